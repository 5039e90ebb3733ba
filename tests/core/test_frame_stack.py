"""Compiling under a deep frame (auvkit/_frame_stack.py): what it calls, and the page faults it saves."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from auvkit._frame_stack import _N_LOCALS, deep_call, deep_compile

_SWINGS = r"""
import json, resource
from auvkit._frame_stack import deep_call

def down(n):
    return 0 if n == 0 else down(n - 1)

def at(b):
    if b:
        return at(b - 1)
    for _ in range(300):
        down(40)

def work():
    for base in range(0, 200, 3):  # swings starting at many depths: some cross a chunk boundary
        at(base)

def faults(f):
    r0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    f()
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - r0

deep_call(lambda: None)  # the deep frame's function made first, outside the measurement
print(json.dumps({"direct": faults(work), "deep": faults(lambda: deep_call(work))}))
"""


def test_deep_call_is_the_call():
    assert deep_call(lambda a, b=0: a - b, 5, b=2) == 3
    with pytest.raises(ZeroDivisionError):
        deep_call(lambda: 1 / 0)
    from auvkit import _frame_stack

    assert _frame_stack._deep.__code__.co_nlocals >= _N_LOCALS  # type: ignore[union-attr]


def test_recursion_swings_fault_no_pages_under_the_deep_frame():
    """Recursion swinging across CPython's frame-chunk boundaries maps and faults pages; not inside."""
    res = subprocess.run(
        [sys.executable, "-c", _SWINGS], capture_output=True, text=True, check=True, timeout=120
    )
    out = json.loads(res.stdout)
    # control: the same work called directly pays the chunk thrash (4,559 faults measured)
    assert out["direct"] > 1000
    assert out["deep"] < out["direct"] / 10


def test_deep_compile_compiles_the_same_function():
    import numpy as np
    from numba import njit

    @deep_compile
    @njit
    def f(x):
        return x * 2.0 + 1.0

    assert f(np.float64(3.0)) == 7.0 and f(np.arange(3.0)).tolist() == [1.0, 3.0, 5.0]
    assert len(f.signatures) == 2  # one compilation per new type, as without the decorator
