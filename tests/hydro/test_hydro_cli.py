"""``auvkit hydro``: tables, --json, writing into vehicle files, exit codes."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from typer.testing import CliRunner

from auvkit.cli.main import app
from auvkit.model.loader import load_vehicle_config

runner = CliRunner()


def run(*args: str):
    return runner.invoke(app, ["hydro", *args])


def test_fit_damping_table_and_json():
    r = run("fit-damping")
    assert r.exit_code == 0, r.output
    assert "surge" in r.output and "32.1" in r.output
    r = run("fit-damping", "--json")
    data = json.loads(r.stdout)
    assert data["fits"]["pitch"]["a"] == pytest.approx(0.531, abs=5e-4)


def test_fit_damping_writes_vehicle_and_plots(tmp_path):
    dest = tmp_path / "v.toml"
    r = run("fit-damping", "--write", str(dest), "--base", "bandara", "--plot", str(tmp_path / "figs"))
    assert r.exit_code == 0, r.output
    cfg = load_vehicle_config(dest)
    q = np.diag(cfg.damping.quadratic_array())
    assert q[3] == pytest.approx(0.2931, abs=5e-4)  # roll from Table 5
    assert q[0] == pytest.approx(32.10, abs=0.005)
    names = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert names == sorted(
        [f"damping-{d}.png" for d in ("surge", "sway", "heave", "roll", "pitch", "yaw")]
        + ["damping-table4_linear.png", "damping-table5_angular.png"]
    )


def test_bad_csv_exit_2_no_traceback(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("velocity,surge\n0.1,x\n")
    r = run("fit-damping", str(p))
    assert r.exit_code == 2
    assert "Traceback" not in r.output and "is not a number" in r.output


def test_write_without_existing_file_exit_2(tmp_path):
    r = run("fit-damping", "--write", str(tmp_path / "none.toml"))
    assert r.exit_code == 2
    assert not (tmp_path / "none.toml").exists()


def test_mass_of_mesh_json(tmp_path):
    p = tmp_path / "box.stl"
    trimesh.creation.box((0.5, 0.3, 0.2)).export(p)
    r = run("mass", str(p), "--density", "1000", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["mass"] == pytest.approx(30.0)
    assert run("mass", str(p)).exit_code == 2  # neither density nor mass


def test_open_mesh_exit_2(tmp_path):
    box = trimesh.creation.box((0.5, 0.3, 0.2))
    p = tmp_path / "open.stl"
    trimesh.Trimesh(box.vertices, box.faces[2:]).export(p)
    r = run("mass", str(p), "--mass", "3")
    assert r.exit_code == 2 and "not closed" in r.output


def test_added_mass_sphere_json():
    pytest.importorskip("capytaine")
    r = run("added-mass", "--sphere", "0.5", "--n-theta", "12", "--rho", "1000", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["diagonal"][0] == pytest.approx(d["analytic_translation"], rel=0.02)


def test_added_mass_needs_one_source():
    assert run("added-mass").exit_code == 2


def test_drag_and_build(tmp_path):
    pytest.importorskip("capytaine")
    r = run("drag", "--paper-vehicle", "--cell", "0.03", "--json")
    assert r.exit_code == 0, r.output
    assert len(json.loads(r.stdout)["quadratic"]) == 6
    out = tmp_path / "geo.toml"
    r = run("build", str(out), "--cell", "0.03")
    assert r.exit_code == 0, r.output
    assert "M_A heave" in r.output
    assert load_vehicle_config(out).name == "from-geometry"


def test_mesh_export(tmp_path):
    out = tmp_path / "auv.stl"
    r = run("mesh", str(out), "--cell", "0.03")
    assert r.exit_code == 0, r.output
    assert trimesh.load(out).is_watertight
    assert run("mesh", str(tmp_path / "auv.xyz")).exit_code == 2


def test_invalid_result_leaves_vehicle_file_untouched(tmp_path):
    from auvkit.model.loader import save_vehicle_config

    dest = save_vehicle_config(load_vehicle_config("bandara"), tmp_path / "v.toml")
    before = dest.read_bytes()
    csv = tmp_path / "neg.csv"
    csv.write_text("velocity,sway\n0.1,0.07\n0.2,0.34\n0.3,0.81\n0.4,1.48\n")  # 10 v^2 - 0.3 v
    r = run("fit-damping", str(csv), "--write", str(dest))
    assert r.exit_code == 2
    assert "not dissipative" in r.output  # the warning, then the schema's refusal
    assert dest.read_bytes() == before
    assert not list(tmp_path.glob(".*.tmp"))
