"""``toeid optimize``: the toe K, C (and gait keys) that minimise energy, kept stable."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import handle_errors, interrupted_exit_code
from .flags import OUT_DIR_FLAGS, flags_in_errors
from .sweep import (
    ENGINE_FLAGS,
    BatchOption,
    ProgressBar,
    SchedulerOption,
    WorkersOption,
)


@handle_errors
def optimize(
    design: Annotated[Path, typer.Argument(help="Design file (schema toeid/sweep/1).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output folder.")],
    objective: Annotated[
        str,
        typer.Option(
            "--objective", help="energy (total ∫|P|), knee-ankle, peak-knee-power or bus."
        ),
    ] = "energy",
    min_margin: Annotated[
        float, typer.Option("--min-margin", help="Smallest ZMP margin in mm.")
    ] = 10.0,
    method: Annotated[
        str, typer.Option("--method", help="differential-evolution or nelder-mead.")
    ] = "differential-evolution",
    maxiter: Annotated[int, typer.Option("--maxiter", help="Generations / iterations.")] = 20,
    popsize: Annotated[
        int, typer.Option("--popsize", help="Differential evolution's population per variable.")
    ] = 8,
    seed: Annotated[int, typer.Option("--seed", help="Seed of differential evolution.")] = 0,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    batch: BatchOption = None,
) -> None:
    """Minimise an energy objective over the design's box (K, C in log) under constraints."""
    from toeid.io import check_output_paths
    from toeid.parallel import EngineOptions
    from toeid.sweep import read_design
    from toeid.sweep.optimize import OptimizeOptions, optimize_design, write_optimization

    with flags_in_errors(ENGINE_FLAGS | _FLAGS):
        spec = read_design(design)
        check_output_paths({"-o": output}, list(spec.inputs()), folders=("-o",))
        options = OptimizeOptions(
            objective=objective,
            min_margin=min_margin * 1e-3,
            method=method,
            maxiter=maxiter,
            popsize=popsize,
            seed=seed,
        )
        engine = EngineOptions(scheduler=scheduler, workers=workers, batch=batch)
    bar = ProgressBar("optimize: batch")
    try:
        with flags_in_errors(ENGINE_FLAGS | _FLAGS):
            result = optimize_design(spec, options, engine=engine, progress=bar)
    except KeyboardInterrupt:
        bar.close()
        typer.echo("interrupted", err=True)
        raise typer.Exit(interrupted_exit_code()) from None
    finally:  # a refusal (no feasible design) starts its error line on a line of its own
        bar.close()
    with flags_in_errors(_FLAGS):
        written = write_optimization(output, result)
    typer.echo(result.summary())
    typer.echo(f"wrote {', '.join(p.name for p in written)} to {output}")


#: Keywords of the optimiser's options in library messages → the flags that set them.
_FLAGS = {
    "objective": "--objective",
    "method": "--method",
    "min_margin": "--min-margin",
    "maxiter": "--maxiter",
    "popsize": "--popsize",
    "seed": "--seed",
    **OUT_DIR_FLAGS,
}
