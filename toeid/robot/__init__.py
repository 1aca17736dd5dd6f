"""Robot model: a toed biped from a robot file + URDF, leg inverse kinematics, foot poses."""

from toeid.robot.frames import FrameMotion, foot_poses, frame_motion, frame_poses
from toeid.robot.kinematics import (
    KNEE_SINGULAR_MARGIN,
    check_joint_ranges,
    configuration,
    leg_angles,
    sole_to_ankle,
    solve_leg_ik,
)
from toeid.robot.load import load_robot
from toeid.robot.model import (
    DEFAULT_ROBOT,
    LEG_JOINTS,
    SIDES,
    JointLimits,
    LegGeometry,
    Robot,
    ToeLink,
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
from toeid.robot.toe_length import max_toe_length, with_toe_length

__all__ = [
    "DEFAULT_ROBOT",
    "KNEE_SINGULAR_MARGIN",
    "LEG_JOINTS",
    "ROBOT_SCHEMA",
    "SIDES",
    "FootGeometry",
    "FrameMotion",
    "FrameNames",
    "JointLimits",
    "JointLimitsEntry",
    "LegGeometry",
    "Robot",
    "RobotFile",
    "ToeLink",
    "ToeSpring",
    "check_joint_ranges",
    "configuration",
    "foot_poses",
    "frame_motion",
    "frame_poses",
    "leg_angles",
    "load_robot",
    "max_toe_length",
    "read_robot_file",
    "sole_to_ankle",
    "solve_leg_ik",
    "with_toe_length",
]
