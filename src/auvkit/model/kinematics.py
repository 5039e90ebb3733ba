"""Rigid-body kinematics in numpy (the friendly layer; the compiled twin is ``auvkit.core.kinematics``).

Conventions (Fossen 2021, ch. 2): ``R`` maps body to NED; ZYX Euler angles
``(phi, theta, psi)`` in rad; unit quaternions scalar first ``[eta, eps1, eps2, eps3]``.
The paper's ``R_I^B`` (eq. 15, eq. 73) is ``R.T`` and its ``J_{k,o}`` is ``T(Theta)^-1``.
"""

from __future__ import annotations

import numpy as np

from auvkit.errors import KinematicSingularityError

__all__ = [
    "EULER_SINGULARITY_TOL",
    "euler_J",
    "euler_T",
    "euler_to_quat",
    "quat_J",
    "quat_conj",
    "quat_mul",
    "quat_T",
    "quat_to_euler",
    "quat_to_euler_rows",
    "quat_to_rot",
    "rot_zyx",
    "rot_to_quat",
    "skew",
]

#: |cos(theta)| below which Euler kinematics refuse to evaluate (about 0.006 deg from +-90 deg).
EULER_SINGULARITY_TOL = 1e-4


def skew(v: np.ndarray) -> np.ndarray:
    """S(v) with S(v) w = v x w (paper eq. 66)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rot_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """R_b^n(Theta) = R_z(psi) R_y(theta) R_x(phi), Fossen (2021) eq. (2.18); paper eq. (15) transposed."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, ct * sf, ct * cf],
        ]
    )


def euler_T(phi: float, theta: float, *, where: str = "") -> np.ndarray:
    """T(Theta) with Theta' = T omega, Fossen (2021) eq. (2.28); inverse of the paper's J_{k,o}.

    Raises
    ------
    KinematicSingularityError
        When |cos(theta)| < ``EULER_SINGULARITY_TOL`` (theta within ~0.006 deg of +-90 deg).
    """
    ct = np.cos(theta)
    if abs(ct) < EULER_SINGULARITY_TOL:
        at = f" at {where}" if where else ""
        raise KinematicSingularityError(
            f"Euler-angle kinematics are singular{at}: pitch theta = {np.degrees(theta):.4f} deg "
            "is at +-90 deg; use the quaternion state instead"
        )
    cf, sf, tt = np.cos(phi), np.sin(phi), np.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def euler_J(eta: np.ndarray) -> np.ndarray:
    """J(eta) = diag(R(Theta), T(Theta)), eta' = J(eta) nu, Fossen (2021) eq. (2.40); paper eq. (14)-(15)."""
    J = np.zeros((6, 6))
    J[:3, :3] = rot_zyx(eta[3], eta[4], eta[5])
    J[3:, 3:] = euler_T(eta[3], eta[4])
    return J


def quat_to_rot(q: np.ndarray) -> np.ndarray:
    """R_b^n(q / |q|), Fossen (2021) eq. (2.72); the transpose of paper eq. (73).

    The rotation of the normalised quaternion for any nonzero ``q`` (RK4 stage quaternions
    are off unit norm by O(dt^2)); the compiled twin computes the same matrix.
    """
    e0, e1, e2, e3 = q
    c = 2.0 / (e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
    return np.array(
        [
            [1 - c * (e2 * e2 + e3 * e3), c * (e1 * e2 - e3 * e0), c * (e1 * e3 + e2 * e0)],
            [c * (e1 * e2 + e3 * e0), 1 - c * (e1 * e1 + e3 * e3), c * (e2 * e3 - e1 * e0)],
            [c * (e1 * e3 - e2 * e0), c * (e2 * e3 + e1 * e0), 1 - c * (e1 * e1 + e2 * e2)],
        ]
    )


def quat_T(q: np.ndarray) -> np.ndarray:
    """T(q) (4x3) with q' = T(q) omega, Fossen (2021) eq. (2.85); paper eq. (74) reordered."""
    e0, e1, e2, e3 = q
    return 0.5 * np.array([[-e1, -e2, -e3], [e0, -e3, e2], [e3, e0, -e1], [-e2, e1, e0]])


def quat_J(q: np.ndarray) -> np.ndarray:
    """J_q (7x6) with [p'; q'] = J_q nu, Fossen (2021) eq. (2.87); paper eqs. (70)-(72)."""
    J = np.zeros((7, 6))
    J[:3, :3] = quat_to_rot(q)
    J[3:, 3:] = quat_T(q)
    return J


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b (scalar first)."""
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return np.array(
        [
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
        ]
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion)."""
    return np.array([q[0], -q[1], -q[2], -q[3]])


def euler_to_quat(phi: float, theta: float, psi: float) -> np.ndarray:
    """Unit quaternion (scalar part >= 0) of ZYX Euler angles, Fossen (2021) eq. (2.97)."""
    cp, sp = np.cos(phi / 2), np.sin(phi / 2)
    ct, st = np.cos(theta / 2), np.sin(theta / 2)
    cs, ss = np.cos(psi / 2), np.sin(psi / 2)
    q = np.array(
        [
            cp * ct * cs + sp * st * ss,
            sp * ct * cs - cp * st * ss,
            cp * st * cs + sp * ct * ss,
            cp * ct * ss - sp * st * cs,
        ]
    )
    return q if q[0] >= 0 else -q


def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """ZYX Euler angles (phi, theta, psi) in rad, psi in (-pi, pi], Fossen (2021) eq. (2.93)."""
    R = quat_to_rot(np.asarray(q, dtype=float))
    return np.array(
        [np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1.0, 1.0)), np.arctan2(R[1, 0], R[0, 0])]
    )


def quat_to_euler_rows(Q: np.ndarray) -> np.ndarray:
    """(n, 3) :func:`quat_to_euler` of each row of the (n, 4) quaternions ``Q``, in one pass.

    The same operations as the one-quaternion function, on columns (the rotation entries of
    eq. 2.72 that eq. 2.93 reads), so a result log of 10^5 rows costs milliseconds, not seconds.
    """
    Q = np.asarray(Q, dtype=float).reshape(-1, 4)
    e0, e1, e2, e3 = Q[:, 0], Q[:, 1], Q[:, 2], Q[:, 3]
    c = 2.0 / (e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
    r00 = 1 - c * (e2 * e2 + e3 * e3)
    r10 = c * (e1 * e2 + e3 * e0)
    r20 = c * (e1 * e3 - e2 * e0)
    r21 = c * (e2 * e3 + e1 * e0)
    r22 = 1 - c * (e1 * e1 + e2 * e2)
    return np.stack([np.arctan2(r21, r22), -np.arcsin(np.clip(r20, -1.0, 1.0)), np.arctan2(r10, r00)], axis=1)


def rot_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion of a rotation matrix (Shepperd's method, scalar part >= 0)."""
    tr = np.trace(R)
    cand = np.array([tr, R[0, 0], R[1, 1], R[2, 2]])
    i = int(np.argmax(cand))
    if i == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    elif i == 1:
        s = 2.0 * np.sqrt(1.0 + 2 * R[0, 0] - tr)
        q = np.array([(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])
    elif i == 2:
        s = 2.0 * np.sqrt(1.0 + 2 * R[1, 1] - tr)
        q = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 + 2 * R[2, 2] - tr)
        q = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q
