"""Restoring forces (paper eq. 13 corrected) and kinematics (paper eqs. 14-15, 65-74)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from auvkit.errors import KinematicSingularityError
from auvkit.model.kinematics import (
    euler_J,
    euler_T,
    euler_to_quat,
    quat_conj,
    quat_J,
    quat_mul,
    quat_T,
    quat_to_euler,
    quat_to_rot,
    rot_to_quat,
    rot_zyx,
    skew,
)
from tests.conftest import offset_vehicle

angle = st.floats(-math.pi, math.pi)
pitch = st.floats(-1.45, 1.45)  # away from the Euler singularity (83 deg)
vec3 = arrays(np.float64, 3, elements=st.floats(-0.1, 0.1))
quat = arrays(np.float64, 4, elements=st.floats(-1.0, 1.0)).filter(lambda q: np.linalg.norm(q) > 0.1)


def eq13_corrected(W, B, r_g, r_b, phi, theta):
    """Paper eq. (13) as 6 rows (Fossen 2021 eq. 4.6): rows 4-6 each join two printed lines."""
    xg, yg, zg = r_g
    xb, yb, zb = r_b
    cf, sf, ct, st_ = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    return np.array(
        [
            (W - B) * st_,
            -(W - B) * ct * sf,
            -(W - B) * ct * cf,
            -(yg * W - yb * B) * ct * cf + (zg * W - zb * B) * ct * sf,
            (zg * W - zb * B) * st_ + (xg * W - xb * B) * ct * cf,
            -(xg * W - xb * B) * ct * sf - (yg * W - yb * B) * st_,
        ]
    )


@given(phi=angle, theta=pitch, psi=angle, seed=st.integers(0, 2**32 - 1))
def test_restoring_matches_eq13_corrected(bandara, phi, theta, psi, seed):
    v = offset_vehicle(bandara, np.random.default_rng(seed))
    expected = eq13_corrected(v.weight, v.buoyancy, v.r_g, v.r_b, phi, theta)
    eta = np.array([1.0, -2.0, 3.0, phi, theta, psi])
    np.testing.assert_allclose(v.restoring(eta), expected, rtol=1e-12, atol=1e-11)
    # the quaternion pose gives the same g
    eta_q = np.concatenate([eta[:3], euler_to_quat(phi, theta, psi)])
    np.testing.assert_allclose(v.restoring(eta_q), expected, rtol=1e-12, atol=1e-11)


def test_bandara_restoring_is_a_pure_righting_moment(bandara):
    # W = B and r_B 2 cm above the CG (assumed): no net force, roll/pitch righting moments
    W = bandara.weight
    g = bandara.restoring(np.array([0, 0, 0, 0.2, 0.0, 1.0]))
    np.testing.assert_allclose(g[:3], 0.0, atol=1e-12)
    assert g[3] == pytest.approx(0.02 * W * math.sin(0.2), rel=1e-12)  # -(-z_B B) cos(theta) sin(phi)
    g = bandara.restoring(np.array([0, 0, 0, 0.0, 0.3, 0.0]))
    assert g[4] == pytest.approx(0.02 * W * math.sin(0.3), rel=1e-12)
    np.testing.assert_array_equal(bandara.with_options(restoring=False).restoring(np.zeros(6)), np.zeros(6))


@given(phi=angle, theta=pitch, psi=angle)
def test_euler_quaternion_round_trip(phi, theta, psi):
    q = euler_to_quat(phi, theta, psi)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    assert q[0] >= 0
    back = quat_to_euler(q)
    # compare angles on the circle (psi and phi wrap at +-pi)
    d = (back - np.array([phi, theta, psi]) + math.pi) % (2 * math.pi) - math.pi
    np.testing.assert_allclose(d, 0.0, atol=1e-9)
    np.testing.assert_allclose(quat_to_rot(q), rot_zyx(phi, theta, psi), atol=1e-15)


@given(q=quat)
def test_quaternion_rotation_round_trip(q):
    qn = q / np.linalg.norm(q)
    if qn[0] < 0:
        qn = -qn
    R = quat_to_rot(q)  # the rotation of q / |q|, even for a non-unit q
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(R, quat_to_rot(qn), atol=1e-15)
    q2 = rot_to_quat(R)
    assert min(np.max(np.abs(q2 - qn)), np.max(np.abs(q2 + qn))) < 1e-12
    # euler angles of the same rotation rebuild it
    assume(abs(R[2, 0]) < 0.999)
    np.testing.assert_allclose(rot_zyx(*quat_to_euler(q)), R, atol=1e-12)


def test_rotation_is_the_transpose_of_the_papers_R_IB():
    phi, theta, psi = 0.3, -0.4, 1.2
    cf, sf, ct, st_, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                               math.cos(psi), math.sin(psi))
    R_IB = np.array(  # paper eq. (15)
        [
            [cp * ct, sp * ct, -st_],
            [-sp * cf + cp * st_ * sf, cp * cf + sp * st_ * sf, sf * ct],
            [sp * sf + cp * st_ * cf, -cp * sf + sp * st_ * cf, cf * ct],
        ]
    )
    np.testing.assert_allclose(rot_zyx(phi, theta, psi), R_IB.T, atol=1e-15)
    # paper eq. (73) in terms of Q = {eps, mu}
    q = euler_to_quat(phi, theta, psi)
    mu, e1, e2, e3 = q
    R73 = np.array(
        [
            [1 - 2 * (e2**2 + e3**2), 2 * (e1 * e2 + e3 * mu), 2 * (e1 * e3 - e2 * mu)],
            [2 * (e1 * e2 - e3 * mu), 1 - 2 * (e1**2 + e3**2), 2 * (e2 * e3 + e1 * mu)],
            [2 * (e1 * e3 + e2 * mu), 2 * (e2 * e3 - e1 * mu), 1 - 2 * (e1**2 + e2**2)],
        ]
    )
    np.testing.assert_allclose(quat_to_rot(q), R73.T, atol=1e-15)
    # paper eq. (15): J_{k,o} is the inverse of Fossen's T(Theta)
    Jko = np.array([[1, 0, -st_], [0, cf, sf * ct], [0, -sf, cf * ct]])
    np.testing.assert_allclose(Jko @ euler_T(phi, theta), np.eye(3), atol=1e-14)
    # paper eq. (74): J_koq with mu first reordered is 2 T(q); J^T J = I for a unit quaternion
    Jkoq = np.array([[mu, -e3, e2], [e3, mu, -e1], [-e2, e1, mu], [-e1, -e2, -e3]])
    np.testing.assert_allclose(2 * quat_T(q), Jkoq[[3, 0, 1, 2]], atol=1e-15)
    np.testing.assert_allclose(quat_T(q).T @ quat_T(q), 0.25 * np.eye(3), atol=1e-15)


def _num_rate(f, x, v, h=1e-6):
    return (f(x + h * v) - f(x - h * v)) / (2 * h)


@given(phi=angle, theta=pitch, psi=angle, w=arrays(np.float64, 3, elements=st.floats(-2, 2)))
def test_euler_J_against_numerical_derivative(phi, theta, psi, w):
    """Theta' = T(Theta) omega is the rate that makes R(Theta)' = R S(omega) (Fossen eq. 2.28)."""
    eta = np.array([0.0, 0.0, 0.0, phi, theta, psi])
    J = euler_J(eta)
    R = rot_zyx(phi, theta, psi)
    np.testing.assert_allclose(J[:3, :3], R, atol=0)
    ang = np.array([phi, theta, psi])
    dR = _num_rate(lambda a: rot_zyx(*a), ang, J[3:, 3:] @ w)
    np.testing.assert_allclose(dR, R @ skew(w), atol=2e-8 / math.cos(theta) ** 2)
    # and the quaternion kinematics give the same R' (eq. 71-72)
    q = euler_to_quat(phi, theta, psi)
    dRq = _num_rate(quat_to_rot, q, quat_T(q) @ w)
    np.testing.assert_allclose(dRq, R @ skew(w), atol=2e-8)
    Jq = quat_J(q)
    np.testing.assert_allclose(Jq[:3, :3], R, atol=1e-15)
    np.testing.assert_allclose(Jq[3:, 3:], quat_T(q), atol=0)


@pytest.mark.parametrize("theta_deg", [90.0, -90.0, 89.99999, -90.000001])
def test_euler_singularity_is_a_clear_error(theta_deg):
    eta = np.array([0, 0, 0, 0.1, math.radians(theta_deg), 0.2])
    with pytest.raises(KinematicSingularityError, match=r"pitch theta = -?(89|90)\.\d+ deg.*quaternion"):
        euler_J(eta)


def test_euler_T_fine_just_outside_the_tolerance():
    T = euler_T(0.0, math.radians(89.9))
    assert np.all(np.isfinite(T)) and abs(T[2, 2]) > 500


def test_quaternion_product_and_conjugate():
    a = euler_to_quat(0.1, 0.2, 0.3)
    b = euler_to_quat(-0.4, 0.5, 1.6)
    np.testing.assert_allclose(quat_to_rot(quat_mul(a, b)), quat_to_rot(a) @ quat_to_rot(b), atol=1e-15)
    np.testing.assert_allclose(quat_mul(a, quat_conj(a)), [1, 0, 0, 0], atol=1e-15)


def test_quat_to_euler_rows_is_the_row_function_bit_for_bit():
    from auvkit.model.kinematics import quat_to_euler_rows

    rng = np.random.default_rng(11)
    Q = rng.normal(size=(2000, 4))  # not normalised: both normalise inside the rotation
    Q[:3] = [[1.0, 0, 0, 0], [0.5, 0.5, 0.5, 0.5], [np.sqrt(0.5), 0, np.sqrt(0.5), 0]]  # theta = 90 deg
    rows = quat_to_euler_rows(Q)
    one = np.array([quat_to_euler(q) for q in Q])
    assert rows.shape == (2000, 3) and rows.tobytes() == one.tobytes()
    # control: the conjugate quaternion (the inverse rotation) gives other angles
    conj = Q * np.array([1.0, -1, -1, -1])
    assert np.abs(quat_to_euler_rows(conj)[3:] - one[3:]).max() > 0.5
