"""The ``toeid`` console script: one sub-command per module in this folder."""

from __future__ import annotations

from typing import Annotated

import typer

import toeid
from toeid_cli import bench_fit as _bench_fit
from toeid_cli import export as _export
from toeid_cli import gait as _gait
from toeid_cli import predict as _predict
from toeid_cli import video as _video

app = typer.Typer(
    name="toeid",
    help="Identify passive toes and transmissions of legged robots; predict what a gait costs.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"toeid {toeid.__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Identify passive toes and transmissions of legged robots; predict what a gait costs."""


app.command("bench-fit")(_bench_fit.bench_fit)
app.command("video")(_video.video)
app.command("gait")(_gait.gait)
app.command("predict")(_predict.predict)
app.command("export")(_export.export)


def main() -> None:
    """Entry point of the console script."""
    app()
