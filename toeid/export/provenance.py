"""Where each exported number came from: input files, their SHA-256, toeid's version."""

from __future__ import annotations

import math
from typing import Any

from toeid.export.plan import ExportPlan

__all__ = ["HEADER_MARK", "header_lines", "provenance"]

HEADER_MARK = "Written by toeid"
"""How every exported file's header starts: a file without it is not toeid's to replace."""


def _g(value: float | None) -> str:
    if value is None:
        return "-"
    return "inf" if math.isinf(value) else f"{value:.9g}"


def provenance(plan: ExportPlan, fmt: str) -> dict[str, Any]:
    """Plain provenance for the merged YAML: inputs, format, toeid version."""
    import toeid

    return {
        "format": fmt,
        "toeid_version": toeid.__version__,
        "inputs": [
            {"role": f.role, "file": str(f.path), "name": f.path.name, "sha256": f.sha256}
            for f in plan.inputs
        ],
        "warnings": list(plan.warnings),
    }


def header_lines(plan: ExportPlan, fmt: str) -> list[str]:
    """Lines of the header comment every exported file starts with.

    They name the inputs with their SHA-256 and the toeid version, and list per joint the
    file values (Eq. 12: Ki, J, C, B in the file's current unit, per radian) beside the
    simulator values they became, so every number can be traced.

    Args:
        plan: The export.
        fmt: ``mjcf``, ``urdf`` or ``yaml``.

    Returns:
        Comment lines without comment markers; none contains ``--``.
    """
    import toeid

    lines = [
        f"{HEADER_MARK} {toeid.__version__} (toeid export, format {fmt}) from:",
        *(f"  {f.role}: {f.path.name}  sha256 {f.sha256}  ({f.path})" for f in plan.inputs),
        "Actuated joints: armature = Ki*J [N*m*s^2/rad], damping = Ki*C [N*m*s/rad],",
        "frictionloss = Ki*B [N*m] from transmission.yaml (paper Eq. 12, tau = Ki*I);",
        "force range = the robot file's peak_torque [N*m].",
        "  joint          entry         Ki          J           C           B"
        "           armature    damping     frictionloss  peak",
    ]
    for d in plan.drives:
        s = d.source
        lines.append(
            f"  {d.joint:<14} {d.entry or '(none)':<13} {_g(s.get('torque_constant')):<11} "
            f"{_g(s.get('inertia')):<11} {_g(s.get('viscous')):<11} {_g(s.get('coulomb')):<11} "
            f"{_g(d.armature):<11} {_g(d.damping):<11} {_g(d.frictionloss):<13} "
            f"{_g(d.peak_torque)}"
        )
        if d.coulomb_positive is not None:
            lines.append(
                f"    {d.joint}: asymmetric Coulomb Ki*B+ = {_g(d.coulomb_positive)} N*m, "
                f"Ki*B- = {_g(d.coulomb_negative)} N*m; frictionloss is their mean"
            )
        if d.offset is not None:
            lines.append(f"    {d.joint}: offset Ki*I0 = {_g(d.offset)} N*m left out (no tag)")
    if plan.toes:
        src = "toe.yaml" if plan.toe_file is not None else "the robot file"
        lines.append(
            f"Passive toes (K, C from {src}; q0 from the robot file): stiffness = K "
            "[N*m/rad], damping = C [N*m*s/rad], springref = q0 along the joint axis [rad]."
        )
        for t in plan.toes:
            lines.append(
                f"  {t.joint}: K = {_g(t.stiffness)}, C = {_g(t.damping)}, q0 = "
                f"{_g(t.rest_angle)} rad (toeid: positive bends the toe down about +y; "
                f"URDF axis sign {t.axis_sign:+.0f}, springref {_g(t.springref)})"
            )
    else:
        lines.append("Rigid feet: no passive toe joints.")
    for w in plan.warnings:
        lines.append(f"warning: {w}")
    return [line.replace("--", "- -") for line in lines]
