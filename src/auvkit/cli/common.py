"""Shared CLI plumbing: one-line errors with exit code 2, consoles, JSON output."""

from __future__ import annotations

import functools
import json
import sys
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape

from auvkit.errors import AuvkitError

console = Console()
err_console = Console(stderr=True)

F = TypeVar("F", bound=Callable[..., Any])

#: Exit code for invalid input (bad file, bad option value).
EXIT_BAD_INPUT = 2
#: Exit code for a run that failed (diverged, uncontrollable).
EXIT_RUN_FAILED = 3


def fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    """Print one line to stderr and exit with ``code`` (no traceback)."""
    # escape: a message quotes paths and values such as "[1, 2]" or "[dir]", not rich markup
    err_console.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def user_errors(func: F) -> F:
    """Turn auvkit's user-facing exceptions into one line and exit code 2."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except AuvkitError as exc:
            from auvkit.errors import DivergenceError

            fail(str(exc), EXIT_RUN_FAILED if isinstance(exc, DivergenceError) else EXIT_BAD_INPUT)
        except (FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError) as exc:
            fail(f"{getattr(exc, 'filename', '') or ''}: {exc.strerror or exc}")
        except FileExistsError as exc:  # an output folder asked for where a file stands
            fail(f"{getattr(exc, 'filename', '') or ''}: exists and is not a folder")
        except KeyboardInterrupt:
            fail("interrupted", 130)

    return wrapper  # type: ignore[return-value]


def _default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def print_json(data: Any) -> None:
    """Machine-readable output on stdout."""
    sys.stdout.write(json.dumps(data, indent=2, default=_default) + "\n")
