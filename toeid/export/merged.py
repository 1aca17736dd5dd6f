"""Merged YAML export (schema ``toeid/model/1``): toe, transmission and robot in one file.

For users who keep their own simulator model: the identified parameters as toeid wrote
them, plus the per-joint simulator values derived from them, read back by the same
validating loader as every toeid parameter file.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Literal

from toeid.errors import ParameterError
from toeid.export.plan import ExportPlan
from toeid.export.provenance import header_lines, provenance
from toeid.io import check_param_body, dump_yaml, read_param_file
from toeid.params import JointTransmission, ToeJointParams

__all__ = [
    "MODEL_SCHEMA",
    "ModelFile",
    "RobotSummary",
    "SimJoint",
    "build_merged",
    "read_model_file",
]

MODEL_SCHEMA = "toeid/model/1"


@dataclass(frozen=True)
class SimJoint:
    """A joint's simulator values.

    Attributes:
        kind: ``actuated`` or ``passive``.
        armature: Reflected rotor inertia Ki·J in [kg·m²].
        damping: Viscous friction Ki·C (drive) or C (toe) in [N·m·s/rad].
        frictionloss: Coulomb friction Ki·B in [N·m].
        stiffness: Spring K in [N·m/rad] (toes).
        springref: Spring rest angle along the joint axis in [rad] (toes).
        lower: Lower end of the range in [rad].
        upper: Upper end of the range in [rad].
        peak_torque: Actuator peak torque in [N·m]; ``None`` for a passive joint.
        transmission_entry: The ``transmission.yaml`` key that applied.
    """

    kind: Literal["actuated", "passive"]
    lower: float
    upper: float
    armature: float = 0.0
    damping: float = 0.0
    frictionloss: float = 0.0
    stiffness: float = 0.0
    springref: float = 0.0
    peak_torque: float | None = None
    transmission_entry: str | None = None

    def __post_init__(self) -> None:
        for name in ("armature", "damping", "frictionloss", "stiffness"):
            value = getattr(self, name)
            if not value >= 0:
                raise ParameterError(f"must be >= 0, got {value}", key=name)
        if not self.lower <= self.upper:
            raise ParameterError(f"lower {self.lower} > upper {self.upper}; swap them", key="lower")
        if self.peak_torque is not None and not self.peak_torque > 0:
            raise ParameterError(f"must be > 0, got {self.peak_torque}", key="peak_torque")


@dataclass(frozen=True)
class RobotSummary:
    """The robot an export describes.

    Attributes:
        name: Robot name.
        mass: Total mass in [kg].
        rigid_feet: True when the robot has no passive toe joints.
        urdf: The URDF file.
        robot_file: The robot file (schema ``toeid/robot/1``).
        actuated_joints: Actuated joint names.
        toe_joints: Passive toe joint names.
        toe_rest_angle: Toe rest angle in toeid's convention (positive bends the toe
            down, about +y) in [rad].
    """

    name: str
    mass: float
    rigid_feet: bool
    urdf: str
    robot_file: str
    actuated_joints: list[str]
    toe_joints: list[str] = field(default_factory=list)
    toe_rest_angle: float = 0.0


@dataclass(frozen=True)
class ModelFile:
    """Content of a merged export file.

    Attributes:
        robot: The robot.
        joints: Joint name → simulator values.
        transmission: ``transmission.yaml``'s entries as read (their own units).
        toe_joint: ``toe.yaml``'s toe joint, when one was given.
        provenance: Inputs with SHA-256, toeid version, warnings.
    """

    robot: RobotSummary
    joints: dict[str, SimJoint]
    transmission: dict[str, JointTransmission]
    toe_joint: ToeJointParams | None = None
    provenance: dict[str, Any] = field(default_factory=dict)


def _body(plan: ExportPlan) -> dict[str, Any]:
    rob = plan.robot
    joints: dict[str, Any] = {}
    for d in plan.drives:
        lim = rob.limits[d.joint]
        joints[d.joint] = {
            "kind": "actuated",
            "lower": lim.lower,
            "upper": lim.upper,
            "armature": d.armature,
            "damping": d.damping,
            "frictionloss": d.frictionloss,
            "peak_torque": d.peak_torque if math.isfinite(d.peak_torque) else None,
            "transmission_entry": d.entry,
        }
    for t in plan.toes:
        lim = rob.limits[t.joint]
        lo, hi = sorted([t.axis_sign * lim.lower, t.axis_sign * lim.upper])
        joints[t.joint] = {
            "kind": "passive",
            "lower": lo,
            "upper": hi,
            "damping": t.damping,
            "stiffness": t.stiffness,
            "springref": t.springref,
        }
    body: dict[str, Any] = {
        "robot": {
            "name": rob.name,
            "mass": rob.mass,
            "rigid_feet": bool(rob.rigid_feet),
            "urdf": rob.source["urdf"],
            "robot_file": rob.source["robot_file"],
            "actuated_joints": list(rob.actuated_joints),
            "toe_joints": list(rob.toe_joints),
            "toe_rest_angle": float(rob.toe_rest_angle),
        },
        "joints": joints,
        "transmission": plan.transmission_file.joints,
    }
    if plan.toe_file is not None:
        body["toe_joint"] = plan.toe_file.toe_joint
    body["provenance"] = provenance(plan, "yaml")
    return body


def build_merged(plan: ExportPlan, *, path: str | os.PathLike[str] = "model.yaml") -> str:
    """The merged YAML text, checked to read back with :func:`read_model_file`.

    Args:
        plan: From :func:`toeid.export.plan_export`.
        path: Destination name, for messages.

    Returns:
        The YAML text with its header comment.

    Raises:
        ParameterError: The content would not read back.
    """
    body = _body(plan)
    check_param_body(ModelFile, body, path=path)
    header = "".join(f"# {line}\n" for line in header_lines(plan, "yaml"))
    return header + dump_yaml({"schema": MODEL_SCHEMA, **body})


def read_model_file(path: str | os.PathLike[str]) -> ModelFile:
    """Read and validate a merged export file.

    Args:
        path: The file.

    Returns:
        The validated content.

    Raises:
        ParameterError: Wrong schema, unknown or missing key, wrong type or value.
    """
    return read_param_file(path, ModelFile, schema=MODEL_SCHEMA)
