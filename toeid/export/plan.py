"""What an export writes: the simulator values of every joint, derived from toeid's files.

The transmission model of the paper's Eq. 12, I = J·θ̈ + C·θ̇ + B·sgn(θ̇) with τ = Ki·I,
becomes MuJoCo's joint ``armature = Ki·J`` [N·m·s²/rad], ``damping = Ki·C`` [N·m·s/rad]
and ``frictionloss = Ki·B`` [N·m] (MuJoCo documentation, XML reference: ``joint``). A
passive toe's −K(q − q0) − C·q̇ becomes the joint's ``stiffness``, ``damping`` and
``springref``, with q0 expressed along the joint axis of the model.
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from toeid.errors import ModelError, ParameterError
from toeid.io import sha256_file
from toeid.params import JointTransmission, ToeFile, TransmissionFile

if TYPE_CHECKING:
    from toeid.robot import Robot

__all__ = ["DriveValues", "ExportPlan", "InputFile", "ToeValues", "input_file", "plan_export"]

logger = logging.getLogger(__name__)

PathLike = str | os.PathLike[str]


@dataclass(frozen=True)
class InputFile:
    """One input of an export.

    Attributes:
        role: ``toe``, ``transmission``, ``robot`` or ``urdf``.
        path: The file as given (resolved).
        sha256: SHA-256 of its bytes, hex.
    """

    role: str
    path: Path
    sha256: str


def input_file(role: str, path: str | os.PathLike[str]) -> InputFile:
    """Describe an input file by its role, resolved path and SHA-256."""
    p = Path(path).resolve()
    return InputFile(role, p, sha256_file(p))


@dataclass(frozen=True)
class DriveValues:
    """One actuated joint's drive in simulator units (Eq. 12 times Ki).

    Attributes:
        joint: Joint name in the URDF.
        entry: The ``transmission.yaml`` key that applied (``knee`` or ``r_knee``), or
            ``None`` when the file has none (then the drive is ideal: zeros).
        torque_constant: Ki in [N·m per current unit].
        armature: Ki·J, reflected rotor inertia in [N·m·s²/rad] = [kg·m²].
        damping: Ki·C, viscous friction in [N·m·s/rad].
        frictionloss: Ki·B, Coulomb friction in [N·m] (the mean of B+ and B− when fitted
            asymmetrically).
        coulomb_positive: Ki·B+ in [N·m] for θ̇ > 0, when fitted asymmetrically.
        coulomb_negative: Ki·B− in [N·m] for θ̇ < 0 (a magnitude), when fitted asymmetrically.
        offset: Ki·offset in [N·m] when fitted (no simulator tag; left out).
        peak_torque: Actuator peak torque in [N·m] (the motor's force range).
        source: The entry's values as written in the file, per radian, with its units.
    """

    joint: str
    entry: str | None
    torque_constant: float
    armature: float
    damping: float
    frictionloss: float
    coulomb_positive: float | None
    coulomb_negative: float | None
    offset: float | None
    peak_torque: float
    source: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ToeValues:
    """One passive toe joint's spring and damper.

    Attributes:
        joint: Joint name in the URDF.
        stiffness: K in [N·m/rad].
        damping: C in [N·m·s/rad].
        rest_angle: q0 in toeid's convention (positive bends the toe link down, about +y)
            in [rad].
        axis_sign: +1 when the URDF joint axis is +y at the neutral pose, −1 when it is −y.
        springref: q0 along the URDF joint axis, ``axis_sign·rest_angle`` in [rad].
        coulomb_friction: Dry friction F of the toe in [N·m] when ``toe.yaml`` has one
            (not exported: toeid's toe model is the viscous −K(q − q0) − C·q̇).
    """

    joint: str
    stiffness: float
    damping: float
    rest_angle: float
    axis_sign: float
    springref: float
    coulomb_friction: float | None = None


@dataclass(frozen=True, eq=False)
class ExportPlan:
    """Everything an exporter writes, checked and in SI units.

    Attributes:
        robot: The validated :class:`toeid.robot.Robot`.
        urdf: The robot's URDF file.
        drives: Per actuated joint, in the robot's order.
        toes: Per passive toe joint (empty for rigid feet).
        toe_file: The parsed ``toe.yaml`` when given.
        transmission_file: The parsed ``transmission.yaml``.
        inputs: Every input file with its SHA-256 (toe, transmission, robot file, URDF).
        warnings: What the simulator cannot express and how it was written instead.
    """

    robot: Robot
    urdf: Path
    drives: tuple[DriveValues, ...]
    toes: tuple[ToeValues, ...]
    toe_file: ToeFile | None
    transmission_file: TransmissionFile
    inputs: tuple[InputFile, ...]
    warnings: tuple[str, ...] = ()

    def drive(self, joint: str) -> DriveValues:
        """The drive of ``joint``.

        Raises:
            ModelError: No such actuated joint.
        """
        for d in self.drives:
            if d.joint == joint:
                return d
        raise ModelError(f"no actuated joint {joint!r}; joints: {self.joint_list()}")

    def joint_list(self) -> str:
        """Actuated joint names, comma-separated (for messages)."""
        return ", ".join(d.joint for d in self.drives)


def _load_robot(
    robot_yaml: PathLike | None, toe: ToeFile | None, toe_path: PathLike | None
) -> Robot:
    from toeid.robot import load_robot

    params = toe.toe_joint if toe is not None else None
    robot_yaml = Path(robot_yaml) if robot_yaml is not None else None
    try:
        return load_robot(robot_yaml, toe=params)
    except ModelError as err:
        try:
            rigid = load_robot(robot_yaml, rigid_feet=True)
        except ModelError:
            raise err from None
        if toe is not None:
            raise ModelError(
                f"robot {rigid.name!r} ({rigid.source['urdf']}) has no passive toe joints "
                f"(r_toe, l_toe), but toe={toe_path} gives a toe's stiffness and damping; "
                "leave out toe= for a rigid-foot robot, or pass a robot with toe joints"
            ) from None
        return rigid


def _entry_key(tfile: TransmissionFile, joint: str) -> str | None:
    if joint in tfile.joints:
        return joint
    generic = joint.split("_", 1)[1] if "_" in joint else joint
    return generic if generic in tfile.joints else None


def _drive(
    joint: str, entry: JointTransmission | None, key: str | None, peak: float, path: str
) -> tuple[DriveValues, list[str]]:
    if entry is None:
        return DriveValues(joint, None, 1.0, 0.0, 0.0, 0.0, None, None, None, peak), []
    ki = entry.torque_constant
    notes: list[str] = []
    b_pos = b_neg = None
    coulomb = entry.coulomb
    if entry.coulomb_positive is not None and entry.coulomb_negative is not None:
        b_pos, b_neg = ki * entry.coulomb_positive, ki * entry.coulomb_negative
        coulomb = 0.5 * (entry.coulomb_positive + entry.coulomb_negative)
        if not math.isclose(b_pos, b_neg, rel_tol=1e-9):
            notes.append(
                f"{path}:joints.{key}: asymmetric Coulomb friction "
                f"B+ = {entry.coulomb_positive:.6g}, B- = {entry.coulomb_negative:.6g} "
                "cannot be expressed in a simulator joint; "
                f"written as their mean, frictionloss = Ki·{coulomb:.6g} = {ki * coulomb:.6g} N·m "
                "(both kept in the file's header comment)"
            )
    if coulomb < 0:
        raise ParameterError(
            f"{path}:joints.{key}.coulomb: {coulomb:.6g} is negative; a Coulomb friction is a "
            "magnitude (refit with toeid bench-fit)",
            path=path,
            key=f"joints.{key}.coulomb",
        )
    for name, value in (("inertia", entry.inertia), ("viscous", entry.viscous)):
        if value < 0:
            raise ParameterError(
                f"{path}:joints.{key}.{name}: {value:.6g} is negative; a simulator joint needs "
                f"{'armature' if name == 'inertia' else 'damping'} >= 0 (refit the joint)",
                path=path,
                key=f"joints.{key}.{name}",
            )
    offset = ki * entry.offset if entry.offset else None
    if offset is not None:
        notes.append(
            f"{path}:joints.{key}: the current offset {entry.offset:.6g} ({offset:.6g} N·m) has "
            "no simulator tag and is left out (kept in the file's header comment)"
        )
    source = {
        "torque_constant": ki,
        "inertia": entry.inertia,
        "viscous": entry.viscous,
        "coulomb": coulomb,
        "coulomb_positive": entry.coulomb_positive,
        "coulomb_negative": entry.coulomb_negative,
        "offset": entry.offset,
        "current_unit": entry.units.current,
    }
    values = DriveValues(
        joint=joint,
        entry=key,
        torque_constant=ki,
        armature=ki * entry.inertia,
        damping=ki * entry.viscous,
        frictionloss=ki * coulomb,
        coulomb_positive=b_pos,
        coulomb_negative=b_neg,
        offset=offset,
        peak_torque=peak,
        source=source,
    )
    return values, notes


def _toe_axis_sign(robot: Robot, joint: str) -> float:
    """+1 or −1: the toe joint's world axis at the neutral pose against toeid's +y."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    jid = model.getJointId(joint)
    jm = model.joints[jid]
    local = {
        "JointModelRX": np.array([1.0, 0.0, 0.0]),
        "JointModelRY": np.array([0.0, 1.0, 0.0]),
        "JointModelRZ": np.array([0.0, 0.0, 1.0]),
    }.get(jm.shortname())
    if local is None:
        local = np.asarray(jm.extract().axis, dtype=float)
    axis = np.asarray(data.oMi[jid].rotation) @ local
    sign = float(np.dot(axis, [0.0, 1.0, 0.0]))
    if not math.isclose(abs(sign), 1.0, abs_tol=1e-9):
        raise ModelError(
            f"toe joint {joint!r} turns about {np.round(axis, 6).tolist()}; a passive toe must "
            "pitch about ±y at the neutral pose"
        )
    return math.copysign(1.0, sign)


def plan_export(
    *,
    transmission: PathLike,
    toe: PathLike | None = None,
    robot: PathLike | None = None,
) -> ExportPlan:
    """Read and check the inputs of an export; derive every simulator value.

    Args:
        transmission: ``transmission.yaml`` (schema ``toeid/transmission/1``); raw current
            units and per-degree J or C are converted (Ki per current unit, per radian).
        toe: ``toe.yaml`` (schema ``toeid/toe/1``); its K and C replace the robot file's.
            ``None``: the robot file's toe spring, or rigid feet for a robot without toes.
        robot: Robot file (schema ``toeid/robot/1``); ``None`` for the shipped robot.

    Returns:
        The plan the MJCF, URDF and merged-YAML writers share.

    Raises:
        ParameterError: An input file is invalid or names a joint the robot lacks.
        ModelError: The robot is invalid, or has no toes while ``toe`` is given.
    """
    from toeid.dynamics import map_transmission
    from toeid.params import read_toe_file, read_transmission_file

    toe_file = read_toe_file(toe) if toe is not None else None
    tfile = read_transmission_file(transmission)
    rob = _load_robot(robot, toe_file, toe)
    tpath = str(transmission)
    mapping = map_transmission(tfile, rob.actuated_joints, passive=rob.toe_joints, path=tpath)
    drives: list[DriveValues] = []
    notes: list[str] = []
    for joint in rob.actuated_joints:
        peak = float(rob.limits[joint].peak_torque) if joint in rob.limits else math.inf
        d, n = _drive(joint, mapping[joint], _entry_key(tfile, joint), peak, tpath)
        drives.append(d)
        notes.extend(n)
    toes = []
    coulomb = toe_file.toe_joint.coulomb_friction if toe_file is not None else None
    if coulomb and rob.toe_joints:
        notes.append(
            f"{toe}: the toe's Coulomb friction {coulomb:.6g} N·m is not exported; toeid's toe "
            "model (and this export) is the spring and viscous damper of toe_joint"
        )
    for joint in rob.toe_joints:
        sign = _toe_axis_sign(rob, joint)
        toes.append(
            ToeValues(
                joint=joint,
                stiffness=float(rob.toe_stiffness),
                damping=float(rob.toe_damping),
                rest_angle=float(rob.toe_rest_angle),
                axis_sign=sign,
                springref=sign * float(rob.toe_rest_angle),
                coulomb_friction=coulomb,
            )
        )
    for note in dict.fromkeys(notes):
        logger.warning("%s", note)
    inputs = [input_file("transmission", transmission)]
    if toe is not None:
        inputs.insert(0, input_file("toe", toe))
    inputs.append(input_file("robot", rob.source["robot_file"]))
    inputs.append(input_file("urdf", rob.source["urdf"]))
    return ExportPlan(
        robot=rob,
        urdf=Path(rob.source["urdf"]),
        drives=tuple(drives),
        toes=tuple(toes),
        toe_file=toe_file,
        transmission_file=tfile,
        inputs=tuple(inputs),
        warnings=tuple(dict.fromkeys(notes)),
    )
