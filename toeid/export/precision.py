"""Full double precision in MuJoCo's XML output.

``MjSpec.to_xml`` prints numbers with 6 significant digits, which would round a URDF's
inertias and the identified parameters on the way out. The exporter rewrites every
numeric attribute that carries model data from the spec itself, with Python's
shortest round-trip ``repr``, so the written file compiles to the same model bit for bit.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from toeid.errors import ModelError

if TYPE_CHECKING:
    import mujoco

__all__ = ["exact_xml"]

_BODY = {"pos": "pos", "quat": "quat"}
_INERTIAL = {"pos": "ipos", "quat": "iquat", "mass": "mass"}
_JOINT = {
    "pos": "pos",
    "axis": "axis",
    "range": "range",
    "ref": "ref",
    "springref": "springref",
    "armature": "armature",
    "frictionloss": "frictionloss",
    "solreffriction": "solref_friction",
    "actuatorfrcrange": "actfrcrange",
}
_JOINT_POLY = {"stiffness": "stiffness", "damping": "damping"}  # first term: the linear one
_GEOM = {"size": "size", "pos": "pos", "quat": "quat", "friction": "friction"}
_ACTUATOR = {"ctrlrange": "ctrlrange", "forcerange": "forcerange"}


def _text(values: Iterable[float] | float) -> str:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    return " ".join(repr(float(v)) for v in arr)


def _rewrite(
    elem: ET.Element, obj: object, table: dict[str, str], *, always: Iterable[str] = ()
) -> None:
    for attr, field in table.items():
        if attr in elem.attrib or attr in always:
            value = np.atleast_1d(np.asarray(getattr(obj, field), dtype=float))
            shown = len(elem.attrib[attr].split()) if attr in elem.attrib else len(value)
            elem.set(attr, _text(value[:shown]))


def _exact_inertial(elem: ET.Element, body: mujoco.MjsBody) -> None:
    """Write the spec's inertia as given (``fullinertia`` or ``diaginertia``), exactly.

    ``to_xml`` writes the compiled principal axes (``quat`` + ``diaginertia``) rounded;
    the spec keeps what the URDF said, which MuJoCo diagonalises again on compile.
    """
    for attr in ("quat", "diaginertia", "fullinertia"):
        elem.attrib.pop(attr, None)
    elem.set("pos", _text(body.ipos))
    elem.set("mass", _text(body.mass))
    full = np.asarray(body.fullinertia, dtype=float)
    if np.isfinite(full).all() and np.any(full != 0):
        elem.set("fullinertia", _text(full))
        if not np.array_equal(np.asarray(body.iquat), [1.0, 0.0, 0.0, 0.0]):
            elem.set("quat", _text(body.iquat))
    else:
        elem.set("quat", _text(body.iquat))
        elem.set("diaginertia", _text(body.inertia))


def exact_xml(xml: str, spec: mujoco.MjSpec) -> str:
    """Rewrite the numbers of ``spec.to_xml()`` output at full precision.

    Args:
        xml: ``spec.to_xml()``.
        spec: The ``mujoco.MjSpec`` it came from.

    Returns:
        The same document with bodies, inertials, joints, geoms, actuators and keyframes
        at full precision.

    Raises:
        ModelError: The document and the spec do not match (a programming error).
    """
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    root = ET.fromstring(xml, parser=parser)
    bodies = {b.name: b for b in spec.bodies if b.name}
    for elem in root.iter("body"):
        body = bodies.get(elem.get("name", ""))
        if body is None:
            raise ModelError(f"MJCF body {elem.get('name')!r} is not in the spec")
        _rewrite(elem, body, _BODY)
        inertial = elem.find("inertial")
        if inertial is not None:
            _exact_inertial(inertial, body)
        geoms = elem.findall("geom")
        if len(geoms) != len(body.geoms):
            raise ModelError(f"MJCF body {body.name!r}: geoms do not match the spec")
        for g_elem, geom in zip(geoms, body.geoms, strict=True):
            _rewrite(g_elem, geom, _GEOM)
    world = root.find("worldbody")
    if world is not None:
        for g_elem, geom in zip(world.findall("geom"), spec.worldbody.geoms, strict=True):
            _rewrite(g_elem, geom, _GEOM)
    for elem in root.iter("joint"):
        joint = spec.joint(elem.get("name"))
        _rewrite(elem, joint, _JOINT)
        for attr, field in _JOINT_POLY.items():
            if attr in elem.attrib:
                elem.set(attr, _text(np.asarray(getattr(joint, field))[:1]))
    actuators = root.find("actuator")
    if actuators is not None:
        for elem, act in zip(list(actuators), spec.actuators, strict=True):
            _rewrite(elem, act, _ACTUATOR)
    keyframes = root.find("keyframe")
    if keyframes is not None:
        for elem, key in zip(keyframes.findall("key"), spec.keys, strict=True):
            _rewrite(elem, key, {"qpos": "qpos"})
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"
