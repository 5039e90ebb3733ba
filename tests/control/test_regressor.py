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
