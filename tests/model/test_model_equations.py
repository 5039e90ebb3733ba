"""The equations of motion (paper eq. 4), the decoupled form (eq. 42), currents, and the vehicle file."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from auvkit.model import load_vehicle
from auvkit.model.kinematics import euler_to_quat

TABLE6_M = np.array([28.960, 38.074, 85.936, 1.355, 0.584])  # m11..m55: surge, sway, heave, pitch, yaw
DOFS5 = [0, 1, 2, 4, 5]


def table6_damping(i: int, x: float) -> float:
    """Damping force of Table 6 (D_ii as a function of the velocity, sign of a drag)."""
    a, b = {0: (32.1, 0.013), 1: (56.32, 0.0), 2: (73.58, 0.0), 4: (0.531, 0.373), 5: (0.345, 0.125)}[i]
    return a * x * abs(x) + b * x


@pytest.fixture(scope="module")
def diagonal_bandara():
    """Diagonal M_A (the paper's simulations), no C_A, no restoring."""
    v = load_vehicle("bandara", added_coriolis=False, restoring=False)
    return dataclasses.replace(v, added_mass=np.diag(np.diag(v.added_mass)))


def test_decoupled_form_of_eq42_one_dof_at_a_time(diagonal_bandara):
    """With diagonal M_A and no C_A, motion in one DOF obeys m_ii nu_i' + d_ii(nu_i) = tau_i (eq. 42)."""
    v = diagonal_bandara
    eta = np.zeros(6)
    for k, i in enumerate(DOFS5):
        for speed, force in [(0.4, 3.0), (-0.25, -1.0), (0.6, 0.0)]:
            nu = np.zeros(6)
            nu[i] = speed
            tau = np.zeros(6)
            tau[i] = force
            acc = v.acceleration(eta, nu, tau)
            expected = (force - table6_damping(i, speed)) / TABLE6_M[k]
            assert acc[i] == pytest.approx(expected, rel=1e-3, abs=1e-12)  # Table 6 rounds m to 3 digits
            others = np.delete(acc, i)
            np.testing.assert_allclose(others, 0.0, atol=1e-15)  # C_RB nu = 0 for one-DOF motion


def test_decoupled_form_of_eq42_all_dofs(diagonal_bandara):
    """Without C_RB too, all five DOFs of eq. (42) decouple for any velocity."""
    v = diagonal_bandara.with_options(rigid_coriolis=False)
    nu = np.array([0.3, -0.2, 0.15, 0.0, 0.5, -0.4])
    tau = np.array([2.0, -1.0, 0.5, 0.0, 0.3, 0.1])
    acc = v.acceleration(np.zeros(6), nu, tau)
    for k, i in enumerate(DOFS5):
        assert acc[i] == pytest.approx((tau[i] - table6_damping(i, nu[i])) / TABLE6_M[k], rel=1e-3)


def test_damping_matrix_and_force(bandara):
    nu = np.array([0.5, -0.3, 0.2, 1.0, -2.0, 1.5])
    D = bandara.damping(nu)
    Dnu = D @ nu
    # Table 4 at 0.5 m/s (surge 8.032 N) and Table 5 at 2 rad/s (pitch 2.870 N m): the fits
    assert Dnu[0] == pytest.approx(8.032, rel=2e-3)
    assert -Dnu[4] == pytest.approx(2.870, rel=0.06)
    assert nu @ D @ nu > 0  # dissipative


def test_acceleration_is_M_inverse_of_the_force_balance(bandara, rng):
    """M nu' + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g = tau + tau_e + M_A nu_c' (eq. 4)."""
    from auvkit.model.kinematics import quat_to_rot
    from auvkit.model.vehicle import coriolis_from_mass

    for _ in range(20):
        q = euler_to_quat(*rng.uniform(-1.2, 1.2, 3))
        eta = np.concatenate([rng.normal(size=3), q])
        nu = rng.normal(scale=0.4, size=6)
        tau = rng.normal(scale=5, size=6)
        tau_e = rng.normal(scale=2, size=6)
        vc = rng.normal(scale=0.3, size=3)
        acc = bandara.acceleration(eta, nu, tau, vc, tau_e=tau_e)
        R = quat_to_rot(q)
        nu_r = nu - np.concatenate([R.T @ vc, np.zeros(3)])
        nu_c_dot = np.concatenate([-np.cross(nu[3:], R.T @ vc), np.zeros(3)])
        lhs = (
            bandara.mass_matrix() @ acc
            + coriolis_from_mass(bandara.rigid_body_mass, nu) @ nu
            + coriolis_from_mass(bandara.added_mass, nu_r) @ nu_r
            + bandara.damping(nu_r) @ nu_r
            + bandara.restoring(eta)
        )
        np.testing.assert_allclose(lhs, tau + tau_e + bandara.added_mass @ nu_c_dot, atol=1e-12)


def test_vehicle_drifting_with_the_current_feels_no_force(bandara):
    """nu = nu_c (at rest relative to the water, W = B, level): nu' = 0."""
    vc = np.array([0.3, -0.1, 0.05])
    q = euler_to_quat(0.0, 0.0, 0.7)
    from auvkit.model.kinematics import quat_to_rot

    nu = np.concatenate([quat_to_rot(q).T @ vc, np.zeros(3)])
    acc = bandara.acceleration(np.concatenate([np.zeros(3), q]), nu, np.zeros(6), vc)
    np.testing.assert_allclose(acc, 0.0, atol=1e-15)


def test_acceleration_does_not_mutate_inputs(bandara):
    eta = np.array([0, 0, 0, 0.1, 0.2, 0.3])
    nu = np.array([0.1, 0.2, 0.3, 0.1, 0.2, 0.3])
    tau = np.ones(6)
    copies = [a.copy() for a in (eta, nu, tau)]
    bandara.acceleration(eta, nu, tau, np.array([0.1, 0, 0]), tau_e=np.ones(6))
    for a, c in zip((eta, nu, tau), copies, strict=True):
        np.testing.assert_array_equal(a, c)


def test_thruster_geometry_reproduces_eq61(bandara):
    T = bandara.thrusters.configuration_matrix()
    eq61 = np.array(
        [
            [1, 1, 0, 0, 0, 0],
            [0, 0, 0.154, -0.154, 0.154, -0.154],
            [0.090, 0.090, 0.210, 0.210, -0.210, -0.210],
            [0.154, -0.154, 0, 0, 0, 0],
        ]
    )
    np.testing.assert_allclose(T[[0, 3, 4, 5]], eq61, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(bandara.thrusters.directions, axis=1), 1.0, atol=1e-15)


def test_bandara_data_as_documented(bandara):
    assert bandara.mass == 16.247  # eq. (17), not Table 1's 16.00 kg
    assert bandara.weight == pytest.approx(16.247 * 9.81)
    assert bandara.buoyancy == bandara.weight
    np.testing.assert_array_equal(bandara.r_g, [0, 0, 0])
    np.testing.assert_array_equal(bandara.r_b, [0, 0, -0.02])  # assumed: 2 cm above the CG
    assert bandara.water_density == 1023.0  # Table 3
    assert bandara.max_speed == 0.6  # Table 1
    np.testing.assert_allclose(bandara.added_mass, bandara.added_mass.T, atol=0)  # symmetric part of (18)
    np.testing.assert_allclose(np.diag(bandara.added_mass), [12.713, 21.827, 69.689, 0.524, 0.971, 0.212])
    np.testing.assert_allclose(np.diag(bandara.quadratic_damping)[[0, 1, 2, 4, 5]],
                               [32.1, 56.32, 73.58, 0.531, 0.345])
    np.testing.assert_allclose(np.diag(bandara.linear_damping)[[0, 4, 5]], [0.013, 0.373, 0.125])
