"""The adaptive tracking controller: engines agree, V does not increase, 90 deg pitch, baselines."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from auvkit.control import (
    AdaptiveTrackingController,
    FixedModelController,
    MeasurementNoise,
    RegressorTerms,
)
from auvkit.errors import ConfigError
from auvkit.guidance import Circle, ConstantPose, Helix, RotatingAttitude, SetpointReference, StraightLine
from auvkit.model import load_vehicle
from auvkit.sim import make_state, simulate

HELIX = Helix(2.0, 0.1, 0.05, attitude=RotatingAttitude((0.1, 0.2, 0.3), (0, 1, 0), 0.2, 0.3, 0.2))


def _perturbed(v):
    return v.scaled(mass=1.3, added_mass=0.6, linear_damping=1.5, quadratic_damping=0.5)


def _on(traj, t=0.0):
    r = traj.at(t)
    return make_state(r.position, r.quaternion, r.body_velocity)


@pytest.mark.parametrize("regressor", ["reference", "desired"])
@pytest.mark.parametrize(
    "options",
    [
        {},
        {"sigma": 0.1, "dead_zone": 0.01},
        {"tau_max": [30, 30, 30, 3, 3, 3]},
        {"measurement_noise": MeasurementNoise(0.01, 0.005, 0.01, 0.005, 0.1, 10.0, seed=3)},
    ],
    ids=["plain", "sigma+deadzone", "saturated", "noise"],
)
def test_compiled_and_python_engines_agree(bandara, regressor, options):
    ctrl = AdaptiveTrackingController.for_vehicle(
        _perturbed(bandara), HELIX, kd=[20] * 6, lam=[1] * 6, gamma=0.5, regressor=regressor, **options
    )
    assert ctrl.compiled_spec() is not None
    x0 = make_state([0.3, -0.2, 0.1], [0.1, 0.1, 0.1])
    rc = simulate(bandara, ctrl, t_final=2.0, dt=0.01, x0=x0, engine="compiled")
    rp = simulate(bandara, ctrl, t_final=2.0, dt=0.01, x0=x0, engine="python")
    assert rc.meta["engine"] == "compiled" and rp.meta["engine"] == "python"
    assert np.max(np.abs(rc.x - rp.x)) < 1e-12
    assert np.max(np.abs(rc.xc - rp.xc)) < 1e-12
    assert np.max(np.abs(rc.tau - rp.tau)) < 1e-12 * max(1.0, np.max(np.abs(rc.tau)))
    for name in ctrl.signal_names:
        assert np.max(np.abs(rc.signals[name] - rp.signals[name])) < 1e-12 * max(
            1.0, np.max(rc.signals[name])
        )
    # the estimates did move
    assert np.max(np.abs(rc.xc[-1] - ctrl.theta0)) > 1e-3


def test_lyapunov_function_does_not_increase_when_the_plant_has_the_model_structure(bandara):
    """V = 1/2 s^T M s + 1/2 theta~^T Gamma^-1 theta~ (eq. 26); V' = -s^T (K_D + D) s (docs/control.md)."""
    terms = RegressorTerms.for_vehicle(bandara)  # mass (with off-diagonals), Coriolis, damping, restoring
    ctrl = AdaptiveTrackingController(
        HELIX,
        terms,
        kd=[20] * 6,
        lam=[1] * 6,
        gamma=0.5,
        theta0=terms.values(_perturbed(bandara)),
        theta_true=terms.values(bandara),
        lyapunov_mass=bandara.mass_matrix(),
        regressor="reference",
    )
    r = simulate(bandara, ctrl, t_final=30.0, dt=0.01, x0=make_state([0.3, -0.2, 0.1], [0.1, 0.1, 0.1]))
    V = r.signals["V"]
    assert V[0] > 1.0  # a real transient
    assert np.max(np.diff(V)) <= 1e-9 * V[0]
    assert V[-1] < 0.99 * V[0]
    # V1 alone is not monotone: the adaptation trades it against V2
    assert np.max(np.diff(r.signals["V1"])) > 0 or np.max(np.diff(r.signals["V2"])) > 0


