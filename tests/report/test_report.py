import json
import shutil
import subprocess

import pytest

from auvkit.errors import ConfigError
from auvkit.report.figures import new_figure, save_figure
from auvkit.report.html import build_report


def _fake_reproduction(tmp_path):
    fig, ax = new_figure()
    ax.plot([0, 1], [0, 1])
    save_figure(fig, tmp_path / "fig07.png")
    claim = {
        "experiment": "circle",
        "name": "tracks after",
        "paper": "~95 s",
        "auvkit": "12.3 s",
        "holds": False,
        "note": "starts on the trajectory",
        "value": 12.3,
        "unit": "s",
    }
    summary = {
        "auvkit_version": "0",
        "created": "now",
        "wall_time_s": 1.0,
        "claims": [claim],
        "experiments": [
            {
                "name": "circle",
                "title": "Circle",
                "claims": [claim],
                "metrics": {},
                "figures": {"fig07": "fig07.png"},
                "tables": {"errors": [{"a": 1.0, "b": "x"}]},
                "notes": ["a deviation"],
                "runs": {},
            }
        ],
    }
    (tmp_path / "summary.json").write_text(json.dumps(summary))


def test_report_embeds_figures_and_tables(tmp_path):
    _fake_reproduction(tmp_path)
    text = build_report(tmp_path).read_text()
    assert text.count("data:image/png;base64,") == 1
    assert "~95 s" in text and "12.3 s" in text and "a deviation" in text
    assert text.count("<table") == 3


def test_missing_summary_or_figure_is_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="no summary.json"):
        build_report(tmp_path)
    _fake_reproduction(tmp_path)
    (tmp_path / "fig07.png").unlink()
    with pytest.raises(ConfigError, match="fig07.png: figure listed in summary.json is missing"):
        build_report(tmp_path)
    assert not (tmp_path / "report.html").exists()


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium is not installed")
def test_report_renders_in_headless_chromium(tmp_path):
    _fake_reproduction(tmp_path)
    page = build_report(tmp_path)
    profile = tmp_path / "profile"
    cmd = [
        "chromium",
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--virtual-time-budget=5000",
        "--dump-dom",
        page.as_uri(),
    ]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=90, check=True).stdout
    assert 'data-images-loaded="1"' in dom
    assert 'data-tables="3"' in dom


@pytest.mark.parametrize(
    "text", ["{}", "[]", '{"claims": [], "experiments": 5}', '{"claims": [{}], "experiments": []}']
)
def test_malformed_summary_is_one_line_and_writes_nothing(tmp_path, text):
    (tmp_path / "summary.json").write_text(text)
    with pytest.raises(ConfigError, match="summary"):
        build_report(tmp_path)
    assert not (tmp_path / "report.html").exists()


def test_cli_output_folder_that_is_a_file(tmp_path):
    from typer.testing import CliRunner

    from auvkit.cli.main import app

    afile = tmp_path / "afile"
    afile.write_text("x")
    res = CliRunner().invoke(app, ["simulate", "circle", "-o", str(afile), "-q", "--no-figures"])
    assert res.exit_code == 2
    assert "exists and is not a folder" in res.output
    assert "Traceback" not in res.output
    res = CliRunner().invoke(app, ["report", str(tmp_path)])
    assert res.exit_code == 2 and "no summary.json" in res.output
