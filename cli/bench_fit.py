"""``toeid bench-fit``: transmission inertia, viscous and Coulomb friction from bench logs."""

from __future__ import annotations

import dataclasses
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from toeid.io.atomic import OUT_DIR
from toeid.io.columns import AngleUnit, CurrentUnit, TimeUnit

from .common import file_name, handle_errors
from .flags import flags_in_errors, flags_in_notes, with_flags


class FilterKind(str, Enum):
    """Low-pass filter of the signals."""

    butter = "butter"
    savgol = "savgol"


class Estimator(str, Enum):
    """Estimator of Eq. 12's parameters."""

    iv = "iv"
    ols = "ols"


class Headline(str, Enum):
    """Which values the joint entry carries."""

    pooled = "pooled"
    mean = "mean"


def _col(value: str | None) -> str | int | None:
    if value is None:
        return None
    return int(value) if value.strip().isdigit() else value


@handle_errors
def bench_fit(
    logs: Annotated[
        list[Path], typer.Argument(help="Bench logs, one trial each (or use --trial-col).")
    ],
    ki: Annotated[
        float,
        typer.Option(
            "--ki",
            help="Torque constant Ki = motor torque constant × gear ratio [N·m per current "
            "unit]; with --current-unit raw, per raw unit.",
        ),
    ],
    joint: Annotated[
        str, typer.Option("--joint", help="Joint name; its entry is added or replaced.")
    ] = "joint",
    output: Annotated[
        Path,
        typer.Option(
            "-o", "--output", help="transmission.yaml to write or update.", parser=file_name
        ),
    ] = Path("transmission.yaml"),
    time_col: Annotated[
        str | None, typer.Option("--time-col", help="Time column name or 0-based index.")
    ] = None,
    current_col: Annotated[
        str | None, typer.Option("--current-col", help="Current column name or index.")
    ] = None,
    angle_col: Annotated[
        str | None, typer.Option("--angle-col", help="Angle column name or index.")
    ] = None,
    velocity_col: Annotated[
        str | None,
        typer.Option("--velocity-col", help="Use this logged velocity for θ̇ (name or index)."),
    ] = None,
    trial_col: Annotated[
        str | None, typer.Option("--trial-col", help="Column that splits one file into trials.")
    ] = None,
    time_unit: Annotated[
        TimeUnit | None,
        typer.Option("--time-unit", help="Time unit (default: from name, else s)."),
    ] = None,
    angle_unit: Annotated[
        AngleUnit | None,
        typer.Option("--angle-unit", help="Angle unit (default: from name, else rad)."),
    ] = None,
    counts_per_rev: Annotated[
        float | None, typer.Option("--counts-per-rev", help="Encoder counts per revolution.")
    ] = None,
    current_unit: Annotated[
        CurrentUnit | None,
        typer.Option("--current-unit", help="Current unit (default: from name, else A)."),
    ] = None,
    cutoff: Annotated[
        float | None,
        typer.Option("--cutoff", help="Low-pass cut-off [Hz] (default: from the motion)."),
    ] = None,
    filter_kind: Annotated[
        FilterKind,
        typer.Option("--filter", help="butter (zero-phase Butterworth) or savgol."),
    ] = FilterKind.butter,
    dead_zone: Annotated[
        float | None,
        typer.Option("--dead-zone", help="Leave out |θ̇| below this [rad/s] (default: auto)."),
    ] = None,
    estimator: Annotated[
        Estimator,
        typer.Option(
            "--estimator",
            help="iv (default; instrumental variables: the regressor filtered at half the "
            "cut-off as instruments, so noise in θ̈ above that does not bias J low) or ols "
            "(least squares).",
        ),
    ] = Estimator.iv,
    asymmetric: Annotated[
        bool, typer.Option("--asymmetric", help="Fit B+ and B− separately.")
    ] = False,
    offset: Annotated[
        bool, typer.Option("--offset", help="Fit a constant current offset.")
    ] = False,
    inertia: Annotated[
        float | None,
        typer.Option(
            "--inertia",
            help="Fix J to this value [current unit·s²/rad, e.g. A·s²/rad] (datasheet or an "
            "earlier dynamic test; 0 allowed) and fit only C and B (and B± / offset): for "
            "constant-speed friction tests, where J is not identifiable; the pooled fit "
            "separates C from B across trials at different plateau speeds.",
        ),
    ] = None,
    inertia_source: Annotated[
        str | None,
        typer.Option(
            "--inertia-source",
            help="Where the --inertia value comes from (e.g. 'motor datasheet', "
            "'sweep fit 2026-12-01'); written to the output.",
        ),
    ] = None,
    headline: Annotated[
        Headline, typer.Option("--headline", help="Which values the file carries.")
    ] = Headline.pooled,
    no_sensitivity: Annotated[
        bool, typer.Option("--no-sensitivity", help="Skip the cut-off / dead-zone table.")
    ] = False,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Folder for current and parameter plots.")
    ] = None,
    force: Annotated[
        bool,
        typer.Option("--force", help="Write the joint even when J, C, B are not identifiable."),
    ] = False,
) -> None:
    """Fit I = J·θ̈ + C·θ̇ + B·sgn(θ̇) (Eq. 12) to bench logs and write transmission.yaml."""
    from toeid.bench import ColumnSpec, FitOptions
    from toeid.bench.run import BenchFitOptions, run_bench_fit, write_bench_fit
    from toeid.bench.writer import check_merge_target
    from toeid.io import check_output_paths

    with flags_in_errors(_FLAGS):
        options = BenchFitOptions(
            logs=tuple(logs),
            ki=ki,
            joint=joint,
            columns=ColumnSpec(
                time=_col(time_col),
                current=_col(current_col),
                angle=_col(angle_col),
                velocity=_col(velocity_col),
                trial=_col(trial_col),
                time_unit=time_unit,
                angle_unit=angle_unit,
                counts_per_rev=counts_per_rev,
                current_unit=current_unit,
            ),
            fit=FitOptions(
                cutoff=cutoff,
                filter=filter_kind.value,
                dead_zone=dead_zone,
                asymmetric=asymmetric,
                offset=offset,
                headline=headline.value,
                sensitivity=not no_sensitivity,
                estimator=estimator.value,
                inertia=inertia,
                inertia_source=inertia_source,
            ),
        )
        check_output_paths(
            {"-o": output, "--plot": plot},
            list(logs),
            inputs_are="logs",
            folders=("--plot",),
            files=("-o",),
        )
        check_merge_target(output)
        report = run_bench_fit(options)
        # the file and the summary say which flag fixes what a warning reports
        fit = flags_in_notes(report.fit, _FLAGS, "warnings", "problems")
        report = dataclasses.replace(report, fit=fit)
        written = write_bench_fit(report, output, plot=plot, force=force)
        typer.echo(with_flags(report.summary(), _FLAGS))
        typer.echo(f"wrote {output} (joint '{joint}')")
        for p in written[1:]:
            typer.echo(f"wrote {p}")


#: Keywords of the library's fit options and column spec → the flags that set them.
_FLAGS = {
    "ki": "--ki",
    "time": "--time-col",
    "current": "--current-col",
    "angle": "--angle-col",
    "velocity": "--velocity-col",
    "trial": "--trial-col",
    "time_unit": "--time-unit",
    "angle_unit": "--angle-unit",
    "counts_per_rev": "--counts-per-rev",
    "current_unit": "--current-unit",
    "cutoff": "--cutoff",
    "filter": "--filter",
    "dead_zone": "--dead-zone",
    "estimator": "--estimator",
    "asymmetric": "--asymmetric",
    "offset": "--offset",
    "inertia": "--inertia",
    "inertia_source": "--inertia-source",
    "headline": "--headline",
    "force": "--force",
    "output": "-o",
    OUT_DIR: "--plot",  # the one folder bench-fit fills is the plots'
}
