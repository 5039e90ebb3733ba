"""``auvkit reproduce`` in worker processes: the same outputs as one experiment after another."""

from __future__ import annotations

import json
import os
import subprocess
import sys

_CLI = "from auvkit.cli.main import main; main()"


def _reproduce(out, *args, env=None):
    return subprocess.run(
        [sys.executable, "-c", _CLI, "reproduce", "--out", str(out), "-q", "--only", "damping",
         "--only", "allocation", *args],
        capture_output=True, text=True, timeout=600, env=env,
    )


def test_jobs_give_the_outputs_of_one_process(tmp_path):
    one = _reproduce(tmp_path / "one", "--jobs", "1")
    two = _reproduce(tmp_path / "two", "--jobs", "2")
    assert one.returncode == 0 and two.returncode == 0, (one.stderr[-800:], two.stderr[-800:])
    a = json.loads((tmp_path / "one" / "summary.json").read_text())
    b = json.loads((tmp_path / "two" / "summary.json").read_text())
    assert [e["name"] for e in b["experiments"]] == ["damping", "allocation"]  # the order asked for
    assert a["claims"] == b["claims"] and a["claims"]
    assert [e["metrics"] for e in a["experiments"]] == [e["metrics"] for e in b["experiments"]]
    for e in b["experiments"]:
        for fig in e["figures"].values():
            assert (tmp_path / "two" / fig).stat().st_size > 1000
    # control: the comparison sees a change of one claim's value
    b["claims"][0]["value"] = 1.0 + (b["claims"][0]["value"] or 0.0)
    assert a["claims"] != b["claims"]


def test_negative_jobs_is_one_line_and_writes_nothing(tmp_path):
    res = _reproduce(tmp_path / "out", "--jobs", "-1")
    assert res.returncode == 2
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--jobs" in lines[0] and "Traceback" not in res.stderr
    assert not (tmp_path / "out").exists()


def test_a_cold_cache_is_said_once_for_all_workers(tmp_path):
    env = dict(os.environ, AUVKIT_CACHE_DIR=str(tmp_path / "empty-cache"))
    env.pop("AUVKIT_QUIET_COMPILE", None)
    res = _reproduce(tmp_path / "out", "--jobs", "2", env=env)
    assert res.returncode == 0, res.stderr[-800:]
    said = [ln for ln in res.stderr.splitlines() if ln.startswith("auvkit: compiling")]
    assert len(said) == 1 and "worker processes" in said[0], res.stderr
    # control: the same cold run told to be quiet says nothing (the count sees the notices)
    quiet = _reproduce(tmp_path / "out2", "--jobs", "2", env=dict(
        env, AUVKIT_CACHE_DIR=str(tmp_path / "empty-cache-2"), AUVKIT_QUIET_COMPILE="1"))
    assert quiet.returncode == 0
    assert not [ln for ln in quiet.stderr.splitlines() if ln.startswith("auvkit: compiling")]
