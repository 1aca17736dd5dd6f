"""Eq. 11 on every sample of a trajectory, with each foot's resultant force and CoP."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.inverse import ContactDynamics
from toeid.dynamics.trajectory import Trajectory
from toeid.errors import ModelError

__all__ = ["MultibodySolution", "solve_trajectory"]

F64 = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class MultibodySolution:
    """Eq. 11 solved on every sample of a trajectory.

    Attributes:
        tau: Actuated torques (N, n) [N·m].
        tau_passive: Passive (toe) torques (N, n_p) [N·m].
        foot_wrench: Side → (N, 6): resultant ground force [Fx, Fy, Fz] [N], its
            centre of pressure [x, y] [m] (NaN unloaded) and the free moment Mz about
            it [N·m].
        patch_wrench: Patch name → (N, 6) world-axes wrench at its frame [N, N·m]
            (zero when not in contact).
        zmp: ZMP of the solved ground reactions (N, 2) [m].
        residual: Largest equation residual per sample [N or N·m].
        pull, cop_outside, friction: (N,) infeasibility flags.
        method: (N,) how each sample was solved.
    """

    tau: F64
    tau_passive: F64
    foot_wrench: dict[str, F64]
    patch_wrench: dict[str, F64]
    zmp: F64
    residual: F64
    pull: NDArray[np.bool_]
    cop_outside: NDArray[np.bool_]
    friction: NDArray[np.bool_]
    method: NDArray[np.str_]

    @property
    def infeasible(self) -> NDArray[np.bool_]:
        """(N,) samples where some contact pulls, tips or slips."""
        return self.pull | self.cop_outside | self.friction


def solve_trajectory(dyn: ContactDynamics, traj: Trajectory) -> MultibodySolution:
    """Solve Eq. 11 at every sample.

    Args:
        dyn: The prepared model.
        traj: The motion; its ``q`` must match the model.

    Returns:
        Torques, wrenches, ZMP and flags per sample.

    Raises:
        ModelError: The trajectory's dimensions do not match the model.
    """
    model = dyn.model
    if traj.q.shape[1] != model.nq or traj.v.shape[1] != model.nv:
        raise ModelError(
            f"trajectory has nq={traj.q.shape[1]}, nv={traj.v.shape[1]}; the robot model has "
            f"nq={model.nq}, nv={model.nv} (rigid feet vs passive toes?)"
        )
    sol = dyn.solve_batch(traj.q, traj.v, traj.a, traj.solver_contact())
    n = len(traj)
    foot_w: dict[str, F64] = {}
    h = dyn.ground_height
    for side in dyn.feet:
        force = np.zeros((n, 3))
        moment = np.zeros((n, 3))
        for name, w in sol.wrenches.items():
            if name.startswith(f"{side}_"):
                o = np.nan_to_num(sol.origins[name])
                force += w[:, :3]
                moment += w[:, 3:] + np.cross(o, w[:, :3])
        loaded = force[:, 2] > dyn.force_tol
        fz = np.where(loaded, force[:, 2], 1.0)
        cx = np.where(loaded, (h * force[:, 0] - moment[:, 1]) / fz, np.nan)
        cy = np.where(loaded, (moment[:, 0] + h * force[:, 1]) / fz, np.nan)
        mz = np.where(loaded, moment[:, 2] - (cx * force[:, 1] - cy * force[:, 0]), 0.0)
        foot_w[side] = np.column_stack((force, cx, cy, mz))
    return MultibodySolution(
        sol.tau,
        sol.tau_passive,
        foot_w,
        sol.wrenches,
        sol.zmp,
        sol.residual,
        sol.pull,
        sol.cop_outside,
        sol.friction,
        sol.method,
    )
