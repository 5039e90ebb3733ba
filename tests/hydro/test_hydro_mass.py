"""Mass properties against analytic solids, the parallel-axis theorem, and the mesh checks."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st

from auvkit.errors import ConfigError
from auvkit.hydro import (
    HullMesh,
    MeshError,
    checked_mesh,
    load_components,
    mass_properties_from_components,
    mass_properties_from_mesh,
    parallel_axis,
)
from auvkit.hydro.added_mass import sphere_mesh


def test_box_mesh_analytic():
    a, b, c, rho = 0.5, 0.3, 0.2, 700.0
    box = trimesh.creation.box((a, b, c))
    box.apply_translation([0.1, -0.2, 0.3])
    mp = mass_properties_from_mesh(box, density=rho)
    m = rho * a * b * c
    assert mp.volume == pytest.approx(a * b * c, rel=1e-12)
    assert mp.mass == pytest.approx(m, rel=1e-12)
    np.testing.assert_allclose(mp.center_of_gravity, [0.1, -0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(mp.center_of_buoyancy, [0.1, -0.2, 0.3], atol=1e-12)
    expect = m / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    np.testing.assert_allclose(mp.inertia, expect, rtol=1e-10, atol=1e-14)


def test_rotated_box_products_of_inertia():
    a, b, c, m = 0.6, 0.2, 0.1, 5.0
    box = trimesh.creation.box((a, b, c))
    R = trimesh.transformations.rotation_matrix(np.pi / 6, [0, 0, 1])
    box.apply_transform(R)
    mp = mass_properties_from_mesh(box, mass=m)
    Ib = m / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    Rm = R[:3, :3]
    np.testing.assert_allclose(mp.inertia, Rm @ Ib @ Rm.T, rtol=1e-9, atol=1e-12)
    # Fossen's convention: the tensor's off-diagonal is minus the product int x y dm
    ixy = -(Rm @ Ib @ Rm.T)[0, 1]
    assert mp.products_of_inertia["Ixy"] == pytest.approx(ixy, rel=1e-9)
    assert ixy != 0


def test_cylinder_components_and_mesh():
    r, L, m = 0.1, 0.8, 12.0
    comp = mass_properties_from_components(
        [{"shape": "cylinder", "radius": r, "length": L, "axis": [0, 0, 1], "mass": m, "position": [0, 0, 0]}]
    )
    np.testing.assert_allclose(np.diag(comp.inertia), [m * (3 * r * r + L * L) / 12] * 2 + [m * r * r / 2])
    assert comp.volume == pytest.approx(np.pi * r * r * L)
    cyl = trimesh.creation.cylinder(radius=r, height=L, sections=256)
    mesh = mass_properties_from_mesh(cyl, mass=m)
    np.testing.assert_allclose(np.diag(mesh.inertia), np.diag(comp.inertia), rtol=2e-3)
    assert mesh.volume == pytest.approx(np.pi * r * r * L, rel=2e-4)


def test_sphere_mesh_and_component():
    r, rho = 0.2, 1000.0
    s = sphere_mesh(r, 64)
    mp = mass_properties_from_mesh(s, density=rho)
    v = 4 / 3 * np.pi * r**3
    assert mp.volume == pytest.approx(v, rel=2e-3)
    np.testing.assert_allclose(np.diag(mp.inertia), 0.4 * rho * v * r * r, rtol=5e-3)
    comp = mass_properties_from_components(
        [{"shape": "sphere", "radius": r, "density": rho, "position": [1, 2, 3]}]
    )
    np.testing.assert_allclose(comp.inertia, 0.4 * rho * v * r * r * np.eye(3), rtol=1e-12)
    np.testing.assert_allclose(comp.center_of_gravity, [1, 2, 3])


def test_offset_component_parallel_axis_products():
    # two point masses and a box: CG, and the products of inertia of an offset component
    comps = [
        {"shape": "point", "mass": 2.0, "position": [0.3, 0.2, 0.0]},
        {"shape": "point", "mass": 2.0, "position": [-0.3, -0.2, 0.0]},
        {
            "shape": "box",
            "size": [0.1, 0.1, 0.1],
            "mass": 1.0,
            "position": [0.0, 0.0, 0.5],
            "displaces": False,
        },
    ]
    mp = mass_properties_from_components(comps)
    cg = np.array([0.0, 0.0, 0.1])
    np.testing.assert_allclose(mp.center_of_gravity, cg, atol=1e-15)
    # int x y dm = 2 (0.3 * 0.2) * 2 = 0.24; int x z dm = 0 (symmetric pair, box on the axis)
    assert mp.products_of_inertia["Ixy"] == pytest.approx(0.24)
    assert mp.products_of_inertia["Ixz"] == pytest.approx(0.0, abs=1e-15)
    ib = 1.0 / 12 * 0.02 * np.eye(3)
    expect = parallel_axis(ib, 1.0, np.array([0, 0, 0.5]) - cg)
    for p in (np.array([0.3, 0.2, 0.0]), np.array([-0.3, -0.2, 0.0])):
        expect = expect + parallel_axis(np.zeros((3, 3)), 2.0, p - cg)
    np.testing.assert_allclose(mp.inertia, expect, atol=1e-15)
    assert mp.volume == 0.0  # the box does not displace, the points have no volume
    # the inertia about another point follows the parallel-axis theorem
    np.testing.assert_allclose(mp.inertia_about(cg), mp.inertia)


def test_components_file_errors(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('[[components]]\nshape = "box"\nsize = [1, 1, -1]\nmass = 1\nposition = [0, 0, 0]\n')
    with pytest.raises(ConfigError, match="box size must be positive"):
        load_components(p)
    p.write_text('[[components]]\nshape = "sphere"\nradius = 1\nposition = [0, 0, 0]\n')
    with pytest.raises(ConfigError, match="exactly one of mass"):
        load_components(p)
    p.write_text('[[components]]\nshape = "cone"\nposition = [0, 0, 0]\n')
    with pytest.raises(ConfigError, match="c.toml"):
        load_components(p)


def test_inward_normals_fixed_or_refused():
    box = HullMesh.from_trimesh(trimesh.creation.box((1.0, 2.0, 3.0)))
    inward = HullMesh(box.vertices, box.faces[:, ::-1].copy())
    with pytest.raises(MeshError, match="inward normals"):
        checked_mesh(inward, "inward box", fix_normals=False)
    fixed, report = checked_mesh(inward, "inward box")
    assert report.inverted_bodies == 1 and report.volume == pytest.approx(6.0)
    assert mass_properties_from_mesh(inward, density=1.0).volume == pytest.approx(6.0)


def test_inconsistent_winding_fixed_or_refused():
    box = HullMesh.from_trimesh(trimesh.creation.box((1.0, 1.0, 1.0)))
    faces = box.faces.copy()
    faces[3] = faces[3][::-1]
    bad = HullMesh(box.vertices, faces)
    with pytest.raises(MeshError, match="wound against their neighbours"):
        checked_mesh(bad, "box", fix_normals=False)
    fixed, report = checked_mesh(bad, "box")
    assert report.flipped_faces == 1
    np.testing.assert_array_equal(fixed.faces[3], box.faces[3])


def test_open_mesh_refused():
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    open_box = trimesh.Trimesh(box.vertices, box.faces[1:], process=False)
    with pytest.raises(MeshError, match="not closed") as exc:
        mass_properties_from_mesh(open_box, density=1000.0, source="open.stl")
    assert str(exc.value).startswith("open.stl:")


def test_mesh_needs_density_or_mass():
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    with pytest.raises(ConfigError, match="exactly one of density"):
        mass_properties_from_mesh(box)


_coord = st.floats(-1.0, 1.0, allow_nan=False)
_len = st.floats(0.05, 1.0, allow_nan=False)


@given(
    size=st.tuples(_len, _len, _len),
    angles=st.tuples(st.floats(-3.1, 3.1), st.floats(-1.5, 1.5), st.floats(-3.1, 3.1)),
    shift=st.tuples(_coord, _coord, _coord),
)
def test_rigid_motion_of_a_mesh_transforms_mass_properties(size, angles, shift):
    box = trimesh.creation.box(size)
    base = mass_properties_from_mesh(box, density=1000.0)
    T = trimesh.transformations.euler_matrix(*angles)
    T[:3, 3] = shift
    moved = box.copy()
    moved.apply_transform(T)
    mp = mass_properties_from_mesh(moved, density=1000.0)
    R = T[:3, :3]
    scale = float(np.max(base.inertia))
    assert mp.mass == pytest.approx(base.mass, rel=1e-9)
    np.testing.assert_allclose(mp.center_of_gravity, shift, atol=1e-9)
    np.testing.assert_allclose(mp.inertia, R @ base.inertia @ R.T, atol=1e-9 * scale)


@given(
    st.lists(
        st.tuples(st.floats(0.1, 10.0), st.tuples(_coord, _coord, _coord), st.tuples(_len, _len, _len)),
        min_size=1,
        max_size=6,
    )
)
def test_component_inertia_is_physical_and_minimal_about_the_cg(parts):
    comps = [{"shape": "box", "mass": m, "position": list(p), "size": list(s)} for m, p, s in parts]
    mp = mass_properties_from_components(comps)
    ev = np.sort(np.linalg.eigvalsh(mp.inertia))
    assert ev[0] > 0
    assert ev[0] + ev[1] >= ev[2] * (1 - 1e-9)  # triangle inequality of a rigid body
    other = mp.center_of_gravity + np.array([0.1, -0.2, 0.3])
    assert np.trace(mp.inertia_about(other)) > np.trace(mp.inertia)
    assert mp.mass == pytest.approx(sum(m for m, _, _ in parts))
