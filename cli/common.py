"""What every command shares: one-line errors, warnings on stderr, progress."""

from __future__ import annotations

import contextlib
import errno
import functools
import logging
import math
import os
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, TypeVar

import typer

# Typer vendors its own click; its exceptions and context live in typer._click.
from typer._click import exceptions as click_errors
from typer._click.globals import get_current_context
from typer.core import TyperGroup

from toeid.errors import ToeidError

__all__ = ["OneLineErrors", "handle_errors"]

F = TypeVar("F", bound=Callable[..., Any])

EXIT_USER_ERROR = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT; a SIGTERM ends with 128 + 15 (see interrupted_exit_code)

#: Errors of the file system rather than of toeid: reported in one line, like a refusal.
_FILE_SYSTEM_ERRORS = frozenset(
    {
        errno.ENAMETOOLONG,
        errno.ENOSPC,
        errno.EDQUOT,
        errno.EFBIG,
        errno.EROFS,
        errno.EACCES,
        errno.EPERM,
        errno.ELOOP,
        errno.ENOTDIR,
        errno.EISDIR,
        errno.EIO,
    }
)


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


def file_name(text: str) -> Path:
    """An output file's name as typed (``parser=`` of a file option).

    A name that ends in a folder separator names a folder: as a ``Path`` it would lose
    the separator, and the file would be written under the folder's name.
    """
    if text.endswith(("/", os.sep)):
        raise typer.BadParameter(
            f"{text!r} ends in {text[-1]!r}, so it names a folder, not a file; give the "
            f"file's name, e.g. {text}NAME"
        )
    return Path(text)


def _error_line(message: str) -> str:
    return "error: " + " ".join(message.split())


class OneLineErrors(TyperGroup):
    """The command group, with click's usage errors as one ``error:`` line and exit 2.

    Typer draws a bad option value or a missing option as a framed box of several
    lines; every other refusal of toeid is one ``error:`` line, and so are these.
    """

    def main(  # type: ignore[override]
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        """Run the group like click does, reporting usage errors in one line."""
        mark = _commits()
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click_errors.NoArgsIsHelpError as err:
            if not standalone_mode:
                raise
            typer.echo(err.ctx.get_help() if err.ctx else str(err))
            sys.exit(0)
        except click_errors.ClickException as err:
            if not standalone_mode:
                raise
            hint = ""
            ctx = getattr(err, "ctx", None)
            if ctx is not None:
                hint = f"; see '{ctx.command_path} --help'"
            message = err.format_message().replace("Value error, ", "").rstrip(".")
            typer.echo(_error_line(message + hint), err=True)
            sys.exit(EXIT_USER_ERROR)
        except typer.Abort:
            if not standalone_mode:
                raise
            if _commits() > mark:  # the command had finished writing: it succeeded
                typer.echo(_AFTER_COMMIT, err=True)
                sys.exit(0)
            sys.exit(interrupted_exit_code())
        if not standalone_mode:
            return rv
        sys.exit(rv if isinstance(rv, int) else 0)


def _check_finite(kwargs: dict[str, Any]) -> None:
    """Refuse a nan or infinite value given to any number option."""
    ctx = get_current_context(silent=True)
    flags = {p.name: p.opts[0] for p in ctx.command.params} if ctx is not None else {}
    for name, value in kwargs.items():
        values = value if isinstance(value, list | tuple) else [value]
        for v in values:
            if isinstance(v, float) and not math.isfinite(v):
                flag = flags.get(name, name)
                raise typer.BadParameter(f"{flag} {v}: expected a finite number")


_AFTER_COMMIT = "interrupted after the outputs were written; they are complete"
_DONE = [False]  # the command returned (or its outputs were complete when interrupted)


_SIGNAL = [int(signal.SIGINT)]  # the signal that interrupted the command


def note_interrupt(signum: int) -> None:
    """Record which signal (SIGINT, SIGTERM) is interrupting the command."""
    _SIGNAL[0] = signum


def interrupted_exit_code() -> int:
    """The shell's 128 + signal number of the interruption (130 for Ctrl-C)."""
    return 128 + _SIGNAL[0]


_OWN_PROCESS = [False]


def claim_process() -> None:
    """The console script runs: the process is the command's own (its threads, its heap)."""
    _OWN_PROCESS[0] = True


def own_process() -> bool:
    """Whether the command runs in a process of its own, not inside a caller's program."""
    return _OWN_PROCESS[0]


def command_done() -> bool:
    """Whether the command has finished its work; a Ctrl-C from then on changes nothing."""
    return _DONE[0]


def _commits() -> int:
    from toeid.io.staged import committed_count

    return committed_count()


def _file_system_error(err: OSError) -> str | None:
    """One line for an operating-system error about a path, or None if it is no such error."""
    if err.errno not in _FILE_SYSTEM_ERRORS:
        return None
    from toeid.io.paths import describe_os_error

    if err.filename is None:  # a failed write() names no file
        if err.errno not in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
            return None
        return f"cannot write the outputs: {describe_os_error('', err)}"
    path = os.fsdecode(err.filename)
    reason = describe_os_error(path, err) or f"{err.strerror}; check the path"
    return f"{path}: {reason}"


def handle_errors(func: F) -> F:
    """Turn a :class:`ToeidError` into one line on stderr and exit 2; Ctrl-C into exit 130.

    Number options are checked as finite first (``--dt nan`` is refused at once). An
    operating-system error about a path (a full disk, a name too long) is one line and
    exit 2 too. A Ctrl-C that comes after the command's outputs were committed (see
    :func:`toeid.io.staged_outputs`) ends it with exit 0: they are complete.
    """

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        mark = _commits()
        with _stderr_logging(verbose=False):
            try:
                try:
                    _check_finite(kwargs)
                except typer.BadParameter as err:
                    typer.echo(_error_line(err.message), err=True)
                    raise typer.Exit(code=EXIT_USER_ERROR) from None
                out = func(*args, **kwargs)
                _DONE[0] = True
                return out
            except ToeidError as err:
                typer.echo(_error_line(str(err)), err=True)
                raise typer.Exit(code=EXIT_USER_ERROR) from None
            except OSError as err:
                line = _file_system_error(err)
                if line is None:
                    raise
                typer.echo(_error_line(line), err=True)
                raise typer.Exit(code=EXIT_USER_ERROR) from None
            except KeyboardInterrupt:  # Ctrl-C: no traceback, the shell's 128 + SIGINT
                if _commits() > mark:
                    _DONE[0] = True
                    typer.echo(_AFTER_COMMIT, err=True)
                    raise typer.Exit(code=0) from None
                typer.echo("interrupted", err=True)
                raise typer.Exit(code=interrupted_exit_code()) from None

    return wrapper  # type: ignore[return-value]
