"""The ``toeid`` console script: one sub-command per module in this folder."""

from __future__ import annotations

import atexit
import gc
import importlib
import os
import signal
import sys
import threading
from collections.abc import Iterable
from typing import Annotated

import typer

import toeid
from toeid_cli.common import OneLineErrors, claim_process, command_done, note_interrupt


def _version(value: bool) -> None:
    if value:
        typer.echo(f"toeid {toeid.__version__}")
        raise typer.Exit()


def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Identify passive toes and transmissions of legged robots; predict what a gait costs."""


#: Each sub-command's name and the function it runs, ``module:function`` in this
#: package: a run loads the module of its own sub-command alone.
COMMANDS: dict[str, str] = {
    "bench-fit": "bench_fit:bench_fit",
    "video": "video:video",
    "gait": "gait:gait",
    "predict": "predict:predict",
    "sweep": "sweep:sweep",
    "optimize": "optimize:optimize",
    "export": "export:export",
    "simulate": "simulate:simulate",
}


def _typer_app(names: Iterable[str]) -> typer.Typer:
    """The ``toeid`` group with the sub-commands ``names``."""
    group = typer.Typer(
        name="toeid",
        cls=OneLineErrors,
        help="Identify passive toes and transmissions of legged robots; predict what a gait costs.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
    )
    group.callback()(_root)
    for name in names:
        module, function = COMMANDS[name].split(":")
        group.command(name)(getattr(importlib.import_module(f"toeid_cli.{module}"), function))
    return group


def __getattr__(name: str) -> typer.Typer:
    """``app``: the group of every sub-command (``toeid --help``), built on first use."""
    if name != "app":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    group = globals()["app"] = _typer_app(COMMANDS)
    return group


def _on_interrupt(signum: int, frame: object) -> None:
    """Ctrl-C or SIGTERM: stop the command, unless it has finished (its outputs are complete).

    Both unwind the same way (staged outputs removed, Dask workers shut down); a
    SIGTERM (``kill``, a batch scheduler's time limit) ends with its own 128 + 15.
    """
    if command_done():
        return
    note_interrupt(signum)
    raise KeyboardInterrupt


def _end_finished_run() -> None:
    """End the process of a run that succeeded now, without Python's teardown.

    The teardown empties every module numpy, PyAV, OpenCV and toeid loaded, object by
    object (0.01–0.02 s after toeid video), for memory the process's end gives back
    anyway. The exit handlers run and the output streams are flushed first, as Python's
    own exit does. It does it all instead (this returns) while another thread runs or
    when a stream cannot be flushed (a closed pipe).
    """
    if threading.active_count() > 1:
        return
    atexit._run_exitfuncs()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):
        return
    os._exit(0)


def main() -> None:
    """Entry point of the console script."""
    claim_process()
    # Between the command's return and the process's end (typer's exit, Python's shutdown)
    # a Ctrl-C would still turn a finished run into exit 130.
    signal.signal(signal.SIGINT, _on_interrupt)
    signal.signal(signal.SIGTERM, _on_interrupt)
    # Typer builds every sub-command's options before it runs one (~0.01 s for all of
    # them), and each sub-command's module loads its own: a run that names its
    # sub-command first gets a group of that one alone.
    first = sys.argv[1] if len(sys.argv) > 1 else None
    try:
        _typer_app([first] if first in COMMANDS else COMMANDS)()
    except SystemExit as done:
        if not done.code:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            _end_finished_run()
        # The process ends here: frozen, the objects it holds spare Python's shutdown its
        # collector passes over all of them (~0.03 s after toeid video); their memory goes
        # back with the process. Exit handlers and thread joins still run.
        gc.freeze()
        raise
