import numpy as np
import pytest
import xarray as xr

from auvkit import load_vehicle
from auvkit.control import PoseHoldPD
from auvkit.errors import ConfigError
from auvkit.io.netcdf import read_result, write_result
from auvkit.sim import make_state, simulate


@pytest.fixture(scope="module")
def result():
    v = load_vehicle("bandara")
    c = PoseHoldPD(kp=[20, 20, 20, 5, 5, 5], kd=[30, 30, 30, 3, 3, 3], position=[1, 2, 3], vehicle=v)
    return simulate(v, c, t_final=3.0, dt=0.01, x0=make_state(attitude=[0.1, 0.2, 0.3]))


def test_round_trip_is_exact(tmp_path, result):
    path = write_result(result, tmp_path / "r.nc", {"scenario": "unit"})
    back = read_result(path)
    np.testing.assert_array_equal(back.t, result.t)
    np.testing.assert_array_equal(back.x, result.x)
    np.testing.assert_array_equal(back.tau, result.tau)
    assert back.meta["engine"] == result.meta["engine"]
    assert back.status == "ok"


def test_every_variable_has_units_and_long_name(tmp_path, result):
    path = write_result(result, tmp_path / "r.nc")
    ds = xr.load_dataset(path)
    for name, var in ds.variables.items():
        assert "units" in var.attrs, name
        assert "long_name" in var.attrs, name
    assert ds["u"].attrs["units"] == "m s-1"
    assert ds["tau_K"].attrs["units"] == "N m"
    # Euler angles in the file agree with the quaternion
    np.testing.assert_allclose(ds["phi"].values[0], 0.1, atol=1e-12)


def test_no_temporary_file_left_and_overwrite(tmp_path, result):
    write_result(result, tmp_path / "r.nc")
    write_result(result, tmp_path / "r.nc")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.nc"]


def test_bad_files_get_clear_errors(tmp_path):
    with pytest.raises(ConfigError, match="no such result file"):
        read_result(tmp_path / "missing.nc")
    bad = tmp_path / "bad.nc"
    bad.write_text("not netcdf")
    with pytest.raises(ConfigError, match="not a readable netCDF"):
        read_result(bad)
    xr.Dataset({"a": ("t", [1.0])}).to_netcdf(tmp_path / "other.nc")
    with pytest.raises(ConfigError, match="not an auvkit result file"):
        read_result(tmp_path / "other.nc")


def test_known_signals_carry_their_units(tmp_path, result):
    import dataclasses

    n = len(result)
    res = dataclasses.replace(
        result, signals={"position_error": np.zeros(n), "V": np.ones(n), "custom": np.ones(n)}
    )
    ds = xr.load_dataset(write_result(res, tmp_path / "s.nc"))
    assert ds["signal_position_error"].attrs["units"] == "m"
    assert ds["signal_V"].attrs["units"] == "J"
    assert ds["signal_custom"].attrs["units"] == "1"
