"""PD gains of the drives from each joint's reflected inertia and a bandwidth.

The inertia a joint's torque meets depends on which foot is on the ground. For a torque
on joint j alone (every other joint limp) with foot f held to the ground, the joint's
acceleration is ``q̈_j = e_jᵀ·M_f⁻¹·e_j·τ_j`` with the constrained mobility
``M_f⁻¹ = M⁻¹ − M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹J M⁻¹`` (M the joint-space inertia with the rotors'
armature, J the 6-D Jacobian of foot f). Its reflected inertia is
``I_j = 1 / (e_jᵀ M_f⁻¹ e_j)`` [kg·m²]: with its own foot down (stance) the joint moves
the rest of the robot, with the other foot down (swing) it moves its own leg. A PD of
bandwidth ω on that inertia has ``Kp = I·ω²`` and ``Kd = 2ζ·I·ω`` (a critically
damped second-order loop for ζ = 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toeid.simulate.model import SimModel

__all__ = ["DriveGains", "drive_gains", "reflected_inertia"]

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class DriveGains:
    """PD gains of every actuated joint, with its own foot on the ground or in the air.

    Attributes:
        joints: Actuated joint names (n,).
        inertia_stance: Reflected inertia with the joint's own foot held (n,) [kg·m²].
        inertia_swing: Reflected inertia with the other foot held (n,) [kg·m²].
        kp_stance: Stiffness with the own foot down (n,) [N·m/rad].
        kd_stance: Damping with the own foot down (n,) [N·m·s/rad].
        kp_swing: Stiffness with the own foot in the air (n,) [N·m/rad].
        kd_swing: Damping with the own foot in the air (n,) [N·m·s/rad].
        bandwidth: The loop's bandwidth [Hz].
        damping_ratio: ζ.
        kp_scale: The factor applied to Kp (Kd by its square root).
    """

    joints: tuple[str, ...]
    inertia_stance: F64
    inertia_swing: F64
    kp_stance: F64
    kd_stance: F64
    kp_swing: F64
    kd_swing: F64
    bandwidth: float
    damping_ratio: float
    kp_scale: float

    def to_dict(self) -> dict[str, dict[str, float]]:
        """Per joint: both inertias [kg·m²] and both gain pairs."""
        return {
            j: {
                "inertia_stance": float(self.inertia_stance[k]),
                "inertia_swing": float(self.inertia_swing[k]),
                "kp_stance": float(self.kp_stance[k]),
                "kd_stance": float(self.kd_stance[k]),
                "kp_swing": float(self.kp_swing[k]),
                "kd_swing": float(self.kd_swing[k]),
            }
            for k, j in enumerate(self.joints)
        }


def reflected_inertia(sim: SimModel, qpos: ArrayLike) -> tuple[F64, F64]:
    """Each actuated joint's reflected inertia with its own foot and with the other held.

    Args:
        sim: The simulation model.
        qpos: The pose, MuJoCo ``qpos`` (nq,).

    Returns:
        (stance, swing) inertias, each (n,) [kg·m²].
    """
    import mujoco

    m = sim.model
    d = mujoco.MjData(m)
    d.qpos[:] = np.asarray(qpos, dtype=float)
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    minv = np.linalg.inv(full)
    mobility: dict[str, F64] = {}
    for side in ("r", "l"):
        body = m.joint(f"{side}_ankle_roll").bodyid[0]
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacBody(m, d, jp, jr, body)
        jac = np.vstack([jp, jr])
        mj = minv @ jac.T
        mobility[side] = minv - mj @ np.linalg.solve(jac @ mj, mj.T)
    stance, swing = np.zeros(len(sim.actuated)), np.zeros(len(sim.actuated))
    for k, joint in enumerate(sim.actuated):
        own = joint[0]
        other = "l" if own == "r" else "r"
        v = sim.vadr[k]
        stance[k] = 1.0 / mobility[own][v, v]
        swing[k] = 1.0 / mobility[other][v, v]
    return stance, swing


def drive_gains(
    sim: SimModel,
    qpos: ArrayLike,
    *,
    bandwidth: float,
    damping_ratio: float = 1.0,
    kp_scale: float = 1.0,
) -> DriveGains:
    """PD gains of every actuated joint at the pose ``qpos`` (see the module docstring).

    Args:
        sim: The simulation model.
        qpos: The pose the inertias are taken at (the walk's first sample).
        bandwidth: Loop bandwidth [Hz].
        damping_ratio: ζ.
        kp_scale: Factor on Kp; Kd gets its square root, so ζ is kept.

    Returns:
        The gains.
    """
    stance, swing = reflected_inertia(sim, qpos)
    omega = 2.0 * math.pi * bandwidth
    kd_scale = math.sqrt(kp_scale)
    return DriveGains(
        joints=sim.actuated,
        inertia_stance=stance,
        inertia_swing=swing,
        kp_stance=kp_scale * stance * omega**2,
        kd_stance=kd_scale * 2.0 * damping_ratio * stance * omega,
        kp_swing=kp_scale * swing * omega**2,
        kd_swing=kd_scale * 2.0 * damping_ratio * swing * omega,
        bandwidth=bandwidth,
        damping_ratio=damping_ratio,
        kp_scale=kp_scale,
    )
