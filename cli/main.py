"""The ``toeid`` console script: one sub-command per module in this folder."""

from __future__ import annotations

import gc
import signal
import sys
from collections.abc import Callable, Iterable
from typing import Annotated

import typer

import toeid
from toeid_cli import bench_fit as _bench_fit
from toeid_cli import export as _export
from toeid_cli import gait as _gait
from toeid_cli import optimize as _optimize
from toeid_cli import predict as _predict
from toeid_cli import simulate as _simulate
from toeid_cli import sweep as _sweep
from toeid_cli import video as _video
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


#: Each sub-command's name and the function it runs.
COMMANDS: dict[str, Callable[..., None]] = {
    "bench-fit": _bench_fit.bench_fit,
    "video": _video.video,
    "gait": _gait.gait,
    "predict": _predict.predict,
    "sweep": _sweep.sweep,
    "optimize": _optimize.optimize,
    "export": _export.export,
    "simulate": _simulate.simulate,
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
        group.command(name)(COMMANDS[name])
    return group


app = _typer_app(COMMANDS)


def _on_interrupt(signum: int, frame: object) -> None:
    """Ctrl-C or SIGTERM: stop the command, unless it has finished (its outputs are complete).

    Both unwind the same way (staged outputs removed, Dask workers shut down); a
    SIGTERM (``kill``, a batch scheduler's time limit) ends with its own 128 + 15.
    """
    if command_done():
        return
    note_interrupt(signum)
    raise KeyboardInterrupt


def main() -> None:
    """Entry point of the console script."""
    claim_process()
    # Between the command's return and the process's end (typer's exit, Python's shutdown)
    # a Ctrl-C would still turn a finished run into exit 130.
    signal.signal(signal.SIGINT, _on_interrupt)
    signal.signal(signal.SIGTERM, _on_interrupt)
    # Typer builds every sub-command's options before it runs one (~0.01 s for all of
    # them): a run that names its sub-command first gets a group of that one alone.
    first = sys.argv[1] if len(sys.argv) > 1 else None
    try:
        (_typer_app([first]) if first in COMMANDS else app)()
    except SystemExit as done:
        if not done.code:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        # The process ends here: frozen, the objects it holds spare Python's shutdown its
        # collector passes over all of them (~0.03 s after toeid video); their memory goes
        # back with the process. Exit handlers and thread joins still run.
        gc.freeze()
        raise
