"""Many runs: batch simulation, Monte Carlo studies, distributed sweeps."""

from auvkit.studies.batch import BatchResult, run_batch

__all__ = ["BatchResult", "run_batch"]
