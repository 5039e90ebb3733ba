"""The regressor Phi is the model's structure: Phi theta equals M a + C(v) b + D(v) b + g."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from tests.conftest import offset_vehicle

from auvkit.control import RegressorTerms, Term, parse_dofs
from auvkit.errors import ConfigError
from auvkit.model.kinematics import quat_to_rot


def test_phi_theta_is_the_model_for_a_general_vehicle(bandara, rng):
    veh = offset_vehicle(bandara, rng)
    # full damping matrices too: every entry is a parameter
    veh = dataclasses.replace(
        veh,
        linear_damping=np.diag(rng.uniform(0.1, 2.0, 6)),
        quadratic_damping=np.diag(rng.uniform(0.1, 50.0, 6)),
    )
    terms = RegressorTerms.for_vehicle(veh)
    assert terms.n == 6 * 3 + 15 + 4
    theta = terms.values(veh)
    for _ in range(5):
        a, v, b = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        k = quat_to_rot(q)[2, :]
        Phi = terms.matrix(a, v, b, k)
        expect = (
            veh.mass_matrix() @ a
            + veh.coriolis(v) @ b
            + veh.damping(v) @ b
            + veh.restoring(np.concatenate([np.zeros(3), q]))
        )
        np.testing.assert_allclose(Phi @ theta, expect, rtol=1e-12, atol=1e-12)


def test_without_coriolis_or_restoring_the_terms_follow_the_options(bandara):
    veh = bandara.with_options(rigid_coriolis=False, added_coriolis=False, restoring=False)
    terms = RegressorTerms.for_vehicle(veh, ("surge", "pitch"))
    assert terms.names == ("M[0,0]", "Dl[0,0]", "Dq[0,0]", "M[4,4]", "Dl[4,4]", "Dq[4,4]", "M[0,4]")
    assert not any(t.coriolis for t in terms.terms)


def test_desired_regressor_of_the_paper_is_eq_43():
    terms = RegressorTerms.from_model((0, 1, 2, 4, 5), linear_damping=False)
    nud = np.array([0.1, -0.2, 0.05, 0.0, 0.3, -0.4])
    nudd = np.array([0.01, 0.02, -0.03, 0.0, 0.04, 0.05])
    Phi = terms.matrix(nudd, nud, nud, np.array([0.0, 0.0, 1.0]))
    ud, vd, wd, _, qd, rd = nud
    a = nudd
    eq43 = np.array(
        [
            [a[0], abs(ud) * ud, 0, 0, 0, 0, 0, 0, 0, 0],
            [0, 0, a[1], abs(vd) * vd, 0, 0, 0, 0, 0, 0],
            [0, 0, 0, 0, a[2], abs(wd) * wd, 0, 0, 0, 0],
            [0, 0, 0, 0, 0, 0, a[4], abs(qd) * qd, 0, 0],
            [0, 0, 0, 0, 0, 0, 0, 0, a[5], abs(rd) * rd],
        ]
    )
    np.testing.assert_allclose(Phi, eq43, atol=1e-15)


def test_physical_bounds():
    terms = RegressorTerms.from_model((0, 5), off_diagonal_mass=True, restoring=True)
    lo, hi = terms.physical_bounds()
    names = terms.names
    assert lo[names.index("M[0,0]")] > 0
    assert lo[names.index("Dq[5,5]")] == 0.0
    assert lo[names.index("M[0,5]")] == -np.inf
    assert np.all(hi == np.inf)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: parse_dofs(["surge", "sideways"]), "unknown DOF 'sideways'"),
        (lambda: parse_dofs([0, 7]), "out of range"),
        (lambda: parse_dofs([0, "surge"]), "listed twice"),
        (lambda: parse_dofs([]), "at least one DOF"),
        (lambda: Term("inertia", 0, 0), "unknown regressor term kind"),
        (lambda: Term("restoring_moment", 4), "axis must be 0, 1 or 2"),
        (lambda: RegressorTerms((0,), (Term("mass", 0, 0), Term("mass", 0, 0))), "listed twice"),
    ],
)
def test_bad_terms_get_one_line(call, match):
    with pytest.raises(ConfigError, match=match) as exc:
        call()
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("dofs", [(0, 1, 2, 3, 4, 5), (0, 3, 4, 5), (1, 5)])
def test_compiled_regressor_loop_is_phi_theta_and_phi_transpose_s(bandara, rng, dofs):
    """``adaptive_kernels._terms`` (no columns formed) against the dense ``Phi`` of ``matrix``."""
    from auvkit.control import AdaptiveTrackingController
    from auvkit.core import adaptive_kernels as ak
    from auvkit.guidance import SetpointReference

    terms = RegressorTerms.from_model(dofs, coriolis=True, off_diagonal_mass=True, restoring=True)
    nd = len(terms.dofs)
    ctrl = AdaptiveTrackingController(SetpointReference(), terms, kd=np.ones(nd), lam=np.ones(nd),
                                      gamma=np.full(terms.n, 0.5), theta0=terms.values(bandara))
    cp = ctrl.compiled_spec().params.copy()
    w = int(cp[ak.H_WORK])
    npar = terms.n
    z = np.zeros(13 + npar)
    theta = rng.normal(size=npar)
    z[13:] = theta
    for _ in range(3):
        a, v, b, s = (rng.normal(size=6) for _ in range(4))
        s[[i for i in range(6) if i not in terms.dofs]] = 0.0  # _prepare zeroes s off the controlled DOFs
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        k = quat_to_rot(q)[2, :]
        cp[w + ak.W_NURD : w + ak.W_NURD + 6] = a
        cp[w + ak.W_NUR : w + ak.W_NUR + 6] = b
        cp[w + ak.W_SE : w + ak.W_SE + 6] = s
        cp[w + ak.W_K : w + ak.W_K + 3] = k
        cp[w + ak.W_TAU : w + ak.W_TAU + 6] = 0.0
        z[7:13] = v
        phis = w + ak.W_Z + int(cp[ak.H_NZ])
        ak._terms(z, cp, w, npar, nd, True, w + ak.W_NURD, w + ak.W_NUR, z, 7, phis, np.bool_(True))
        Phi = terms.matrix(a, v, b, k)  # the controlled rows, in the order of terms.dofs
        rows = list(terms.dofs)
        want_tau = np.zeros(6)
        want_tau[rows] = Phi @ theta
        np.testing.assert_allclose(cp[w + ak.W_TAU : w + ak.W_TAU + 6], want_tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(cp[phis : phis + npar], Phi.T @ s[rows], rtol=1e-12, atol=1e-12)
        # control: the regressor of the wrong velocity (b for v) is not what the kernel computes
        wrong = terms.matrix(a, b, b, k)
        assert np.abs(wrong.T @ s[rows] - cp[phis : phis + npar]).max() > 1e-6
