"""Figures of the damping fits (paper Figs. 4-5), PNG on matplotlib's Agg backend, written atomically."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from auvkit.hydro.damping import ANGULAR_DOFS, LINEAR_DOFS, DampingFit, units
from auvkit.io.atomic import atomic_path

__all__ = ["plot_damping_fit", "plot_damping_fits", "plot_fit_panels"]


def _save(fig: Any, path: str | Path) -> Path:
    import matplotlib.pyplot as plt

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_fit_panels(fits: Mapping[str, DampingFit], path: str | Path, title: str = "") -> Path:
    """One panel per DOF: the samples and the fitted curve F = a v|v| + b v; PNG at ``path``."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    items = list(fits.items())
    if not items:
        raise ValueError("no fits to plot")
    fig, axes = plt.subplots(1, len(items), figsize=(4.6 * len(items), 3.9), squeeze=False)
    for ax, (dof, fit) in zip(axes[0], items, strict=True):
        u = units(dof)
        vmax = float(np.max(np.abs(fit.velocity))) * 1.05
        vmin = min(0.0, float(np.min(fit.velocity)) * 1.05)
        grid = np.linspace(vmin, vmax, 200)
        ax.plot(fit.velocity, fit.force, "o", label="samples")
        ax.plot(grid, fit.predict(grid), "-", label=f"{fit.a:.4g} v|v| + {fit.b:.4g} v")
        ax.set_xlabel(f"{dof} velocity ({u['velocity']})")
        ax.set_ylabel(f"damping ({u['force']})")
        ax.set_title(f"{dof}\nR$^2$ = {fit.r2:.5f}, rms = {fit.rms:.2g} {u['force']}", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    if title:
        fig.subplots_adjust(top=0.78)
        fig.suptitle(title)
    return _save(fig, path)


def plot_damping_fit(fit: DampingFit, path: str | Path) -> Path:
    """One DOF's samples and fitted curve F = a v|v| + b v as a PNG at ``path``."""
    return plot_fit_panels({fit.dof or "dof": fit}, path)


def plot_damping_fits(
    fits: Mapping[str, DampingFit], linear_path: str | Path, angular_path: str | Path
) -> tuple[Path, Path]:
    """Write the equivalents of paper Fig. 4 (surge, sway, heave) and Fig. 5 (roll, pitch, yaw).

    Parameters
    ----------
    fits : mapping
        DOF name -> :class:`DampingFit`, e.g. from :func:`auvkit.hydro.fit_paper_tables`.
    linear_path, angular_path : path
        PNG files to write (atomically).
    """
    lin = {d: fits[d] for d in LINEAR_DOFS if d in fits}
    ang = {d: fits[d] for d in ANGULAR_DOFS if d in fits}
    if not lin or not ang:
        raise ValueError("plot_damping_fits needs at least one linear and one angular DOF")
    return (
        plot_fit_panels(lin, linear_path, "Damping force vs linear velocity (paper Fig. 4)"),
        plot_fit_panels(ang, angular_path, "Damping torque vs angular velocity (paper Fig. 5)"),
    )
