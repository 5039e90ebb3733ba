"""The simulator: both engines agree, energy, RK4 order, currents, divergence, results."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from auvkit.control import PoseHoldPD
from auvkit.errors import ConfigError, DivergenceError
from auvkit.model.kinematics import quat_to_rot
from auvkit.sim import ConstantWrench, FunctionController, make_state, simulate
from tests.conftest import offset_vehicle

X0 = make_state([1.0, -2.0, 0.5], [0.3, -0.2, 1.0], [0.3, 0.1, -0.1, 0.4, -0.3, 0.5])


def _pd(vehicle=None):
    return PoseHoldPD(kp=[20, 20, 20, 5, 5, 5], kd=[30, 30, 30, 3, 3, 3], position=[0.5, 0.2, -0.3],
                      quaternion=[0.9, 0.1, -0.2, 0.3], vehicle=vehicle)


@pytest.mark.parametrize(
    "case",
    ["pd", "pd_gcomp", "pd_no_restoring", "pd_sampled", "constant_current", "tau_e", "offsets"],
)
def test_compiled_and_python_engines_agree_to_1e12(bandara, case):
    v = bandara
    kw = {}
    ctrl = _pd()
    if case == "pd_gcomp":
        ctrl = _pd(v)
    elif case == "pd_no_restoring":
        v = v.with_options(restoring=False)
    elif case == "pd_sampled":
        kw["sampled"] = True
    elif case == "constant_current":
        kw["current"] = np.array([0.2, -0.1, 0.05])
    elif case == "tau_e":
        kw["tau_e"] = np.array([1.0, -0.5, 0.3, 0.05, -0.02, 0.1])
        kw["current"] = np.array([0.1, 0.1, 0.0])
    elif case == "offsets":
        v = offset_vehicle(bandara, np.random.default_rng(7))
        ctrl = _pd(v)
    a = simulate(v, ctrl, t_final=8.0, dt=0.01, x0=X0, engine="compiled", **kw)
    b = simulate(v, ctrl, t_final=8.0, dt=0.01, x0=X0, engine="python", **kw)
    assert a.meta["engine"] == "compiled" and b.meta["engine"] == "python"
    assert a.ok and b.ok and len(a) == len(b) == 801
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.tau, b.tau, rtol=1e-12, atol=1e-11)
    assert np.max(np.abs(a.x[-1] - a.x[0])) > 0.1  # it moved


def test_constant_wrench_engines_agree(bandara):
    tau = np.array([5.0, -2.0, 1.0, 0.1, -0.2, 0.3])
    a = simulate(bandara, ConstantWrench(tau), t_final=5.0, dt=0.01, x0=X0, engine="compiled")
    b = simulate(bandara, FunctionController(lambda t, x: tau), t_final=5.0, dt=0.01, x0=X0)
    assert b.meta["engine"] == "python"
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.tau, np.tile(tau, (len(a), 1)))


def test_seeded_determinism_bit_identical(bandara):
    a = simulate(bandara, _pd(bandara), t_final=2.0, dt=0.01, x0=X0)
    b = simulate(bandara, _pd(bandara), t_final=2.0, dt=0.01, x0=X0)
    np.testing.assert_array_equal(a.x, b.x)


def _kinetic(v, nu):
    M = v.mass_matrix()
    return 0.5 * np.einsum("ni,ij,nj->n", nu, M, nu)


@pytest.mark.parametrize("engine", ["compiled", "python"])
@pytest.mark.parametrize("no_restoring_work", ["restoring_off", "W_eq_B_rG_eq_rB"])
def test_passivity_kinetic_energy_never_increases(bandara, engine, no_restoring_work):
    """tau = 0 and g doing no work: dE/dt = -nu^T D(nu) nu <= 0 (C is skew, Fossen eq. 6.43)."""
    if no_restoring_work == "restoring_off":
        v = offset_vehicle(bandara, np.random.default_rng(3)).with_options(restoring=False)
    else:
        v = offset_vehicle(bandara, np.random.default_rng(4))
        v = dataclasses.replace(v, r_b=v.r_g.copy(), buoyancy=v.weight)
        np.testing.assert_allclose(v.restoring(X0[:7]), 0.0, atol=1e-12)
    x0 = make_state([0, 0, 0], [0.4, -0.3, 2.0], [0.5, -0.4, 0.3, 1.5, -1.0, 2.0])
    t_final = 20.0 if engine == "compiled" else 4.0
    r = simulate(v, None, t_final=t_final, dt=0.005, x0=x0, engine=engine)
    E = _kinetic(v, r.nu)
    dE = np.diff(E)
    assert np.all(dE <= 1e-13 * E[0]), f"energy rose by {dE.max():.3g} J"
    assert E[-1] < 0.7 * E[0]  # and damping did dissipate
    # the energy drop matches the damping work: dE/dt = -nu^T D(nu) nu (trapezoid)
    Dnu = np.array([v.damping(n) @ n for n in r.nu])
    power = np.einsum("ni,ni->n", r.nu, Dnu)
    work = np.sum(0.5 * (power[1:] + power[:-1])) * 0.005
    assert E[0] - E[-1] == pytest.approx(work, rel=1e-3)


def test_passivity_without_damping_conserves_energy(bandara):
    """With D = 0 as well, 1/2 nu^T M nu is a constant of motion (to RK4 accuracy)."""
    v = dataclasses.replace(offset_vehicle(bandara, np.random.default_rng(5)).with_options(restoring=False),
                            linear_damping=np.zeros((6, 6)), quadratic_damping=np.zeros((6, 6)))
    x0 = make_state([0, 0, 0], [0.1, 0.2, 0.3], [0.5, -0.4, 0.3, 1.5, -1.0, 2.0])
    r = simulate(v, None, t_final=10.0, dt=0.002, x0=x0)
    E = _kinetic(v, r.nu)
    assert np.max(np.abs(E - E[0])) < 1e-8 * E[0]  # measured 1.7e-9: RK4's truncation error


def _reference(v, ctrl, x0, t_final, dt=0.05, **kw):
    return simulate(v, ctrl, t_final=t_final, dt=dt, x0=x0, engine="python", method="DOP853",
                    rtol=1e-13, atol=1e-13, **kw)


def test_rk4_global_error_is_fourth_order(bandara):
    """Halving dt divides the RK4 error by about 16, against DOP853 at rtol = atol = 1e-13.

    Free motion (tau = 0) with restoring, Coriolis, damping and a current; the error is the
    largest state error over the common grid t = 0, 0.1, ..., 4 s. Measured: ratios 16.5,
    15.9, 16.2 (order 4.05, 3.99, 4.02) for dt = 0.1, 0.05, 0.025, 0.0125 s.
    """
    x0 = make_state([1.0, -1.0, 0.5], [0.4, -0.3, 1.0], [0.4, 0.2, -0.2, 0.8, -0.6, 1.0])
    vc = np.array([0.2, 0.1, 0.0])
    ref = _reference(bandara, None, x0, 4.0, dt=0.1, current=vc)
    errs = []
    for dt in [0.1, 0.05, 0.025, 0.0125]:
        r = simulate(bandara, None, t_final=4.0, dt=dt, x0=x0, current=vc)
        errs.append(np.max(np.linalg.norm(r.x[:: round(0.1 / dt)] - ref.x, axis=1)))  # common times
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    order = np.log2(ratios)
    assert np.all((ratios > 13) & (ratios < 19.5)), f"errors {errs}, ratios {ratios}"
    assert np.all(np.abs(order - 4) < 0.25), f"measured order {order}"
    assert errs[-1] < 1e-7


def test_reference_integrator_agrees_with_rk4_at_small_step(bandara):
    x0 = make_state([0, 0, 0], [0.1, 0.2, 0.3], [0.3, 0.0, 0.1, 0.2, 0.1, -0.3])
    ref = _reference(bandara, None, x0, 3.0)
    r = simulate(bandara, None, t_final=3.0, dt=0.005, x0=x0)
    np.testing.assert_allclose(r.x[::10], ref.x, rtol=0, atol=1e-9)
    assert ref.meta["method"] == "DOP853"


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_vehicle_at_rest_in_a_current_drifts_with_it(bandara, engine):
    """tau = 0, start at rest in a constant NED current: the relative velocity decays to zero."""
    vc = np.array([0.3, -0.2, 0.05])
    t_final = 300.0 if engine == "compiled" else 30.0
    r = simulate(bandara, None, t_final=t_final, dt=0.02, current=vc, engine=engine)
    vel_ned = np.array([quat_to_rot(q) @ nu[:3] for q, nu in zip(r.quaternion, r.nu, strict=True)])
    rel = np.linalg.norm(vel_ned - vc, axis=1)
    assert rel[0] == pytest.approx(np.linalg.norm(vc))
    # quadratic drag (sway and heave have no linear term): |nu_r| decays like 1/t
    tol = 0.02 if engine == "compiled" else 0.1
    assert rel[-1] < tol * np.linalg.norm(vc), f"relative speed {rel[-1]:.3g} m/s"
    assert rel[-1] < 0.65 * rel[len(rel) // 2]  # halves when t doubles (1/t: measured 0.53-0.57)
    assert np.max(np.abs(r.nu[-1, 3:])) < (0.001 if engine == "compiled" else 0.05)  # it stops turning
    assert np.max(np.abs(np.linalg.norm(r.quaternion, axis=1) - 1.0)) < 1e-12
    # the drift: the vehicle travels downstream
    assert np.dot(r.position[-1], vc) > 0.5 * np.dot(vc, vc) * t_final


def test_time_varying_current_runs_in_both_engines(bandara):
    def current(t):
        return np.array([0.2 * np.sin(0.1 * t), 0.1, 0.0])

    r = simulate(bandara, None, t_final=2.0, dt=0.01, current=current)
    assert r.meta["engine"] == "compiled" and r.ok  # tabulated at the RK4 stage times
    p = simulate(bandara, None, t_final=2.0, dt=0.01, current=current, engine="python")
    np.testing.assert_allclose(r.x, p.x, rtol=0, atol=1e-12)


def _gust(t):
    """A disturbance of time: a surge and yaw gust, a sway step at 1.005 s (between grid points)."""
    return np.array([8.0 * np.sin(3.0 * t), 4.0 if t > 1.005 else 0.0, 0.0, 0.0, 0.0, 1.5 * np.cos(5.0 * t)])


def test_a_disturbance_of_time_runs_compiled_and_agrees_with_python(bandara):
    kw = dict(t_final=3.0, dt=0.01, x0=X0, current=np.array([0.1, 0.0, 0.0]))
    a = simulate(bandara, _pd(bandara), tau_e=_gust, **kw)
    b = simulate(bandara, _pd(bandara), tau_e=_gust, engine="python", **kw)
    assert a.meta["engine"] == "compiled" and b.meta["engine"] == "python" and a.ok and b.ok
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.tau, b.tau, rtol=1e-12, atol=1e-11)
    # the disturbance acts, and the step at 1.005 s is seen at the midpoint stage, as in Python
    c = simulate(bandara, _pd(bandara), **kw)
    assert np.max(np.abs(c.x - a.x)) > 1e-2
    # control: the same comparison fails for the wrench read half a step late
    late = simulate(bandara, _pd(bandara), tau_e=lambda t: _gust(t - 0.005), **kw)
    assert np.max(np.abs(late.x - b.x)) > 1e-6
    # a sampled controller (held over each step) sees the same table
    s1 = simulate(bandara, _pd(bandara), tau_e=_gust, sampled=True, **kw)
    s2 = simulate(bandara, _pd(bandara), tau_e=_gust, sampled=True, engine="python", **kw)
    np.testing.assert_allclose(s1.x, s2.x, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "bad", [lambda t: np.full(6, np.nan) if t > 0.5 else np.zeros(6), lambda t: np.zeros(3)]
)
def test_a_bad_disturbance_of_time_is_one_clear_error(bandara, bad):
    with pytest.raises(ConfigError, match=r"tau_e\(t\) must return 6 finite numbers .* at t = "):
        simulate(bandara, None, t_final=1.0, dt=0.01, tau_e=bad)


@pytest.mark.parametrize(("engine", "method"), [("compiled", "rk4"), ("python", "rk4"), ("python", "DOP853")])
def test_divergence_error_names_time_and_state_and_keeps_the_partial_result(bandara, engine, method):
    with pytest.raises(DivergenceError) as info:
        simulate(bandara, ConstantWrench([1e4, 0, 0, 0, 0, 0]), t_final=20.0, dt=0.01, engine=engine,
                 method=method)
    err = info.value
    msg = str(err)
    assert "\n" not in msg
    assert f"t = {err.time:.6g} s" in msg
    assert "u = " in msg and "exceeds the bound 12 m/s" in msg
    assert "state [p_n, q, nu] = [" in msg
    r = err.result
    assert r.status == "diverged" and not r.ok and r.message == msg
    assert 2 < len(r) < 10 and r.t[-1] == pytest.approx(err.time)
    np.testing.assert_array_equal(err.state[:13], r.x[-1])
    assert abs(r.nu[-1, 0]) >= 12.0 * (1 - 1e-9)  # the last row is the state that crossed the bound
    assert np.all(np.abs(r.nu[:-1, 0]) < 12.0)
    assert np.all(np.diff(r.x[:, 0]) > 0)  # the rows before are the computed trajectory


def test_divergence_on_nan_and_return_mode(bandara):
    def bad(t, x):
        return np.full(6, np.nan) if t >= 1.0 - 1e-9 else np.zeros(6)

    # sampled control: the NaN command appears first at the grid point t = 1 s
    r = simulate(bandara, bad, t_final=5.0, dt=0.01, sampled=True, on_divergence="return")
    assert r.status == "diverged" and r.t[-1] == pytest.approx(1.0)
    assert "commanded wrench became non-finite" in r.message and "t = 1 s" in r.message
    assert np.all(np.isnan(r.tau_cmd[-1])) and np.all(np.isfinite(r.x))
    # continuous control: RK4's last stage at t = 1 s already poisons the state of that row
    r = simulate(bandara, bad, t_final=5.0, dt=0.01, on_divergence="return")
    assert r.t[-1] == pytest.approx(1.0) and "state became non-finite (u = nan" in r.message


def test_bad_arguments_are_config_errors(bandara):
    with pytest.raises(ConfigError, match="t_final"):
        simulate(bandara, None, t_final=-1.0)
    with pytest.raises(ConfigError, match="x0"):
        simulate(bandara, None, t_final=1.0, x0=np.zeros(12))
    with pytest.raises(ConfigError, match="unit quaternion, its norm is 0"):
        simulate(bandara, None, t_final=1.0, x0=np.zeros(13))
    with pytest.raises(ConfigError, match="engine"):
        simulate(bandara, None, t_final=1.0, engine="gpu")
    with pytest.raises(ConfigError, match="current"):
        simulate(bandara, None, t_final=1.0, current=[np.nan, 0, 0])


def test_results_views_and_euler(bandara):
    x0 = make_state([1, 2, 3], [0.1, -0.2, 0.3], np.zeros(6))
    r = simulate(bandara, _pd(bandara), t_final=1.0, dt=0.1, x0=x0)
    assert r.x.shape == (11, 13) and r.tau.shape == (11, 6) and r.forces.shape == (11, 0)
    np.testing.assert_allclose(r.euler[0], [0.1, -0.2, 0.3], atol=1e-14)
    np.testing.assert_allclose(r.eta[0], [1, 2, 3, 0.1, -0.2, 0.3], atol=1e-14)
    np.testing.assert_array_equal(r.position, r.x[:, :3])
    np.testing.assert_array_equal(r.nu, r.x[:, 7:])


def test_make_state(bandara):
    x = make_state([1, 2, 3], [0, 0, np.pi / 2], [1, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(x[3:7], [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-15)
    np.testing.assert_allclose(make_state(attitude=[2.0, 0, 0, 0])[3:7], [1, 0, 0, 0])
    with pytest.raises(ConfigError):
        make_state(attitude=[0, 0, 0, 0])
    with pytest.raises(ConfigError):
        make_state(position=[1, 2])


def test_callable_environment_equals_constant_environment(bandara):
    """A current and a disturbance given as functions of time (Python engine) match the constants."""
    vc = np.array([0.2, -0.1, 0.05])
    te = np.array([1.0, -0.5, 0.3, 0.05, -0.02, 0.1])
    a = simulate(bandara, _pd(bandara), t_final=3.0, dt=0.01, x0=X0, current=vc, tau_e=te, engine="compiled")
    b = simulate(bandara, _pd(bandara), t_final=3.0, dt=0.01, x0=X0, current=lambda t: vc, tau_e=lambda t: te,
                 engine="python")
    assert b.meta["engine"] == "python"
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    # and tabulated for the compiled engine: the table holds the constants, the run is the same
    d = simulate(bandara, _pd(bandara), t_final=3.0, dt=0.01, x0=X0, current=vc, tau_e=lambda t: te)
    assert d.meta["engine"] == "compiled"
    np.testing.assert_array_equal(d.x, a.x)
    # and the disturbance does act: without it the trajectory differs
    c = simulate(bandara, _pd(bandara), t_final=3.0, dt=0.01, x0=X0, current=vc, engine="compiled")
    assert np.max(np.abs(c.x - a.x)) > 1e-3


def test_storage_check_names_a_run_too_big_for_memory_and_skips_small_ones(monkeypatch):
    from auvkit.sim import simulator

    with pytest.raises(ConfigError, match="would need .* of storage"):
        simulator.check_storage(1e13, 26, "t_final - t0 = 1e11 s at dt = 0.01 s")
    with pytest.raises(ConfigError, match="not a finite number"):
        simulator.check_storage(float("inf"), 26)

    def no_read() -> int:
        raise AssertionError("a small run read /proc/meminfo")

    monkeypatch.setattr(simulator, "available_memory", no_read)
    assert simulator.check_storage(4000.0, 26) == 4000  # 0.8 MB: not worth a look at /proc
    # control: above the threshold the memory is read and a run larger than it is refused
    monkeypatch.setattr(simulator, "available_memory", lambda: 50 * 2**20)
    with pytest.raises(ConfigError, match="more than the 50 MiB"):
        simulator.check_storage(100 * 2**20 / (8 * 26), 26)
