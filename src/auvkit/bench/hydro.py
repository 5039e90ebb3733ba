"""Hydro benchmarks: capytaine added-mass solve time and error against the analytic sphere."""

from __future__ import annotations

import time

import numpy as np

from auvkit.bench import Figure, benchmark

#: panels along a meridian of the benchmark spheres (n x 2n panels: 288 ... 2,048)
SPHERE_RESOLUTIONS = (12, 16, 20, 24, 28, 32)


@benchmark("hydro")
def added_mass_sphere() -> list[Figure]:
    """Six radiation solves on spheres of rising panel count; error of the translational added mass."""
    from auvkit.hydro import added_mass, paper_vehicle_mesh, sphere_mesh

    rho, r = 1025.0, 0.5
    analytic = 0.5 * rho * 4.0 / 3.0 * np.pi * r**3
    figures = []
    t0 = time.perf_counter()
    added_mass(sphere_mesh(r, 8), rho=rho)  # first call: imports and Green-function set-up
    figures.append(
        Figure("hydro", "first added-mass call (import + 128 panels)", time.perf_counter() - t0, "s")
    )
    for n in SPHERE_RESOLUTIONS:
        res = added_mass(sphere_mesh(r, n), rho=rho)
        err = float(np.max(np.abs(np.diag(res.matrix)[:3] / analytic - 1.0)))
        goal = "< 0.5 % in < 2 s" if 1200 <= res.panels <= 2100 else ""
        figures.append(Figure("hydro", f"sphere {res.panels} panels: solve time", res.solve_time, "s", goal))
        figures.append(
            Figure("hydro", f"sphere {res.panels} panels: max error surge/sway/heave", 100 * err, "%", goal)
        )
    for cell in (0.03, 0.025):
        res = added_mass(paper_vehicle_mesh(cell), rho=rho)
        figures.append(
            Figure(
                "hydro",
                f"paper vehicle, cell {cell} m: solve time",
                res.solve_time,
                "s",
                note=f"{res.panels} panels",
            )
        )
    return figures
