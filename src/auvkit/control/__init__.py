"""Controllers: the adaptive tracking controller and its baselines."""

from auvkit.control.adaptive import (
    AdaptiveTrackingController,
    FixedModelController,
    MeasurementNoise,
    TrackingErrors,
)
from auvkit.control.pd import PoseHoldPD
from auvkit.control.regressor import DOF_NAMES, RegressorTerms, Term, parse_dofs

__all__ = [
    "DOF_NAMES",
    "AdaptiveTrackingController",
    "FixedModelController",
    "MeasurementNoise",
    "PoseHoldPD",
    "RegressorTerms",
    "Term",
    "TrackingErrors",
    "parse_dofs",
]
