"""Checks of a URDF and its Pinocchio model: tree, masses, inertias, joints, limits."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ModelError
from toeid.robot.model import (
    AXIS_TOL,
    JOINT_AXES,
    LEG_JOINTS,
    PARENT_JOINT,
    SIDES,
    TOE_JOINT,
    JointLimits,
)
from toeid.robot.params import RobotFile

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "MAX_URDF_BYTES",
    "MAX_URDF_DEPTH",
    "MAX_URDF_JOINTS",
    "MAX_URDF_LINKS",
    "apply_limits",
    "check_joints",
    "check_model_inertias",
    "check_urdf_file",
    "inertia_problem",
    "joint_limits",
]

MAX_URDF_BYTES = 16 * 1024 * 1024
"""Largest URDF read [bytes]; the shipped one is 20 kB, meshes live in their own files."""
MAX_URDF_LINKS = 1000
"""Most ``<link>`` elements of a URDF; a humanoid with hands has about 100."""
MAX_URDF_JOINTS = 1000
"""Most ``<joint>`` elements of a URDF (a tree has one fewer than it has links)."""
MAX_URDF_DEPTH = 128
"""Most joints from the root to a leaf; a humanoid's deepest chain has about 20. Pinocchio
and MuJoCo parse the tree recursively and crash the process (SIGSEGV) on a deep chain,
and the MJCF export nests one XML element per level."""

# Numeric attributes of the elements below a <link> or <joint>: how many numbers each holds.
_NUMBERS: dict[str, dict[str, int]] = {
    "origin": {"xyz": 3, "rpy": 3},
    "axis": {"xyz": 3},
    "limit": {"lower": 1, "upper": 1, "effort": 1, "velocity": 1},
    "dynamics": {"damping": 1, "friction": 1},
    "mass": {"value": 1},
    "inertia": {k: 1 for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")},
    "box": {"size": 3},
    "cylinder": {"radius": 1, "length": 1},
    "sphere": {"radius": 1},
    "mesh": {"scale": 3},
    "mimic": {"multiplier": 1, "offset": 1},
}


def inertia_problem(inertia: NDArray[np.float64]) -> str | None:
    """Why a 3×3 rotational inertia is not physical, or None."""
    if not np.allclose(inertia, inertia.T, atol=1e-12):
        return "is not symmetric"
    eig = np.linalg.eigvalsh(inertia)
    if eig[0] <= 0:
        return f"is not positive definite (principal moments {eig.tolist()})"
    a, b, c = eig
    if a + b < c * (1 - 1e-9):
        return f"breaks the triangle inequality (principal moments {a:.6g} + {b:.6g} < {c:.6g})"
    return None


def _check_tree(root: ET.Element, urdf_path: Path) -> None:
    """Check the links and joints form one tree: Pinocchio crashes (no exception) on a cycle.

    Raises:
        ModelError: A duplicate link or joint name, a joint naming an undefined link or
            its own parent as child, a link with two parent joints, not exactly one
            root link, links cut off the tree by a cycle, or a tree deeper than
            :data:`MAX_URDF_DEPTH`.
    """
    links: list[str] = []
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise ModelError(f"{urdf_path}: a <link> has no name; name it")
        if name in links:
            raise ModelError(f"{urdf_path}: link {name!r} is defined twice; rename one")
        links.append(name)
    known = set(links)
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {}
    joints: set[str] = set()
    for joint in root.findall("joint"):
        jname = joint.get("name")
        if jname in joints:
            raise ModelError(f"{urdf_path}: joint {jname!r} is defined twice; rename one")
        joints.add(str(jname))
        ends: dict[str, str] = {}
        for tag in ("parent", "child"):
            el = joint.find(tag)
            ref = el.get("link") if el is not None else None
            if ref not in known:
                raise ModelError(
                    f"{urdf_path}: joint {jname!r} names {tag} link {ref!r}, "
                    "which the file does not define; fix the joint or add the link"
                )
            ends[tag] = str(ref)
        parent, child = ends["parent"], ends["child"]
        if parent == child:
            raise ModelError(
                f"{urdf_path}: joint {jname!r} makes link {child!r} its own parent; fix the joint"
            )
        if child in parent_of:
            raise ModelError(
                f"{urdf_path}: link {child!r} is the child of two joints (parents "
                f"{parent_of[child]!r} and {parent!r}); a URDF is a tree"
            )
        parent_of[child] = parent
        children.setdefault(parent, []).append(child)
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise ModelError(
            f"{urdf_path}: a URDF needs exactly one root link, found {len(roots)}: "
            f"{', '.join(roots[:5]) or 'none (the joints form a cycle)'}; "
            "a link without a parent joint is cut off the tree"
        )
    depth = {roots[0]: 0}
    todo = [roots[0]]
    while todo:
        here = todo.pop()
        for child in children.get(here, []):
            if child not in depth:
                depth[child] = depth[here] + 1
                if depth[child] > MAX_URDF_DEPTH:
                    raise ModelError(
                        f"{urdf_path}: link {child!r} lies more than {MAX_URDF_DEPTH} joints "
                        f"below the root {roots[0]!r}; toeid reads trees at most "
                        f"{MAX_URDF_DEPTH} joints deep (merge chains of fixed links)"
                    )
                todo.append(child)
    seen = set(depth)
    cut = [name for name in links if name not in seen]
    if cut:
        raise ModelError(
            f"{urdf_path}: links {', '.join(map(repr, cut[:5]))} form a cycle of joints, "
            f"cut off from the root {roots[0]!r}; a URDF is a tree"
        )


def check_urdf_file(urdf_path: Path) -> None:
    """Check a URDF's tree and every link's mass and inertia before Pinocchio reads it.

    The tree is checked with the standard library's XML parser first, since Pinocchio
    crashes the process on a cycle, a link that is its own parent or a very deep chain,
    and its URDF parser prints its complaints about a number to the terminal.

    Raises:
        ModelError: Unreadable, larger than :data:`MAX_URDF_BYTES`, not XML or not a
            URDF, more links or joints than :data:`MAX_URDF_LINKS` /
            :data:`MAX_URDF_JOINTS`, not one tree (see :func:`_check_tree`), a number
            that is missing or not finite, or a link with a non-positive mass or an
            unphysical inertia.
    """
    try:
        with open(urdf_path, "rb") as fh:
            text = fh.read(MAX_URDF_BYTES + 1)
    except OSError as err:
        raise ModelError(
            f"{urdf_path}: cannot be read ({err.strerror or err}); pass a URDF file"
        ) from err
    if len(text) > MAX_URDF_BYTES:
        raise ModelError(
            f"{urdf_path}: more than {MAX_URDF_BYTES:,} bytes, too large for a URDF toeid "
            "reads; is it the right file?"
        )
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise ModelError(f"{urdf_path}: not valid XML ({err}); fix the URDF") from err
    except RecursionError as err:
        raise ModelError(f"{urdf_path}: nested too deeply to be a URDF") from err
    if root.tag != "robot":
        raise ModelError(f"{urdf_path}: top element is <{root.tag}>, not <robot>; pass a URDF")
    for tag, bound in (("link", MAX_URDF_LINKS), ("joint", MAX_URDF_JOINTS)):
        count = len(root.findall(tag))
        if count > bound:
            raise ModelError(
                f"{urdf_path}: {count:,} <{tag}> elements, more than the {bound:,} toeid "
                "reads; merge chains of fixed links"
            )
    _check_tree(root, urdf_path)
    _check_numbers(root, urdf_path)
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = link.get("name")
        mass_el = inertial.find("mass")
        in_el = inertial.find("inertia")
        try:
            mass = float(mass_el.get("value", "nan")) if mass_el is not None else math.nan
            keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
            v = {k: float(in_el.get(k, "0")) for k in keys} if in_el is not None else None
        except ValueError as err:
            raise ModelError(f"{urdf_path}: link {name!r} has a non-numeric inertial") from err
        if not mass > 0:
            raise ModelError(
                f"{urdf_path}: link {name!r} has mass {mass}; masses must be > 0 "
                "(remove the <inertial> of a massless frame link)"
            )
        if v is None:
            raise ModelError(f"{urdf_path}: link {name!r} has a mass but no <inertia>")
        tensor = np.array(
            [
                [v["ixx"], v["ixy"], v["ixz"]],
                [v["ixy"], v["iyy"], v["iyz"]],
                [v["ixz"], v["iyz"], v["izz"]],
            ]
        )
        problem = inertia_problem(tensor)
        if problem:
            raise ModelError(f"{urdf_path}: inertia of link {name!r} {problem}; fix the URDF")


def _check_numbers(root: ET.Element, urdf_path: Path) -> None:
    """Check every numeric attribute of the links and joints holds finite numbers.

    Raises:
        ModelError: An attribute with the wrong count of numbers, or one that is not a
            finite number; the message names the link or joint and the attribute.
    """
    for owner in (*root.findall("link"), *root.findall("joint")):
        for el in owner.iter():
            for attr, count in _NUMBERS.get(el.tag, {}).items():
                value = el.get(attr)
                if value is None:
                    continue
                parts = value.split()
                try:
                    ok = len(parts) == count and all(math.isfinite(float(v)) for v in parts)
                except ValueError:
                    ok = False
                if not ok:
                    what = "a finite number" if count == 1 else f"{count} finite numbers"
                    raise ModelError(
                        f"{urdf_path}: {owner.tag} {owner.get('name')!r} has <{el.tag} "
                        f"{attr}={value[:80]!r}>; {attr} must be {what}; fix the URDF"
                    )


def check_model_inertias(model: pin.Model, urdf_path: Path) -> None:
    """Check every moving body of a model (fixed links merged) has a physical inertia.

    Raises:
        ModelError: A body with a non-positive mass or an unphysical inertia.
    """
    for jid in range(1, model.njoints):
        inertia = model.inertias[jid]
        name = model.names[jid]
        if not inertia.mass > 0:
            raise ModelError(
                f"{urdf_path}: the body moved by joint {name!r} has mass {inertia.mass}; "
                "give its link a positive mass"
            )
        problem = inertia_problem(np.asarray(inertia.inertia))
        if problem:
            raise ModelError(f"{urdf_path}: inertia of the body of joint {name!r} {problem}")


def check_joints(model: pin.Model, urdf_path: Path, rigid_feet: bool) -> bool:
    """Check names, types, axes and the chain; return whether toe joints exist."""
    import pinocchio as pin

    present = list(model.names[1:])
    needed = [f"{s}_{j}" for s in SIDES for j in LEG_JOINTS]
    toes = [f"{s}_{TOE_JOINT}" for s in SIDES]
    missing = [n for n in needed if not model.existJointName(n)]
    toe_missing = [n for n in toes if not model.existJointName(n)]
    if toe_missing and not rigid_feet and len(toe_missing) == 2:
        missing += toe_missing
    if missing or len(toe_missing) == 1:
        hint = (
            "; a robot without toe joints loads with rigid_feet=True"
            if set(missing) <= set(toes) and missing
            else ""
        )
        raise ModelError(
            f"{urdf_path}: missing joint(s) {', '.join(missing or toe_missing)}; "
            f"the URDF has: {', '.join(present)}{hint}"
        )
    has_toes = not toe_missing
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    for side in SIDES:
        for j in (*LEG_JOINTS, TOE_JOINT) if has_toes else LEG_JOINTS:
            name = f"{side}_{j}"
            jid = model.getJointId(name)
            jm = model.joints[jid]
            short = jm.shortname()
            local = {
                "JointModelRX": np.array([1.0, 0.0, 0.0]),
                "JointModelRY": np.array([0.0, 1.0, 0.0]),
                "JointModelRZ": np.array([0.0, 0.0, 1.0]),
            }.get(short)
            if local is None and short == "JointModelRevoluteUnaligned":
                local = np.asarray(jm.extract().axis, dtype=np.float64)
            if local is None:
                raise ModelError(
                    f"{urdf_path}: joint {name!r} is {short}; it must be a 'revolute' joint "
                    "with <limit> (continuous joints are not supported)"
                )
            axis = np.asarray(data.oMi[jid].rotation) @ local
            want = np.array(JOINT_AXES[j])
            if not np.allclose(axis, want, atol=AXIS_TOL):
                raise ModelError(
                    f"{urdf_path}: joint {name!r} turns about {np.round(axis, 6).tolist()} at "
                    f"the neutral pose; toeid expects {want.tolist()} (pitch +y, roll +x, yaw +z)"
                )
            if not np.allclose(
                np.asarray(model.jointPlacements[jid].rotation), np.eye(3), atol=AXIS_TOL
            ):
                raise ModelError(
                    f"{urdf_path}: joint {name!r} has a rotated <origin rpy>; toeid needs all "
                    "leg joint frames aligned with the pelvis at the neutral pose (rpy='0 0 0')"
                )
            parent = model.names[model.parents[jid]]
            expected = f"{side}_{PARENT_JOINT[j]}" if j in PARENT_JOINT else "root_joint"
            if parent != expected:
                shown = "the root link" if expected == "root_joint" else repr(expected)
                raise ModelError(
                    f"{urdf_path}: joint {name!r} hangs from {parent!r}; it must hang from {shown}"
                    " (leg chain hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll, toe)"
                )
    return has_toes


def joint_limits(
    model: pin.Model, spec: RobotFile, yaml_path: Path, has_toes: bool
) -> dict[str, JointLimits]:
    """Joint ranges and actuator limits from the robot file, else from the URDF.

    Raises:
        ModelError: An unknown joint in ``limits``, an empty range, or an actuated joint
            without a peak torque or speed.
    """
    known = set(LEG_JOINTS) | {TOE_JOINT}
    exact = {f"{s}_{j}" for s in SIDES for j in known}
    for key in spec.limits:
        if key not in known and key not in exact:
            raise ModelError(
                f"{yaml_path}:limits.{key}: unknown joint; use a generic name "
                f"({', '.join(sorted(known))}) or an exact one like r_knee"
            )
    out: dict[str, JointLimits] = {}
    for side in SIDES:
        for j in (*LEG_JOINTS, TOE_JOINT) if has_toes else LEG_JOINTS:
            name = f"{side}_{j}"
            entry = spec.limits.get(name) or spec.limits.get(j)
            jm = model.joints[model.getJointId(name)]
            if entry is None:
                lo = float(model.lowerPositionLimit[jm.idx_q])
                hi = float(model.upperPositionLimit[jm.idx_q])
                eff = float(model.effortLimit[jm.idx_v])
                vel = float(model.velocityLimit[jm.idx_v])
                if j == TOE_JOINT:
                    eff = vel = math.inf
                if not lo < hi:
                    raise ModelError(
                        f"{yaml_path}: joint {name} has no usable range (URDF lower {lo}, upper "
                        f"{hi}); add limits.{j} to the robot file"
                    )
                beyond = next((v for v in (lo, hi) if abs(v) > 2 * math.pi), None)
                if beyond is not None:  # a leg joint within a turn: the numbers are degrees
                    raise ModelError(
                        f"{spec.urdf}: joint {name} has a <limit> of {beyond:g} rad, more than "
                        f"a full turn; URDF limits are in radians ({beyond:g}° would be "
                        f"{math.radians(beyond):.4f} rad): fix the URDF or add limits.{j} to "
                        "the robot file"
                    )
                out[name] = JointLimits(
                    lo, hi, eff if eff > 0 else math.inf, vel if vel > 0 else math.inf
                )
            else:
                out[name] = JointLimits(
                    entry.lower,
                    entry.upper,
                    entry.peak_torque if entry.peak_torque is not None else math.inf,
                    entry.max_speed if entry.max_speed is not None else math.inf,
                )
            lim = out[name]
            if j != TOE_JOINT and not (
                math.isfinite(lim.peak_torque) and math.isfinite(lim.max_speed)
            ):
                raise ModelError(
                    f"{yaml_path}: actuated joint {name} has no peak torque or speed limit; "
                    f"add limits.{j}: {{lower, upper, peak_torque, max_speed}}"
                )
    return out


def apply_limits(model: pin.Model, limits: dict[str, JointLimits]) -> None:
    """Write the limits into the model's position, effort and velocity limits."""
    for name, lim in limits.items():
        if not model.existJointName(name):
            continue
        jm = model.joints[model.getJointId(name)]
        model.lowerPositionLimit[jm.idx_q] = lim.lower
        model.upperPositionLimit[jm.idx_q] = lim.upper
        model.effortLimit[jm.idx_v] = lim.peak_torque if math.isfinite(lim.peak_torque) else 0.0
        model.velocityLimit[jm.idx_v] = lim.max_speed if math.isfinite(lim.max_speed) else 0.0
