"""Gait planning (Eqs. 2–7), leg IK over a walk, passive toe angle (Eq. 9), ZMP (Eq. 8)."""

from toeid.gait.params import DEFAULT_GAIT, GAIT_SCHEMA, GaitParams, read_gait_file
from toeid.gait.result import GaitResult, plan_walk

__all__ = ["DEFAULT_GAIT", "GAIT_SCHEMA", "GaitParams", "GaitResult", "plan_walk", "read_gait_file"]
