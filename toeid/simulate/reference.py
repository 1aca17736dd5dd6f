"""What the drives follow: the planned motion and predict's torques, at the simulator's step.

The plan is sampled at the gait's ``dt``; the simulation steps at the export's 1 ms. The
reference at a simulation step is the plan interpolated linearly between its samples
(the pelvis quaternion normalised after), and the feedforward torque likewise, so a plan
at 10 ms and one at 1 ms drive the same controller.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.export.replay import mujoco_states
from toeid.simulate.model import SimModel

if TYPE_CHECKING:
    from toeid.dynamics.prediction import Prediction
    from toeid.dynamics.trajectory import Trajectory

__all__ = ["Reference", "build_reference", "interpolate_columns"]

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class Reference:
    """The walk at every simulation step.

    Attributes:
        t: Simulation times (S,) [s], from the plan's first sample, step ``timestep``.
        timestep: The simulator's step [s].
        sample: Index of the plan sample at or before each step (S,).
        qpos: Planned MuJoCo ``qpos`` (S, nq) [m, quaternion, rad].
        qvel: Planned MuJoCo ``qvel`` (S, nv) [m/s, rad/s].
        q: Planned actuated joint angles (S, n) [rad].
        qd: Planned actuated joint rates (S, n) [rad/s].
        tau_ff: Predicted joint torque, multibody + transmission (S, n) [N·m].
        stance: Whether each actuated joint's own foot is on the ground in the plan (S, n).
    """

    t: F64
    timestep: float
    sample: I64
    qpos: F64
    qvel: F64
    q: F64
    qd: F64
    tau_ff: F64
    stance: NDArray[np.bool_]

    def __len__(self) -> int:
        return len(self.t)


def interpolate_columns(t_plan: F64, values: F64, t: F64) -> F64:
    """Linear interpolation of each column of ``values`` (N, k) at times ``t``."""
    idx = np.clip(np.searchsorted(t_plan, t, side="right") - 1, 0, len(t_plan) - 2)
    frac = ((t - t_plan[idx]) / (t_plan[idx + 1] - t_plan[idx]))[:, None]
    out: F64 = values[idx] * (1.0 - frac) + values[idx + 1] * frac
    return out


def build_reference(sim: SimModel, traj: Trajectory, pred: Prediction) -> Reference:
    """The plan and the prediction at each step of the simulation.

    Args:
        sim: The simulation model.
        traj: The planned motion (Pinocchio order).
        pred: ``toeid predict``'s prediction along it.

    Returns:
        The reference.
    """
    m = sim.model
    n = len(traj.t)
    qpos, qvel = mujoco_states(sim.model, sim.plan.robot, np.asarray(traj.q), np.asarray(traj.v))
    step = float(m.opt.timestep)
    count = int(np.floor((traj.t[-1] - traj.t[0]) / step + 1e-9)) + 1
    t = traj.t[0] + step * np.arange(count)
    sample = np.clip(np.searchsorted(traj.t, t + 1e-9, side="right") - 1, 0, n - 1)
    qpos_s = interpolate_columns(traj.t, qpos, t)
    qpos_s[:, 3:7] /= np.linalg.norm(qpos_s[:, 3:7], axis=1, keepdims=True)
    qvel_s = interpolate_columns(traj.t, qvel, t)
    own_down = np.column_stack([traj.contact[j[0]] != "swing" for j in sim.actuated])
    return Reference(
        t=t,
        timestep=step,
        sample=sample.astype(np.int64),
        qpos=qpos_s,
        qvel=qvel_s,
        q=qpos_s[:, sim.qadr],
        qd=qvel_s[:, sim.vadr],
        tau_ff=interpolate_columns(traj.t, pred.tau, t),
        stance=own_down[sample],
    )
