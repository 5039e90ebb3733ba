"""``auvkit plot``: the standard figures of a result file."""

from __future__ import annotations

from pathlib import Path

import typer

from auvkit.cli.common import console, user_errors


@user_errors
def plot_cmd(
    results: Path = typer.Argument(..., help="a netCDF result file written by auvkit"),
    out: Path = typer.Option(None, "--out", "-o", help="folder for the PNG files (default: beside the file)"),
) -> None:
    """Draw the path, pose, velocity, wrench and thruster figures of a result file."""
    from auvkit.io.netcdf import read_result
    from auvkit.report.figures import plot_result

    res = read_result(results)
    out_dir = out or results.parent
    paths = plot_result(res, out_dir, prefix=results.stem)
    for name, p in paths.items():
        console.print(f"{name}: {p}")
