"""``toeid simulate``: walk the planned gait in MuJoCo's forward dynamics, assisted and free."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import handle_errors
from .flags import OUT_DIR_FLAGS, flags_in_errors, with_flags


@handle_errors
def simulate(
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
    bandwidth: Annotated[
        float,
        typer.Option("--bandwidth", help="Bandwidth of each joint's PD in Hz (Kp = I·ω²)."),
    ] = 4.0,
    kp_scale: Annotated[
        float,
        typer.Option(
            "--kp-scale",
            help="Factor on every Kp (Kd by its square root); 0: no PD; at most "
            "(100 / bandwidth)².",
        ),
    ] = 1.0,
    weld_timeconst: Annotated[
        float,
        typer.Option(
            "--weld-timeconst", help="Time constant in s of the assisted run's soft weld."
        ),
    ] = 0.02,
    ds_split: Annotated[
        str,
        typer.Option(
            "--ds-split", help="Double-support split of the feedforward prediction: pinv, zmp, qp."
        ),
    ] = "pinv",
    friction: Annotated[
        float,
        typer.Option("--friction", help="Friction coefficient μ (prediction checks, slip ratio)."),
    ] = 0.6,
    dt: Annotated[
        float | None,
        typer.Option("--dt", help="Planner step in seconds (default: the gait file's)."),
    ] = None,
    compare_rigid: Annotated[
        bool,
        typer.Option(
            "--compare-rigid", help="Also simulate the same gait on the rigid-foot robot."
        ),
    ] = False,
    video: Annotated[
        Path | None,
        typer.Option(
            "--video",
            help="Film the free run into this MP4 (MuJoCo's offscreen renderer: EGL or OSMesa).",
        ),
    ] = None,
    force: Annotated[
        bool,
        typer.Option("--force", help="Plan a walk that needs more memory than toeid's bound."),
    ] = False,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write the PNG plot.")] = True,
) -> None:
    """Walk the planned gait in MuJoCo: feedforward from predict plus a joint PD."""
    from toeid.io import check_output_paths
    from toeid.simulate import SimulateOptions, check_film_path, simulate_walk, write_simulation

    inputs = {"--toe": toe, "--transmission": transmission, "--robot": robot, "--gait": gait}
    check_output_paths(
        {"-o": output, "--video": video}, inputs, folders=("-o",), files=("--video",)
    )
    with flags_in_errors(_FLAGS):
        if video is not None:
            check_film_path(video)
        options = SimulateOptions(
            bandwidth=bandwidth,
            kp_scale=kp_scale,
            weld_timeconst=weld_timeconst,
            ds_split=ds_split,
            friction=friction,
            dt=dt,
            compare_rigid=compare_rigid,
            force=force,
            plots=plots,
        )
        report = simulate_walk(
            toe=toe, transmission=transmission, robot=robot, gait=gait, options=options
        )
        written = write_simulation(output, report, plots=plots, video=video)
    typer.echo(with_flags(report.summary(), _FLAGS))
    folder = [p.name for p in written if p.parent == output]
    typer.echo(f"\nwrote {', '.join(folder)} to {output}")
    if video is not None and video in written:
        typer.echo(f"wrote the free run's film to {video}")


#: Keywords of the library's simulation options → the flags that set them.
_FLAGS = {
    "bandwidth": "--bandwidth",
    "kp_scale": "--kp-scale",
    "weld_timeconst": "--weld-timeconst",
    "ds_split": "--ds-split",
    "friction": "--friction",
    "dt": "--dt",
    "compare_rigid": "--compare-rigid",
    "video": "--video",
    "force": "--force",
    "gait_file": "--gait",
    **OUT_DIR_FLAGS,
}
