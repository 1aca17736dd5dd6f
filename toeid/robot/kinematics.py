"""Analytic 6-DoF leg inverse kinematics and the configurations built from its angles.

The leg IK is the closed form of Kajita et al., *Introduction to Humanoid Robotics*
(Springer 2014), §2.5: the knee from the hip–ankle distance, ankle roll and pitch from the
hip position seen from the foot, then hip yaw, roll and pitch from the remaining rotation
``R = R_pelvisᵀ · R_foot · Rx(−q_ankle_roll) · Ry(−q_ankle_pitch − q_knee) = Rz·Rx·Ry``.
It is exact for legs whose hip axes cross on the yaw axis and whose ankle axes cross, which
:func:`toeid.robot.load_robot` checks. Everything is vectorised over samples. Forward
kinematics (frame poses and motions) is in :mod:`toeid.robot.frames`.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toeid.errors import KinematicsError
from toeid.robot.model import LEG_JOINTS, SIDES, Robot

__all__ = [
    "KNEE_SINGULAR_MARGIN",
    "check_joint_ranges",
    "configuration",
    "leg_angles",
    "sole_to_ankle",
    "solve_leg_ik",
]

logger = logging.getLogger(__name__)

KNEE_SINGULAR_MARGIN = 1e-3
"""Knee angles below this [rad] are reported as a (near-)singular stretched knee."""

_REACH_TOL = 1e-9  # [m] hip–ankle distance beyond the leg length still taken as reachable

F64 = NDArray[np.float64]


def _batch(x: ArrayLike, tail: tuple[int, ...], name: str) -> tuple[F64, bool]:
    a = np.asarray(x, dtype=np.float64)
    if a.shape == tail:
        return a[None], True
    if a.ndim != len(tail) + 1 or a.shape[1:] != tail:
        raise ValueError(f"{name} must have shape {tail} or (N, {', '.join(map(str, tail))})")
    return a, False


def _rot_x(angle: F64) -> F64:
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros((angle.shape[0], 3, 3))
    out[:, 0, 0] = 1.0
    out[:, 1, 1], out[:, 1, 2], out[:, 2, 1], out[:, 2, 2] = c, -s, s, c
    return out


def _rot_y(angle: F64) -> F64:
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros((angle.shape[0], 3, 3))
    out[:, 1, 1] = 1.0
    out[:, 0, 0], out[:, 0, 2], out[:, 2, 0], out[:, 2, 2] = c, s, -s, c
    return out


def _where(t: F64 | None, i: int) -> str:
    return f"t = {t[i]:.4f} s" if t is not None else f"sample {i}"


def solve_leg_ik(
    robot: Robot,
    side: str,
    pelvis_pos: ArrayLike,
    pelvis_rot: ArrayLike,
    ankle_pos: ArrayLike,
    ankle_rot: ArrayLike,
    *,
    t: ArrayLike | None = None,
    check_limits: bool = True,
    knee_margin: float = KNEE_SINGULAR_MARGIN,
    singular: Literal["raise", "warn"] = "raise",
) -> F64:
    """Joint angles of one leg that put its ankle at a pose (Kajita et al. 2014, §2.5).

    Args:
        robot: The robot (:func:`toeid.robot.load_robot`).
        side: ``"r"`` or ``"l"``.
        pelvis_pos: Pelvis (free-flyer) origin in the world, in [m], shape (3,) or (N, 3).
        pelvis_rot: Pelvis orientation, rotation matrix, shape (3, 3) or (N, 3, 3).
        ankle_pos: Ankle centre (ankle pitch/roll crossing) in the world, in [m].
        ankle_rot: Foot orientation (the sole's), rotation matrix.
        t: Sample times in [s], shape (N,), used in error messages only.
        check_limits: Check every angle against ``robot.limits``.
        knee_margin: Knee angles below this, in [rad], count as a singular stretched knee.
        singular: ``"raise"`` a :class:`KinematicsError` on a singular knee, or ``"warn"``
            (log one warning, keep the clamped solution).

    Returns:
        Angles in [rad] in :data:`LEG_JOINTS` order (hip_yaw, hip_roll, hip_pitch, knee,
        ankle_pitch, ankle_roll), shape (6,) or (N, 6) following the inputs.

    Raises:
        KinematicsError: An ankle out of reach (hip–ankle distance beyond thigh + shank or
            below |thigh − shank|), a singular knee, or an angle outside its range; the
            message and attributes give the time, leg, joint, value and limit.
        ValueError: ``side`` or an input shape is wrong.
    """
    if side not in SIDES:
        raise ValueError(f"side must be 'r' or 'l', got {side!r}")
    p_b, single_b = _batch(pelvis_pos, (3,), "pelvis_pos")
    r_b, _ = _batch(pelvis_rot, (3, 3), "pelvis_rot")
    p_a, single_a = _batch(ankle_pos, (3,), "ankle_pos")
    r_a, _ = _batch(ankle_rot, (3, 3), "ankle_rot")
    n = max(p_b.shape[0], r_b.shape[0], p_a.shape[0], r_a.shape[0])
    p_b, r_b, p_a, r_a = (np.broadcast_to(x, (n, *x.shape[1:])) for x in (p_b, r_b, p_a, r_a))
    times = None if t is None else np.broadcast_to(np.asarray(t, dtype=np.float64), (n,))
    leg = robot.legs[side]
    a_len, b_len = leg.thigh, leg.shank

    hip = p_b + np.einsum("nij,j->ni", r_b, leg.hip_offset)
    # Hip centre seen from the ankle, in the foot frame.
    r = np.einsum("nji,nj->ni", r_a, hip - p_a)
    dist = np.linalg.norm(r, axis=1)
    far = dist - (a_len + b_len)
    near = max(abs(a_len - b_len), 1e-6) - dist  # keeps the ankle off the hip centre
    bad = np.flatnonzero((far > _REACH_TOL) | (near > _REACH_TOL))
    if bad.size:
        i = int(bad[0])
        limit = a_len + b_len if far[i] > 0 else max(abs(a_len - b_len), 1e-6)
        kind = "beyond the leg length" if far[i] > 0 else "closer than the leg can fold"
        raise KinematicsError(
            f"{_where(times, i)}: {side} leg: ankle out of reach, hip–ankle distance "
            f"{dist[i]:.6f} m is {kind} {limit:.6f} m ({bad.size} samples); lower the "
            "pelvis or shorten the step",
            time=None if times is None else float(times[i]),
            leg=side,
            joint=f"{side}_knee",
            value=float(dist[i]),
            limit=float(limit),
        )
    c_knee = (dist**2 - a_len**2 - b_len**2) / (2.0 * a_len * b_len)
    knee = np.arccos(np.clip(c_knee, -1.0, 1.0))
    stretched = np.flatnonzero(knee < knee_margin)
    if stretched.size:
        i = int(stretched[0])
        message = (
            f"{_where(times, i)}: {side} leg: knee {knee[i]:.6f} rad is within {knee_margin} rad "
            f"of straight (singular; {stretched.size} samples); lower the pelvis (Z_pl) so the "
            "knee stays bent"
        )
        if singular == "raise":
            raise KinematicsError(
                message,
                time=None if times is None else float(times[i]),
                leg=side,
                joint=f"{side}_knee",
                value=float(knee[i]),
                limit=float(knee_margin),
            )
        logger.warning(message)
    sub = np.arcsin(np.clip(a_len / dist * np.sin(np.pi - knee), -1.0, 1.0))
    ankle_roll = np.arctan2(r[:, 1], r[:, 2])
    ankle_roll = np.where(ankle_roll > np.pi / 2, ankle_roll - np.pi, ankle_roll)
    ankle_roll = np.where(ankle_roll < -np.pi / 2, ankle_roll + np.pi, ankle_roll)
    sign_z = np.where(r[:, 2] >= 0, 1.0, -1.0)
    ankle_pitch = -np.arctan2(r[:, 0], sign_z * np.hypot(r[:, 1], r[:, 2])) - sub
    rest = np.einsum("nji,njk->nik", r_b, r_a)
    rest = rest @ _rot_x(-ankle_roll) @ _rot_y(-ankle_pitch - knee)
    hip_yaw = np.arctan2(-rest[:, 0, 1], rest[:, 1, 1])
    cz, sz = np.cos(hip_yaw), np.sin(hip_yaw)
    hip_roll = np.arctan2(rest[:, 2, 1], -rest[:, 0, 1] * sz + rest[:, 1, 1] * cz)
    hip_pitch = np.arctan2(-rest[:, 2, 0], rest[:, 2, 2])
    q = np.stack([hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll], axis=1)
    if check_limits:
        check_joint_ranges(robot, [f"{side}_{j}" for j in LEG_JOINTS], q, t=times)
    return q[0] if (single_b and single_a and n == 1) else q


def check_joint_ranges(
    robot: Robot,
    names: Sequence[str],
    values: ArrayLike,
    *,
    t: ArrayLike | None = None,
    tol: float = 1e-9,
) -> None:
    """Check joint angles against the robot's ranges (RoM).

    Args:
        robot: The robot.
        names: Joint names, one per column of ``values``.
        values: Angles in [rad], shape (len(names),) or (N, len(names)).
        t: Sample times in [s], shape (N,), for the message.
        tol: Slack in [rad] for round-off at a range end.

    Raises:
        KinematicsError: The first sample (earliest) outside a range, with time, leg,
            joint, value and limit.
    """
    v = np.atleast_2d(np.asarray(values, dtype=np.float64))
    times = None if t is None else np.broadcast_to(np.asarray(t, dtype=np.float64), (v.shape[0],))
    lower = np.array([robot.limits[n].lower for n in names])
    upper = np.array([robot.limits[n].upper for n in names])
    low, high = v < lower - tol, v > upper + tol
    bad = low | high
    if not bad.any():
        return
    rows = np.flatnonzero(bad.any(axis=1))
    i = int(rows[0])
    k = int(np.flatnonzero(bad[i])[0])
    name = names[k]
    limit = float(lower[k] if low[i, k] else upper[k])
    word = "below its lower" if low[i, k] else "above its upper"
    raise KinematicsError(
        f"{_where(times, i)}: {name.split('_', 1)[0]} leg: {name} = {v[i, k]:.4f} rad "
        f"({np.degrees(v[i, k]):.1f}°) is {word} limit {limit:.4f} rad "
        f"({np.degrees(limit):.1f}°) in {rows.size} samples; change the gait or the "
        "robot file's limits",
        time=None if times is None else float(times[i]),
        leg=name.split("_", 1)[0],
        joint=name,
        value=float(v[i, k]),
        limit=limit,
    )


def sole_to_ankle(robot: Robot, side: str, sole_pos: ArrayLike, sole_rot: ArrayLike) -> F64:
    """Ankle centre from a sole pose (the sole frame is rigidly fixed to the foot).

    Args:
        robot: The robot.
        side: ``"r"`` or ``"l"``.
        sole_pos: Sole frame origin in the world, in [m], shape (3,) or (N, 3).
        sole_rot: Foot orientation, shape (3, 3) or (N, 3, 3).

    Returns:
        Ankle centre in [m], same leading shape as ``sole_pos``.
    """
    pos = np.asarray(sole_pos, dtype=np.float64)
    rot = np.asarray(sole_rot, dtype=np.float64)
    offset = robot.legs[side].sole_offset
    return np.asarray(pos - np.einsum("...ij,j->...i", rot, offset), dtype=np.float64)


def leg_angles(robot: Robot, q: ArrayLike, side: str) -> F64:
    """The six leg angles of ``side`` from configurations, in :data:`LEG_JOINTS` order.

    Args:
        robot: The robot.
        q: Configurations, shape (nq,) or (N, nq).
        side: ``"r"`` or ``"l"``.

    Returns:
        Angles in [rad], shape (6,) or (N, 6).
    """
    qa = np.asarray(q, dtype=np.float64)
    idx = [robot.q_index(f"{side}_{j}") for j in LEG_JOINTS]
    return np.asarray(qa[..., idx], dtype=np.float64)


def configuration(
    robot: Robot,
    pelvis_pos: ArrayLike,
    pelvis_rot: ArrayLike,
    legs: Mapping[str, ArrayLike],
    toes: Mapping[str, ArrayLike] | None = None,
) -> F64:
    """Assemble Pinocchio configurations from a pelvis pose and joint angles.

    Args:
        robot: The robot.
        pelvis_pos: Pelvis origin in [m], shape (3,) or (N, 3).
        pelvis_rot: Pelvis orientation, shape (3, 3) or (N, 3, 3).
        legs: ``side -> angles`` in [rad], shape (6,) or (N, 6), :data:`LEG_JOINTS` order.
        toes: ``side -> toe angle`` in [rad], shape () or (N,); missing toes (and all
            toes when ``None``) stay at the rest angle. Ignored for rigid feet.

    Returns:
        ``q``, shape (N, nq) (N = 1 for single inputs).
    """
    p, _ = _batch(pelvis_pos, (3,), "pelvis_pos")
    r, _ = _batch(pelvis_rot, (3, 3), "pelvis_rot")
    n = max(p.shape[0], r.shape[0], *(np.atleast_2d(np.asarray(v)).shape[0] for v in legs.values()))
    q = np.tile(robot.neutral(), (n, 1))
    q[:, 0:3] = np.broadcast_to(p, (n, 3))
    q[:, 3:7] = np.broadcast_to(_quaternions(r), (n, 4))  # x, y, z, w
    for side, angles in legs.items():
        a = np.atleast_2d(np.asarray(angles, dtype=np.float64))
        for k, j in enumerate(LEG_JOINTS):
            q[:, robot.q_index(f"{side}_{j}")] = a[:, k]
    if toes is not None and robot.toe_joints:
        for side, angle in toes.items():
            q[:, robot.q_index(f"{side}_toe")] = np.asarray(angle, dtype=np.float64)
    return q


def _quaternions(r: F64) -> F64:
    """(N, 4) unit quaternions (x, y, z, w) of rotation matrices (N, 3, 3).

    Shepperd's method, as SciPy's ``Rotation.from_matrix`` (the largest of the trace and
    the diagonal picks the formula), without importing SciPy for the rotations a
    planner makes; a matrix that is not orthonormal to 1e-12 or is left-handed goes to
    SciPy, which projects it onto the rotations or refuses it.
    """
    gram = r @ np.swapaxes(r, -1, -2)
    if not (np.all(np.abs(gram - np.eye(3)) <= 1e-12) and np.all(np.linalg.det(r) > 0)):
        from scipy.spatial.transform import Rotation

        return np.asarray(Rotation.from_matrix(r).as_quat(), dtype=np.float64)
    trace = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    choice = np.argmax(np.stack([r[:, 0, 0], r[:, 1, 1], r[:, 2, 2], trace], axis=1), axis=1)
    quat = np.empty((r.shape[0], 4))
    for i in range(3):
        m = choice == i
        j, k = (i + 1) % 3, (i + 2) % 3
        quat[m, i] = 1.0 - trace[m] + 2.0 * r[m, i, i]
        quat[m, j] = r[m, j, i] + r[m, i, j]
        quat[m, k] = r[m, k, i] + r[m, i, k]
        quat[m, 3] = r[m, k, j] - r[m, j, k]
    m = choice == 3
    quat[m, 0] = r[m, 2, 1] - r[m, 1, 2]
    quat[m, 1] = r[m, 0, 2] - r[m, 2, 0]
    quat[m, 2] = r[m, 1, 0] - r[m, 0, 1]
    quat[m, 3] = 1.0 + trace[m]
    return np.asarray(quat / np.linalg.norm(quat, axis=1, keepdims=True), dtype=np.float64)
