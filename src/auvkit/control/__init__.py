"""Controllers: the adaptive tracking controller and its baselines."""

from auvkit.control.pd import PoseHoldPD

__all__ = ["PoseHoldPD"]
