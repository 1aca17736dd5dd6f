"""Eq. 11 on every sample of a trajectory, with each foot's resultant force and CoP."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.model import ContactModel
from toeid.dynamics.solver import solve
from toeid.dynamics.trajectory import Trajectory
from toeid.dynamics.wrench import resultant, zmp_of
from toeid.errors import DataError, ModelError

__all__ = ["MultibodySolution", "solve_trajectory", "unsupported_samples"]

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
    sol = solve(model, traj.q, traj.v, traj.a, traj.solver_contact())
    n = len(traj)
    foot_w: dict[str, F64] = {}
    for side in model.feet:
        names = [p.name for p in model.patches() if p.name.startswith(f"{side}_")]
        origins = [np.nan_to_num(sol.origins[name]) for name in names]
        force, moment = resultant(origins, [sol.wrenches[name] for name in names], n)
        cop = zmp_of(force, moment, model.ground_height, model.force_tol)
        loaded = np.isfinite(cop[:, 0])
        free = moment[:, 2] - (cop[:, 0] * force[:, 1] - cop[:, 1] * force[:, 0])
        foot_w[side] = np.column_stack((force, cop, np.where(loaded, free, 0.0)))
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
