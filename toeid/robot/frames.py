"""Forward kinematics with Pinocchio: world poses and motions of frames along a trajectory."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toeid.errors import ModelError
from toeid.robot.model import SIDES, Robot

__all__ = ["FrameMotion", "foot_poses", "frame_motion", "frame_poses"]

F64 = NDArray[np.float64]


def frame_poses(robot: Robot, q: ArrayLike, names: Sequence[str]) -> dict[str, tuple[F64, F64]]:
    """World poses of frames along a trajectory.

    Args:
        robot: The robot.
        q: Configurations, shape (nq,) or (N, nq).
        names: Frame names (e.g. ``robot.frames["r"]["sole"]``).

    Returns:
        ``name -> (position (N, 3) [m], rotation (N, 3, 3))``.
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    qa = np.atleast_2d(np.asarray(q, dtype=np.float64))
    ids = [_frame_id(robot, n) for n in names]
    pos = {n: np.empty((qa.shape[0], 3)) for n in names}
    rot = {n: np.empty((qa.shape[0], 3, 3)) for n in names}
    for i, qi in enumerate(qa):
        pin.forwardKinematics(model, data, qi)
        for n, fid in zip(names, ids, strict=True):
            m = pin.updateFramePlacement(model, data, fid)
            pos[n][i] = m.translation
            rot[n][i] = m.rotation
    return {n: (pos[n], rot[n]) for n in names}


def foot_poses(robot: Robot, q: ArrayLike, side: str) -> dict[str, tuple[F64, F64]]:
    """World poses of one foot's frames (sole, toe, heel, tip, toe_joint, ankle).

    Args:
        robot: The robot.
        q: Configurations, shape (nq,) or (N, nq).
        side: ``"r"`` or ``"l"``.

    Returns:
        ``key -> (position (N, 3) [m], rotation (N, 3, 3))`` with the keys of
        ``robot.frames[side]``.
    """
    names = robot.frames[side]
    poses = frame_poses(robot, q, list(names.values()))
    return {key: poses[name] for key, name in names.items()}


class FrameMotion(NamedTuple):
    """Motion of a frame along a trajectory, in world-aligned axes.

    Attributes:
        position: Origin in [m], (N, 3).
        rotation: Orientation, (N, 3, 3).
        velocity: Origin velocity in [m/s], (N, 3).
        angular_velocity: In [rad/s], (N, 3).
        acceleration: Classical (second time derivative of ``position``) in [m/s²], (N, 3).
        angular_acceleration: In [rad/s²], (N, 3).
    """

    position: F64
    rotation: F64
    velocity: F64
    angular_velocity: F64
    acceleration: F64
    angular_acceleration: F64


def frame_motion(
    robot: Robot, q: ArrayLike, v: ArrayLike, a: ArrayLike, names: Sequence[str]
) -> dict[str, FrameMotion]:
    """Positions, velocities and classical accelerations of frames along a trajectory.

    Used for the toe pivot's acceleration and the sole's pitch rate in Eq. 9.

    Args:
        robot: The robot.
        q: Configurations, (N, nq).
        v: Velocities, (N, nv).
        a: Accelerations, (N, nv).
        names: Frame names.

    Returns:
        ``name -> FrameMotion`` in world-aligned axes (Pinocchio LOCAL_WORLD_ALIGNED).
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    qa, va, aa = (np.atleast_2d(np.asarray(x, dtype=np.float64)) for x in (q, v, a))
    n = qa.shape[0]
    ids = [_frame_id(robot, name) for name in names]
    buf: dict[str, list[F64]] = {
        name: [np.empty((n, 3)), np.empty((n, 3, 3))] + [np.empty((n, 3)) for _ in range(4)]
        for name in names
    }
    ref = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for i in range(n):
        pin.forwardKinematics(model, data, qa[i], va[i], aa[i])
        for name, fid in zip(names, ids, strict=True):
            m = pin.updateFramePlacement(model, data, fid)
            vel = pin.getFrameVelocity(model, data, fid, ref)
            acc = pin.getFrameClassicalAcceleration(model, data, fid, ref)
            b = buf[name]
            b[0][i], b[1][i] = m.translation, m.rotation
            b[2][i], b[3][i] = vel.linear, vel.angular
            b[4][i], b[5][i] = acc.linear, acc.angular
    return {name: FrameMotion(*buf[name]) for name in names}


def _frame_id(robot: Robot, name: str) -> int:
    if not robot.model.existFrame(name):
        have = ", ".join(sorted(robot.frames[s][k] for s in SIDES for k in robot.frames[s]))
        raise ModelError(f"robot {robot.name!r} has no frame {name!r}; contact frames: {have}")
    return int(robot.model.getFrameId(name))