def test_exact_model_on_the_trajectory_stays_on_it(bandara):
    ctrl = AdaptiveTrackingController.for_vehicle(bandara, HELIX, kd=[20] * 6, lam=[1] * 6, gamma=0.5)
    r = simulate(bandara, ctrl, t_final=20.0, dt=0.01, x0=_on(HELIX))
    assert np.max(r.signals["position_error"]) < 1e-7
    assert np.max(r.signals["attitude_error"]) < 1e-7
    np.testing.assert_allclose(r.xc[-1], ctrl.theta0, atol=1e-7)


@pytest.mark.parametrize("nominal", ["exact", "perturbed"])
def test_tracks_through_90_deg_pitch_on_the_6dof_bandara(bandara, nominal):
    """Pitch rotates at 0.05 rad/s through theta = 90 deg (Euler-singular) while the vehicle moves."""
    att = RotatingAttitude((0.0, 0.0, 0.4), (0.0, 1.0, 0.0), rate=0.05)
    traj = StraightLine([0, 0, 0], [0.1, 0.05, 0.0], attitude=att)
    model = bandara if nominal == "exact" else _perturbed(bandara)
    ctrl = AdaptiveTrackingController.for_vehicle(
        model, traj, kd=[30] * 6, lam=[2] * 6, gamma=1.0, regressor="reference"
    )
    x0 = _on(traj)
    x0[:3] += [0.1, -0.1, 0.05]
    r = simulate(bandara, ctrl, t_final=50.0, dt=0.01, x0=x0)
    assert r.ok
    pitch = r.euler[:, 1]
    i90 = int(np.argmax(pitch))
    assert pitch[i90] > np.radians(89.9)  # the vehicle passed 90 deg (Euler pitch peaks there) ...
    assert 30.0 < r.t[i90] < 33.0
    # ... tracking it there, with a unit quaternion
    att_err = np.degrees(r.signals["attitude_error"])
    after = r.t > 10.0
    tol = 0.1 if nominal == "exact" else 1.5  # deg; the perturbed model adapts during the turn
    assert np.max(att_err[after]) < tol
    assert att_err[i90] < tol
    assert np.max(r.signals["position_error"][after]) < (0.005 if nominal == "exact" else 0.01)
    assert np.max(np.abs(np.linalg.norm(r.quaternion, axis=1) - 1.0)) < 1e-12


def test_paper_regressor_has_zero_pitch_and_yaw_rows_on_the_circle():
    terms = RegressorTerms.from_model((0, 1, 2, 4, 5), linear_damping=False)
    tr = Circle.paper()
    ctrl = AdaptiveTrackingController(
        tr,
        terms,
        kd=[10, 15, 40, 10, 10],
        lam=[45, 15, 20, 20, 20],
        gamma=np.ones(10),
        theta0=np.ones(10),
        regressor="desired",
    )
    for t in (0.0, 50.0, 300.0):
        Phi = ctrl.regressor_matrix(t, _on(tr, t))
        np.testing.assert_allclose(Phi[3:], 0.0, atol=1e-15)  # q_d = r_d = 0 (not persistently exciting)
        assert np.any(Phi[:3] != 0.0)


def test_projection_keeps_estimates_physical():
    terms = RegressorTerms.from_model((0,), linear_damping=False)
    kw = {"kd": [1.0], "lam": [1.0], "gamma": [1e3, 1e3], "theta0": [1e-6, 0.0]}
    ctrl = AdaptiveTrackingController(ConstantPose([1.0, 0, 0]), terms, **kw)
    raw_ctrl = AdaptiveTrackingController(ConstantPose([1.0, 0, 0]), terms, projection=False, **kw)
    # behind the target, moving towards it: the raw law drives the mass estimate below its bound
    x = make_state([0.0, 0, 0], [0, 0, 0], [0.3, 0, 0, 0, 0, 0])
    raw = raw_ctrl.derivative(0.0, x, ctrl.theta0)
    proj = ctrl.derivative(0.0, x, ctrl.theta0)
    assert raw[0] < 0 and proj[0] == 0.0  # mass stays >= its lower bound
    assert proj[1] == raw[1] > 0  # moving inside the bounds is allowed
    # the same holds along a run with the compiled kernel
    r = simulate(load_vehicle("bandara"), ctrl, t_final=5.0, x0=x)
    lo, _ = terms.physical_bounds()
    assert np.all(r.xc >= lo - 1e-9)


