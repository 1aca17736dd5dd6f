"""A planned walk replayed on an exported robot with MuJoCo's inverse dynamics."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    import mujoco

    from toeid.dynamics.trajectory import Trajectory
    from toeid.robot import Robot

__all__ = ["Replay", "mujoco_state", "mujoco_states", "replay_inverse"]

F64 = NDArray[np.float64]


def mujoco_state(
    model: mujoco.MjModel, robot: Robot, q: ArrayLike, v: ArrayLike, a: ArrayLike
) -> tuple[F64, F64, F64]:
    """Pinocchio (q, v, a) of ``robot`` as MuJoCo (qpos, qvel, qacc) of its export.

    Pinocchio's free-flyer velocity is in the base frame with the linear part at the
    base origin; MuJoCo's free joint has its linear velocity in world axes. The linear
    acceleration converts with the transport term ω × v.
    """
    import pinocchio as pin

    from toeid.export.mjcf import mujoco_qpos

    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    rot = np.asarray(pin.Quaternion(q[3:7]).toRotationMatrix())
    qpos = mujoco_qpos(model, robot, q)
    qvel = np.zeros(model.nv)
    qacc = np.zeros(model.nv)
    omega, v_lin = v[3:6], v[:3]
    qvel[:3], qvel[3:6] = rot @ v_lin, omega
    qacc[:3], qacc[3:6] = rot @ (a[:3] + np.cross(omega, v_lin)), a[3:6]
    for name in robot.joint_names:
        k = model.joint(name).dofadr[0]
        qvel[k] = v[robot.v_index(name)]
        qacc[k] = a[robot.v_index(name)]
    return qpos, qvel, qacc


def mujoco_states(
    model: mujoco.MjModel, robot: Robot, q: ArrayLike, v: ArrayLike
) -> tuple[F64, F64]:
    """Pinocchio (q, v) of every sample as MuJoCo (qpos, qvel), all samples at once.

    :func:`mujoco_state` for a whole trajectory: the free flyer's linear velocity (base
    frame) is rotated into world axes, joints are matched by name.

    Args:
        model: The compiled model of the export.
        robot: The robot it was exported from.
        q: Configurations (N, nq of the robot).
        v: Velocities (N, nv of the robot).

    Returns:
        (qpos (N, model.nq), qvel (N, model.nv)).
    """
    from scipy.spatial.transform import Rotation

    from toeid.export.mjcf import mujoco_qpos

    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    names = robot.joint_names
    qvel = np.zeros((len(q), model.nv))
    rot = Rotation.from_quat(q[:, 3:7]).as_matrix()  # scalar last, as Pinocchio's
    qvel[:, :3] = np.einsum("nij,nj->ni", rot, v[:, :3])
    qvel[:, 3:6] = v[:, 3:6]
    qvel[:, [model.joint(j).dofadr[0] for j in names]] = v[:, [robot.v_index(j) for j in names]]
    return mujoco_qpos(model, robot, q), qvel


@dataclass(frozen=True)
class Replay:
    """Inverse dynamics of an exported robot along a motion, with given contact wrenches.

    Attributes:
        tau: Actuated joint torques (N, n) [N·m]: ``qfrc_inverse`` (armature and damping
            included) minus the contact wrenches, plus frictionloss·sgn(q̇).
        toe_passive: MuJoCo's own toe spring–damper force ``qfrc_passive`` (N, n_toe) [N·m].
        toe_net: The toe rows' remaining force (N, n_toe) [N·m] (zero when the contact
            wrenches balance the toe link).
        base: The free joint's remaining force (N, 6) [N, N·m].
    """

    tau: F64
    toe_passive: F64
    toe_net: F64
    base: F64


def replay_inverse(
    xml: str,
    robot: Robot,
    traj: Trajectory,
    patch_wrench: dict[str, F64],
    patch_frame: dict[str, str],
) -> Replay:
    """Run ``mj_inverse`` on an export along ``traj`` with toeid's solved contact wrenches.

    MuJoCo's friction loss is a constraint, and ``mj_inverse`` returns whatever force the
    soft constraint model assigns to the given acceleration, not B·sgn(q̇); constraints
    are therefore switched off and frictionloss·sgn(q̇) is added, the force MuJoCo's
    forward dynamics applies while the joint slides (see :func:`drive_joint`).

    Args:
        xml: Exported MJCF text.
        robot: The :class:`toeid.robot.Robot` it was exported from.
        traj: The motion (``t``, ``q``, ``v``, ``a``).
        patch_wrench: Contact patch → (N, 6) world-axes wrench at its frame (from
            ``Prediction.multibody.patch_wrench``).
        patch_frame: Contact patch → the frame (a URDF link, so a body of the export).

    Returns:
        The replay.
    """
    import mujoco

    model = mujoco.MjModel.from_xml_string(xml)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    data = mujoco.MjData(model)
    act = [model.joint(j).dofadr[0] for j in robot.actuated_joints]
    toes = [model.joint(j).dofadr[0] for j in robot.toe_joints]
    bodies = {p: model.body(f).id for p, f in patch_frame.items()}
    n = len(traj.t)
    tau = np.zeros((n, len(act)))
    passive = np.zeros((n, len(toes)))
    net_toe = np.zeros((n, len(toes)))
    base = np.zeros((n, 6))
    contact = np.zeros(model.nv)
    for i in range(n):
        data.qpos[:], data.qvel[:], data.qacc[:] = mujoco_state(
            model, robot, traj.q[i], traj.v[i], traj.a[i]
        )
        mujoco.mj_inverse(model, data)
        contact[:] = 0.0
        for name, w in patch_wrench.items():
            wi = np.asarray(w[i], dtype=float)
            if not np.any(wi):
                continue
            b = bodies[name]
            mujoco.mj_applyFT(
                model, data, wi[:3].copy(), wi[3:].copy(), data.xpos[b].copy(), b, contact
            )
        net = data.qfrc_inverse - contact
        friction = model.dof_frictionloss * np.sign(data.qvel)
        tau[i] = net[act] + friction[act]
        passive[i] = data.qfrc_passive[toes]
        net_toe[i] = net[toes]
        base[i] = net[:6]
    return Replay(tau, passive, net_toe, base)
