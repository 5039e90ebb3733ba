import os
import subprocess
import sys

from auvkit import _numba_cache


def test_key_follows_kernel_sources_only(tmp_path, monkeypatch):
    (tmp_path / "kern.py").write_text("from numba import njit\n")
    (tmp_path / "plain.py").write_text("x = 1\n")
    monkeypatch.setattr(_numba_cache, "_ROOT", tmp_path)
    k0 = _numba_cache.cache_key()
    (tmp_path / "plain.py").write_text("x = 2\n")
    assert _numba_cache.cache_key() == k0  # a module without compiled code does not matter
    (tmp_path / "kern.py").write_text("from numba import njit\n# changed\n")
    assert _numba_cache.cache_key() != k0  # any kernel change gives a fresh cache folder


def test_cache_folder_under_user_setting_and_not_nested_in_children(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "AUVKIT_USER_NUMBA_CACHE_DIR")}
    env["NUMBA_CACHE_DIR"] = str(tmp_path)
    code = (
        "import os, subprocess, sys, auvkit; print(os.environ['NUMBA_CACHE_DIR']); sys.stdout.flush(); "
        "subprocess.run([sys.executable, '-c', 'import os, auvkit; print(os.environ[\"NUMBA_CACHE_DIR\"])'])"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    parent, child = out.stdout.split()
    assert parent == child
    assert parent.startswith(str(tmp_path / "auvkit-"))
