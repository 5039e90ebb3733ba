"""Attitude before surge, strictly, for any finite demand (issue 14).

Unclipped, a surge demand of ~3e10 N swamped the 10^4-weighted attitude terms and the
constrained allocation returned K = -13.7, M = -10.1 N m where zero was asked; clipped, the
single weighted problem still gave up to 0.42 % of the attitude demand for surge. The two-stage
(lexicographic) solve gives up none: attitude first within the box, surge in what remains, in
Python and in the compiled twin alike.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog, lsq_linear

from auvkit.allocation import ThrustAllocator, constrained_allocation
from auvkit.allocation.actuator import pack_allocator
from auvkit.allocation.constrained import box_range, regularisation
from auvkit.core.allocation_kernels import allocate
from auvkit.model.loader import load_vehicle

VEHICLE = load_vehicle("bandara")
ALLOC = ThrustAllocator(VEHICLE)
T = ALLOC.configuration.matrix
UNC = [i for i in range(6) if i not in ALLOC.configuration.dofs]
LO, HI = -ALLOC.max_reverse, ALLOC.max_forward
BOT, TOP = box_range(T, LO, HI)
#: strict: relative to the attitude demand, or to 1 N m for a demand below it
STRICT = 1e-9


def _python(tau4: np.ndarray):
    return constrained_allocation(
        T, tau4, LO, HI, weights=ALLOC.weights, T_unc=ALLOC.configuration.full[UNC], w_unc=ALLOC.weights_unc,
    )


def _compiled(tau4: np.ndarray) -> np.ndarray:
    ap = pack_allocator(ALLOC)
    tau6 = np.array([tau4[0], 0.0, 0.0, *tau4[1:]])
    f, t6 = np.empty(6), np.empty(6)
    allocate(0.0, ap, True, tau6, t6, f)
    return f


def _single_weighted(tau4: np.ndarray) -> np.ndarray:
    """The allocation before the two stages: one weighted problem, W = 1e4 on K, M, N (clipped)."""
    w = np.sqrt(ALLOC.weights)
    A = np.vstack([w[:, None] * T, np.sqrt(ALLOC.weights_unc)[:, None] * ALLOC.configuration.full[UNC],
                   np.sqrt(regularisation(T, ALLOC.weights)) * np.eye(T.shape[1])])
    b = np.zeros(A.shape[0])
    b[:4] = w * np.clip(tau4, BOT, TOP)
    return lsq_linear(A, b, bounds=(LO, HI), method="bvls", tol=1e-14).x


def _surge_reach(att: np.ndarray, heave: float, sign: float) -> float:
    """Most (sign +1) or least (-1) surge of any force in the box with this attitude and heave (LP)."""
    full = ALLOC.configuration.full
    res = linprog(-sign * T[0], A_eq=np.vstack([T[1:], full[2]]), b_eq=[*att, heave],
                  bounds=list(zip(LO, HI, strict=True)), method="highs")
    assert res.success
    return float(T[0] @ res.x)


huge = st.floats(min_value=-1e300, max_value=1e300, allow_nan=False, allow_infinity=False)
moderate = st.floats(min_value=-2.0, max_value=2.0)


@settings(max_examples=150, deadline=None)
@given(huge, st.lists(moderate, min_size=3, max_size=3))
def test_attitude_is_kept_exactly_whatever_the_surge_demand(x, att):
    """An attainable attitude demand is met to 1e-9 for any finite surge demand; surge gets the rest."""
    tau = np.array([x, *att])
    res = _python(tau)
    assert np.all(np.isfinite(res.forces))
    assert np.all(res.forces >= LO - 1e-12) and np.all(res.forces <= HI + 1e-12)
    scale = max(1.0, max(map(abs, att)))
    np.testing.assert_allclose(res.achieved[1:], att, rtol=0, atol=STRICT * scale)
    # surge: beyond what the box can give with this attitude, it gets all the box can give (but
    # for the least-thrust term eps, relative 1e-6)
    heave = float(ALLOC.configuration.full[2] @ res.forces)
    if x >= TOP[0]:
        assert abs(res.achieved[0] - _surge_reach(res.achieved[1:], heave, 1.0)) < 1e-5 * TOP[0]
    elif x <= BOT[0]:
        assert abs(res.achieved[0] - _surge_reach(res.achieved[1:], heave, -1.0)) < 1e-5 * -BOT[0]
    # beyond the box's range in surge, more demand changes nothing
    clipped = _python(np.array([np.clip(x, BOT[0], TOP[0]), *att]))
    np.testing.assert_allclose(res.forces, clipped.forces, atol=1e-3)  # eps: one solve inside, one at the box
    # the compiled twin solves the same problem, as strictly
    fc = _compiled(tau)
    np.testing.assert_allclose(fc, res.forces, atol=1e-7 * max(1.0, np.abs(res.forces).max()))
    np.testing.assert_allclose(T[1:] @ fc, att, rtol=0, atol=STRICT * scale)


def test_the_single_weighted_problem_is_not_strict():
    """Negative control: W = 1e4 alone gives up ~0.4 % of the attitude, which the test above rejects."""
    tau = np.array([1e6, 2.0, -2.0, 2.0])
    old = T @ _single_weighted(tau)
    assert np.max(np.abs(old[1:] - tau[1:])) > 1e3 * STRICT * 2.0
    new = _python(tau)
    assert np.max(np.abs(new.achieved[1:] - tau[1:])) <= STRICT * 2.0


def test_an_unattainable_attitude_gets_its_closest_wrench_before_surge():
    """Stage 1 alone decides the attitude: the same with and without surge demand."""
    tau = np.array([0.0, 0.0, 60.0, 30.0])  # pitch and yaw beyond the box
    with_surge = _python(np.array([500.0, *tau[1:]]))
    without = _python(tau)
    np.testing.assert_allclose(with_surge.achieved[1:], without.achieved[1:], atol=STRICT * 60.0)
    assert not without.attained and without.achieved[2] < tau[2] - 10.0
    np.testing.assert_allclose(_compiled(np.array([500.0, *tau[1:]])), with_surge.forces, atol=1e-6)


def test_the_reported_case_and_its_negative_control():
    """3e10 N of surge with zero attitude: zero attitude (the unclipped solve did not give it)."""
    tau = np.array([3e10, 0.0, 0.0, 0.0])
    res = _python(tau)
    assert np.max(np.abs(res.achieved[1:])) <= STRICT
    assert res.forces[0] > 0.99 * ALLOC.max_forward[0]  # surge still gets all it can
    # negative control: the same bounded problem without clipping breaks the priority
    w = np.sqrt(ALLOC.weights)
    A = np.vstack([w[:, None] * T, np.sqrt(ALLOC.weights_unc)[:, None] * ALLOC.configuration.full[UNC],
                   1e-3 * np.eye(T.shape[1])])
    b = np.zeros(A.shape[0])
    b[:4] = w * tau
    with np.errstate(all="ignore"):
        raw = lsq_linear(A, b, bounds=(LO, HI), method="bvls", tol=1e-14).x
    assert np.max(np.abs((T @ raw)[1:])) > 1.0


def _both(alloc: ThrustAllocator, tau4: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Python, compiled) forces of ``alloc`` for the wrench (X, K, M, N)."""
    tau6 = np.array([tau4[0], 0.0, 0.0, *tau4[1:]])
    f, t6 = np.empty(6), np.empty(6)
    allocate(0.0, pack_allocator(alloc), True, tau6, t6, f)
    return alloc.allocate(0.0, tau6), f


