"""``toeid predict``: joint torque, power and energy of a gait with passive toes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import handle_errors


@handle_errors
def predict(
    toe: Annotated[Path, typer.Option("--toe", help="toe.yaml (from toeid video).")],
    transmission: Annotated[
        Path, typer.Option("--transmission", help="transmission.yaml (from toeid bench-fit).")
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output folder.")],
    robot: Annotated[
        Path | None, typer.Option("--robot", help="Robot file (default: shipped robot).")
    ] = None,
    gait: Annotated[
        Path | None, typer.Option("--gait", help="Gait file (default: the paper's walk).")
    ] = None,
    ds_split: Annotated[
        str,
        typer.Option(
            "--ds-split",
            help="Double-support force split: pinv (paper, minimum norm), zmp, qp.",
        ),
    ] = "pinv",
    friction: Annotated[
        float, typer.Option("--friction", help="Friction coefficient μ (cone check, qp).")
    ] = 0.6,
    rigid_feet: Annotated[
        bool,
        typer.Option("--rigid-feet", help="Predict with the toes locked into the feet."),
    ] = False,
    compare_rigid: Annotated[
        bool, typer.Option("--compare-rigid", help="Also predict the gait with rigid feet.")
    ] = False,
    rigid_heel_off: Annotated[
        str | None,
        typer.Option(
            "--rigid-heel-off",
            help="Heel-off of the --compare-rigid walk: degrees, or same-lift (the angle that "
            "lifts the ankle as much as the toed foot's; default: the gait file's, as the "
            "paper).",
        ),
    ] = None,
    sweep_stiffness: Annotated[
        str | None,
        typer.Option(
            "--sweep-stiffness",
            help="K values [N·m/rad] for the heel-off sweep: a,b,c | start:stop:n | "
            "log:start:stop:n.",
        ),
    ] = None,
    sweep_damping: Annotated[
        str | None,
        typer.Option("--sweep-damping", help="C values [N·m·s/rad] for the heel-off sweep."),
    ] = None,
    trajectory: Annotated[
        Path | None,
        typer.Option("--trajectory", help="joints.csv to analyse instead of planning the walk."),
    ] = None,
    smooth: Annotated[
        float | None,
        typer.Option(
            "--smooth", help="Savitzky–Golay window in seconds for --trajectory (noisy logs)."
        ),
    ] = None,
    measured: Annotated[
        Path | None,
        typer.Option("--measured", help="currents.csv: compare predicted with measured energy."),
    ] = None,
    dt: Annotated[
        float | None,
        typer.Option("--dt", help="Planner step in seconds (default: the gait file's)."),
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", help="Processes for the sweep (default: all cores).")
    ] = None,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write PNG plots.")] = True,
) -> None:
    """Predict joint torques, powers and energy with passive toes (paper §5–6)."""
    from toeid.dynamics.report import (
        PredictOptions,
        parse_range,
        run_prediction,
        write_prediction,
    )
    from toeid.params import read_toe_file, read_transmission_file

    options = PredictOptions(
        ds_split=ds_split,
        friction=friction,
        compare_rigid=compare_rigid,
        sweep_stiffness=parse_range(sweep_stiffness, name="--sweep-stiffness")
        if sweep_stiffness
        else (),
        sweep_damping=parse_range(sweep_damping, name="--sweep-damping") if sweep_damping else (),
        dt=dt,
        smooth=smooth,
        workers=workers,
        plots=plots,
        rigid_feet=rigid_feet,
        rigid_heel_off=_heel_off(rigid_heel_off),
    )
    report = run_prediction(
        robot_file=robot,
        gait_file=gait,
        toe=read_toe_file(toe),
        toe_path=toe,
        transmission=read_transmission_file(transmission),
        transmission_path=transmission,
        trajectory_csv=trajectory,
        measured_csv=measured,
        options=options,
    )
    written = write_prediction(output, report, plots=plots)
    typer.echo(report.summary())
    typer.echo(f"\nwrote {', '.join(p.name for p in written)} to {output}")


def _heel_off(text: str | None) -> float | str | None:
    """``--rigid-heel-off``: None, ``same-lift`` or an angle [deg]."""
    if text is None or text.strip() == "same-lift":
        return None if text is None else "same-lift"
    try:
        return float(text)
    except ValueError:
        return text  # PredictOptions names the value and the accepted forms
