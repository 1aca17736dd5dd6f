"""``toeid predict``: joint torque, power and energy of a gait with passive toes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import handle_errors
from .flags import OUT_DIR_FLAGS, flags_in_errors, with_flags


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
    rigid_pivot: Annotated[
        str | None,
        typer.Option(
            "--rigid-pivot",
            help="Where the --compare-rigid foot rotates in heel-off (its sole's front edge): "
            "tip (the toed foot's tip, default), toe-axis (the toe joint axis) or a distance "
            "ahead of the ankle in metres.",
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
        int | None,
        typer.Option(
            "--workers", help="Processes for the sweep or the draws (default: all cores)."
        ),
    ] = None,
    uncertainty: Annotated[
        int | None,
        typer.Option(
            "--uncertainty",
            help="Draw N parameter sets from the toe and transmission files' stated "
            "uncertainty and report each headline number's mean, sd and 95 % interval.",
        ),
    ] = None,
    seed: Annotated[
        int | None, typer.Option("--seed", help="Seed of the --uncertainty draws (reproducible).")
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            help="Dask scheduler address (tcp://host:8786) for the --uncertainty draws; "
            "default $TOEID_SCHEDULER, else a local cluster.",
        ),
    ] = None,
    max_points: Annotated[
        int,
        typer.Option("--max-points", help="Largest K–C sweep grid run without --force."),
    ] = 100_000,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Run a sweep grid larger than --max-points, or a walk that needs more "
            "memory than toeid's bound.",
        ),
    ] = False,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write PNG plots.")] = True,
) -> None:
    """Predict joint torques, powers and energy with passive toes (paper §5–6)."""
    from toeid.dynamics import PredictOptions, run_prediction, write_prediction
    from toeid.dynamics.writer import start_plotter
    from toeid.io import check_output_paths
    from toeid.params import read_toe_file, read_transmission_file
    from toeid.sweep.axes import parse_axis_values

    inputs = {
        "--toe": toe,
        "--transmission": transmission,
        "--robot": robot,
        "--gait": gait,
        "--trajectory": trajectory,
        "--measured": measured,
    }
    check_output_paths({"-o": output}, inputs, folders=("-o",))
    with flags_in_errors(_FLAGS):
        options = PredictOptions(
            ds_split=ds_split,
            friction=friction,
            compare_rigid=compare_rigid,
            sweep_stiffness=()
            if sweep_stiffness is None
            else parse_axis_values(
                sweep_stiffness, name="stiffness", where="--sweep-stiffness"
            ).values,
            sweep_damping=()
            if sweep_damping is None
            else parse_axis_values(sweep_damping, name="damping", where="--sweep-damping").values,
            dt=dt,
            smooth=smooth,
            workers=workers,
            rigid_feet=rigid_feet,
            rigid_heel_off=_number_or_name(rigid_heel_off),
            rigid_pivot=_number_or_name(rigid_pivot),
            max_points=max_points,
            force=force,
            trajectory_given=trajectory is not None,
            uncertainty=uncertainty,
            seed=seed,
            scheduler=scheduler,
        )
    toe_file = read_toe_file(toe)
    tfile = read_transmission_file(transmission)
    # the plotting child imports matplotlib on the second core while the walk is computed
    plotter = start_plotter() if plots else None
    try:
        with flags_in_errors(_FLAGS):
            report = run_prediction(
                robot_file=robot,
                gait_file=gait,
                toe=toe_file,
                toe_path=toe,
                transmission=tfile,
                transmission_path=transmission,
                trajectory_csv=trajectory,
                measured_csv=measured,
                options=options,
                plotter=plotter,
            )
            written = write_prediction(output, report, plots=plots, plotter=plotter)
    except BaseException:
        if plotter is not None:
            plotter.cancel()
        raise
    typer.echo(with_flags(report.summary(), _FLAGS))
    typer.echo(f"\nwrote {', '.join(p.name for p in written)} to {output}")


#: Keywords of the library's prediction options → the flags that set them.
_FLAGS = {
    "ds_split": "--ds-split",
    "friction": "--friction",
    "compare_rigid": "--compare-rigid",
    "rigid_feet": "--rigid-feet",
    "rigid_heel_off": "--rigid-heel-off",
    "rigid_pivot": "--rigid-pivot",
    "sweep_stiffness": "--sweep-stiffness",
    "sweep_damping": "--sweep-damping",
    "max_points": "--max-points",
    "force": "--force",
    "smooth": "--smooth",
    "workers": "--workers",
    "dt": "--dt",
    "trajectory_csv": "--trajectory",
    "uncertainty": "--uncertainty",
    "seed": "--seed",
    "scheduler": "--scheduler",
    "gait_file": "--gait",
    **OUT_DIR_FLAGS,
}


def _number_or_name(text: str | None) -> float | str | None:
    """An option that takes a number or a name: the number, else the stripped name."""
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        return text.strip()  # PredictOptions names the value and the accepted forms
