"""Reference trajectories: analytic cases, C2 checks, compiled twins, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from auvkit.core.trajectory_kernels import N_OUT, traj_eval
from auvkit.guidance import (
    AnalyticTrajectory,
    Circle,
    ConstantPose,
    Helix,
    Reference,
    RotatingAttitude,
    SetpointReference,
    StraightLine,
    TrajectoryError,
    WaypointSpline,
)
from auvkit.model.kinematics import euler_to_quat, quat_to_euler

WAYPOINTS = ([0.0, 10.0, 20.0, 35.0], [[0, 0, 0], [5, 1, 1], [6, 6, 2], [0, 3, 0]])


def builtins():
    rot = RotatingAttitude((0.1, 0.2, 0.3), (0.0, 1.0, 0.0), rate=0.1, amplitude=0.3, frequency=0.2)
    return [
        Circle.paper(),
        Helix(2.0, 0.1, 0.05, center=(1, 2, 3), phase=0.3, attitude=rot),
        StraightLine([1, 2, 3], [0.1, 0.2, -0.05], attitude=(0.0, 0.1, -0.4)),
        ConstantPose([1, 2, 3], [0.1, 0.2, 0.3]),
        WaypointSpline(*WAYPOINTS, attitude=rot),
    ]


def test_circle_is_eq_44():
    tr = Circle.paper()
    for t in (0.0, 12.5, 100.0, 630.0):
        r = tr.at(t)
        expect = [5 * np.sin(0.02 * t), 5 * np.cos(0.02 * t), 0.5 * np.sin(0.02 * t)]
        np.testing.assert_allclose(r.position, expect, atol=1e-14)
        np.testing.assert_allclose(
            r.velocity, [0.1 * np.cos(0.02 * t), -0.1 * np.sin(0.02 * t), 0.01 * np.cos(0.02 * t)], atol=1e-14
        )
        np.testing.assert_allclose(r.euler, [0.0, np.pi / 4, np.pi / 6], atol=1e-14)
        np.testing.assert_allclose(r.angular_velocity, 0.0)


@pytest.mark.parametrize("tr", builtins(), ids=lambda t: type(t).__name__)
def test_builtins_are_c2_and_compiled_twin_agrees(tr):
    tr.verify_c2((-5.0, 60.0))
    data = tr.compiled_data()
    out = np.empty(N_OUT)
    for t in np.linspace(-5.0, 60.0, 37):
        traj_eval(data, 0, t, out, 0)
        np.testing.assert_allclose(out, tr.at(t).as_vector(), rtol=0, atol=1e-12)


def test_compiled_twin_reads_at_an_offset():
    tr = Helix(2.0, 0.1, 0.05)
    data = np.concatenate([np.full(7, np.nan), tr.compiled_data()])
    out = np.full(N_OUT + 3, -1.0)
    traj_eval(data, 7, 3.0, out, 3)
    np.testing.assert_allclose(out[3:], tr.at(3.0).as_vector(), atol=1e-14)
    assert np.all(out[:3] == -1.0)


def test_spline_passes_through_waypoints_and_extends_linearly():
    tr = WaypointSpline(*WAYPOINTS)
    for t, p in zip(*WAYPOINTS, strict=True):
        np.testing.assert_allclose(tr.at(t).position, p, atol=1e-12)
    # natural ends: zero acceleration, so the extension is a straight line
    r0, r1 = tr.at(35.0), tr.at(45.0)
    np.testing.assert_allclose(r0.acceleration, 0.0, atol=1e-12)
    np.testing.assert_allclose(r1.position, r0.position + 10.0 * r0.velocity, atol=1e-12)


def test_helix_and_line_analytic():
    h = Helix(2.0, 0.5, -0.1)
    r = h.at(1.0)
    assert np.hypot(*r.position[:2]) == pytest.approx(2.0)
    assert np.linalg.norm(r.acceleration[:2]) == pytest.approx(2.0 * 0.25)
    assert r.velocity[2] == pytest.approx(-0.1)
    line = StraightLine([0, 0, 0], [0.3, 0.0, 0.1])
    np.testing.assert_allclose(line.at(10.0).position, [3.0, 0.0, 1.0])


def test_rotating_attitude_passes_through_90_deg_pitch():
    att = RotatingAttitude((0.0, 0.0, 0.3), (0.0, 1.0, 0.0), rate=0.05)
    tr = ConstantPose([0, 0, 0], att)
    t90 = (np.pi / 2) / 0.05
    e = quat_to_euler(tr.at(t90).quaternion)
    assert e[1] == pytest.approx(np.pi / 2, abs=1e-6)
    tr.verify_c2((0.0, 2 * t90))
    np.testing.assert_allclose(tr.at(t90).angular_velocity, [0.0, 0.05, 0.0])


def test_body_terms_round_trip():
    nu = np.array([0.4, 0.05, -0.02, 0.01, 0.02, -0.03])
    nud = np.array([0.01, 0.0, 0.002, 0.001, -0.002, 0.0])
    r = Reference.from_body([1, 2, 3], [0.1, 0.2, 0.3], nu, nud)
    np.testing.assert_allclose(r.body_velocity, nu, atol=1e-15)
    np.testing.assert_allclose(r.body_acceleration, nud, atol=1e-15)
    np.testing.assert_allclose(Reference.from_vector(r.as_vector()).as_vector(), r.as_vector())


def test_setpoint_reference_is_settable_and_compiled():
    ref = SetpointReference()
    ref.set_body([1, 0, 2], [0.0, 0.3, 1.0], [0.5, 0, 0, 0, 0, 0])
    out = np.empty(N_OUT)
    traj_eval(ref.compiled_data(), 0, 5.0, out, 0)
    np.testing.assert_allclose(out, ref.reference(5.0).as_vector())
    np.testing.assert_allclose(ref.reference(0.0).quaternion, euler_to_quat(0.0, 0.3, 1.0))


def test_analytic_trajectory_accepted_when_consistent():
    tr = AnalyticTrajectory(
        lambda t: [np.sin(t), t**2, 0.0],
        lambda t: [np.cos(t), 2 * t, 0.0],
        lambda t: [-np.sin(t), 2.0, 0.0],
        check_span=(0.0, 10.0),
    )
    np.testing.assert_allclose(tr.at(1.0).acceleration, [-np.sin(1.0), 2.0, 0.0])
    assert tr.compiled_data() is None


def test_analytic_trajectory_without_continuous_second_derivative_is_refused():
    # p = t|t|/2 has p' = |t| and p'' = sign(t): C1, not C2 (the note under eq. 44)
    with pytest.raises(TrajectoryError, match="not C2 near t = "):
        AnalyticTrajectory(
            lambda t: [0.5 * t * abs(t), 0, 0],
            lambda t: [abs(t), 0, 0],
            lambda t: [np.sign(t), 0, 0],
            check_span=(-1.0, 1.0),
            check_points=200,
        )


def test_analytic_trajectory_with_wrong_derivative_is_refused():
    with pytest.raises(TrajectoryError, match="position does not integrate"):
        AnalyticTrajectory(
            lambda t: [np.sin(t), 0, 0],
            lambda t: [2 * np.cos(t), 0, 0],
            lambda t: [-2 * np.sin(t), 0, 0],
            check_span=(0.0, 5.0),
        )


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: WaypointSpline([0, 2, 1], [[0, 0, 0]] * 3), "increase strictly"),
        (lambda: WaypointSpline([0, 1], [[0, 0, 0]]), "2 rows of 3"),
        (lambda: Circle(5.0, float("nan")), "omega must be finite"),
        (lambda: ConstantPose([0, 0], (0, 0, 0)), "position must be 3"),
        (lambda: ConstantPose([0, 0, 0], (0, 0, 0, 0)), "zero norm"),
        (lambda: RotatingAttitude(axis=(0, 0, 0)), "non-zero"),
        (lambda: AnalyticTrajectory(1.0, None, None), "must be a function"),
    ],
)
def test_bad_trajectories_get_one_line(make, match):
    with pytest.raises(TrajectoryError, match=match) as exc:
        make()
    assert "\n" not in str(exc.value)
