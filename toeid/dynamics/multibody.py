"""Eq. 11 on every sample of a trajectory, checked against the robot and its contacts."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.model import ContactModel
from toeid.dynamics.solver import Solution, solve
from toeid.dynamics.trajectory import Trajectory
from toeid.errors import DataError, ModelError

__all__ = ["MultibodySolution", "solve_trajectory", "unsupported_samples"]

F64 = NDArray[np.float64]


#: Eq. 11 solved on every sample of a trajectory (:class:`~toeid.dynamics.solver.Solution`).
MultibodySolution = Solution


def unsupported_samples(traj: Trajectory) -> NDArray[np.intp]:
    """Indices of the samples where nothing touches the ground.

    That is both feet in ``swing`` and no toe resting on its tip.
    """
    labels = traj.solver_contact()
    return np.flatnonzero((labels["r"] == "swing") & (labels["l"] == "swing"))


def solve_trajectory(model: ContactModel, traj: Trajectory) -> MultibodySolution:
    """Solve Eq. 11 at every sample.

    Args:
        model: The prepared model.
        traj: The motion; its ``q`` must match the model.

    Returns:
        Torques, wrenches, ZMP and flags per sample.

    Raises:
        ModelError: The trajectory's dimensions do not match the model.
        DataError: Samples where the contact labels leave the robot unsupported (a
            walk has no flight phase; Eq. 11 would need the ground to carry nothing).
    """
    pm = model.model
    if traj.q.shape[1] != pm.nq or traj.v.shape[1] != pm.nv:
        raise ModelError(
            f"trajectory has nq={traj.q.shape[1]}, nv={traj.v.shape[1]}; the robot model has "
            f"nq={pm.nq}, nv={pm.nv} (rigid feet vs passive toes?)"
        )
    flight = unsupported_samples(traj)
    if len(flight):
        raise DataError(
            f"{len(flight)} of {len(traj)} samples have both feet in swing (first at "
            f"t = {traj.t[flight[0]]:.6g} s, sample {int(flight[0])}, last at "
            f"t = {traj.t[flight[-1]]:.6g} s); a walk keeps a foot on the ground: fix the "
            "r_contact/l_contact labels"
        )
    return solve(model, traj.q, traj.v, traj.a, traj.solver_contact())
