"""The bad-input corpus (issue 14): every case exits 2 with one stderr line naming file and field.

Each case runs the real command line in this process (fast: every case fails while reading its
input, before anything is computed), in a folder of its own, and asserts: exit code 2, exactly
one line on stderr, starting ``error:`` and naming the file and the field (or the option), no
traceback, and the folder left exactly as it was (no output, no temporary, nothing modified).
"""

from __future__ import annotations

import pytest

from tests.robustness.corpus import all_cases
from tests.robustness.harness import judge

CASES = all_cases()


@pytest.mark.parametrize("case", [pytest.param(c, id=c.id) for c in CASES])
def test_bad_input_is_one_line_and_exit_2(case, tmp_path):
    judge(case, tmp_path)


def test_the_corpus_covers_every_command_and_file_kind():
    from tests.robustness.corpus import _commands

    ids = " ".join(c.id for c in CASES)
    for path, _ in _commands():
        assert f"args[{' '.join(path)} " in ids, f"no argument case for `auvkit {' '.join(path)}`"
    for kind in (
        "vehicle-check[",
        "simulate[",
        "sweep[",
        "hydro-mass-components[",
        "hydro-mass[",
        "hydro-fit-damping[",
        "report[",
        "plot[",
        "allocate[",
    ):
        assert kind in ids
    assert len(CASES) > 200
