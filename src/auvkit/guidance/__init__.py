"""Guidance: reference trajectories (and, from issue 5, waypoint guidance and line of sight)."""

from auvkit.guidance.los import LOSGuidance
from auvkit.guidance.trajectories import (
    AnalyticTrajectory,
    Attitude,
    Circle,
    ConstantAttitude,
    ConstantPose,
    Harmonic,
    Helix,
    Reference,
    ReferenceProvider,
    RotatingAttitude,
    SetpointReference,
    StraightLine,
    Trajectory,
    TrajectoryError,
    WaypointSpline,
)
from auvkit.guidance.waypoints import WaypointGuidance

__all__ = [
    "AnalyticTrajectory",
    "Attitude",
    "Circle",
    "ConstantAttitude",
    "ConstantPose",
    "Harmonic",
    "Helix",
    "LOSGuidance",
    "Reference",
    "ReferenceProvider",
    "RotatingAttitude",
    "SetpointReference",
    "StraightLine",
    "Trajectory",
    "TrajectoryError",
    "WaypointGuidance",
    "WaypointSpline",
]
