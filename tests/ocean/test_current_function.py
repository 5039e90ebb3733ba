"""A current given as a function of time runs in both engines and they agree."""

from __future__ import annotations

import numpy as np
import pytest

from auvkit import load_vehicle
from auvkit.errors import ConfigError
from auvkit.ocean import OceanCurrent
from auvkit.sim import make_state, simulate


def _tide(t: float) -> np.ndarray:
    """A turning, strengthening current (m/s): its rate feeds the added-mass term."""
    return np.array([0.3 * np.sin(0.4 * t), 0.2 * np.cos(0.25 * t) + 0.02 * t, 0.05 * np.sin(t)])


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("bandara")


def test_function_of_time_current_runs_compiled_and_equals_the_python_engine(vehicle):
    from auvkit.control import PoseHoldPD

    pd = PoseHoldPD(kp=np.array([40.0, 40, 40, 8, 8, 8]), kd=np.array([60.0, 60, 60, 4, 4, 4]),
                    position=np.array([1.0, 0.5, 10.5]), vehicle=vehicle)
    kw = dict(t_final=8.0, dt=0.02, x0=make_state([0.0, 0.0, 10.0], [0.0, 0.0, 0.3]), current=_tide)
    a = simulate(vehicle, pd, **kw)  # auto: compiled now
    b = simulate(vehicle, pd, engine="python", **kw)
    assert a.meta["engine"] == "compiled" and b.meta["engine"] == "python"
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-11)
    np.testing.assert_allclose(a.tau, b.tau, rtol=0, atol=1e-9)
    # the current matters (negative control: the same run in still water differs), and so does
    # its rate (the added-mass term): a current held at its grid-point value differs too
    still = simulate(vehicle, pd, **{**kw, "current": None})
    assert np.abs(still.position - a.position).max() > 1e-2

    table = OceanCurrent.time_series(_tide, 0.0, 0.02, 400)
    n = int(table.mean_data[0])
    no_rate = OceanCurrent(table.mean_kind, table.mean_data.copy())
    no_rate.mean_data[3 + 3 * n :] = 0.0  # the same current, its rate left out
    c = simulate(vehicle, pd, **{**kw, "current": no_rate})
    d = simulate(vehicle, pd, **{**kw, "current": table})
    np.testing.assert_allclose(d.x, a.x, rtol=0, atol=1e-12)
    assert np.abs(c.position - a.position).max() > 1e-5


def test_time_series_reads_back_the_function_and_its_rate_at_the_stage_times():
    from auvkit.core import ocean_kernels as ok

    cur = OceanCurrent.time_series(_tide, 1.0, 0.1, 20)
    assert cur.mean_kind == ok.M_SERIES
    z = np.array([0.0, 0, 5, 1, 0, 0, 0, 0.5, 0, 0, 0, 0, 0])
    for t in (1.0, 1.05, 1.7, 1.75, 3.0):
        vc, ac = cur.at(t, 0.1, z)
        np.testing.assert_allclose(vc, _tide(t), rtol=0, atol=1e-14)
        rate = (_tide(t + 1e-6) - _tide(t - 1e-6)) / 2e-6
        np.testing.assert_allclose(ac, rate, rtol=0, atol=1e-9)  # a difference quotient: 1e-16 / h
    assert not cur.left_grid
    cur.at(3.2, 0.1, z)  # past the tabulated run: clamped to the last node and flagged
    assert cur.left_grid


def test_a_bad_function_of_time_is_named():
    with pytest.raises(ConfigError, match="current\\(t\\) must return 3 finite numbers"):
        OceanCurrent.time_series(lambda t: np.array([np.nan, 0.0, 0.0]), 0.0, 0.1, 5)
    with pytest.raises(ConfigError, match="current\\(t\\) must return 3 finite numbers"):
        OceanCurrent.time_series(lambda t: np.zeros(2), 0.0, 0.1, 5)
