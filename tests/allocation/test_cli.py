"""``auvkit allocate``."""

from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

from auvkit.cli.main import app

runner = CliRunner()


def test_allocate_json_reproduces_the_wrench():
    r = runner.invoke(app, ["allocate", "bandara", "--wrench", "20", "0.5", "-1", "0.3", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["attained"] and d["saturated"] == []
    ach = d["achieved"]
    np.testing.assert_allclose([ach["X"], ach["K"], ach["M"], ach["N"]], [20, 0.5, -1, 0.3], atol=1e-10)


def test_allocate_with_limits_reports_the_shortfall():
    r = runner.invoke(app, ["allocate", "bandara", "--wrench", "200", "5", "-3", "2", "--limits", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert not d["attained"] and "f1" in d["saturated"]
    assert max(d["forces"].values()) <= 50.0 + 1e-9
    assert d["achieved"]["X"] < 200.0
    r = runner.invoke(app, ["allocate", "bandara", "--wrench", "200", "5", "-3", "2", "--limits"])
    assert r.exit_code == 0 and "closest attainable" in r.output


def test_allocate_bad_input_exits_2_without_traceback():
    r = runner.invoke(app, ["allocate", "bandara", "--wrench", "1", "2", "3", "nan"])
    assert r.exit_code == 2 and "Traceback" not in r.output and "finite" in r.output
    r = runner.invoke(app, ["allocate", "no-such-vehicle", "--wrench", "1", "2", "3", "4"])
    assert r.exit_code == 2 and "no-such-vehicle" in r.output


def test_allocate_cli_matches_the_simulator_block():
    from auvkit.allocation import ThrustAllocator
    from auvkit.model.loader import load_vehicle

    args = ["allocate", "bandara", "--wrench", "-120", "20", "-30", "9", "--limits", "--json"]
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    tau6, f = ThrustAllocator(load_vehicle("bandara")).apply(0.0, np.array([-120.0, 0, 0, 20.0, -30.0, 9.0]))
    np.testing.assert_allclose(list(d["forces"].values()), f, atol=1e-5)
    np.testing.assert_allclose(list(d["achieved"].values()), tau6, atol=1e-5)
