"""A short planned walk as the dynamics tests take it: two steps at dt = 10 ms."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from toeid.dynamics.trajectory import Trajectory
from toeid.gait.support import phase_labels


def short_walk(robot: Any, **over: Any) -> Trajectory:
    """Plan two steps of the shipped gait on ``robot`` and wrap them as a trajectory.

    Args:
        robot: A loaded robot (with passive toes or rigid feet).
        over: Gait fields to replace (default two steps, 0.3 s start and stop, dt 0.01 s).

    Returns:
        The trajectory, with the planner's toe states: a toe resting on its tip
        carries a normal force.
    """
    from toeid.gait.params import read_gait_file
    from toeid.gait.walk import solve_walk

    fields = {"steps": 2, "start_time": 0.3, "stop_time": 0.3, "dt": 0.01, **over}
    w = solve_walk(robot, dataclasses.replace(read_gait_file(None), **fields))
    contact = {s: np.asarray(w.feet[s].contact).astype(str) for s in "rl"}
    toes = {s: np.asarray(w.toes[s].state).astype(str) for s in w.toes}
    return Trajectory(
        w.t, w.q, w.v, w.a, contact, phase_labels(contact["r"], contact["l"]), toe_state=toes
    )
