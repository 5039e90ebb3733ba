"""Closed meshes from constructive geometry: a union of boxes and cylinders, meshed by surface nets.

The paper's CAD model (Fig. 1) is not available. :func:`paper_vehicle_parts` describes a
representative complex-shaped AUV of the paper's Table 1 size (0.525 x 0.406 x 0.395 m): a
cylindrical electronics hull, a syntactic-foam float on top, two battery tubes below, side rails
and cross members, four vertical and two horizontal thruster housings at the thruster positions
of ``bandara.toml``. :func:`mesh_parts` turns any such union into one closed, outward-oriented
quadrilateral surface (no internal faces where parts overlap) by naive surface nets on the
signed-distance function of the union, with each vertex projected onto the surface; the cell
size sets the panel count, which makes mesh-refinement studies a single parameter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from auvkit.errors import ConfigError
from auvkit.hydro.mass import BoxComponent, ComponentList, CylinderComponent
from auvkit.hydro.mesh import HullMesh, checked_mesh

__all__ = [
    "PAPER_SIZE",
    "Part",
    "mesh_parts",
    "paper_vehicle_components",
    "paper_vehicle_mesh",
    "paper_vehicle_parts",
]

#: paper Table 1: length, width, height (m)
PAPER_SIZE = (0.525, 0.406, 0.395)
_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class Part:
    """A solid box or cylinder of the vehicle (body frame: x forward, y starboard, z down; m, kg).

    ``size`` is (lx, ly, lz) for a box; (radius, length) for a cylinder with its axis along
    ``axis``. ``mass`` is the part's share of the vehicle mass, spread uniformly over it.
    """

    name: str
    shape: Literal["box", "cylinder"]
    center: tuple[float, float, float]
    size: tuple[float, ...]
    mass: float
    axis: Literal["x", "y", "z"] = "x"

    def sdf(self, p: np.ndarray) -> np.ndarray:
        """Signed distance (m) of points ``p`` (N, 3): negative inside."""
        q = p - np.asarray(self.center)
        if self.shape == "box":
            d = np.abs(q) - 0.5 * np.asarray(self.size)
        else:
            k = _AXES[self.axis]
            others = [i for i in range(3) if i != k]
            radial = np.hypot(q[:, others[0]], q[:, others[1]]) - self.size[0]
            axial = np.abs(q[:, k]) - 0.5 * self.size[1]
            d = np.stack([radial, axial], axis=1)
        outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
        return outside + np.minimum(d.max(axis=1), 0.0)

    def component(self) -> BoxComponent | CylinderComponent:
        """The same part as a mass-properties component."""
        base = {"name": self.name, "position": list(self.center), "mass": self.mass}
        if self.shape == "box":
            return BoxComponent.model_validate({**base, "shape": "box", "size": list(self.size)})
        axis = [0.0, 0.0, 0.0]
        axis[_AXES[self.axis]] = 1.0
        return CylinderComponent.model_validate(
            {**base, "shape": "cylinder", "radius": self.size[0], "length": self.size[1], "axis": axis}
        )


def paper_vehicle_parts() -> list[Part]:
    """Parts of the representative paper vehicle, 0.525 x 0.406 x 0.395 m, 16.00 kg (Table 1).

    Masses are assumed (the paper gives only the total): dense parts (batteries, electronics,
    thrusters) low and in the hulls, the light foam float on top, so that the CG lies below the
    centre of buoyancy as in a self-righting vehicle.
    """
    L, W, H = PAPER_SIZE
    xs, ys = 0.21, 0.154  # vertical thruster positions of bandara.toml (eq. 61 geometry)
    return [
        Part("electronics hull", "cylinder", (0.03125, 0.0, 0.0), (0.055, 0.4625), 5.6, "x"),
        Part("foam float", "box", (0.0, 0.0, -H / 2 + 0.025), (0.40, 0.22, 0.05), 1.3),
        Part("float strut fwd", "box", (0.12, 0.0, -0.11), (0.04, 0.05, 0.12), 0.15),
        Part("float strut aft", "box", (-0.12, 0.0, -0.11), (0.04, 0.05, 0.12), 0.15),
        Part("battery tube port", "cylinder", (0.0, -0.075, H / 2 - 0.035), (0.035, 0.38), 2.6, "x"),
        Part("battery tube stbd", "cylinder", (0.0, 0.075, H / 2 - 0.035), (0.035, 0.38), 2.6, "x"),
        Part("keel fwd", "box", (0.12, 0.0, 0.09), (0.04, 0.19, 0.09), 0.15),
        Part("keel aft", "box", (-0.12, 0.0, 0.09), (0.04, 0.19, 0.09), 0.15),
        Part("side rail port", "box", (0.0, -ys, 0.0), (2 * xs, 0.04, 0.05), 0.35),
        Part("side rail stbd", "box", (0.0, ys, 0.0), (2 * xs, 0.04, 0.05), 0.35),
        Part("cross member fwd", "box", (0.12, 0.0, 0.0), (0.04, 2 * ys, 0.04), 0.2),
        Part("cross member aft", "box", (-0.12, 0.0, 0.0), (0.04, 2 * ys, 0.04), 0.2),
        Part("vertical thruster f5", "cylinder", (xs, ys, 0.0), (W / 2 - ys, 0.09), 0.35, "z"),
        Part("vertical thruster f6", "cylinder", (xs, -ys, 0.0), (W / 2 - ys, 0.09), 0.35, "z"),
        Part("vertical thruster f3", "cylinder", (-xs, ys, 0.0), (W / 2 - ys, 0.09), 0.35, "z"),
        Part("vertical thruster f4", "cylinder", (-xs, -ys, 0.0), (W / 2 - ys, 0.09), 0.35, "z"),
        Part("surge thruster f1", "cylinder", (-L / 2 + 0.07, -ys, 0.075), (0.04, 0.14), 0.35, "x"),
        Part("surge thruster f2", "cylinder", (-L / 2 + 0.07, ys, 0.075), (0.04, 0.14), 0.35, "x"),
        Part("surge strut port", "box", (-L / 2 + 0.07, -ys, 0.035), (0.04, 0.04, 0.05), 0.05),
        Part("surge strut stbd", "box", (-L / 2 + 0.07, ys, 0.035), (0.04, 0.04, 0.05), 0.05),
    ]


def paper_vehicle_components() -> ComponentList:
    """The parts of :func:`paper_vehicle_parts` as a mass-properties component list.

    Each part displaces its volume except where noted by the mesh: the displaced volume and
    centre of buoyancy of the vehicle are taken from the closed mesh (overlaps counted once).
    """
    return ComponentList(components=[p.component() for p in paper_vehicle_parts()])


def _union_sdf(parts: Sequence[Part], p: np.ndarray) -> np.ndarray:
    d = np.full(p.shape[0], np.inf)
    for part in parts:
        d = np.minimum(d, part.sdf(p))
    return d


def mesh_parts(parts: Sequence[Part], cell: float, *, project_iterations: int = 3) -> HullMesh:
    """One closed quadrilateral surface of the union of ``parts``, by surface nets.

    Parameters
    ----------
    parts : sequence of Part
        Boxes and cylinders (m).
    cell : float
        Grid spacing (m); features must be at least two cells thick. The panel count grows as
        1/cell^2.
    project_iterations : int
        Newton steps moving each vertex onto the zero level set.

    Returns
    -------
    HullMesh
        Closed, outward-oriented quads (checked by :func:`auvkit.hydro.mesh.checked_mesh`).
    """
    if not parts:
        raise ConfigError("mesh of parts: no parts")
    if not (np.isfinite(cell) and cell > 0):
        raise ConfigError(f"mesh of parts: cell size must be positive, got {cell}")
    lo = np.min([np.asarray(p.center) - _extent(p) for p in parts], axis=0) - 2 * cell
    hi = np.max([np.asarray(p.center) + _extent(p) for p in parts], axis=0) + 2 * cell
    n = np.ceil((hi - lo) / cell).astype(int) + 1
    if int(np.prod(n)) > 30_000_000:
        raise ConfigError(f"mesh of parts: cell {cell} m needs a {n.tolist()} grid; use a larger cell")
    axes = [lo[i] + cell * np.arange(n[i]) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    f = _union_sdf(parts, grid.reshape(-1, 3)).reshape(n)
    inside = f < 0
    ncell = n - 1
    acc = np.zeros((*ncell, 3))
    cnt = np.zeros(ncell)
    quads: list[np.ndarray] = []
    quad_cells: list[np.ndarray] = []
    for ax in range(3):
        sl0 = [slice(None)] * 3
        sl1 = [slice(None)] * 3
        sl0[ax] = slice(0, -1)
        sl1[ax] = slice(1, None)
        a, b = inside[tuple(sl0)], inside[tuple(sl1)]
        fa, fb = f[tuple(sl0)], f[tuple(sl1)]
        idx = np.argwhere(a != b)
        t = fa[tuple(idx.T)] / (fa[tuple(idx.T)] - fb[tuple(idx.T)])
        pts = grid[tuple(idx.T)].copy()
        pts[:, ax] += t * cell
        o1, o2 = [i for i in range(3) if i != ax]
        # the four cells around the edge
        for d1 in (0, 1):
            for d2 in (0, 1):
                c = idx.copy()
                c[:, o1] -= d1
                c[:, o2] -= d2
                ok = np.all((c >= 0) & (c < ncell), axis=1)
                np.add.at(acc, tuple(c[ok].T), pts[ok])
                np.add.at(cnt, tuple(c[ok].T), 1.0)
        # quad: cells ordered so that (o1 step) x (o2 step) points along +ax
        corners = []
        for d1, d2 in ((1, 1), (0, 1), (0, 0), (1, 0)):
            c = idx.copy()
            c[:, o1] -= d1
            c[:, o2] -= d2
            corners.append(c)
        cells = np.stack(corners, axis=1)  # (E, 4, 3)
        if (o1, o2) != ((ax + 1) % 3, (ax + 2) % 3):
            cells = cells[:, ::-1]
        outward_positive = a[tuple(idx.T)]  # inside at the lower end: the surface faces +ax
        cells[~outward_positive] = cells[~outward_positive][:, ::-1]
        quad_cells.append(cells)
    del quads
    has = cnt > 0
    vid = np.full(ncell, -1, dtype=np.int64)
    vid[has] = np.arange(int(has.sum()))
    verts = acc[has] / cnt[has][:, None]
    # each vertex stays inside its own cell (as in dual contouring): projections towards a convex
    # corner would otherwise make vertices of neighbouring cells coincide
    cell_lo = lo + cell * np.argwhere(has)
    margin = 0.02 * cell
    eps = 1e-3 * cell
    for _ in range(project_iterations):
        d = _union_sdf(parts, verts)
        grad = np.stack(
            [
                (_union_sdf(parts, verts + eps * e) - _union_sdf(parts, verts - eps * e)) / (2 * eps)
                for e in np.eye(3)
            ],
            axis=1,
        )
        g2 = np.maximum(np.sum(grad * grad, axis=1), 1e-12)
        step = (d / g2)[:, None] * grad
        # a vertex never moves by more than half a cell (creases have no unique gradient)
        norm = np.linalg.norm(step, axis=1, keepdims=True)
        verts = verts - step * np.minimum(1.0, 0.5 * cell / np.maximum(norm, 1e-300))
        verts = np.clip(verts, cell_lo + margin, cell_lo + cell - margin)
    cells = np.concatenate(quad_cells)
    faces = vid[cells[..., 0], cells[..., 1], cells[..., 2]]
    if np.any(faces < 0):
        raise ConfigError("mesh of parts: surface nets produced an incomplete face (grid too coarse)")
    hull, _ = checked_mesh(HullMesh(verts, faces), f"surface mesh of {len(parts)} parts (cell {cell} m)")
    return hull


def _extent(p: Part) -> np.ndarray:
    if p.shape == "box":
        return 0.5 * np.asarray(p.size)
    e = np.full(3, p.size[0])
    e[_AXES[p.axis]] = 0.5 * p.size[1]
    return e


def paper_vehicle_mesh(cell: float = 0.025) -> HullMesh:
    """Closed mesh of the representative paper vehicle (:func:`paper_vehicle_parts`).

    Origin at the geometric centre; ``cell`` (m) sets the panel count (0.03 m: ~1,400 panels,
    0.025 m: ~1,900, 0.02 m: ~3,000).
    """
    return mesh_parts(paper_vehicle_parts(), cell)
