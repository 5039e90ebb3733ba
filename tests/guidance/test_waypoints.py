"""Set-point guidance, eqs. (45)-(50) corrected: geometry, speed law, switching, hold."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvkit.errors import ConfigError
from auvkit.guidance.waypoints import O_DIST, O_INDEX, O_PSI, O_THETA, O_UD, WaypointGuidance, wrap_angle
from auvkit.sim.state import make_state


def _x(pos, att=(0.0, 0.0, 0.0)):
    return make_state(pos, att)


def test_heading_and_pitch_point_the_nose_at_b():
    g = WaypointGuidance([[3.0, 4.0, 0.0]], theta_max=math.radians(80))
    out = g.reference(_x([0, 0, 0]))
    assert out[O_PSI] == pytest.approx(math.atan2(4, 3))
    assert out[O_THETA] == pytest.approx(0.0)
    assert out[O_DIST] == pytest.approx(5.0)
    # B 1 m deeper (NED z down) at 1 m horizontal distance: nose down 45 deg (theta < 0)
    g = WaypointGuidance([[0.6, 0.8, 1.0]], theta_max=math.radians(80))
    out = g.reference(_x([0, 0, 0]))
    assert out[O_THETA] == pytest.approx(-math.pi / 4)
    # eq. (48) as printed, atan(e3/e1) = atan(1/0.6), would give +59 deg: wrong sign and size
    assert out[O_THETA] != pytest.approx(math.atan(1.0 / 0.6))


def test_nose_direction_points_at_b():
    rng = np.random.default_rng(0)
    for _ in range(20):
        b = rng.uniform(-10, 10, 3)
        g = WaypointGuidance([b], theta_max=math.radians(89))
        out = g.reference(_x([0, 0, 0]))
        th, ps = out[O_THETA], out[O_PSI]
        nose = np.array([math.cos(th) * math.cos(ps), math.cos(th) * math.sin(ps), -math.sin(th)])
        np.testing.assert_allclose(nose, b / np.linalg.norm(b), atol=1e-12)


def test_speed_saturates_and_slows_when_misaligned():
    g = WaypointGuidance([[20.0, 0.0, 0.0]], k=0.2, max_speed=0.6)
    assert g.reference(_x([0, 0, 0]))[O_UD] == pytest.approx(0.6)  # saturated (k|e| = 4)
    g = WaypointGuidance([[2.0, 0.0, 0.0]], k=0.2)
    assert g.reference(_x([0, 0, 0]))[O_UD] == pytest.approx(0.4)  # k |e|
    # facing 60 deg away: u_d = k|e| cos(60 deg)
    assert g.reference(_x([0, 0, 0], (0, 0, math.radians(60))))[O_UD] == pytest.approx(0.2)
    # facing away: stop and turn (the printed eq. 46 would be singular at 90 deg)
    assert g.reference(_x([0, 0, 0], (0, 0, math.radians(120))))[O_UD] == 0.0
    sharp = WaypointGuidance([[2.0, 0.0, 0.0]], k=0.2, align_power=2.0)
    assert sharp.reference(_x([0, 0, 0], (0, 0, math.radians(60))))[O_UD] == pytest.approx(0.1)
    paper = WaypointGuidance([[2.0, 0.0, 0.0]], k=0.2, speed_law="paper")
    assert paper.reference(_x([0, 0, 0], (0, 0, math.radians(60))))[O_UD] == pytest.approx(0.6)
    assert paper.reference(_x([0, 0, 0], (0, 0, math.radians(90))))[O_UD] == pytest.approx(0.6)


@settings(max_examples=100, deadline=None)
@given(st.floats(-20, 20), st.floats(-20, 20), st.floats(-20, 20), st.floats(-3.1, 3.1), st.floats(-1.0, 1.0))
def test_speed_is_bounded_and_finite(x, y, z, psi, theta):
    g = WaypointGuidance([[1.0, 2.0, 3.0]], acceptance_radius=0.1)
    out = g.reference(_x([x, y, z], (0.0, theta, psi)))
    assert np.all(np.isfinite(out))
    assert 0.0 <= out[O_UD] <= 0.6
    assert abs(out[O_THETA]) <= math.radians(45) + 1e-12


def test_switching_through_set_points_and_hold():
    wp = [[1.0, 0, 0], [1.0, 5.0, 0], [4.0, 5.0, 0]]
    g = WaypointGuidance(wp, acceptance_radius=0.5)
    assert g.reference(_x([0, 0, 0]))[O_INDEX] == 0
    assert g.reference(_x([0.7, 0, 0]))[O_INDEX] == 1  # inside 0.5 m of set-point 1
    assert g.reference(_x([0.0, 0, 0]))[O_INDEX] == 1  # latched: no going back
    out = g.reference(_x([1.0, 4.8, 0]))
    assert out[O_INDEX] == 2 and not g.done
    out = g.reference(_x([3.8, 5.1, 0], (0, 0, 0.3)))
    assert g.done and out[O_UD] == 0.0 and out[O_THETA] == 0.0 and out[O_PSI] == pytest.approx(0.3)
    assert g.state[3] == 3  # three set-points reached
    g.reset()
    assert g.reference(_x([0, 0, 0]))[O_INDEX] == 0 and not g.done


def test_wrap_angle():
    for a in np.linspace(-10, 10, 41):
        w = wrap_angle(a)
        assert -math.pi < w <= math.pi + 1e-12
        assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-12)
        assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"waypoints": [[0, 0]]}, "list of \\[x, y, z\\]"),
        ({"waypoints": [[0, 0, 0], [1, float("nan"), 0]]}, "waypoint 2 is not finite"),
        ({"waypoints": [[1, 0, 0]], "k": -1.0}, "guidance k"),
        ({"waypoints": [[1, 0, 0]], "acceptance_radius": 0.0}, "acceptance_radius"),
        ({"waypoints": [[1, 0, 0]], "speed_law": "fast"}, "speed_law"),
    ],
)
def test_bad_input_is_named(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        WaypointGuidance(**kwargs)


def test_nan_state_is_refused():
    g = WaypointGuidance([[1.0, 0, 0]])
    x = _x([0, 0, 0])
    x[0] = np.nan
    with pytest.raises(ConfigError, match="not finite"):
        g.reference(x)
