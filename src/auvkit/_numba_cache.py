"""Where numba keeps auvkit's compiled kernels, keyed by the kernels' source.

Numba's on-disk cache checks only the source file of each cached function, so a kernel in
``closed_loop.py`` that calls ``plant_rhs`` would keep running the old ``plant_rhs`` after
``dynamics.py`` changed. auvkit therefore points numba at a cache folder named by a hash of
every auvkit module that defines compiled code: any change to any kernel gives a fresh folder
and a full, consistent rebuild. The folder is ``$NUMBA_CACHE_DIR/auvkit-<key>`` when the user
set ``NUMBA_CACHE_DIR``, else ``$XDG_CACHE_HOME/auvkit/numba/<key>`` (``~/.cache`` by default).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

__all__ = ["cache_key", "configure"]

_ROOT = Path(__file__).resolve().parent


def cache_key() -> str:
    """A short hash of the source of every auvkit module that uses numba."""
    h = hashlib.sha256()
    for path in sorted(_ROOT.rglob("*.py")):
        data = path.read_bytes()
        if b"numba" in data:
            h.update(str(path.relative_to(_ROOT)).encode())
            h.update(data)
    return h.hexdigest()[:16]


def configure() -> Path | None:
    """Set numba's cache folder for this process (and its children); return it."""
    key = cache_key()
    # what the user had, remembered for child processes (which inherit our NUMBA_CACHE_DIR)
    user = os.environ.get("AUVKIT_USER_NUMBA_CACHE_DIR")
    if user is None:
        user = os.environ.get("NUMBA_CACHE_DIR", "")
        os.environ["AUVKIT_USER_NUMBA_CACHE_DIR"] = user
    if user:
        folder = Path(user) / f"auvkit-{key}"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        folder = base / "auvkit" / "numba" / key
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None  # not writable: numba falls back to its own default locations
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    if "numba" in sys.modules:  # numba already imported: its config was read already
        from numba.core import config

        config.CACHE_DIR = str(folder)  # type: ignore[attr-defined]
    return folder