def test_the_largest_weight_comes_first_whichever_dof_it_is():
    """Surge given the largest weight: surge is kept exactly, attitude gives way."""
    alloc = ThrustAllocator(VEHICLE, priority={"surge": 1e5, "roll": 1.0, "pitch": 1.0, "yaw": 1.0})
    tau = np.array([90.0, 20.0, 30.0, 10.0])
    fp, fc = _both(alloc, tau)
    assert abs(T[0] @ fp - 90.0) <= STRICT * TOP[0]
    assert np.max(np.abs(T[1:] @ fp - tau[1:])) > 1.0
    np.testing.assert_allclose(fc, fp, atol=1e-6)


def test_one_weight_for_all_is_the_plain_weighted_problem():
    """One level: no stage 1, the forces of the single weighted problem (clipped demand)."""
    alloc = ThrustAllocator(VEHICLE, priority={"surge": 1.0, "roll": 1.0, "pitch": 1.0, "yaw": 1.0})
    tau = np.array([150.0, 2.0, -2.0, 8.0])
    fp, fc = _both(alloc, tau)
    w = np.ones(4)
    A = np.vstack([T, ALLOC.configuration.full[UNC], np.sqrt(regularisation(T, w)) * np.eye(6)])
    b = np.zeros(A.shape[0])
    b[:4] = np.clip(tau, BOT, TOP)
    ref = lsq_linear(A, b, bounds=(LO, HI), method="bvls", tol=1e-14).x
    np.testing.assert_allclose(fp, ref, atol=1e-9)
    np.testing.assert_allclose(fc, ref, atol=1e-7)
    assert np.max(np.abs(T[1:] @ fp - tau[1:])) > 1e-3  # attitude shares the shortfall
