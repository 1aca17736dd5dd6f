"""``toeid gait``: plan a walk, solve IK and toe angles, check ZMP stability."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import handle_errors
from .flags import OUT_DIR_FLAGS, flags_in_errors


@handle_errors
def gait(
    out: Annotated[Path, typer.Option("-o", "--out", help="Output folder.")],
    robot: Annotated[
        Path | None, typer.Option("--robot", help="Robot file (toeid/robot/1); default: shipped.")
    ] = None,
    gait_file: Annotated[
        Path | None, typer.Option("--gait", help="Gait file (toeid/gait/1); default: shipped.")
    ] = None,
    toe: Annotated[
        Path | None, typer.Option("--toe", help="toe.yaml from `toeid video` (K, C).")
    ] = None,
    rigid_feet: Annotated[
        bool, typer.Option("--rigid-feet", help="Lock the toe joints (no passive toes).")
    ] = False,
    dt: Annotated[
        float | None,
        typer.Option("--dt", help="Sampling step in seconds; default: the gait file's."),
    ] = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Write tables only.")] = False,
    force: Annotated[
        bool,
        typer.Option("--force", help="Plan a walk that needs more memory than toeid's bound."),
    ] = False,
) -> None:
    """Plan a walk (Eqs. 2–7), solve IK and the toe angle (Eq. 9), check the ZMP (Eq. 8)."""
    from toeid.errors import ParameterError
    from toeid.gait import plan_walk, read_gait_file
    from toeid.gait.output import write_gait_outputs
    from toeid.gait.toe_step import dt_origin
    from toeid.io import atomic_output_dir, check_output_paths
    from toeid.params import read_toe_file
    from toeid.robot import load_robot

    check_output_paths({"-o": out}, [robot, gait_file, toe], folders=("-o",))
    toe_params = read_toe_file(toe).toe_joint if toe is not None else None
    params = read_gait_file(gait_file)
    flags = {"rigid_feet": "--rigid-feet", "toe": "--toe", "dt": "--dt", "force": "--force"}
    with flags_in_errors(flags):
        try:
            params = params.sampled(dt, force=force)
            model = load_robot(robot, rigid_feet=rigid_feet, toe=toe_params)
            check_output_paths({"-o": out}, [Path(model.source["urdf"])], folders=("-o",))
            result = plan_walk(model, params)
        except ParameterError as err:
            if err.key != "dt":
                raise
            raise ParameterError(f"{dt_origin(dt, gait_file)}: {err}", key="dt") from err
    with flags_in_errors(OUT_DIR_FLAGS), atomic_output_dir(out) as tmp:
        write_gait_outputs(result, model, tmp, plots=not no_plots)
    typer.echo(result.summary())
    typer.echo(f"wrote {out}")
