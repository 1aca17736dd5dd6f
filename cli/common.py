"""What every command shares: one-line errors, warnings on stderr, progress."""

from __future__ import annotations

import contextlib
import functools
import logging
import sys
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import typer

from toeid.errors import ToeidError

__all__ = ["handle_errors"]

F = TypeVar("F", bound=Callable[..., Any])

EXIT_USER_ERROR = 2
EXIT_INTERRUPTED = 130


class _StderrFormatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        level = "warning" if record.levelno >= logging.WARNING else "info"
        return f"{level}: {record.getMessage()}"


@contextlib.contextmanager
def _stderr_logging(verbose: bool) -> Iterator[None]:
    """Library log records as ``warning:`` lines on stderr while a command runs.

    The logger's previous state is restored afterwards, so a command run in-process (tests,
    a notebook) leaves no handler on a stream that may since have been closed.
    """
    root = logging.getLogger("toeid")
    saved = (list(root.handlers), root.level, root.propagate)
    for h in saved[0]:
        root.removeHandler(h)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_StderrFormatter())
    root.addHandler(handler)
    root.setLevel(logging.INFO if verbose else logging.WARNING)
    root.propagate = False
    try:
        yield
    finally:
        root.removeHandler(handler)
        for h in saved[0]:
            root.addHandler(h)
        root.setLevel(saved[1])
        root.propagate = saved[2]


def handle_errors(func: F) -> F:
    """Turn a :class:`ToeidError` into one line on stderr and exit 2; Ctrl-C into exit 130."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with _stderr_logging(verbose=False):
            try:
                return func(*args, **kwargs)
            except ToeidError as err:
                typer.echo(f"error: {err}", err=True)
                raise typer.Exit(code=EXIT_USER_ERROR) from None
            except KeyboardInterrupt:  # Ctrl-C: no traceback, the shell's 128 + SIGINT
                typer.echo("interrupted", err=True)
                raise typer.Exit(code=EXIT_INTERRUPTED) from None

    return wrapper  # type: ignore[return-value]
