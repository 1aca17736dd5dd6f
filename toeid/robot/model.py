"""Load a toed biped (robot file + URDF) into a validated Pinocchio model.

Conventions (shared by every part of toeid):

- Free-flyer root on the URDF's root link (the pelvis); ``q = [x, y, z, qx, qy, qz, qw,
  joints...]`` and ``v = [v_lin, ω, joint rates...]`` in Pinocchio's order, which is not
  the URDF order: always map joints by name (:meth:`Robot.q_index`).
- World x forward, y left, z up. Pitch joints turn about +y, roll about +x, yaw about +z,
  so a positive knee angle bends the knee, a positive ankle pitch puts the toes down and a
  positive toe angle bends the toe link down relative to the sole. In heel-off the toe
  joint angle is negative (the paper's Eq. 9 angle is counter-clockwise in the x–z plane,
  i.e. the opposite sign).
- At ``q`` = neutral the legs are straight, the feet flat and every joint frame is
  aligned with the pelvis.
"""

from __future__ import annotations

import hashlib
import logging
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ModelError
from toeid.params.toe import ToeJointParams
from toeid.robot.params import FootGeometry, FrameNames, RobotFile, read_robot_file

__all__ = [
    "DEFAULT_ROBOT",
    "LEG_JOINTS",
    "SIDES",
    "JointLimits",
    "LegGeometry",
    "Robot",
    "ToeLink",
    "load_robot",
]

logger = logging.getLogger(__name__)

DEFAULT_ROBOT = Path(__file__).resolve().parents[2] / "data" / "robots" / "surena3_like.yaml"
SIDES = ("r", "l")
LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
TOE_JOINT = "toe"
_AXES = {
    "hip_yaw": (0.0, 0.0, 1.0),
    "hip_roll": (1.0, 0.0, 0.0),
    "hip_pitch": (0.0, 1.0, 0.0),
    "knee": (0.0, 1.0, 0.0),
    "ankle_pitch": (0.0, 1.0, 0.0),
    "ankle_roll": (1.0, 0.0, 0.0),
    "toe": (0.0, 1.0, 0.0),
}
_PARENT = {
    "hip_roll": "hip_yaw",
    "hip_pitch": "hip_roll",
    "knee": "hip_pitch",
    "ankle_pitch": "knee",
    "ankle_roll": "ankle_pitch",
    "toe": "ankle_roll",
}
_GEOMETRY_TOL = 1e-3  # [m] agreement of URDF placements with the robot file's foot geometry
_AXIS_TOL = 1e-9


@dataclass(frozen=True)
class JointLimits:
    """Range and actuator limits of one joint.

    Attributes:
        lower: Lower end of the range in [rad].
        upper: Upper end of the range in [rad].
        peak_torque: Actuator peak torque in [N·m]; ``inf`` for a passive joint.
        max_speed: Actuator maximum speed in [rad/s]; ``inf`` for a passive joint.
    """

    lower: float
    upper: float
    peak_torque: float = math.inf
    max_speed: float = math.inf


@dataclass(frozen=True)
class LegGeometry:
    """What the analytic leg IK needs (Kajita et al. 2014, §2.5).

    Attributes:
        hip_offset: Hip centre (where the roll and pitch axes cross, on the yaw axis) in
            the pelvis frame, in [m], shape (3,).
        thigh: Hip centre to knee axis, in [m].
        shank: Knee axis to ankle centre, in [m].
        sole_offset: Sole frame in the foot (ankle) frame, in [m], shape (3,).
    """

    hip_offset: NDArray[np.float64]
    thigh: float
    shank: float
    sole_offset: NDArray[np.float64]


@dataclass(frozen=True)
class ToeLink:
    """Inertial data of one toe link, in its toe joint frame (paper Eq. 9).

    Attributes:
        mass: M in [kg].
        com: Centre of mass in the toe joint frame, in [m], shape (3,).
        inertia_about_joint: J + M·L², the moment about the joint axis, in [kg·m²].
        inertia_about_com: J, the moment about the axis through the COM, in [kg·m²].
    """

    mass: float
    com: NDArray[np.float64]
    inertia_about_joint: float
    inertia_about_com: float


