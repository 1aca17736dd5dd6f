"""Exported models run in MuJoCo: the simulations that check an export against its inputs.

Each function takes an exported MJCF text, reduces it to the experiment (every other
joint removed so the rest of the robot is welded to the world, gravity and contacts
off where the experiment says so) and returns what a bench or a camera would record.
They are the known-answer problems of ``tests/test_export_roundtrip.py`` and
``benchmarks/bench_export.py``; :mod:`toeid.export.replay` replays a whole walk and
:mod:`toeid.export.film` films a toe release.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ModelError

if TYPE_CHECKING:
    import mujoco

__all__ = [
    "DriveRecord",
    "ToeRecord",
    "chirp_sine_torque",
    "drive_joint",
    "isolate_joint",
    "release_toe",
]

F64 = NDArray[np.float64]


def isolate_joint(xml: str, joint: str) -> mujoco.MjSpec:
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


def _joint_inertia(model: mujoco.MjModel, data: mujoco.MjData) -> float:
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
