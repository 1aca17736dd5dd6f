"""``toeid sweep``: every point of a design grid (toe K, C and gait keys), on Dask."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import IO, Annotated, Any

import typer

from .common import handle_errors, interrupted_exit_code
from .flags import OUT_DIR_FLAGS, flags_in_errors


class ProgressBar:
    """Points done, failed and the ETA on one terminal line; silent off a terminal."""

    def __init__(self, label: str, stream: IO[str] | None = None) -> None:
        self.stream = stream or sys.stderr
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.label = label
        self._drawn = False

    def __call__(self, p: Any) -> None:
        """Draw a :class:`toeid.parallel.Progress`."""
        if not self.enabled:
            return
        width = 30
        filled = int(width * p.done / max(p.total, 1))
        eta = "" if p.eta is None else f", ETA {_clock(p.eta)}"
        self.stream.write(
            f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {p.done}/{p.total} "
            f"({p.failed} failed){eta}   "
        )
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        """End the line."""
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False


def _clock(seconds: float) -> str:
    s = round(seconds)
    return (
        f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"
    )


SchedulerOption = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        help="Dask scheduler address (tcp://host:8786); default $TOEID_SCHEDULER unless "
        "--workers is given, else a local cluster on every core.",
    ),
]
WorkersOption = Annotated[
    int | None,
    typer.Option(
        "--workers",
        help="Worker processes of the local cluster (default: all cores; 1: serial; at most "
        "the cores and the points); overrides $TOEID_SCHEDULER.",
    ),
]
BatchOption = Annotated[
    int | None,
    typer.Option("--batch", help="Points per task (default: tasks of about 3 s)."),
]
#: Keywords of the engine options in library messages → the flags that set them.
ENGINE_FLAGS = {"scheduler": "--scheduler", "workers": "--workers", "batch": "--batch"}
#: Keywords of the sweep's other options → the flags that set them.
_FLAGS = {
    "max_points": "--max-points",
    "force": "--force",
    "resume": "--resume",
    **OUT_DIR_FLAGS,
}

MaxPointsOption = Annotated[
    int,
    typer.Option("--max-points", help="Refuse larger grids unless --force."),
]


@handle_errors
def sweep(
    design: Annotated[Path, typer.Argument(help="Design file (schema toeid/sweep/1).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output folder.")],
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    batch: BatchOption = None,
    resume: Annotated[
        bool,
        typer.Option(
            "--resume", help="Continue from the checkpoints in DIR.partial/ (beside DIR)."
        ),
    ] = False,
    max_points: MaxPointsOption = 100_000,
    force: Annotated[bool, typer.Option("--force", help="Run a grid over --max-points.")] = False,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write PNG plots.")] = True,
) -> None:
    """Sweep a design grid: plan, toe ODE, ZMP, inverse dynamics and energy per point."""
    from toeid.io import check_output_paths
    from toeid.parallel import EngineOptions
    from toeid.sweep import read_design, run_sweep, write_sweep
    from toeid.sweep.checkpoint import checkpoint_folder, checkpointed_points
    from toeid.sweep.outputs import summary_text

    with flags_in_errors(ENGINE_FLAGS | _FLAGS):
        spec = read_design(design, max_points=max_points, force=force)
        check_output_paths({"-o": output}, list(spec.inputs()), folders=("-o",))
        engine = EngineOptions(scheduler=scheduler, workers=workers, batch=batch)
    bar = ProgressBar(f"sweep {spec.n_points} points")
    try:
        with flags_in_errors(ENGINE_FLAGS | _FLAGS):
            run = run_sweep(spec, output, engine=engine, resume=resume, progress=bar)
    except KeyboardInterrupt:
        bar.close()
        kept = checkpointed_points(output)
        note = (
            f": {kept} of {spec.n_points} points checkpointed in {checkpoint_folder(output)}, "
            f"nothing written to {output}; rerun with --resume to finish"
            if kept
            else f": no point had finished, nothing written to {output}"
        )
        typer.echo(f"interrupted{note}", err=True)
        raise typer.Exit(interrupted_exit_code()) from None
    bar.close()
    with flags_in_errors(_FLAGS):
        written = write_sweep(output, run, plots=plots)
    typer.echo(summary_text(run))
    typer.echo(f"wrote {', '.join(p.name for p in written)} to {output}")
