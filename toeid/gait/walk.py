"""Joint-space walk: leg IK over the task-space plan, toe angles, q, q̇, q̈.

Leg angles come from the robot's analytic IK at every sample. Joint velocities and
accelerations are not differentiated numerically: they solve the legs' Jacobian
equations with the splines' analytic task-space velocities and accelerations,
``J_leg·q̇_leg = V_foot − J_base·v_base`` and ``J_leg·q̈_leg = A_foot − (J̇·q̇)``, so
q, q̇, q̈ are consistent to round-off (as inverse dynamics needs).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.errors import KinematicsError, ModelError, ParameterError
from toeid.gait.params import GaitParams
from toeid.gait.plan import FootMotion, FootPoints, TaskPlan, plan_task_space
from toeid.gait.toe import PivotMotion, ToeModel, ToeTrajectory, simulate_toe
from toeid.gait.toe_step import check_toe_step
from toeid.robot import LEG_JOINTS, SIDES, Robot
from toeid.robot.params import ToeSpring

if TYPE_CHECKING:
    from toeid.gait.batch import BatchKinematics

__all__ = ["JointTrajectory", "foot_points", "solve_walk", "toe_angle_sweep"]

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class JointTrajectory:
    """The walk in joint space.

    Attributes:
        t: (N,) [s].
        q: (N, nq) Pinocchio configurations (free-flyer quaternion x, y, z, w).
        v: (N, nv) [m/s, rad/s]; base twist in the base frame (Pinocchio convention).
        a: (N, nv) [m/s², rad/s²].
        plan: The task-space plan.
        feet: Per side, the foot motion at the samples.
        toes: Per side, the toe trajectory (empty for rigid feet).
        poses: The joint poses along ``q`` from the vectorised kinematics, for reuse
            (``None`` when the model needed Pinocchio's per-sample path).
    """

    t: F64
    q: F64
    v: F64
    a: F64
    plan: TaskPlan
    feet: dict[str, FootMotion]
    toes: dict[str, ToeTrajectory]
    poses: BatchKinematics | None = None


def foot_points(robot: Robot) -> FootPoints:
    """The planner's foot points from a robot's foot geometry."""
    f = robot.foot
    return FootPoints(
        ankle_height=f.ankle_height,
        toe_joint=(f.ankle_to_toe_joint, -f.ankle_height),
        tip=(f.ankle_to_tip, -f.ankle_height),
        heel=(-f.ankle_to_heel, -f.ankle_height),
        sole_width=f.sole_width,
        has_toe=bool(robot.toe_joints),
    )


def _rot_y(b: F64) -> F64:
    c, s = np.cos(b), np.sin(b)
    r = np.zeros((b.size, 3, 3))
    r[:, 0, 0], r[:, 0, 2], r[:, 1, 1], r[:, 2, 0], r[:, 2, 2] = c, s, 1.0, -s, c
    return r


def _toe_model(robot: Robot) -> ToeModel:
    link = robot.toe_link
    g = float(np.linalg.norm(robot.model.gravity.linear))
    return ToeModel(
        inertia_about_joint=link.inertia_about_joint,
        mass=link.mass,
        com=(float(link.com[0]), float(link.com[2])),
        tip=(robot.foot.toe_length, 0.0),
        spring=ToeSpring(robot.toe_stiffness, robot.toe_damping, robot.toe_rest_angle),
        gravity=g,
    )


def _pivot_function(
    plan: TaskPlan, side: str, r_piv: tuple[float, float]
) -> Callable[[F64], PivotMotion]:
    """Toe axis motion (a point of the foot) and sole angle, in Eq. 9's convention."""

    def pivot(t: F64) -> PivotMotion:
        f = plan.foot_motion(side, t)
        b, bd, bdd = f.pitch, f.pitch_rate, f.pitch_acc
        c, s = np.cos(b), np.sin(b)
        ux, uz = c * r_piv[0] + s * r_piv[1], -s * r_piv[0] + c * r_piv[1]
        dux, duz = -s * r_piv[0] + c * r_piv[1], -c * r_piv[0] - s * r_piv[1]
        return PivotMotion(
            x=f.pos[:, 0] + ux,
            z=f.pos[:, 2] + uz,
            xd=f.vel[:, 0] + dux * bd,
            zd=f.vel[:, 2] + duz * bd,
            xdd=f.acc[:, 0] - ux * bd**2 + dux * bdd,
            zdd=f.acc[:, 2] - uz * bd**2 + duz * bdd,
            qf=-b,
            qfd=-bd,
            qfdd=-bdd,
        )

    return pivot


def _pivot_scalar(plan: TaskPlan, side: str, off: F64) -> Callable[[float], tuple[float, ...]]:
    rx, rz = float(off[0]), float(off[2])

    def at(t: float) -> tuple[float, ...]:
        x, z, xd, zd, xdd, zdd, b, bd, bdd = plan.foot_state(side, t)
        c, s = math.cos(b), math.sin(b)
        ux, uz = c * rx + s * rz, -s * rx + c * rz
        dux, duz = -s * rx + c * rz, -c * rx - s * rz
        return (
            x + ux,
            z + uz,
            xd + dux * bd,
            zd + duz * bd,
            xdd - ux * bd**2 + dux * bdd,
            zdd - uz * bd**2 + duz * bdd,
            -b,
            -bd,
            -bdd,
        )

    return at


def _check_heel_off(robot: Robot, gait: GaitParams) -> None:
    """A heel-off bends the toe by −Q_fb; refuse before planning if it cannot."""
    for name in robot.toe_joints:
        lim = robot.limits[name]
        bend = -gait.heel_off
        if bend < lim.lower:
            raise KinematicsError(
                f"heel_off_deg = {gait.heel_off_deg:g}° bends {name} to {math.degrees(bend):.1f}°, "
                f"below its lower limit {math.degrees(lim.lower):.1f}°; lower heel_off_deg or "
                "widen the toe range in the robot file",
                leg=name.split("_", 1)[0],
                joint=name,
                value=bend,
                limit=lim.lower,
            )


def _check_feet_apart(robot: Robot, gait: GaitParams) -> None:
    """Refuse ankles closer than the soles are wide: the swing foot would pass through the other."""
    width = robot.foot.sole_width
    if gait.ankle_spacing < width:
        raise ParameterError(
            f"ankle_spacing = {gait.ankle_spacing:g} m puts the ankles closer than the soles "
            f"are wide ({width:g} m, the robot file's foot.sole_width): the feet would overlap; "
            f"give ankle_spacing >= {width:g} m, or check the sole width",
            key="ankle_spacing",
        )


def solve_walk(robot: Robot, gait: GaitParams, *, dt: float | None = None) -> JointTrajectory:
    """Plan the walk and solve it in joint space (IK, toe angles, q̇, q̈).

    Args:
        robot: The robot.
        gait: Gait parameters.
        dt: Sampling step [s]; ``None`` takes the gait file's.

    Returns:
        The joint trajectory.

    Raises:
        KinematicsError: Unreachable ankle, singular knee or a joint out of its range
            (time, leg, joint, value and limit attached).
        ModelError: The robot lacks a joint the planner needs.
        ParameterError: A step too coarse for the passive toe
            (:func:`toeid.gait.toe_step.check_toe_step`).
    """
    from toeid.robot.kinematics import check_joint_ranges, configuration, solve_leg_ik

    step = gait.dt if dt is None else dt
    if not 0 < step <= gait.cycle_time / 20:
        raise KinematicsError(f"dt must lie in (0, {gait.cycle_time / 20:.3g}] s, got {step}")
    check_toe_step(robot, step)
    _check_heel_off(robot, gait)
    _check_feet_apart(robot, gait)
    plan = plan_task_space(gait, foot_points(robot))
    n = round(plan.duration / step) + 1
    t = np.arange(n, dtype=np.float64) * step
    pelvis = plan.pelvis(t)
    eye = np.broadcast_to(np.eye(3), (n, 3, 3))
    feet = {s: plan.foot_motion(s, t) for s in SIDES}
    legs = {
        s: solve_leg_ik(robot, s, pelvis.pos, eye, feet[s].pos, _rot_y(feet[s].pitch), t=t)
        for s in SIDES
    }
    toes: dict[str, ToeTrajectory] = {}
    toe_q: dict[str, F64] = {}
    toe_v: dict[str, F64] = {}
    toe_a: dict[str, F64] = {}
    if robot.toe_joints:
        model_toe = _toe_model(robot)

        def toe(s: str) -> ToeTrajectory:
            jid = robot.model.getJointId(f"{s}_toe")
            off = np.asarray(robot.model.jointPlacements[jid].translation)
            pivot = _pivot_function(plan, s, (float(off[0]), float(off[2])))
            ground = np.isin(feet[s].contact, ("sole", "toe"))
            return simulate_toe(model_toe, t, ground, pivot, _pivot_scalar(plan, s, off))

        for s in SIDES:
            toes[s] = toe(s)
        for s in SIDES:
            traj = toes[s]
            f = feet[s]
            toe_q[s] = -(traj.qt + f.pitch)
            toe_v[s] = -(traj.qtd + f.pitch_rate)
            toe_a[s] = -(traj.qtdd + f.pitch_acc)
        names = [f"{s}_toe" for s in SIDES]
        check_joint_ranges(robot, names, np.stack([toe_q[s] for s in SIDES], axis=1), t=t)
    q = configuration(robot, pelvis.pos, eye, legs, toe_q if toes else None)
    v, a, poses = _joint_rates(robot, q, pelvis.vel, pelvis.acc, feet, toe_v, toe_a, t)
    return JointTrajectory(t=t, q=q, v=v, a=a, plan=plan, feet=feet, toes=toes, poses=poses)


def _joint_rates(
    robot: Robot,
    q: F64,
    pelvis_vel: F64,
    pelvis_acc: F64,
    feet: dict[str, FootMotion],
    toe_v: dict[str, F64],
    toe_a: dict[str, F64],
    t: F64,
) -> tuple[F64, F64, BatchKinematics | None]:
    """Leg joint rates from the task-space rates through the leg Jacobians.

    ``J_leg·q̇_leg = V_ankle − V_ankle(q̇_leg = 0)`` and
    ``J_leg·q̈_leg = A_ankle − A_ankle(q̈_leg = 0)`` (the drift J̇·q̇ and base terms), with
    the ankle's twist and classical acceleration from the plan.

    Returns:
        q̇ and q̈ (N, nv), and the joint poses along ``q`` when the vectorised
        kinematics computed them (else ``None``).
    """
    from toeid.gait.batch import batch_kinematics, cross_rows, point_motion, supports_batch

    model = robot.model
    n = q.shape[0]
    v = np.zeros((n, model.nv))
    a = np.zeros((n, model.nv))
    # Level pelvis, no rotation: the base twist is the pelvis velocity.
    v[:, 0:3] = pelvis_vel
    a[:, 0:3] = pelvis_acc
    for s in toe_v:
        v[:, robot.v_index(f"{s}_toe")] = toe_v[s]
        a[:, robot.v_index(f"{s}_toe")] = toe_a[s]
    cols = {s: [robot.v_index(f"{s}_{j}") for j in LEG_JOINTS] for s in SIDES}
    target_v, target_a = {}, {}
    for s in SIDES:
        f = feet[s]
        w = np.zeros((n, 3))
        w[:, 1] = f.pitch_rate
        wd = np.zeros((n, 3))
        wd[:, 1] = f.pitch_acc
        target_v[s] = np.concatenate([f.vel, w], axis=1)
        target_a[s] = np.concatenate([f.acc, wd], axis=1)
    kin = None
    if not supports_batch(model):
        _joint_rates_pinocchio(robot, q, v, a, cols, target_v, target_a)
    else:
        frames = {s: model.frames[model.getFrameId(robot.frames[s]["ankle"])] for s in SIDES}
        kin = batch_kinematics(model, q, v, a)  # legs at rest: base-induced motion
        jacs = {}
        for s in SIDES:
            fr = frames[s]
            joint, off = int(fr.parentJoint), np.asarray(fr.placement.translation)
            ankle = point_motion(kin, joint, off)
            pos, vel, w = ankle.position, ankle.velocity, ankle.angular_velocity
            jac = np.empty((n, 6, 6))
            for k, name in enumerate(LEG_JOINTS):
                jid = model.getJointId(f"{s}_{name}")
                ax = kin.axis[:, jid]
                jac[:, 0:3, k] = cross_rows(ax, pos - kin.pos[:, jid])
                jac[:, 3:6, k] = ax
            jacs[s] = jac
            rhs = target_v[s] - np.concatenate([vel, w], axis=1)
            v[:, cols[s]] = np.linalg.solve(jac, rhs[..., None])[..., 0]
        drift = batch_kinematics(model, q, v, a, poses=kin)  # leg q̈ = 0: the drift
        for s in SIDES:
            fr = frames[s]
            ankle = point_motion(drift, int(fr.parentJoint), np.asarray(fr.placement.translation))
            acc, wd = ankle.acceleration, ankle.angular_acceleration
            rhs = target_a[s] - np.concatenate([acc, wd], axis=1)
            a[:, cols[s]] = np.linalg.solve(jacs[s], rhs[..., None])[..., 0]
    if not np.all(np.isfinite(v)) or not np.all(np.isfinite(a)):
        i = int(np.flatnonzero(~np.isfinite(v).all(axis=1) | ~np.isfinite(a).all(axis=1))[0])
        raise KinematicsError(f"t = {t[i]:.4f} s: singular leg Jacobian", time=float(t[i]))
    return v, a, kin


def _joint_rates_pinocchio(
    robot: Robot,
    q: F64,
    v: F64,
    a: F64,
    cols: dict[str, list[int]],
    target_v: dict[str, F64],
    target_a: dict[str, F64],
) -> None:
    """Per-sample Pinocchio version of the Jacobian solves (any joint type), in place."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    n = q.shape[0]
    ref = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    ankle = {s: model.getFrameId(robot.frames[s]["ankle"]) for s in SIDES}
    jacs = {s: np.empty((n, 6, 6)) for s in SIDES}
    base = {s: np.empty((n, 6, 6)) for s in SIDES}
    for i in range(n):
        pin.computeJointJacobians(model, data, q[i])
        for s in SIDES:
            jac = pin.getFrameJacobian(model, data, ankle[s], ref)
            jacs[s][i] = jac[:, cols[s]]
            base[s][i] = jac[:, 0:6]
    for s in SIDES:
        rhs = target_v[s] - np.einsum("nij,nj->ni", base[s], v[:, 0:6])
        v[:, cols[s]] = np.linalg.solve(jacs[s], rhs[..., None])[..., 0]
    drift = {s: np.empty((n, 6)) for s in SIDES}
    for i in range(n):
        pin.forwardKinematics(model, data, q[i], v[i], a[i])
        for s in SIDES:
            drift[s][i] = pin.getFrameClassicalAcceleration(model, data, ankle[s], ref).vector
    for s in SIDES:
        a[:, cols[s]] = np.linalg.solve(jacs[s], (target_a[s] - drift[s])[..., None])[..., 0]


def toe_angle_sweep(
    robot: Robot,
    gait: GaitParams,
    cases: list[tuple[float, float]],
    *,
    side: str = "r",
    dt: float | None = None,
) -> tuple[F64, dict[tuple[float, float], F64]]:
    """Toe angle over a walk for several springs and dampers (the paper's Fig. 10).

    Only the toe depends on K and C (the legs follow the plan), so this integrates
    Eq. 9 for each case without re-solving the legs.

    Args:
        robot: A robot with toes.
        gait: Gait parameters.
        cases: (K [N·m/rad], C [N·m·s/rad]) pairs.
        side: The foot.
        dt: Sampling step [s]; ``None`` takes the gait file's.

    Returns:
        Times (N,) [s] and, per case, the URDF toe angle (N,) [rad].

    Raises:
        ModelError: The robot has rigid feet.
    """
    if not robot.toe_joints:
        raise ModelError(f"robot {robot.name!r} has rigid feet; a toe sweep needs toe joints")
    step = gait.dt if dt is None else dt
    plan = plan_task_space(gait, foot_points(robot))
    n = round(plan.duration / step) + 1
    t = np.arange(n, dtype=np.float64) * step
    f = plan.foot_motion(side, t)
    jid = robot.model.getJointId(f"{side}_toe")
    off = np.asarray(robot.model.jointPlacements[jid].translation)
    pivot = _pivot_function(plan, side, (float(off[0]), float(off[2])))
    at = _pivot_scalar(plan, side, off)
    ground = np.isin(f.contact, ("sole", "toe"))
    base = _toe_model(robot)
    out: dict[tuple[float, float], F64] = {}
    for k, c in cases:
        model = base.with_spring(k, c)
        traj = simulate_toe(model, t, ground, pivot, at)
        out[(k, c)] = -(traj.qt + f.pitch)
    return t, out
