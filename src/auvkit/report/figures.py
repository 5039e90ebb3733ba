"""Standard figures of a run (paths, states, wrenches, thruster forces), PNG via matplotlib Agg."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from auvkit.io.atomic import atomic_path
from auvkit.sim.results import SimulationResult

__all__ = ["new_figure", "plot_result", "save_figure"]


def new_figure(*args: Any, **kwargs: Any) -> tuple[Any, Any]:
    """``plt.subplots`` on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def save_figure(fig: Any, path: str | Path, dpi: int = 110) -> Path:
    """Save ``fig`` as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_result(result: SimulationResult, out_dir: str | Path, prefix: str = "run") -> dict[str, Path]:
    """Write the standard figures of ``result`` into ``out_dir``; returns name -> path."""
    out = Path(out_dir)
    t = result.t
    paths: dict[str, Path] = {}
    # path in the horizontal and vertical planes (NED: plot east vs north, depth down)
    fig, ax = new_figure(1, 2, figsize=(10, 4.2))
    ax[0].plot(result.position[:, 1], result.position[:, 0], lw=1.2)
    ax[0].set_xlabel("y east (m)")
    ax[0].set_ylabel("x north (m)")
    ax[0].set_title("path, horizontal plane")
    ax[0].axis("equal")
    ax[1].plot(result.position[:, 0], result.position[:, 2], lw=1.2)
    ax[1].invert_yaxis()
    ax[1].set_xlabel("x north (m)")
    ax[1].set_ylabel("z down (m)")
    ax[1].set_title("path, vertical plane")
    paths["path"] = save_figure(fig, out / f"{prefix}-path.png")

    eul = np.degrees(result.euler)
    panels = {
        "pose": ((result.position, "xyz", "position (m)"), (eul, ("roll", "pitch", "yaw"), "attitude (deg)")),
        "velocity": (
            (result.nu[:, :3], "uvw", "linear velocity (m/s)"),
            (result.nu[:, 3:], "pqr", "angular velocity (rad/s)"),
        ),
        "wrench": ((result.tau[:, :3], "XYZ", "force (N)"), (result.tau[:, 3:], "KMN", "moment (N m)")),
    }
    for name, rows in panels.items():
        fig, ax = new_figure(2, 1, figsize=(9, 6), sharex=True)
        for axis, (values, labels, ylabel) in zip(ax, rows, strict=True):
            for i, label in enumerate(labels):
                axis.plot(t, values[:, i], label=label)
            axis.set_ylabel(ylabel)
            axis.legend(loc="best")
        ax[1].set_xlabel("time (s)")
        paths[name] = save_figure(fig, out / f"{prefix}-{name}.png")

    if result.forces.shape[1]:
        fig, ax = new_figure(figsize=(9, 4))
        for j, n in enumerate(result.force_names):
            ax.plot(t, result.forces[:, j], label=n)
        ax.set_ylabel("thruster force (N)")
        ax.set_xlabel("time (s)")
        ax.legend(loc="best", ncol=3)
        paths["thrusters"] = save_figure(fig, out / f"{prefix}-thrusters.png")
    return paths
