"""The robot file (schema ``toeid/robot/1``): what a URDF cannot say about a toed biped.

A robot file names its URDF (relative to the YAML file) and holds the passive toe's spring
and damper, the foot geometry the gait planner uses (the paper's L_an, L_af, L_ab), the
contact frame names, and the joint ranges and actuator limits.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

from toeid.errors import ParameterError
from toeid.io.paramfile import read_param_file

__all__ = [
    "ROBOT_SCHEMA",
    "FootGeometry",
    "FrameNames",
    "JointLimitsEntry",
    "RobotFile",
    "ToeSpring",
    "read_robot_file",
]

ROBOT_SCHEMA = "toeid/robot/1"


def _positive(name: str, value: float) -> None:
    if not value > 0:
        raise ParameterError(f"must be > 0, got {value}", key=name)


@dataclass(frozen=True)
class ToeSpring:
    """Passive toe spring and damper (paper §2, Eq. 9).

    Attributes:
        stiffness: K in [N·m/rad].
        damping: C in [N·m·s/rad].
        rest_angle: Toe joint angle at which the spring is relaxed, about the URDF +y
            axis, in [rad].
    """

    stiffness: float
    damping: float
    rest_angle: float = 0.0

    def __post_init__(self) -> None:
        _positive("stiffness", self.stiffness)
        if not self.damping >= 0:
            raise ParameterError(f"must be >= 0, got {self.damping}", key="damping")


@dataclass(frozen=True)
class FootGeometry:
    """Foot dimensions on the sole plane (paper Eqs. 3–4).

    Attributes:
        ankle_height: L_an, ankle centre above the sole plane, in [m].
        ankle_to_toe_joint: L_af, toe joint axis ahead of the ankle, in [m].
        ankle_to_heel: L_ab, heel edge behind the ankle, in [m].
        toe_length: Toe joint axis to the sole tip, in [m]; the sole tip is
            ``ankle_to_toe_joint + toe_length`` ahead of the ankle.
        sole_width: Width of the sole, in [m], centred on the ankle.
    """

    ankle_height: float
    ankle_to_toe_joint: float
    ankle_to_heel: float
    toe_length: float
    sole_width: float

    def __post_init__(self) -> None:
        for name in ("ankle_height", "ankle_to_heel", "toe_length", "sole_width"):
            _positive(name, getattr(self, name))
        if not self.ankle_to_toe_joint >= 0:
            raise ParameterError(
                f"must be >= 0 (toe joint ahead of the ankle), got {self.ankle_to_toe_joint}",
                key="ankle_to_toe_joint",
            )

    @property
    def ankle_to_tip(self) -> float:
        """Distance from the ankle to the sole tip along the foot, in [m]."""
        return self.ankle_to_toe_joint + self.toe_length


@dataclass(frozen=True)
class FrameNames:
    """Names of the contact frames; ``{side}`` is replaced by ``r`` or ``l``.

    Attributes:
        sole: Under the ankle on the sole plane.
        toe: On the toe link's sole plane, at its centre.
        heel: Centre of the heel line, on the sole plane.
        tip: Front edge of the sole (the toe link's front edge with toes).
    """

    sole: str = "{side}_sole"
    toe: str = "{side}_toe_contact"
    heel: str = "{side}_heel"
    tip: str = "{side}_tip"

    def __post_init__(self) -> None:
        for key in ("sole", "toe", "heel", "tip"):
            value = getattr(self, key)
            try:
                name = value.format(side="r")
            except (IndexError, KeyError, ValueError, AttributeError) as err:
                shown = repr(value) if len(value) <= 60 else repr(value[:60]) + "…"
                raise ParameterError(
                    f"{shown} is not a frame name pattern ({type(err).__name__}: {err}); "
                    "the only placeholder is {side} (e.g. '{side}_sole'); write a literal "
                    "brace as {{ or }}",
                    key=key,
                ) from err
            if not name.strip():
                raise ParameterError("must not be empty (e.g. '{side}_sole')", key=key)


@dataclass(frozen=True)
class JointLimitsEntry:
    """One ``limits:`` entry of the robot file.

    Attributes:
        lower: Lower end of the range in [rad].
        upper: Upper end of the range in [rad].
        peak_torque: Actuator peak torque in [N·m]; omit for a passive joint.
        max_speed: Actuator maximum speed in [rad/s]; omit for a passive joint.
    """

    lower: float
    upper: float
    peak_torque: float | None = None
    max_speed: float | None = None

    def __post_init__(self) -> None:
        if not self.lower < self.upper:
            raise ParameterError(
                f"lower {self.lower} must be < upper {self.upper}; swap them", key="lower"
            )
        # A leg joint's range within one turn; beyond it the numbers are degrees.
        for name in ("lower", "upper"):
            value = getattr(self, name)
            if abs(value) > 2 * math.pi:
                raise ParameterError(
                    f"{value:g} rad is more than a full turn; limits are in radians "
                    f"({value:g}° would be {math.radians(value):.4f} rad)",
                    key=name,
                )
        for name in ("peak_torque", "max_speed"):
            value = getattr(self, name)
            if value is not None and not (value > 0 and math.isfinite(value)):
                raise ParameterError(f"must be > 0, got {value}", key=name)


@dataclass(frozen=True)
class RobotFile:
    """Content of a robot file.

    Attributes:
        name: Robot name used in summaries.
        urdf: URDF file, relative to the robot file (or absolute).
        toe: Toe spring and damper; overridden by a ``toe.yaml``.
        foot: Foot geometry.
        frames: Contact frame names that must exist in the URDF; when omitted, the
            frames ``{side}_sole``, ``{side}_toe_contact``, ``{side}_heel``,
            ``{side}_tip`` are used if present and created from ``foot`` otherwise.
        limits: Per joint (exact name like ``r_knee``, or generic like ``knee``);
            joints not listed keep the URDF ``<limit>`` values.
    """

    name: str
    urdf: str
    toe: ToeSpring
    foot: FootGeometry
    frames: FrameNames | None = None
    limits: dict[str, JointLimitsEntry] = field(default_factory=dict)


def read_robot_file(path: str | os.PathLike[str]) -> RobotFile:
    """Read and validate a robot file.

    Args:
        path: The YAML file (schema ``toeid/robot/1``).

    Returns:
        The validated content.

    Raises:
        ParameterError: Wrong schema, unknown or missing key, wrong type or value.
    """
    return read_param_file(path, RobotFile, schema=ROBOT_SCHEMA)
