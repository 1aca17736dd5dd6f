"""URDF export: the robot's own URDF with toeid's joint dynamics and the toe springs.

URDF's ``<dynamics damping friction>`` carries the viscous and Coulomb friction of every
joint (ROS URDF XML specification, ``joint``). URDF has no tag for a joint spring or a
rotor inertia: the toe spring is written as the Gazebo extension ``<gazebo
reference="joint">`` with ``<springStiffness>``/``<springReference>``, which the URDF to
SDFormat converter turns into ``axis/dynamics/spring_stiffness`` and ``spring_reference``
(gazebosim sdf_tutorials, "SDFormat extensions to URDF"); the armature Ki·J is stated in
an XML comment beside each joint.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from toeid.errors import ModelError
from toeid.export.plan import ExportPlan
from toeid.export.provenance import header_lines

__all__ = ["build_urdf", "relative_meshes"]


def relative_meshes(urdf: Path) -> list[str]:
    """Mesh file names of ``urdf`` that are relative paths (they resolve from its folder)."""
    names = [m.get("filename", "") for m in ET.parse(urdf).getroot().iter("mesh")]
    return [n for n in names if n and not n.startswith(("package://", "file://", "/"))]


def _g(value: float) -> str:
    return repr(float(value))


def _joint(root: ET.Element, name: str) -> ET.Element:
    for j in root.iter("joint"):
        if j.get("name") == name:
            return j
    raise ModelError(f"the URDF has no joint {name!r}")


def _set_dynamics(joint: ET.Element, damping: float, friction: float) -> None:
    for old in joint.findall("dynamics"):
        joint.remove(old)
    ET.SubElement(joint, "dynamics", damping=_g(damping), friction=_g(friction))


def _set_limit(joint: ET.Element, lower: float, upper: float, effort: float | None) -> None:
    limit = joint.find("limit")
    if limit is None:
        limit = ET.SubElement(joint, "limit")
    limit.set("lower", _g(lower))
    limit.set("upper", _g(upper))
    if effort is not None:
        limit.set("effort", _g(effort))


def build_urdf(plan: ExportPlan) -> str:
    """The URDF text of an export.

    Kinematics and inertias are the source URDF's, element for element; joint
    ``<dynamics>`` and ``<limit>`` come from the plan.

    Args:
        plan: From :func:`toeid.export.plan_export`.

    Returns:
        The XML text.

    Raises:
        ModelError: The URDF lacks a joint the plan names.
    """
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    root = ET.parse(plan.urdf, parser=parser).getroot()
    limits = plan.robot.limits
    for d in plan.drives:
        joint = _joint(root, d.joint)
        _set_dynamics(joint, d.damping, d.frictionloss)
        lim = limits[d.joint]
        peak = d.peak_torque if d.peak_torque != float("inf") else None
        _set_limit(joint, lim.lower, lim.upper, peak)
        note = (
            f" toeid: rotor inertia (armature) Ki*J = {_g(d.armature)} kg*m^2, no URDF tag; "
            f"damping Ki*C, friction Ki*B from transmission entry {d.entry or '(none)'} "
        )
        if d.coulomb_positive is not None:
            note += (
                f"; asymmetric Coulomb Ki*B+ = {_g(d.coulomb_positive)}, Ki*B- = "
                f"{_g(d.coulomb_negative or 0.0)} N*m, friction is their mean "
            )
        joint.append(ET.Comment(note.replace("--", "- -")))
    for t in plan.toes:
        joint = _joint(root, t.joint)
        _set_dynamics(joint, t.damping, 0.0)
        lim = limits[t.joint]
        lo, hi = sorted([t.axis_sign * lim.lower, t.axis_sign * lim.upper])
        _set_limit(joint, lo, hi, None)
        gz = ET.Element("gazebo", reference=t.joint)
        gz.append(
            ET.Comment(
                f" toeid: passive toe spring K = {_g(t.stiffness)} N*m/rad about the joint axis, "
                f"rest angle {_g(t.rest_angle)} rad (toeid: positive bends the toe down) "
            )
        )
        ET.SubElement(gz, "springStiffness").text = _g(t.stiffness)
        ET.SubElement(gz, "springReference").text = _g(t.springref)
        ET.SubElement(gz, "implicitSpringDamper").text = "true"
        root.append(gz)
    header = "\n".join(header_lines(plan, "urdf"))
    root.insert(0, ET.Comment("\n" + header + "\n"))
    ET.indent(root, space="  ")
    body = ET.tostring(root, encoding="unicode")
    return '<?xml version="1.0"?>\n' + body + "\n"
