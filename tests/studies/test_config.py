"""Study files: validation with one-line errors that name the field."""

import pytest

from auvkit.errors import ConfigError
from auvkit.studies.config import list_studies, load_study, parse_study


def test_shipped_studies_load():
    names = list_studies()
    assert "hold-uncertainty" in names
    for name in names:
        cfg = load_study(name)
        assert cfg.study.runs >= 1 and cfg.simulation.n_steps >= 1


def test_relative_shorthand_is_uniform_plus_minus(small_data):
    cfg = parse_study(small_data)
    am = cfg.uncertainty.added_mass
    assert (am.dist, am.low, am.high) == ("uniform", -0.3, 0.3)
    assert cfg.window_start == 3.0
    assert cfg.simulation.stride == 10


@pytest.mark.parametrize(
    ("edit", "where"),
    [
        (lambda d: d["study"].update(runs=0), "study.runs"),
        (lambda d: d["study"].update(seed=-1), "study.seed"),
        (lambda d: d["simulation"].update(dt=-0.1), "simulation.dt"),
        (lambda d: d["simulation"].update(log_interval=0.001), "simulation"),
        (lambda d: d["uncertainty"].update(added_mass=1.5), "uncertainty.added_mass"),
        (
            lambda d: d["uncertainty"].update(damping={"dist": "uniform", "low": 0.5, "high": -0.5}),
            "uncertainty.damping",
        ),
        (
            lambda d: d["uncertainty"].update(current_speed={"dist": "normal", "mean": 0.1, "std": 0.1}),
            "uncertainty.current_speed",
        ),
        (lambda d: d["uncertainty"].update(thruster_typo=1), "uncertainty.thruster_typo: unknown key"),
        (lambda d: d["controller"].update(kp=[1, 2, 3]), "controller.kp"),
        (lambda d: d["controller"].update(type="lqr"), "controller.type"),
        (lambda d: d["metrics"].update(window_start=10.0), "window_start"),
        (lambda d: d["metrics"].update(percentiles=[120]), "metrics.percentiles"),
    ],
)
def test_bad_fields_give_one_line_naming_them(small_data, edit, where):
    edit(small_data)
    with pytest.raises(ConfigError) as info:
        parse_study(small_data, "s.toml")
    msg = str(info.value)
    assert msg.startswith("s.toml: ") and where in msg
    assert "\n" not in msg


def test_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="no such study file"):
        load_study(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[study\nname=1")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_study(bad)
    with pytest.raises(ConfigError, match="is a directory"):
        load_study(tmp_path)


def test_fingerprint_ignores_chunking_and_runs(small_data):
    a = parse_study(small_data)
    small_data["study"]["chunk_runs"] = 7
    small_data["study"]["runs"] = 30
    b = parse_study(small_data)
    assert a.fingerprint() == b.fingerprint()
    small_data["study"]["seed"] = 43
    assert parse_study(small_data).fingerprint() != a.fingerprint()
