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

    fig, ax = new_figure(2, 1, figsize=(9, 6), sharex=True)
    for i, n in enumerate("xyz"):
        ax[0].plot(t, result.position[:, i], label=n)
    ax[0].set_ylabel("position (m)")
    ax[0].legend(loc="best")
    eul = np.degrees(result.euler)
    for i, n in enumerate(["roll", "pitch", "yaw"]):
        ax[1].plot(t, eul[:, i], label=n)
    ax[1].set_ylabel("attitude (deg)")
    ax[1].set_xlabel("time (s)")
    ax[1].legend(loc="best")
    paths["pose"] = save_figure(fig, out / f"{prefix}-pose.png")

    fig, ax = new_figure(2, 1, figsize=(9, 6), sharex=True)
    for i, n in enumerate("uvw"):
        ax[0].plot(t, result.nu[:, i], label=n)
    ax[0].set_ylabel("linear velocity (m/s)")
    ax[0].legend(loc="best")
    for i, n in enumerate("pqr"):
        ax[1].plot(t, result.nu[:, 3 + i], label=n)
    ax[1].set_ylabel("angular velocity (rad/s)")
    ax[1].set_xlabel("time (s)")
    ax[1].legend(loc="best")
    paths["velocity"] = save_figure(fig, out / f"{prefix}-velocity.png")

    fig, ax = new_figure(2, 1, figsize=(9, 6), sharex=True)
    for i, n in enumerate("XYZ"):
        ax[0].plot(t, result.tau[:, i], label=n)
    ax[0].set_ylabel("force (N)")
    ax[0].legend(loc="best")
    for i, n in enumerate("KMN"):
        ax[1].plot(t, result.tau[:, 3 + i], label=n)
    ax[1].set_ylabel("moment (N m)")
    ax[1].set_xlabel("time (s)")
    ax[1].legend(loc="best")
    paths["wrench"] = save_figure(fig, out / f"{prefix}-wrench.png")

    if result.forces.shape[1]:
        fig, ax = new_figure(figsize=(9, 4))
        for j, n in enumerate(result.force_names):
            ax.plot(t, result.forces[:, j], label=n)
        ax.set_ylabel("thruster force (N)")
        ax.set_xlabel("time (s)")
        ax.legend(loc="best", ncol=3)
        paths["thrusters"] = save_figure(fig, out / f"{prefix}-thrusters.png")
    return paths
