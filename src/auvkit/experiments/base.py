"""What an experiment returns, so that ``auvkit reproduce`` can gather and report it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvkit.sim.results import SimulationResult

__all__ = ["Claim", "ExperimentOutput", "Progress"]

#: progress callback: (completed fraction 0..1, short description)
Progress = Callable[[float, str], None]


@dataclass(frozen=True)
class Claim:
    """One row of the paper-versus-auvkit table.

    ``paper`` is the paper's claimed value as text (e.g. "~95 s"), ``auvkit`` the value this
    run measured (computed, never typed in), ``holds`` whether the claim is reproduced
    (None when not comparable), ``note`` why it differs.
    """

    experiment: str
    name: str
    paper: str
    auvkit: str
    holds: bool | None
    note: str = ""
    value: float | None = None  # the measured number behind ``auvkit``, for summary.json
    unit: str = ""


@dataclass
class ExperimentOutput:
    """Everything one experiment produced."""

    name: str
    title: str
    results: dict[str, SimulationResult] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)  # extra numbers for summary.json
    figures: dict[str, Path] = field(default_factory=dict)  # "fig07" -> PNG path
    tables: dict[str, list[dict[str, Any]]] = field(default_factory=dict)  # name -> rows
    notes: list[str] = field(default_factory=list)  # deviations from the paper and why