@dataclass(frozen=True, eq=False)
class Robot:
    """A validated toed biped.

    Attributes:
        model: The ``pinocchio.Model`` (free-flyer root; ``nq = 7 + n``, ``nv = 6 + n``).
        name: Robot name.
        mass: Total mass in [kg].
        actuated_joints: The 12 leg joints, right leg first, hip to ankle.
        toe_joints: ``("r_toe", "l_toe")``, or ``()`` for rigid feet.
        toe_stiffness: K in [N·m/rad].
        toe_damping: C in [N·m·s/rad].
        toe_rest_angle: Toe angle with the spring relaxed in [rad].
        foot: Foot geometry (L_an, L_af, L_ab, toe length, sole width).
        frames: ``side -> {"sole", "toe", "heel", "tip", "ankle", "toe_joint"} -> frame
            name``. ``toe_joint`` is a frame on the toe axis (fixed to the foot for rigid
            feet); ``ankle`` is the ankle roll joint frame.
        limits: Per joint name, range and actuator limits.
        legs: Per side, the geometry the analytic IK uses.
        toe_link: Inertial data of a toe link (merged into the foot for rigid feet).
        rigid_feet: True when the toe joints are locked into the feet.
        source: Robot file and URDF paths and their SHA-256.
    """

    model: Any
    name: str
    mass: float
    actuated_joints: tuple[str, ...]
    toe_joints: tuple[str, ...]
    toe_stiffness: float
    toe_damping: float
    toe_rest_angle: float
    foot: FootGeometry
    frames: dict[str, dict[str, str]]
    limits: dict[str, JointLimits]
    legs: dict[str, LegGeometry]
    toe_link: ToeLink
    rigid_feet: bool = False
    source: dict[str, str] = field(default_factory=dict)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the non-root joints in Pinocchio order."""
        return tuple(self.model.names[2:])

    def q_index(self, name: str) -> int:
        """Index of joint ``name`` in ``q``.

        Raises:
            ModelError: No such joint.
        """
        return int(self.model.joints[self._joint_id(name)].idx_q)

    def v_index(self, name: str) -> int:
        """Index of joint ``name`` in ``v`` (and ``a``, ``tau``).

        Raises:
            ModelError: No such joint.
        """
        return int(self.model.joints[self._joint_id(name)].idx_v)

    def neutral(self) -> NDArray[np.float64]:
        """Configuration with straight legs, flat feet, toes at rest, pelvis at the origin.

        Returns:
            ``q``, shape (nq,).
        """
        import pinocchio as pin

        q = np.asarray(pin.neutral(self.model), dtype=np.float64).copy()
        for name in self.toe_joints:
            q[self.q_index(name)] = self.toe_rest_angle
        return q

    def standing(self) -> NDArray[np.float64]:
        """Neutral configuration with the pelvis raised so the soles are on z = 0.

        Returns:
            ``q``, shape (nq,).
        """
        q = self.neutral()
        leg = self.legs["r"]
        q[2] = -(leg.hip_offset[2] - leg.thigh - leg.shank + leg.sole_offset[2])
        return q

    def _joint_id(self, name: str) -> int:
        if not self.model.existJointName(name):
            raise ModelError(
                f"robot {self.name!r} has no joint {name!r}; joints: {', '.join(self.joint_names)}"
            )
        return int(self.model.getJointId(name))

    def summary(self) -> str:
        """A few lines for the terminal."""
        feet = "rigid feet" if self.rigid_feet else "passive toes"
        leg = self.legs["r"]
        return "\n".join(
            [
                f"robot {self.name}: {self.mass:.2f} kg, {self.model.nv - 6} joints, {feet}",
                f"  leg: thigh {leg.thigh:.4f} m, shank {leg.shank:.4f} m, "
                f"hip offset y ±{abs(leg.hip_offset[1]):.4f} m",
                f"  foot: L_an {self.foot.ankle_height} m, L_af {self.foot.ankle_to_toe_joint} m,"
                f" L_ab {self.foot.ankle_to_heel} m, toe {self.foot.toe_length} m",
                f"  toe: K {self.toe_stiffness:.6g} N·m/rad, C {self.toe_damping:.6g} N·m·s/rad,"
                f" J about joint {self.toe_link.inertia_about_joint:.4g} kg·m²",
            ]
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain description (no model) for writers."""
        return {
            "name": self.name,
            "mass_kg": self.mass,
            "rigid_feet": self.rigid_feet,
            "actuated_joints": list(self.actuated_joints),
            "toe_joints": list(self.toe_joints),
            "toe_stiffness": self.toe_stiffness,
            "toe_damping": self.toe_damping,
            "toe_rest_angle": self.toe_rest_angle,
            "foot": self.foot,
            "frames": self.frames,
            "limits": self.limits,
            "source": self.source,
        }


