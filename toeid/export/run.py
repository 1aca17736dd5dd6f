"""``toeid export``: check the inputs, build one format, write it atomically."""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from toeid.errors import ParameterError
from toeid.export.merged import build_merged
from toeid.export.mjcf import build_mjcf
from toeid.export.plan import ExportPlan, plan_export
from toeid.export.provenance import HEADER_MARK
from toeid.export.urdf import build_urdf, relative_meshes
from toeid.io import (
    atomic_write_text,
    check_output_paths,
    check_written_by_toeid,
    staged_outputs,
)

__all__ = ["FORMATS", "ExportResult", "export_model"]

logger = logging.getLogger(__name__)

Format = Literal["mjcf", "urdf", "yaml"]
FORMATS: tuple[Format, ...] = ("mjcf", "urdf", "yaml")


@dataclass(frozen=True, eq=False)
class ExportResult:
    """What an export wrote.

    Attributes:
        path: The output file.
        format: ``mjcf``, ``urdf`` or ``yaml``.
        plan: The values written.
    """

    path: Path
    format: Format
    plan: ExportPlan

    def summary(self) -> str:
        """A few lines for the terminal."""
        plan = self.plan
        with_tr = [d for d in plan.drives if d.entry is not None]
        lines = [
            f"{self.format} export of {plan.robot.name} ({plan.robot.mass:.2f} kg): "
            f"{len(plan.drives)} actuated joints, {len(with_tr)} with a transmission entry",
        ]
        for d in with_tr:
            lines.append(
                f"  {d.joint:<14} armature {d.armature:.6g} kg·m², damping {d.damping:.6g} "
                f"N·m·s/rad, frictionloss {d.frictionloss:.6g} N·m, peak ±{d.peak_torque:g} N·m"
            )
        for t in plan.toes:
            lines.append(
                f"  {t.joint:<14} stiffness {t.stiffness:.6g} N·m/rad, damping {t.damping:.6g} "
                f"N·m·s/rad, springref {t.springref:.6g} rad"
            )
        if not plan.toes:
            lines.append("  rigid feet: no passive toe joints")
        lines.append(f"wrote {self.path}")
        return "\n".join(lines)


#: Endings that name a format; an output ending in another format's is refused (a tool
#: that goes by the ending would read the other format's text).
SUFFIXES: dict[str, Format] = {
    ".xml": "mjcf",
    ".mjcf": "mjcf",
    ".urdf": "urdf",
    ".yaml": "yaml",
    ".yml": "yaml",
}


def _check_suffix(out: Path, fmt: str) -> None:
    """Refuse ``model.urdf`` as MJCF, ``model.xml`` as URDF or YAML, ``model.yaml`` as XML."""
    named = SUFFIXES.get(out.suffix.lower())
    if named is not None and named != fmt:
        raise ParameterError(
            f"output={str(out)!r} ends in {out.suffix}, a {named} file, but fmt={fmt!r}; "
            f"pass fmt={named!r}, or name the file for {fmt}",
            key="fmt",
        )


def export_model(
    output: str | os.PathLike[str],
    *,
    transmission: str | os.PathLike[str],
    toe: str | os.PathLike[str] | None = None,
    robot: str | os.PathLike[str] | None = None,
    fmt: str = "mjcf",
    force: bool = False,
) -> ExportResult:
    """Export toeid's identified parameters into a simulator model file.

    Args:
        output: The file to write (replaced atomically if it exists).
        transmission: ``transmission.yaml``.
        toe: ``toe.yaml``; ``None`` keeps the robot file's toe spring.
        robot: Robot file; ``None`` for the shipped robot.
        fmt: ``mjcf`` (MuJoCo), ``urdf`` (with the Gazebo spring extension) or ``yaml``
            (merged parameter file, schema ``toeid/model/1``).
        force: Replace an existing ``output`` that toeid did not write (its header does
            not start with :data:`~toeid.export.provenance.HEADER_MARK`).

    Returns:
        What was written.

    Raises:
        ParameterError: Bad format, bad input file, an output that is an input, is not a
            regular file, or is a file toeid did not write (and ``force`` is not set).
        ModelError: The robot is invalid or lacks the toes ``toe`` asks for.
        OutputError: The output cannot be written.
    """
    if fmt not in FORMATS:
        raise ParameterError(f"fmt={fmt!r} is not one of {', '.join(FORMATS)}")
    out = Path(output)
    given = [Path(p) for p in (toe, transmission, robot) if p is not None]
    check_output_paths({"output": out}, list(given), files=("output",))
    check_written_by_toeid(out, option="output", mark=HEADER_MARK, force=force)
    _check_suffix(out, fmt)
    plan = plan_export(transmission=transmission, toe=toe, robot=robot)
    check_output_paths({"output": out}, [f.path for f in plan.inputs], files=("output",))
    if fmt == "mjcf":
        text = build_mjcf(plan)
    elif fmt == "urdf":
        text = build_urdf(plan)
        meshes = relative_meshes(plan.urdf)
        if meshes and out.resolve().parent != plan.urdf.resolve().parent:
            logger.warning(
                "%s names meshes by relative path (%s); they resolve from %s, so copy them "
                "beside %s or write the export into that folder",
                plan.urdf.name,
                meshes[0],
                plan.urdf.resolve().parent,
                out,
            )
    else:
        text = build_merged(plan, path=out)
    with staged_outputs():  # the run's outputs are complete once this block ends
        atomic_write_text(out, text)
    return ExportResult(out, fmt, plan)  # type: ignore[arg-type]
