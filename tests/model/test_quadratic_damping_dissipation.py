import tomllib
from importlib import resources

import numpy as np
import pytest

from auvkit.errors import VehicleFileError
from auvkit.model.loader import parse_vehicle_config


def _bandara() -> dict:
    return tomllib.loads(resources.files("auvkit.model.data").joinpath("bandara.toml").read_text())


def test_full_quadratic_damping_that_adds_energy_is_refused():
    d = _bandara()
    q = np.diag(d["damping"]["quadratic"]).tolist()
    q[0][1] = -200.0  # row surge pushes with |v| v: energy grows for some (u, v)
    d["damping"]["quadratic"] = q
    with pytest.raises(VehicleFileError, match=r"damping\.quadratic: quadratic damping is not dissipative"):
        parse_vehicle_config(d, "v.toml")


def test_weakly_coupled_quadratic_damping_is_accepted():
    d = _bandara()
    q = np.diag(d["damping"]["quadratic"]).tolist()
    q[0][1] = q[1][0] = 1.0
    d["damping"]["quadratic"] = q
    assert parse_vehicle_config(d, "v.toml").damping.quadratic_array()[0, 1] == 1.0