def load_robot(
    robot_yaml: Path | str | None = None,
    *,
    rigid_feet: bool = False,
    toe: ToeJointParams | None = None,
) -> Robot:
    """Load and validate a robot file and its URDF.

    Args:
        robot_yaml: Robot file (schema ``toeid/robot/1``); ``None`` loads the shipped
            SURENA-III-class robot ``data/robots/surena3_like.yaml``.
        rigid_feet: Lock each toe joint at its rest angle and merge the toe link into the
            foot (same total mass). A URDF without toe joints needs this.
        toe: Identified toe joint (``toe.yaml``); its stiffness and damping replace the
            robot file's. The rest angle stays the robot file's (the clip's angle is in
            the camera frame).

    Returns:
        The validated robot.

    Raises:
        ParameterError: The robot file is invalid.
        ModelError: The URDF is missing, unreadable, misses a needed joint or frame, has
            a joint axis or placement the analytic IK cannot use, disagrees with the foot
            geometry, or has invalid masses or inertias.
    """
    import pinocchio as pin

    yaml_path = Path(robot_yaml) if robot_yaml is not None else DEFAULT_ROBOT
    spec = read_robot_file(yaml_path)
    urdf_path = Path(spec.urdf)
    if not urdf_path.is_absolute():
        urdf_path = yaml_path.parent / urdf_path
    if not urdf_path.is_file():
        raise ModelError(f"{yaml_path}:urdf: {urdf_path} not found; check the path")
    _check_urdf_file(urdf_path)
    try:
        model = pin.buildModelFromUrdf(str(urdf_path), pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as err:
        raise ModelError(f"{urdf_path}: Pinocchio cannot read it ({err}); fix the URDF") from err

    toe_names = tuple(f"{s}_{TOE_JOINT}" for s in SIDES)
    has_toes = _check_joints(model, urdf_path, rigid_feet)
    if has_toes:
        _check_toe_placement(model, spec.foot, urdf_path)
    frames = _contact_frames(model, spec, urdf_path, has_toes)
    legs = {side: _leg_geometry(model, side, spec.foot, frames[side], urdf_path) for side in SIDES}
    if has_toes:
        toe_link = _toe_link(model, "r_toe")
    else:
        toe_link = ToeLink(0.0, np.zeros(3), 0.0, 0.0)
    limits = _limits(model, spec, yaml_path, has_toes)

    stiffness, damping = spec.toe.stiffness, spec.toe.damping
    if toe is not None:
        stiffness, damping = toe.stiffness, toe.damping
        if has_toes and not math.isclose(toe.inertia, toe_link.inertia_about_joint, rel_tol=0.1):
            logger.warning(
                "toe.yaml inertia %.4g kg·m² differs from the model's toe link inertia about "
                "its joint %.4g kg·m² by more than 10 %%; K = J·ωn² assumes the same link",
                toe.inertia,
                toe_link.inertia_about_joint,
            )

    if has_toes and rigid_feet:
        ids = [model.getJointId(n) for n in toe_names]
        q_ref = pin.neutral(model)
        for n in toe_names:
            q_ref[model.joints[model.getJointId(n)].idx_q] = spec.toe.rest_angle
        model = pin.buildReducedModel(model, ids, q_ref)
    _check_model_inertias(model, urdf_path)
    _apply_limits(model, limits)

    actuated = tuple(f"{s}_{j}" for s in SIDES for j in LEG_JOINTS)
    return Robot(
        model=model,
        name=spec.name,
        mass=float(pin.computeTotalMass(model)),
        actuated_joints=actuated,
        toe_joints=() if rigid_feet else toe_names,
        toe_stiffness=stiffness,
        toe_damping=damping,
        toe_rest_angle=spec.toe.rest_angle,
        foot=spec.foot,
        frames=frames,
        limits={k: v for k, v in limits.items() if not (rigid_feet and k in toe_names)},
        legs=legs,
        toe_link=toe_link,
        rigid_feet=rigid_feet,
        source={
            "robot_file": str(yaml_path),
            "robot_file_sha256": _sha256(yaml_path),
            "urdf": str(urdf_path),
            "urdf_sha256": _sha256(urdf_path),
        },
    )


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _inertia_problem(inertia: NDArray[np.float64]) -> str | None:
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


def _check_urdf_file(urdf_path: Path) -> None:
    try:
        root = ET.parse(urdf_path).getroot()
    except ET.ParseError as err:
        raise ModelError(f"{urdf_path}: not valid XML ({err}); fix the URDF") from err
    if root.tag != "robot":
        raise ModelError(f"{urdf_path}: top element is <{root.tag}>, not <robot>; pass a URDF")
    links = [link.get("name") for link in root.findall("link")]
    children = set()
    for joint in root.findall("joint"):
        for tag in ("parent", "child"):
            el = joint.find(tag)
            ref = el.get("link") if el is not None else None
            if ref not in links:
                raise ModelError(
                    f"{urdf_path}: joint {joint.get('name')!r} names {tag} link {ref!r}, "
                    "which the file does not define; fix the joint or add the link"
                )
        child = joint.find("child")
        children.add(child.get("link") if child is not None else None)
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise ModelError(
            f"{urdf_path}: a URDF needs exactly one root link, found {len(roots)}: "
            f"{', '.join(map(str, roots))}; a link without a parent joint is cut off the tree"
        )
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
        problem = _inertia_problem(tensor)
        if problem:
            raise ModelError(f"{urdf_path}: inertia of link {name!r} {problem}; fix the URDF")


def _check_model_inertias(model: Any, urdf_path: Path) -> None:
    for jid in range(1, model.njoints):
        inertia = model.inertias[jid]
        name = model.names[jid]
        if not inertia.mass > 0:
            raise ModelError(
                f"{urdf_path}: the body moved by joint {name!r} has mass {inertia.mass}; "
                "give its link a positive mass"
            )
        problem = _inertia_problem(np.asarray(inertia.inertia))
        if problem:
            raise ModelError(f"{urdf_path}: inertia of the body of joint {name!r} {problem}")


def _check_joints(model: Any, urdf_path: Path, rigid_feet: bool) -> bool:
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
            "; a robot without toe joints loads with rigid_feet=True (--rigid-feet)"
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
            want = np.array(_AXES[j])
            if not np.allclose(axis, want, atol=_AXIS_TOL):
                raise ModelError(
                    f"{urdf_path}: joint {name!r} turns about {np.round(axis, 6).tolist()} at "
                    f"the neutral pose; toeid expects {want.tolist()} (pitch +y, roll +x, yaw +z)"
                )
            if not np.allclose(
                np.asarray(model.jointPlacements[jid].rotation), np.eye(3), atol=_AXIS_TOL
            ):
                raise ModelError(
                    f"{urdf_path}: joint {name!r} has a rotated <origin rpy>; toeid needs all "
                    "leg joint frames aligned with the pelvis at the neutral pose (rpy='0 0 0')"
                )
            parent = model.names[model.parents[jid]]
            expected = f"{side}_{_PARENT[j]}" if j in _PARENT else "root_joint"
            if parent != expected:
                shown = "the root link" if expected == "root_joint" else repr(expected)
                raise ModelError(
                    f"{urdf_path}: joint {name!r} hangs from {parent!r}; it must hang from {shown}"
                    " (leg chain hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll, toe)"
                )
    return has_toes


def _contact_frames(
    model: Any, spec: RobotFile, urdf_path: Path, has_toes: bool
) -> dict[str, dict[str, str]]:
    """Find (or create from the foot geometry) the contact frames of both feet."""
    import pinocchio as pin

    names = spec.frames if spec.frames is not None else FrameNames()
    required = spec.frames is not None
    foot = spec.foot
    out: dict[str, dict[str, str]] = {}
    for side in SIDES:
        ankle = model.getJointId(f"{side}_ankle_roll")
        toe = model.getJointId(f"{side}_toe") if has_toes else None
        an, af, tl = foot.ankle_height, foot.ankle_to_toe_joint, foot.toe_length
        # Where each frame goes when created: (parent joint, translation in that joint's frame).
        if toe is not None:
            places = {
                "sole": (ankle, (0.0, 0.0, -an)),
                "heel": (ankle, (-foot.ankle_to_heel, 0.0, -an)),
                "toe": (toe, (tl / 2, 0.0, 0.0)),
                "tip": (toe, (tl, 0.0, 0.0)),
                "toe_joint": (toe, (0.0, 0.0, 0.0)),
            }
        else:
            places = {
                "sole": (ankle, (0.0, 0.0, -an)),
                "heel": (ankle, (-foot.ankle_to_heel, 0.0, -an)),
                "toe": (ankle, (af + tl / 2, 0.0, -an)),
                "tip": (ankle, (af + tl, 0.0, -an)),
                "toe_joint": (ankle, (af, 0.0, -an)),
            }
        frames: dict[str, str] = {}
        for key in ("sole", "toe", "heel", "tip"):
            name = getattr(names, key).format(side=side)
            if not model.existFrame(name):
                if required:
                    have = sorted({f.name for f in model.frames if f.name.startswith(side)})
                    raise ModelError(
                        f"{spec.name}: frame {name!r} (frames.{key}) is not in {urdf_path}; "
                        f"frames there: {', '.join(have)}; add a fixed link or fix frames.{key}"
                    )
                parent, xyz = places[key]
                placement = pin.SE3(np.eye(3), np.array(xyz))
                model.addFrame(pin.Frame(name, parent, placement, pin.FrameType.OP_FRAME), False)
                logger.info("created frame %s from the foot geometry", name)
            frames[key] = name
        toe_joint_frame = f"{side}_toe_joint_axis"
        parent, xyz = places["toe_joint"]
        model.addFrame(
            pin.Frame(
                toe_joint_frame, parent, pin.SE3(np.eye(3), np.array(xyz)), pin.FrameType.OP_FRAME
            ),
            False,
        )
        frames["toe_joint"] = toe_joint_frame
        frames["ankle"] = f"{side}_ankle_roll"
        out[side] = frames
    _check_frame_placements(model, out, foot, urdf_path)
    return out


def _check_frame_placements(
    model: Any, frames: dict[str, dict[str, str]], foot: FootGeometry, urdf_path: Path
) -> None:
    import pinocchio as pin

    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    an = foot.ankle_height
    expected = {
        "sole": (0.0, -an),
        "heel": (-foot.ankle_to_heel, -an),
        "toe": (foot.ankle_to_toe_joint + foot.toe_length / 2, -an),
        "tip": (foot.ankle_to_tip, -an),
    }
    for side, names in frames.items():
        ankle = data.oMi[model.getJointId(f"{side}_ankle_roll")]
        for key, (ex, ez) in expected.items():
            fid = model.getFrameId(names[key])
            rel = ankle.actInv(data.oMf[fid])
            x, y, z = np.asarray(rel.translation)
            off = max(abs(x - ex), abs(y), abs(z - ez))
            if off > _GEOMETRY_TOL or not np.allclose(rel.rotation, np.eye(3), atol=1e-6):
                raise ModelError(
                    f"{urdf_path}: frame {names[key]!r} sits at ({x:.4f}, {y:.4f}, {z:.4f}) m "
                    f"from the ankle; the robot file's foot geometry puts the {key} at "
                    f"({ex:.4f}, 0, {ez:.4f}) m, aligned with the foot; "
                    "make the URDF and foot.* agree"
                )
            parent = model.names[model.frames[fid].parentJoint]
            allowed = {f"{side}_ankle_roll", f"{side}_toe"}
            if key in ("sole", "heel"):
                allowed = {f"{side}_ankle_roll"}
            if parent not in allowed:
                raise ModelError(
                    f"{urdf_path}: frame {names[key]!r} is carried by joint {parent!r}; it "
                    f"must be on the foot ({side}_ankle_roll) or toe ({side}_toe) link"
                )


def _check_toe_placement(model: Any, foot: FootGeometry, urdf_path: Path) -> None:
    for side in SIDES:
        jid = model.getJointId(f"{side}_toe")
        x, y, z = np.asarray(model.jointPlacements[jid].translation)
        ex, ez = foot.ankle_to_toe_joint, -foot.ankle_height
        if max(abs(x - ex), abs(y), abs(z - ez)) > _GEOMETRY_TOL:
            raise ModelError(
                f"{urdf_path}: joint {side}_toe is at ({x:.4f}, {y:.4f}, {z:.4f}) m from the "
                f"ankle; the robot file says foot.ankle_to_toe_joint = {ex} and "
                f"foot.ankle_height = {-ez} (toe axis on the sole plane); make them agree"
            )


def _leg_geometry(
    model: Any, side: str, foot: FootGeometry, frames: dict[str, str], urdf_path: Path
) -> LegGeometry:
    import pinocchio as pin

    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))

    def pos(joint: str) -> NDArray[np.float64]:
        return np.asarray(data.oMi[model.getJointId(f"{side}_{joint}")].translation).copy()

    yaw, roll, pitch = pos("hip_yaw"), pos("hip_roll"), pos("hip_pitch")
    knee, ankle_p, ankle_r = pos("knee"), pos("ankle_pitch"), pos("ankle_roll")
    tol = 1e-9
    checks = [
        (np.allclose(roll, pitch, atol=tol), "the hip roll and pitch axes must cross"),
        (np.allclose(yaw[:2], roll[:2], atol=tol), "the hip centre must lie on the yaw axis"),
        (np.allclose(knee[:2], pitch[:2], atol=tol), "the knee must be straight below the hip"),
        (np.allclose(ankle_p[:2], knee[:2], atol=tol), "the ankle must be straight below the knee"),
        (np.allclose(ankle_p, ankle_r, atol=tol), "the ankle pitch and roll axes must cross"),
    ]
    for ok, what in checks:
        if not ok:
            raise ModelError(
                f"{urdf_path}: {side} leg: the analytic leg IK (Kajita §2.5) needs a leg whose "
                f"axes meet like SURENA's: {what} at the neutral pose"
            )
    sole = np.asarray(data.oMf[model.getFrameId(frames["sole"])].translation) - ankle_r
    return LegGeometry(
        hip_offset=pitch,
        thigh=float(pitch[2] - knee[2]),
        shank=float(knee[2] - ankle_p[2]),
        sole_offset=sole,
    )


def _toe_link(model: Any, joint: str) -> ToeLink:
    inertia = model.inertias[model.getJointId(joint)]
    com = np.asarray(inertia.lever, dtype=np.float64).copy()
    ic = np.asarray(inertia.inertia, dtype=np.float64)
    axis = np.array(_AXES["toe"])
    about_com = float(axis @ ic @ axis)
    about_joint = about_com + float(inertia.mass) * float(com @ com - (axis @ com) ** 2)
    return ToeLink(float(inertia.mass), com, about_joint, about_com)


def _limits(model: Any, spec: RobotFile, yaml_path: Path, has_toes: bool) -> dict[str, JointLimits]:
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


def _apply_limits(model: Any, limits: dict[str, JointLimits]) -> None:
    for name, lim in limits.items():
        if not model.existJointName(name):
            continue
        jm = model.joints[model.getJointId(name)]
        model.lowerPositionLimit[jm.idx_q] = lim.lower
        model.upperPositionLimit[jm.idx_q] = lim.upper
        model.effortLimit[jm.idx_v] = lim.peak_torque if math.isfinite(lim.peak_torque) else 0.0
        model.velocityLimit[jm.idx_v] = lim.max_speed if math.isfinite(lim.max_speed) else 0.0
