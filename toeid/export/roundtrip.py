"""Exported models run in MuJoCo: the simulations that check an export against its inputs.

Each function takes an exported MJCF text, reduces it to the experiment (every other
joint removed so the rest of the robot is welded to the world, gravity and contacts
off where the experiment says so) and returns what a bench or a camera would record.
They are the known-answer problems of ``tests/test_export_roundtrip.py`` and
``benchmarks/bench_export.py``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ModelError

__all__ = [
    "DriveRecord",
    "Replay",
    "ToeRecord",
    "chirp_sine_torque",
    "drive_joint",
    "isolate_joint",
    "mujoco_state",
    "release_toe",
    "replay_inverse",
]

F64 = NDArray[np.float64]


def isolate_joint(xml: str, joint: str) -> Any:
    """An exported model with every joint but ``joint`` removed (the rest welded in place).

    Actuators of removed joints and keyframes go too; the remaining actuator keeps its
    force range.

    Args:
        xml: Exported MJCF text.
        joint: The joint to keep.

    Returns:
        The ``mujoco.MjSpec``, not compiled.

    Raises:
        ModelError: No such joint.
    """
    import mujoco

    spec = mujoco.MjSpec.from_string(xml)
    names = [j.name for j in spec.joints]
    if joint not in names:
        raise ModelError(f"the export has no joint {joint!r}; joints: {', '.join(names)}")
    for key in list(spec.keys):
        spec.delete(key)
    for act in list(spec.actuators):
        if act.target != joint:
            spec.delete(act)
    for j in list(spec.joints):
        if j.name != joint:
            spec.delete(j)
    return spec


def _joint_inertia(model: Any, data: Any) -> float:
    """The 1×1 joint-space inertia of a one-dof model (armature included) [kg·m²]."""
    import mujoco

    dense = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, dense)
    return float(dense[0, 0])


@dataclass(frozen=True)
class ToeRecord:
    """A simulated toe release sampled like a camera.

    Attributes:
        t: Sample times in [s], shape (N,); the release is at ``release_time``.
        angle: Toe angle in toeid's convention in [rad], shape (N,).
        release_time: End of the hold in [s].
        inertia: The toe link's moment of inertia about the joint in the model [kg·m²].
    """

    t: F64
    angle: F64
    release_time: float
    inertia: float


def release_toe(
    xml: str,
    joint: str = "r_toe",
    *,
    axis_sign: float = 1.0,
    hold_deg: float = 10.0,
    hold_s: float = 0.5,
    duration: float = 5.0,
    rate: float = 240.0,
    substeps: int = 40,
    integrator: str = "RK4",
) -> ToeRecord:
    """Hold the toe ``hold_deg`` from its spring's rest, let go with gravity off, sample it.

    Args:
        xml: Exported MJCF text.
        joint: The toe joint; the foot and the rest of the robot are welded in place.
        axis_sign: The toe's joint axis against toeid's +y (the export's ``axis_sign``).
        hold_deg: Deflection from the rest angle in toeid's convention [deg].
        hold_s: Time held before the release [s].
        duration: Record length [s].
        rate: Sampling rate [Hz] (a camera's frame rate).
        substeps: Integration steps per sample (timestep = 1 / (rate·substeps)).
        integrator: ``RK4`` or ``implicit``.

    Returns:
        The record.
    """
    import mujoco

    spec = isolate_joint(xml, joint)
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    spec.option.timestep = 1.0 / (rate * substeps)
    spec.option.integrator = {
        "RK4": mujoco.mjtIntegrator.mjINT_RK4,
        "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    }[integrator]
    model = spec.compile()
    data = mujoco.MjData(model)
    ref = float(model.qpos_spring[0])
    data.qpos[0] = ref + axis_sign * math.radians(hold_deg)
    mujoco.mj_forward(model, data)
    inertia = _joint_inertia(model, data)
    n_hold = round(hold_s * rate)
    n = round(duration * rate)
    angle = np.empty(n)
    angle[:n_hold] = data.qpos[0]
    for i in range(n_hold, n):
        angle[i] = data.qpos[0]
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    return ToeRecord(np.arange(n) / rate, axis_sign * angle, n_hold / rate, inertia)


def chirp_sine_torque(
    amplitude: float,
    *,
    f0: float = 0.1,
    f1: float = 2.0,
    sine_hz: float = 0.35,
    period: float = 12.0,
) -> Callable[[float], float]:
    """A linear chirp from ``f0`` to ``f1`` over ``period`` plus a slower sine, in [N·m].

    The chirp excites the inertia at its high end and the viscous term at its low end;
    the sine adds long sweeps at steady speed that separate Coulomb from viscous friction.
    """

    def torque(t: float) -> float:
        phase = 2 * math.pi * (f0 * t + 0.5 * (f1 - f0) / period * t * t)
        return amplitude * (0.6 * math.sin(phase) + 0.4 * math.sin(2 * math.pi * sine_hz * t))

    return torque


@dataclass(frozen=True)
class DriveRecord:
    """A joint driven by a known torque, recorded like a bench log.

    Attributes:
        t: Sample times in [s], shape (N,).
        angle: Joint angle in [rad], shape (N,).
        velocity: Joint rate in [rad/s], shape (N,).
        torque: Applied motor torque in [N·m], shape (N,).
        friction: MuJoCo's friction-loss constraint force on the joint in [N·m], (N,).
        link_inertia: Inertia of the links the joint moves, about its axis [kg·m²] (the
            joint-space inertia minus the armature).
        armature: The joint's armature [kg·m²].
    """

    t: F64
    angle: F64
    velocity: F64
    torque: F64
    friction: F64
    link_inertia: float
    armature: float


def drive_joint(
    xml: str,
    joint: str,
    torque: Callable[[float], float],
    *,
    duration: float = 12.0,
    rate: float = 500.0,
    link_mass_scale: float = 1e-9,
    solver: dict[str, Any] | None = None,
) -> DriveRecord:
    """Drive one exported joint with a torque profile on a fixed base; log it.

    The rest of the robot is welded in place, gravity, contacts and joint limits are off,
    and the masses of the links the joint moves are scaled by ``link_mass_scale`` so
    that the recorded dynamics are the transmission's alone (the remaining link
    inertia is returned). The model's own solver settings apply unless ``solver`` names
    others (``noslip_iterations``, ``impratio``, ``solref_friction``, ``timestep``,
    ``integrator``).

    Args:
        xml: Exported MJCF text.
        joint: An actuated joint.
        torque: Motor torque [N·m] as a function of time [s].
        duration: Record length [s].
        rate: Logging rate [Hz]; must divide the simulation rate.
        link_mass_scale: Factor on the masses and inertias the joint moves.
        solver: Overrides of the export's settings.

    Returns:
        The record.

    Raises:
        ModelError: The logging rate does not divide the simulation rate.
    """
    import mujoco

    spec = isolate_joint(xml, joint)
    opts = dict(solver or {})
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.disableflags |= (
        mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_LIMIT
    )
    if "solref_friction" in opts:
        spec.joint(joint).solref_friction = list(opts.pop("solref_friction"))
    for name, value in opts.items():
        setattr(spec.option, name, value)
    body = spec.joint(joint).parent
    stack = [body]
    while stack:
        b = stack.pop()
        b.mass *= link_mass_scale
        b.fullinertia = list(np.asarray(b.fullinertia) * link_mass_scale)
        b.inertia = list(np.asarray(b.inertia) * link_mass_scale)
        stack.extend(b.bodies)
    for act in spec.actuators:
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
    model = spec.compile()
    data = mujoco.MjData(model)
    dt = float(model.opt.timestep)
    sub = round(1.0 / (rate * dt))
    if not math.isclose(sub * rate * dt, 1.0, rel_tol=1e-9):
        raise ModelError(f"logging rate {rate} Hz does not divide the simulation rate {1 / dt} Hz")
    n = round(duration * rate)
    out = np.empty((n, 5))
    mujoco.mj_forward(model, data)
    armature = float(model.dof_armature[0])
    link = _joint_inertia(model, data) - armature
    for i in range(n):
        tau = torque(data.time)
        data.ctrl[0] = tau
        mujoco.mj_forward(model, data)
        out[i] = (data.time, data.qpos[0], data.qvel[0], tau, data.qfrc_constraint[0])
        for _ in range(sub):
            data.ctrl[0] = torque(data.time)
            mujoco.mj_step(model, data)
    cols = [out[:, k].copy() for k in range(5)]
    return DriveRecord(cols[0], cols[1], cols[2], cols[3], cols[4], link, armature)


def mujoco_state(model: Any, robot: Any, q: Any, v: Any, a: Any) -> tuple[F64, F64, F64]:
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
    robot: Any,
    traj: Any,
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


def render_toe_clip(
    xml: str,
    record: ToeRecord,
    path: Any,
    joint: str = "r_toe",
    *,
    axis_sign: float = 1.0,
    size: tuple[int, int] = (320, 240),
    marker_radius: float = 0.003,
) -> dict[str, Any]:
    """Film a simulated toe release with MuJoCo's offscreen renderer, as ``toeid video`` sees it.

    Two white markers are put on the toe link (at 20 mm and 62 mm from the joint, on its
    side facing the camera); a camera looks along +y at the toe, so the marker line's
    image angle follows the toe angle. Only the markers are drawn, on a black background.
    Needs an OpenGL backend (``MUJOCO_GL=egl`` or ``osmesa``).

    Args:
        xml: Exported MJCF text.
        record: From :func:`release_toe` on the same export and joint.
        path: Output ``.mp4`` (H.264, lossless luma, at the record's rate).
        joint: The toe joint.
        axis_sign: The toe's joint axis against toeid's +y.
        size: (width, height) [px].
        marker_radius: Marker radius [m].

    Returns:
        ``fps``, ``frames`` and the camera distance [m].
    """
    from fractions import Fraction

    import av
    import mujoco

    spec = isolate_joint(xml, joint)
    for geom in spec.geoms:
        geom.group = 0
    toe = spec.joint(joint).parent
    group = 5
    for x in (0.020, 0.062):
        toe.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[marker_radius, 0.0, 0.0],
            pos=[x, -0.085, 0.004],
            rgba=[1.0, 1.0, 1.0, 1.0],
            contype=0,
            conaffinity=0,
            group=group,
            mass=0.0,
        )
    model0 = spec.compile()
    data0 = mujoco.MjData(model0)
    mujoco.mj_forward(model0, data0)
    centre = data0.xpos[model0.body(toe.name).id] + np.array([0.035, 0.0, 0.0])
    distance = 0.16
    spec.worldbody.add_camera(
        name="side", pos=list(centre - [0.0, distance, 0.0]), xyaxes=[1, 0, 0, 0, 0, 1], fovy=45
    )
    for light in spec.lights:
        light.active = False
    model = spec.compile()
    model.vis.quality.offsamples = 0  # no multisampling: software GL is slow with it
    model.vis.headlight.ambient = [1.0, 1.0, 1.0]
    model.vis.headlight.diffuse = [0.0, 0.0, 0.0]
    model.vis.headlight.specular = [0.0, 0.0, 0.0]
    data = mujoco.MjData(model)
    option = mujoco.MjvOption()
    option.geomgroup[:] = 0
    option.geomgroup[group] = 1
    w, h = size
    fps = round(1.0 / float(record.t[1] - record.t[0]))
    renderer = mujoco.Renderer(model, height=h, width=w)
    flags = mujoco.mjtRndFlag
    for flag in (flags.mjRND_SHADOW, flags.mjRND_REFLECTION, flags.mjRND_SKYBOX):
        renderer.scene.flags[flag] = False
    container = av.open(str(path), mode="w")
    try:
        stream = container.add_stream("libx264", rate=fps)
        stream.width, stream.height = w, h
        stream.pix_fmt = "yuv444p"
        stream.options = {"qp": "0"}
        stream.codec_context.time_base = Fraction(1, fps)
        for i, angle in enumerate(record.angle):
            data.qpos[0] = axis_sign * angle
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            renderer.update_scene(data, camera="side", scene_option=option)
            frame = av.VideoFrame.from_ndarray(renderer.render(), format="rgb24")
            frame.pts = i
            for packet in stream.encode(frame):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    finally:
        container.close()
        renderer.close()
    return {"fps": fps, "frames": len(record.angle), "distance_m": distance}
