"""``toeid export``: identified parameters into an MJCF, a URDF or one merged YAML file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import file_name, handle_errors
from .flags import flags_in_errors


@handle_errors
def export(
    transmission: Annotated[
        Path, typer.Option("--transmission", help="transmission.yaml from toeid bench-fit.")
    ],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="File to write.", parser=file_name)
    ],
    toe: Annotated[
        Path | None,
        typer.Option("--toe", help="toe.yaml from toeid video (default: the robot file's toe)."),
    ] = None,
    robot: Annotated[
        Path | None,
        typer.Option("--robot", help="Robot file (schema toeid/robot/1); default: shipped."),
    ] = None,
    fmt: Annotated[
        str,
        typer.Option(
            "--format",
            help="mjcf (MuJoCo, via its URDF compiler) | urdf (with the Gazebo toe-spring "
            "extension) | yaml (merged parameter file, schema toeid/model/1).",
        ),
    ] = "mjcf",
    force: Annotated[
        bool,
        typer.Option("--force", help="Replace an existing -o file that toeid did not write."),
    ] = False,
) -> None:
    """Write the toe's K, C and the transmissions' Ki·J, Ki·C, Ki·B into a simulator model."""
    from toeid.export import export_model

    with flags_in_errors(_FLAGS):
        result = export_model(
            output, transmission=transmission, toe=toe, robot=robot, fmt=fmt, force=force
        )
    typer.echo(result.summary())


#: Keywords of :func:`toeid.export.export_model` → the flags that set them.
_FLAGS = {
    "output": "-o",
    "toe": "--toe",
    "fmt": "--format",
    "rigid_feet": "--rigid-feet",
    "force": "--force",
}
