"""Monte Carlo study over parameter uncertainty: the adaptive controller on the circle, 200 runs.

The shipped study ``circle-uncertainty`` (the paper's eq. 44 circle, Table 6 gains, plants
with added mass +-30 %, damping +-50 %, currents up to 0.2 m/s, noisy measurements), shortened
to 200 runs, once with adaptation and once with the same law frozen at the nominal estimate
(the fixed-model baseline), on the same 200 sampled plants (same seed).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from auvkit.experiments.base import Claim, ExperimentOutput, Progress

__all__ = ["RUNS", "run"]

NAME = "uncertainty"
#: runs of each of the two studies
RUNS = 200


def _row(label: str, stats: dict[str, Any]) -> dict[str, Any]:
    m = stats["metrics"]
    rms, settle = m["rms_position_error"], m["settling_time"]
    return {
        "controller": label,
        "runs": stats["runs"],
        "finished": stats["finished"],
        "success rate (%)": round(100 * stats["success_rate"], 1),
        "RMS position error p50 (mm)": round(1e3 * rms["p50"], 3),
        "RMS position error p95 (mm)": round(1e3 * rms["p95"], 3),
        "max position error p95 (mm)": round(1e3 * m["max_position_error"]["p95"], 3),
        "settling time p50 (s)": settle["p50"],
        "settling time p95 (s)": settle["p95"],
        "RMS attitude error p50 (deg)": round(m["rms_attitude_error_deg"]["p50"], 3),
        "peak force p95 (N)": round(m["peak_force"]["p95"], 2),
    }


def _spread(d: Any) -> str:
    """A relative-deviation distribution as text."""
    if d is None:
        return "nominal"
    lo, hi = d.bounds()
    return f"{lo:+.0%}..{hi:+.0%}"


def _change(a: float, b: float) -> str:
    if not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return "not comparable"
    return f"{100 * (a - b) / b:+.1f} %"


def run(out_dir: Path, progress: Progress | None = None) -> ExperimentOutput:
    """Run the two 200-run studies into ``out_dir/studies/``; figures, statistics and claims."""
    from auvkit.studies.config import load_study
    from auvkit.studies.runner import run_study

    out_dir = Path(out_dir)
    base = load_study("circle-uncertainty").with_runs(RUNS)
    fixed = base.model_copy(
        update={
            "study": base.study.model_copy(update={"name": "circle-uncertainty-fixed-model"}),
            "controller": base.controller.model_copy(update={"adapt": False}),
        }
    )

    def stage(lo: float, hi: float, what: str):  # type: ignore[no-untyped-def]
        def cb(done: int, total: int, _w: str) -> None:
            if progress:
                progress(lo + (hi - lo) * done / max(total, 1), what)

        return cb

    adaptive = run_study(
        base,
        out_dir / "studies" / "uncertainty-adaptive",
        overwrite=True,
        progress=stage(0.0, 0.5, "uncertainty: adaptive, 200 runs"),
    )
    frozen = run_study(
        fixed,
        out_dir / "studies" / "uncertainty-fixed-model",
        overwrite=True,
        progress=stage(0.5, 0.95, "uncertainty: fixed model, 200 runs"),
    )
    sa, sf = adaptive.stats, frozen.stats
    rate = sa["success_rate"]
    p95 = sa["metrics"]["rms_position_error"]["p95"]
    a50 = sa["metrics"]["rms_position_error"]["p50"]
    f50 = sf["metrics"]["rms_position_error"]["p50"]
    claims = [
        Claim(
            NAME,
            "consistent position tracking under hydrodynamic parameter uncertainty (abstract, Sec. 4)",
            "consistent results",
            f"success {100 * rate:.1f} % of {sa['runs']} runs; RMS error p95 "
            f"{1e3 * p95:.1f} mm (band {1e3 * base.metrics.settling_band:.0f} mm)",
            bool(rate >= 0.95),
            "success judges position only: settles into the band before the end and RMS position "
            f"error after {base.window_start:g} s below {1e3 * base.metrics.max_rms_error:.0f} mm; "
            "attitude is not judged (the 5-DOF controller of Table 6 leaves roll free, so attitude "
            "errors of tens of degrees occur; see the histograms)",
            rate,
            "",
        ),
        Claim(
            NAME,
            "adaptation against the same law with the nominal model frozen",
            "not compared in the paper",
            f"median RMS position error {1e3 * a50:.2f} mm adaptive vs {1e3 * f50:.2f} mm fixed model "
            f"({_change(a50, f50)})",
            None,
            "same sampled plants and Table 6 gains; on this slow circle the feedback (Lambda, K_D) does "
            "the work and the reference is not persistently exciting (issue 4), so adaptation changes "
            "little",
            a50,
            "m",
        ),
    ]
    figures = {f"uncertainty_{k}": p for k, p in adaptive.figures.items()}
    figures.update({f"uncertainty_fixed_{k}": p for k, p in frozen.figures.items() if k == "envelope"})
    if progress:
        progress(1.0, "uncertainty: done")
    u = base.uncertainty
    return ExperimentOutput(
        name=NAME,
        title="Monte Carlo study: adaptive tracking of the circle under parameter uncertainty",
        claims=claims,
        metrics={
            "adaptive": sa,
            "fixed_model": sf,
            "study_folders": {"adaptive": str(adaptive.out_dir), "fixed_model": str(frozen.out_dir)},
        },
        figures=figures,
        tables={"uncertainty": [_row("adaptive (Table 6)", sa), _row("fixed model (no adaptation)", sf)]},
        notes=[
            f"{RUNS} runs of the shipped study circle-uncertainty (seed {base.study.seed}): added mass "
            f"{_spread(u.added_mass)} and damping {_spread(u.damping)} per DOF, current 0-0.2 m/s in any "
            "horizontal direction, start offsets (5 cm, 2 deg), measurement noise; the controller starts "
            "from the nominal parameters.",
            "Runs start on the reference: the paper does not say where its runs start, and a start at rest "
            "demands forces of 1e3-1e6 N with Table 6's gains (issue 4).",
            "The attitude error includes roll, which the 5-DOF controller of Table 6 does not control.",
            f"Success: the position error settles into {1e3 * base.metrics.settling_band:.0f} mm and its "
            f"RMS after {base.window_start:g} s is below {1e3 * base.metrics.max_rms_error:.0f} mm.",
        ],
    )
