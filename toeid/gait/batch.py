"""Forward kinematics of a whole trajectory at once (NumPy, vectorised over samples).

Per-sample Pinocchio calls from Python cost ~50 µs of interpreter overhead each once
every link's pose, velocity and acceleration are read back. For the models toeid builds
(free-flyer root, revolute joints about x, y, z or a fixed unit axis) the recursion is
short enough to run over all samples at once, with the joint placements, axes and
inertias taken from the Pinocchio model. Everything is in world-aligned axes at each
joint's origin; the tests check it against Pinocchio's own per-sample results.

Recursion for joint j with parent p, placement (R_pl, t_pl) and unit axis u:

    R_j = R_p·R_pl·Rot(u, q_j)            p_j = p_p + R_p·t_pl       a_j = R_p·R_pl·u
    ω_j = ω_p + a_j·q̇_j                   v_j = v_p + ω_p × (p_j − p_p)
    ω̇_j = ω̇_p + a_j·q̈_j + ω_p × a_j·q̇_j   v̇_j = v̇_p + ω̇_p × r + ω_p × (ω_p × r)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.robot.frames import FrameMotion

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["BatchKinematics", "batch_kinematics", "cross_rows", "point_motion", "supports_batch"]

F64 = NDArray[np.float64]

_AXES = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
}


@dataclass(frozen=True)
class BatchKinematics:
    """Joint frames along a trajectory; index 0 (the universe) is the world.

    Attributes:
        rot: (N, J, 3, 3) orientation. pos: (N, J, 3) origin [m].
        omega: (N, J, 3) angular velocity [rad/s]. vel: (N, J, 3) origin velocity [m/s].
        alpha: (N, J, 3) angular acceleration [rad/s²].
        acc: (N, J, 3) classical acceleration of the origin [m/s²].
        axis: (N, J, 3) world joint axis (zero for the root).
    """

    rot: F64
    pos: F64
    omega: F64
    vel: F64
    alpha: F64
    acc: F64
    axis: F64


def _joint_axis(joint: pin.JointModel) -> tuple[float, float, float] | None:
    name = joint.shortname()
    if name in _AXES:
        return _AXES[name]
    if name == "JointModelRevoluteUnaligned":
        axis = np.asarray(joint.extract().axis, dtype=float)
        return (float(axis[0]), float(axis[1]), float(axis[2]))
    return None


def supports_batch(model: pin.Model) -> bool:
    """Whether :func:`batch_kinematics` handles every joint of ``model``."""
    for j in range(1, model.njoints):
        name = model.joints[j].shortname()
        if j == 1 and name == "JointModelFreeFlyer":
            continue
        if model.parents[j] == 0 or _joint_axis(model.joints[j]) is None:
            return False
    return bool(model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer")


def _rodrigues(axis: F64, angle: F64) -> F64:
    """(N, 3, 3) rotations about one unit axis by (N,) angles."""
    c, s = np.cos(angle), np.sin(angle)
    for k in range(3):
        if axis[k] == 1.0:
            i, j = (k + 1) % 3, (k + 2) % 3
            out = np.zeros((angle.size, 3, 3))
            out[:, k, k] = 1.0
            out[:, i, i], out[:, i, j], out[:, j, i], out[:, j, j] = c, -s, s, c
            return out
    x, y, z = axis
    skew = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    s3, c3 = s[:, None, None], c[:, None, None]
    return np.asarray(np.eye(3) + s3 * skew + (1.0 - c3) * (skew @ skew), dtype=np.float64)


def _rotate(r: F64, axis: F64, angle: F64) -> F64:
    """``r · Rot(axis, angle)`` for (N, 3, 3) ``r``; column arithmetic for x, y, z axes."""
    for k in range(3):
        if axis[k] == 1.0:
            i, j = (k + 1) % 3, (k + 2) % 3
            c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
            out = np.empty_like(r) if r.flags.writeable else np.empty(r.shape)
            ci, cj = r[:, :, i], r[:, :, j]
            out[:, :, k] = r[:, :, k]
            out[:, :, i] = c * ci + s * cj
            out[:, :, j] = c * cj - s * ci
            return out
    return np.asarray(r @ _rodrigues(axis, angle), dtype=np.float64)


def _quat_to_rot(quat: F64) -> F64:
    x, y, z, w = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    r = np.empty((quat.shape[0], 3, 3))
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - z * w)
    r[:, 0, 2] = 2 * (x * z + y * w)
    r[:, 1, 0] = 2 * (x * y + z * w)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - x * w)
    r[:, 2, 0] = 2 * (x * z - y * w)
    r[:, 2, 1] = 2 * (y * z + x * w)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def batch_kinematics(
    model: pin.Model, q: F64, v: F64, a: F64, *, poses: BatchKinematics | None = None
) -> BatchKinematics:
    """Poses, velocities and classical accelerations of every joint frame.

    Args:
        model: A Pinocchio model accepted by :func:`supports_batch`.
        q: (N, nq) configurations.
        v: (N, nv) velocities (free-flyer twist in the base frame, Pinocchio's).
        a: (N, nv) accelerations (free-flyer spatial acceleration in the base frame).
        poses: An earlier result for the same ``q``: its orientations, origins and axes
            are reused, only the rates are computed.

    Returns:
        The joint frames.

    Raises:
        ValueError: A joint type this recursion does not handle.
    """
    if not supports_batch(model):
        raise ValueError("batch kinematics needs a free-flyer root and revolute joints")
    n, nj = q.shape[0], model.njoints
    # Joint-major storage, (J, N, 3): each joint's rows are contiguous while the
    # recursion reads and writes them; the result is the (N, J, 3) view of it.
    omega, vel, alpha, acc = (np.zeros((nj, n, 3)) for _ in range(4))
    if poses is None:
        rot = np.empty((nj, n, 3, 3))
        rot[0] = np.eye(3)
        pos, axis_w = np.zeros((nj, n, 3)), np.zeros((nj, n, 3))
    else:
        rot, pos, axis_w = (np.swapaxes(x, 0, 1) for x in (poses.rot, poses.pos, poses.axis))
    # root: free flyer
    r_b = _quat_to_rot(q[:, 3:7]) if poses is None else rot[1]
    w_l = v[:, 3:6]
    if poses is None:
        rot[1] = r_b
        pos[1] = q[:, 0:3]
    omega[1] = _apply(r_b, w_l)
    vel[1] = _apply(r_b, v[:, 0:3])
    alpha[1] = _apply(r_b, a[:, 3:6])
    acc[1] = _apply(r_b, a[:, 0:3] + cross_rows(w_l, v[:, 0:3]))
    for j in range(2, nj):
        p = model.parents[j]
        joint = model.joints[j]
        iq, iv = joint.idx_q, joint.idx_v
        if poses is None:
            u = np.asarray(_joint_axis(joint))
            placement = model.jointPlacements[j]
            r_pl = np.asarray(placement.rotation)
            t_pl = np.asarray(placement.translation)
            r_parent = rot[p] if np.array_equal(r_pl, np.eye(3)) else rot[p] @ r_pl
            rot[j] = _rotate(r_parent, u, q[:, iq])
            r = rot[p] @ t_pl
            pos[j] = pos[p] + r
            aw = r_parent @ u
            axis_w[j] = aw
        else:
            r = pos[j] - pos[p]
            aw = axis_w[j]
        qd, qdd = v[:, iv, None], a[:, iv, None]
        wp, ap = omega[p], alpha[p]
        omega[j] = wp + aw * qd
        vel[j] = vel[p] + cross_rows(wp, r)
        alpha[j] = ap + aw * qdd + cross_rows(wp, aw * qd)
        acc[j] = acc[p] + cross_rows(ap, r) + cross_rows(wp, cross_rows(wp, r))
    w_s, v_s, al_s, ac_s = (np.swapaxes(x, 0, 1) for x in (omega, vel, alpha, acc))
    if poses is not None:
        return BatchKinematics(poses.rot, poses.pos, w_s, v_s, al_s, ac_s, poses.axis)
    return BatchKinematics(
        np.swapaxes(rot, 0, 1),
        np.swapaxes(pos, 0, 1),
        w_s,
        v_s,
        al_s,
        ac_s,
        np.swapaxes(axis_w, 0, 1),
    )


def _apply(r: F64, x: F64) -> F64:
    return np.asarray((r @ x[..., None])[..., 0], dtype=np.float64)


def cross_rows(a: F64, b: F64) -> F64:
    """Row-wise cross product of (…, 3) arrays (faster than np.cross for small rows).

    The same products and differences in the same order as ``np.cross``, so the same
    values, without its axis moves and temporaries.
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def point_motion(kin: BatchKinematics, joint: int, offset: F64) -> FrameMotion:
    """A point fixed to a joint's body: its motion, with the body's rotation and rates.

    Args:
        kin: Joint frames.
        joint: Joint index.
        offset: (3,) the point in the joint frame [m].

    Returns:
        The point's position, velocity and classical acceleration (N, 3), the body's
        rotation (N, 3, 3) and its ω, ω̇ (N, 3), in world axes.
    """
    rot = kin.rot[:, joint]
    r = rot @ offset
    w, wd = kin.omega[:, joint], kin.alpha[:, joint]
    return FrameMotion(
        position=kin.pos[:, joint] + r,
        rotation=rot,
        velocity=kin.vel[:, joint] + cross_rows(w, r),
        angular_velocity=w,
        acceleration=kin.acc[:, joint] + cross_rows(wd, r) + cross_rows(w, cross_rows(w, r)),
        angular_acceleration=wd,
    )
