"""Closed hull meshes: loading (STL/OBJ/PLY via trimesh), closedness and normal checks.

Volume integrals (mass properties, displaced volume) and the boundary-element added mass both
need a closed, consistently oriented surface whose normals point out of the body, into the
fluid. An open mesh is refused; an inconsistent or inward orientation is fixed (or refused when
fixing is turned off), and the report says what was done.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from auvkit.errors import ConfigError

__all__ = ["HullMesh", "MeshError", "MeshReport", "checked_mesh", "load_mesh", "signed_volume"]


class MeshError(ConfigError):
    """A hull mesh is unusable: unreadable, empty, open, non-manifold or wrongly oriented."""


@dataclass(frozen=True, eq=False)
class HullMesh:
    """A polygon surface mesh: triangles, or quadrilaterals whose repeated last index marks a triangle.

    Attributes
    ----------
    vertices : (V, 3) array
        Vertex coordinates in the body frame (m).
    faces : (F, 3) or (F, 4) int array
        Vertex indices of each panel, counter-clockwise seen from outside (normals into the fluid).
    """

    vertices: np.ndarray
    faces: np.ndarray

    @classmethod
    def from_trimesh(cls, mesh: Any) -> HullMesh:
        """Wrap a ``trimesh.Trimesh``."""
        return cls(
            np.asarray(mesh.vertices, dtype=float).copy(), np.asarray(mesh.faces, dtype=np.int64).copy()
        )

    @property
    def panels(self) -> int:
        """Number of faces (boundary-element panels)."""
        return int(self.faces.shape[0])

    def triangles(self) -> np.ndarray:
        """(T, 3) triangle indices: quads split along their 0-2 diagonal, degenerate ones dropped."""
        f = self.faces
        if f.shape[1] == 3:
            tri = f
        else:
            tri = np.concatenate([f[:, [0, 1, 2]], f[:, [0, 2, 3]]])
        keep = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])
        return tri[keep]

    def to_trimesh(self) -> Any:
        """Triangulated ``trimesh.Trimesh`` (no processing)."""
        import trimesh

        return trimesh.Trimesh(self.vertices, self.triangles(), process=False)

    def face_areas(self) -> np.ndarray:
        """Area of each face (m^2)."""
        v = self.vertices[self.faces]
        a = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
        if self.faces.shape[1] == 4:
            a = a + 0.5 * np.linalg.norm(np.cross(v[:, 2] - v[:, 0], v[:, 3] - v[:, 0]), axis=1)
        return a

    def face_normals(self) -> np.ndarray:
        """Unit normal of each face (cross product of the diagonals for quads)."""
        v = self.vertices[self.faces]
        if self.faces.shape[1] == 4:
            n = np.cross(v[:, 2] - v[:, 0], v[:, 3] - v[:, 1])
        else:
            n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)

    def bounds(self) -> np.ndarray:
        """(2, 3) lower and upper corner of the bounding box (m)."""
        return np.stack([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    def translated(self, shift: np.ndarray) -> HullMesh:
        """A copy moved by ``shift`` (m)."""
        return HullMesh(self.vertices + np.asarray(shift, dtype=float), self.faces.copy())

    def subdivided(self) -> HullMesh:
        """Each panel split into four (edge midpoints; quads also through their centre); same geometry."""
        v = self.vertices
        f = self.faces
        if f.shape[1] == 4 and np.any(f[:, 3] == f[:, 2]):
            return HullMesh.from_trimesh(self.to_trimesh()).subdivided()
        k = f.shape[1]
        edges = np.stack([f, np.roll(f, -1, axis=1)], axis=2).reshape(-1, 2)
        key, inv = np.unique(np.sort(edges, axis=1), axis=0, return_inverse=True)
        mids = 0.5 * (v[key[:, 0]] + v[key[:, 1]])
        mid = (len(v) + inv.ravel()).reshape(-1, k)
        if k == 3:
            verts = np.concatenate([v, mids])
            a, b, c = f.T
            ab, bc, ca = mid.T
            faces = np.concatenate(
                [np.stack(x, axis=1) for x in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))]
            )
            return HullMesh(verts, faces)
        centres = v[f].mean(axis=1)
        cid = len(v) + len(mids) + np.arange(len(f))
        verts = np.concatenate([v, mids, centres])
        a, b, c, d = f.T
        ab, bc, cd, da = mid.T
        faces = np.concatenate(
            [
                np.stack(x, axis=1)
                for x in ((a, ab, cid, da), (ab, b, bc, cid), (cid, bc, c, cd), (da, cid, cd, d))
            ]
        )
        return HullMesh(verts, faces)


@dataclass(frozen=True)
class MeshReport:
    """What the checks found and fixed on a mesh."""

    source: str
    faces: int
    vertices: int
    bodies: int
    flipped_faces: int
    inverted_bodies: int
    volume: float
    area: float

    @property
    def fixed(self) -> bool:
        """True when faces were re-oriented."""
        return self.flipped_faces > 0

    def as_dict(self) -> dict[str, object]:
        """JSON-ready mapping."""
        return {
            "source": self.source,
            "faces": self.faces,
            "vertices": self.vertices,
            "bodies": self.bodies,
            "flipped_faces": self.flipped_faces,
            "inverted_bodies": self.inverted_bodies,
            "volume": self.volume,
            "area": self.area,
        }


def load_mesh(path: str | Path) -> Any:
    """Read a triangle mesh (STL, OBJ, PLY, ... anything trimesh reads) as a ``trimesh.Trimesh``.

    Raises
    ------
    MeshError
        Missing or unreadable file, or no triangles in it.
    """
    import trimesh

    p = Path(path)
    if not p.exists():
        raise MeshError(f"{p}: no such mesh file")
    if p.is_dir():
        raise MeshError(f"{p}: is a directory, not a mesh file")
    try:
        mesh = trimesh.load(str(p), force="mesh", process=True)
    except Exception as exc:  # trimesh raises many kinds on bad files
        raise MeshError(f"{p}: cannot read the mesh: {exc}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshError(f"{p}: no triangles in the file")
    return mesh


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Signed enclosed volume sum(v0 . (v1 x v2)) / 6 over the triangulated faces (m^3).

    Negative when the normals point inward. Quads are split along their 0-2 diagonal.
    """
    f = np.asarray(faces)
    tri = f if f.shape[1] == 3 else np.concatenate([f[:, [0, 1, 2]], f[:, [0, 2, 3]]])
    v = vertices[tri]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def _merge_vertices(vertices: np.ndarray, faces: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices closer than ``tol`` (on a grid) and drop unused ones."""
    scale = max(float(np.ptp(vertices, axis=0).max()), 1e-300)
    q = np.round(vertices / (tol * scale)).astype(np.int64)
    _, first, inv = np.unique(q, axis=0, return_index=True, return_inverse=True)
    faces = inv.ravel()[faces]
    used, remap = np.unique(faces, return_inverse=True)
    return vertices[first][used], remap.reshape(faces.shape)


def _edge_pairs(faces: np.ndarray, source: str) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of faces sharing each edge and whether they traverse it the same way."""
    k = faces.shape[1]
    directed = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)
    face_of = np.repeat(np.arange(faces.shape[0]), k)
    real = directed[:, 0] != directed[:, 1]  # the repeated index of a triangle stored as a quad
    directed, face_of = directed[real], face_of[real]
    forward = directed[:, 0] < directed[:, 1]
    key = np.sort(directed, axis=1)
    _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    n_open = int(np.sum(counts == 1))
    n_multi = int(np.sum(counts > 2))
    if n_open:
        raise MeshError(
            f"{source}: the mesh is not closed (not watertight): {n_open} edge(s) belong to a single face; "
            f"a closed hull is needed for volumes and added mass"
        )
    if n_multi:
        raise MeshError(
            f"{source}: the mesh is not manifold: {n_multi} edge(s) are shared by more than two faces"
        )
    order = np.argsort(inv, kind="stable").reshape(-1, 2)
    pairs = face_of[order]
    same_direction = forward[order[:, 0]] == forward[order[:, 1]]
    return pairs, same_direction


