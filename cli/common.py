"""What every command shares: one-line errors, warnings on stderr, progress."""

from __future__ import annotations

import functools
import logging
import sys
from collections.abc import Callable
from typing import Any, TypeVar

import typer

from toeid.errors import ToeidError

__all__ = ["handle_errors"]

F = TypeVar("F", bound=Callable[..., Any])

EXIT_USER_ERROR = 2


class _StderrFormatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        level = "warning" if record.levelno >= logging.WARNING else "info"
        return f"{level}: {record.getMessage()}"


def _configure_logging(verbose: bool) -> None:
    root = logging.getLogger("toeid")
    for h in list(root.handlers):
        root.removeHandler(h)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_StderrFormatter())
    root.addHandler(handler)
    root.setLevel(logging.INFO if verbose else logging.WARNING)
    root.propagate = False


def handle_errors(func: F) -> F:
    """Turn a :class:`ToeidError` into one line on stderr and exit status 2."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        _configure_logging(verbose=False)
        try:
            return func(*args, **kwargs)
        except ToeidError as err:
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(code=EXIT_USER_ERROR) from None

    return wrapper  # type: ignore[return-value]
