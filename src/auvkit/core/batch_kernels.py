"""Compiled batch kernels: many pipeline runs, one per row, spread over the cores.

Each row runs the one compiled closed loop :func:`auvkit.core.closed_loop.run_pipeline` on its
own parameters (``KS[r]``, ``Z0[r]``, ``P[r]``, ``CP[r]``, ``AP[r]``, ``UP[r]`` (actuator
dynamics: a run's thruster failure times are in it), ``SP[r]``, ``D[r]``, ``KEYS[r]``); the
guidance and ocean parameters are shared. The optional stages (``ACP``, ``AP``, ``GP``, ``SP``,
``NAVP``, ``EP``: :func:`auvkit.core.closed_loop.optional_stages`) are None when no row uses
them, so that their code is not compiled; otherwise the kinds are run-time integers and each
row dispatches on its own (no kind-specialised copies).
The friendly layer is :func:`auvkit.studies.batch.run_batch`.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

from auvkit.core.closed_loop import run_pipeline

__all__ = ["batch_parallel", "batch_serial", "row_of"]


def row_of(A, r):  # pragma: no cover - replaced by the overload in compiled code
    """Row ``r`` of ``A``, or None when ``A`` is None (a stage no run of the batch uses)."""
    return None if A is None else A[r]


@overload(row_of, jit_options={"cache": True})
def _row_of(A, r):  # pragma: no cover - compiled
    if isinstance(A, types.NoneType):
        return lambda A, r: None
    return lambda A, r: A[r]


@njit(cache=True, nogil=True)
def _row(
    r, KS, Z0, P, CP, ACP, AP, UP, WP, GP, SP, NAVP, EP, D, KEYS, t0, dt, n_steps, sampled, stride, max_speed,
    max_rate, Z_LOG, TC_LOG, TA_LOG, F_LOG, SIG_LOG, G_LOG, Y_LOG, Z_END, N_VALID,
):  # pragma: no cover - compiled
    """Run row ``r`` of a batch: the one compiled closed loop on the row's parameters."""
    N_VALID[r] = run_pipeline(
        KS[r], Z0[r], P[r], CP[r], row_of(ACP, r), row_of(AP, r), UP[r], WP, GP, row_of(SP, r),
        row_of(NAVP, r), EP, D[r], KEYS[r], np.int64(0), t0, dt,
        n_steps, sampled, stride, max_speed, max_rate, Z_LOG[r], TC_LOG[r], TA_LOG[r], F_LOG[r], SIG_LOG[r],
        G_LOG[r], Y_LOG[r], Z_END[r],
    )


@njit(cache=True, parallel=True)
def batch_parallel(
    KS, Z0, P, CP, ACP, AP, UP, WP, GP, SP, NAVP, EP, D, KEYS, t0, dt, n_steps, sampled, stride, max_speed,
    max_rate, Z_LOG, TC_LOG, TA_LOG, F_LOG, SIG_LOG, G_LOG, Y_LOG, Z_END, N_VALID,
):  # pragma: no cover - compiled
    """All rows, spread over the cores (``prange``): the row a thread computes does not matter."""
    for r in prange(Z0.shape[0]):
        _row(r, KS, Z0, P, CP, ACP, AP, UP, WP, GP, SP, NAVP, EP, D, KEYS, t0, dt, n_steps, sampled, stride,
             max_speed, max_rate, Z_LOG, TC_LOG, TA_LOG, F_LOG, SIG_LOG, G_LOG, Y_LOG, Z_END, N_VALID)


@njit(cache=True, nogil=True)
def batch_serial(
    KS, Z0, P, CP, ACP, AP, UP, WP, GP, SP, NAVP, EP, D, KEYS, t0, dt, n_steps, sampled, stride, max_speed,
    max_rate, Z_LOG, TC_LOG, TA_LOG, F_LOG, SIG_LOG, G_LOG, Y_LOG, Z_END, N_VALID,
):  # pragma: no cover - compiled
    """All rows in this thread, without the GIL (for callers with their own threads)."""
    for r in range(Z0.shape[0]):
        _row(r, KS, Z0, P, CP, ACP, AP, UP, WP, GP, SP, NAVP, EP, D, KEYS, t0, dt, n_steps, sampled, stride,
             max_speed, max_rate, Z_LOG, TC_LOG, TA_LOG, F_LOG, SIG_LOG, G_LOG, Y_LOG, Z_END, N_VALID)
