"""M_RB (paper eq. 5), M = M_RB + M_A, and the Coriolis matrices (paper eqs. 7-8)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from auvkit.model.kinematics import skew
from auvkit.model.vehicle import coriolis_from_mass, rigid_body_mass_matrix
from tests.conftest import offset_vehicle, random_spd

finite = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)
vec6 = arrays(np.float64, 6, elements=finite)
vec3 = arrays(np.float64, 3, elements=st.floats(-0.3, 0.3))


def paper_eq5(m: float, r_g: np.ndarray, I_o: np.ndarray) -> np.ndarray:
    """Paper eq. (5) entry by entry (I_o about the body origin, products as printed)."""
    xg, yg, zg = r_g
    Ixx, Iyy, Izz = I_o[0, 0], I_o[1, 1], I_o[2, 2]
    Ixy, Ixz, Iyz = -I_o[0, 1], -I_o[0, 2], -I_o[1, 2]  # the matrix holds -I_xy etc.
    return np.array(
        [
            [m, 0, 0, 0, m * zg, -m * yg],
            [0, m, 0, -m * zg, 0, m * xg],
            [0, 0, m, m * yg, -m * xg, 0],
            [0, -m * zg, m * yg, Ixx, -Ixy, -Ixz],
            [m * zg, 0, -m * xg, -Ixy, Iyy, -Iyz],
            [-m * yg, m * xg, 0, -Ixz, -Iyz, Izz],
        ]
    )


def test_bandara_mass_matrix_is_eq17_plus_eq18(bandara):
    # eq. (17): CO at the CG, diagonal inertia
    np.testing.assert_allclose(
        bandara.rigid_body_mass, np.diag([16.247] * 3 + [0.2568, 0.3841, 0.3716]), atol=1e-15
    )
    # Table 6: m11..m55 = diag(M_RB + M_A) for surge, sway, heave, pitch, yaw
    M = bandara.mass_matrix()
    np.testing.assert_allclose(M[[0, 1, 2, 4, 5], [0, 1, 2, 4, 5]], [28.960, 38.074, 85.936, 1.355, 0.584],
                               atol=6e-4)
    # the symmetric part of eq. (18): (M_A[0,1] + M_A[1,0]) / 2 = (-0.103 + 0.158) / 2
    assert M[0, 1] == pytest.approx(0.0275, abs=1e-12)
    assert M[5, 1] == pytest.approx((-0.796 - 0.785) / 2, abs=1e-12)


def test_bandara_mass_matrix_symmetric_positive_definite(bandara):
    M = bandara.mass_matrix()
    np.testing.assert_array_equal(M, M.T)
    assert np.min(np.linalg.eigvalsh(M)) > 0.2  # smallest is about the yaw inertia 0.58
    np.testing.assert_allclose(bandara._mass_inverse @ M, np.eye(6), atol=1e-12)


@given(m=st.floats(0.5, 200.0), r_g=vec3, seed=st.integers(0, 2**32 - 1))
def test_rigid_body_mass_matches_eq5_for_general_rg(m, r_g, seed):
    rng = np.random.default_rng(seed)
    I_g = random_spd(rng, 3, 0.3, 3.0)
    M = rigid_body_mass_matrix(m, r_g, I_g)
    # parallel-axis theorem: I_o = I_g - m S(r_g)^2 = I_g + m (|r|^2 I - r r^T)
    I_o = I_g + m * (np.dot(r_g, r_g) * np.eye(3) - np.outer(r_g, r_g))
    np.testing.assert_allclose(M, paper_eq5(m, r_g, I_o), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(M, M.T, atol=0)
    assert np.min(np.linalg.eigvalsh(M)) > 0


def test_parallel_axis_point_mass():
    # a point mass 2 kg at r = (0, 0, 0.5): I_o = m * diag(z^2, z^2, 0)
    M = rigid_body_mass_matrix(2.0, np.array([0.0, 0.0, 0.5]), np.zeros((3, 3)))
    np.testing.assert_allclose(np.diag(M)[3:], [0.5, 0.5, 0.0], atol=1e-15)
    assert M[0, 4] == pytest.approx(2.0 * 0.5)  # m z_G (eq. 5)
    assert M[1, 3] == pytest.approx(-2.0 * 0.5)


@given(nu=vec6, seed=st.integers(0, 2**32 - 1))
def test_coriolis_does_no_work_random_symmetric_mass(nu, seed):
    """nu^T C(nu) nu = 0 and C(nu) = -C(nu)^T for any symmetric M (Fossen 2021 eq. 6.43)."""
    rng = np.random.default_rng(seed)
    M = random_spd(rng, 6, 10.0, 100.0)
    C = coriolis_from_mass(M, nu)
    np.testing.assert_allclose(C, -C.T, atol=0)
    scale = np.abs(nu) @ np.abs(M) @ np.abs(nu) + 1.0
    assert abs(nu @ C @ nu) <= 1e-14 * scale * (1 + np.abs(nu).sum())


@given(nu=vec6, seed=st.integers(0, 2**32 - 1))
def test_vehicle_coriolis_does_no_work_with_offsets(bandara, nu, seed):
    v = offset_vehicle(bandara, np.random.default_rng(seed))
    nu_r = nu * 0.7 + 0.1
    C = v.coriolis(nu, nu_r)
    np.testing.assert_allclose(C, -C.T, atol=0)
    # C_RB(nu) nu and C_A(nu_r) nu_r each do no work on their own argument
    Crb = v.with_options(added_coriolis=False).coriolis(nu)
    Ca = v.with_options(rigid_coriolis=False).coriolis(nu, nu_r)
    assert abs(nu @ Crb @ nu) < 1e-12 * (1 + nu @ nu) ** 1.5 * 50
    assert abs(nu_r @ Ca @ nu_r) < 1e-12 * (1 + nu_r @ nu_r) ** 1.5 * 200


@given(nu=vec6)
def test_rigid_coriolis_equals_paper_eq7_when_rg_zero(bandara, nu):
    v = bandara.with_options(added_coriolis=False)
    m = v.mass
    Ixx, Iyy, Izz = np.diag(v.inertia_cg)
    u, vv, w, p, q, r = nu
    eq7 = np.array(
        [
            [0, 0, 0, 0, m * w, -m * vv],
            [0, 0, 0, -m * w, 0, m * u],
            [0, 0, 0, m * vv, -m * u, 0],
            [0, m * w, -m * vv, 0, Izz * r, -Iyy * q],
            [-m * w, 0, m * u, -Izz * r, 0, Ixx * p],
            [m * vv, -m * u, 0, Iyy * q, -Ixx * p, 0],
        ]
    )
    np.testing.assert_allclose(v.coriolis(nu), eq7, rtol=1e-14, atol=1e-14)


def test_added_coriolis_equals_eq8_for_diagonal_added_mass():
    """Eq. (8) is written in SNAME derivatives, X_u' = -M_A[0,0] etc., so alpha = -(M_A nu)[:3]."""
    MA = np.diag([12.713, 21.827, 69.689, 0.524, 0.971, 0.212])
    nu = np.array([0.3, -0.2, 0.1, 0.4, -0.5, 0.6])
    Xu, Yv, Zw, Kp, Mq, Nr = -np.diag(MA)  # the SNAME added-mass derivatives (negative)
    u, v, w, p, q, r = nu
    a1, a2, a3 = Xu * u, Yv * v, Zw * w  # eq. (8)'s alpha_i with the off-diagonal terms zero
    b1, b2, b3 = Kp * p, Mq * q, Nr * r
    eq8 = np.array(
        [
            [0, 0, 0, 0, -a3, a2],
            [0, 0, 0, a3, 0, -a1],
            [0, 0, 0, -a2, a1, 0],
            [0, -a3, a2, 0, -b3, b2],
            [a3, 0, -a1, b3, 0, -b1],
            [-a2, a1, 0, -b2, b1, 0],
        ]
    )
    np.testing.assert_allclose(coriolis_from_mass(MA, nu), eq8, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(coriolis_from_mass(MA, nu)[:3, 3:], -skew(MA[:3, :3] @ nu[:3]), atol=1e-15)


def test_coriolis_switches(bandara):
    nu = np.array([0.3, -0.2, 0.1, 0.4, -0.5, 0.6])
    np.testing.assert_array_equal(
        bandara.with_options(rigid_coriolis=False, added_coriolis=False).coriolis(nu), np.zeros((6, 6))
    )
    total = bandara.coriolis(nu)
    parts = bandara.with_options(added_coriolis=False).coriolis(nu) + bandara.with_options(
        rigid_coriolis=False
    ).coriolis(nu)
    np.testing.assert_allclose(total, parts, atol=1e-15)
