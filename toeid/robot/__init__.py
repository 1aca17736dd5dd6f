"""Robot model: a toed biped from a robot file + URDF, leg inverse kinematics, foot poses."""

from toeid.robot.model import (
    DEFAULT_ROBOT,
    LEG_JOINTS,
    SIDES,
    JointLimits,
    LegGeometry,
    Robot,
    ToeLink,
    load_robot,
)
from toeid.robot.params import (
    ROBOT_SCHEMA,
    FootGeometry,
    FrameNames,
    JointLimitsEntry,
    RobotFile,
    ToeSpring,
    read_robot_file,
)

__all__ = [
    "DEFAULT_ROBOT",
    "LEG_JOINTS",
    "ROBOT_SCHEMA",
    "SIDES",
    "FootGeometry",
    "FrameNames",
    "JointLimits",
    "JointLimitsEntry",
    "LegGeometry",
    "Robot",
    "RobotFile",
    "ToeLink",
    "ToeSpring",
    "load_robot",
    "read_robot_file",
]