def checked_mesh(
    mesh: Any, source: str = "<mesh>", *, fix_normals: bool = True
) -> tuple[HullMesh, MeshReport]:
    """Check that ``mesh`` is a closed, outward-oriented surface; re-orient it if allowed.

    Parameters
    ----------
    mesh : HullMesh or trimesh.Trimesh
        Surface mesh (m).
    source : str
        Label for messages.
    fix_normals : bool
        Re-orient faces whose winding disagrees with their neighbours', and bodies whose normals
        point inward (negative signed volume). When False such a mesh raises :class:`MeshError`.

    Returns
    -------
    (HullMesh, MeshReport)
        A corrected copy (duplicate vertices merged, degenerate faces dropped) and the report.

    Raises
    ------
    MeshError
        Empty, open (holes), non-manifold or non-orientable meshes, zero-volume bodies, or (with
        ``fix_normals=False``) inconsistent or inward normals.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    hull = mesh if isinstance(mesh, HullMesh) else HullMesh.from_trimesh(mesh)
    vertices = np.asarray(hull.vertices, dtype=float)
    faces = np.asarray(hull.faces, dtype=np.int64)
    if faces.ndim != 2 or faces.shape[0] == 0 or faces.shape[1] not in (3, 4):
        raise MeshError(f"{source}: the mesh has no triangle or quadrilateral faces")
    if not np.all(np.isfinite(vertices)):
        raise MeshError(f"{source}: vertex coordinates contain NaN or infinity")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(f"{source}: faces refer to vertices that do not exist")
    vertices, faces = _merge_vertices(vertices, faces, 1e-9)
    areas = HullMesh(vertices, faces).face_areas()
    faces = faces[areas > 1e-12 * max(float(areas.max()), 1e-300)]
    if faces.shape[0] < 4:
        raise MeshError(f"{source}: the mesh has fewer than 4 non-degenerate faces")
    pairs, same = _edge_pairs(faces, source)
    n = faces.shape[0]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)).tocsr()
    n_bodies, label = connected_components(graph, directed=False)
    flip = np.zeros(n, dtype=bool)
    # parity propagation along a BFS tree: a neighbour traversing the shared edge the same way flips
    nbr_same: dict[tuple[int, int], bool] = {}
    for (i, j), s in zip(pairs.tolist(), same.tolist(), strict=True):
        nbr_same[(i, j)] = s
        nbr_same[(j, i)] = s
    for body in range(n_bodies):
        start = int(np.flatnonzero(label == body)[0])
        order, pred = breadth_first_order(graph, start, directed=False, return_predecessors=True)
        for node in order[1:].tolist():
            p = int(pred[node])
            flip[node] = flip[p] ^ nbr_same[(p, node)]
    consistent = (flip[pairs[:, 0]] ^ flip[pairs[:, 1]]) == same
    if not np.all(consistent):
        raise MeshError(f"{source}: the surface is not orientable (no consistent normals exist)")
    inverted = 0
    for body in range(n_bodies):
        sel = label == body
        fb = faces[sel].copy()
        fb[flip[sel]] = fb[flip[sel]][:, ::-1]
        vol = signed_volume(vertices, fb)
        if abs(vol) < 1e-15:
            raise MeshError(f"{source}: body {body} of the mesh encloses no volume")
        if vol < 0:
            flip[sel] = ~flip[sel]
            inverted += 1
    n_flipped = int(flip.sum())
    if n_flipped and not fix_normals:
        what = (
            f"{inverted} of {n_bodies} bodies have inward normals"
            if inverted
            else f"{n_flipped} faces are wound against their neighbours"
        )
        raise MeshError(
            f"{source}: {what} (normals must point out of the hull, into the fluid); allow fixing the normals"
        )
    faces = faces.copy()
    faces[flip] = faces[flip][:, ::-1]
    out = HullMesh(vertices, faces)
    report = MeshReport(
        source=source,
        faces=int(n),
        vertices=int(len(vertices)),
        bodies=int(n_bodies),
        flipped_faces=n_flipped,
        inverted_bodies=inverted,
        volume=signed_volume(vertices, faces),
        area=float(out.face_areas().sum()),
    )
    return out, report