def test_fixed_model_baseline_is_the_adaptive_law_frozen(bandara):
    ctrl = AdaptiveTrackingController.for_vehicle(
        _perturbed(bandara), HELIX, kd=[20] * 6, lam=[1] * 6, gamma=0.5
    )
    fixed = ctrl.fixed_model()
    assert isinstance(fixed, FixedModelController) and fixed.n_states == 0
    x = make_state([0.3, -0.2, 0.1], [0.1, 0.1, 0.1], [0.1, 0, 0, 0, 0.02, 0])
    np.testing.assert_allclose(
        fixed.output(1.0, x, np.zeros(0)), ctrl.output(1.0, x, ctrl.theta0), atol=1e-13
    )
    rc = simulate(bandara, fixed, t_final=1.0, dt=0.01, x0=x, engine="compiled")
    rp = simulate(bandara, fixed, t_final=1.0, dt=0.01, x0=x, engine="python")
    assert np.max(np.abs(rc.x - rp.x)) < 1e-12
    assert np.all(rc.signals["V2"] == 0.0)


def test_four_dof_use_with_a_settable_reference(bandara):
    """Surge speed, roll, pitch, yaw from a guidance-like setpoint (issue 5's use); sway and heave free."""
    ref = SetpointReference()
    ref.set_body([0, 0, 0], [0.0, 0.2, 0.5], [0.3, 0, 0, 0, 0, 0])
    ctrl = AdaptiveTrackingController.for_vehicle(
        _perturbed(bandara),
        ref,
        ("surge", "roll", "pitch", "yaw"),
        kd=[20, 5, 5, 5],
        lam=[0, 1, 1, 1],
        gamma=5.0,
    )
    assert ctrl.dof_names == ("surge", "roll", "pitch", "yaw")
    # the sway and heave masses are parameters too: their Coriolis terms (the Munk moment) reach yaw
    assert {"M[1,1]", "M[2,2]"} <= set(ctrl.terms.names)
    r = simulate(bandara, ctrl, t_final=120.0, dt=0.01)
    assert r.meta["engine"] == "compiled"
    assert r.nu[-1, 0] == pytest.approx(0.3, abs=0.005)
    assert np.degrees(r.signals["attitude_error"][-1]) < 0.1
    assert np.all(r.tau_cmd[:, 1:3] == 0.0)  # sway and heave are not commanded


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"kd": [1, 2]}, "kd needs 6 values"),
        ({"lam": [-1] * 6}, "lam must be non-negative"),
        ({"regressor": "slotine"}, "regressor must be"),
        ({"gamma": [1.0, 2.0]}, "gamma needs"),
        ({"theta0": "neg"}, "theta0 outside the projection bounds for M\\[0,0\\]"),
        ({"dead_zone": -1.0}, "dead_zone and sigma"),
    ],
)
def test_bad_controller_arguments_get_one_line(bandara, kwargs, match):
    terms = RegressorTerms.for_vehicle(bandara)
    base = {"kd": [1] * 6, "lam": [1] * 6, "gamma": 1.0, "theta0": terms.values(bandara)}
    if kwargs.get("theta0") == "neg":
        th = terms.values(bandara)
        th[0] = -1.0
        kwargs = {"theta0": th}
    base.update(kwargs)
    with pytest.raises(ConfigError, match=match) as exc:
        AdaptiveTrackingController(HELIX, terms, **base)
    assert "\n" not in str(exc.value)


def test_table6_plant_helper_matches_table_6():
    from auvkit.experiments.circle import table6_plant

    plant = table6_plant()
    M = plant.mass_matrix()
    np.testing.assert_allclose(np.diag(M)[[0, 1, 2, 4, 5]], [28.960, 38.074, 85.936, 1.355, 0.584], atol=1e-3)
    assert np.count_nonzero(M - np.diag(np.diag(M))) == 0
    np.testing.assert_allclose(
        np.diag(plant.quadratic_damping)[[0, 1, 2, 4, 5]], [32.1, 56.32, 73.58, 0.531, 0.345]
    )
    np.testing.assert_allclose(np.diag(plant.linear_damping)[[0, 4, 5]], [0.013, 0.373, 0.125])
    assert not (plant.options.rigid_coriolis or plant.options.added_coriolis or plant.options.restoring)
    assert dataclasses.is_dataclass(plant)
