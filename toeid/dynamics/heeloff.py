"""Heel-off measures of one (K, C) point of the toe sweep, and the engine tasks behind it.

:func:`toeid.dynamics.sweep_toe` ships :class:`Shared` to its engine's workers once and
runs :func:`plan_batch` (plan the walk at a few (K, C)) and :func:`point_batch` (each
point's heel-off peaks and energy, paper §6.5) on them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NoReturn, TypeVar

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.trajectory import Trajectory
from toeid.errors import ParameterError, ToeidError

if TYPE_CHECKING:
    from toeid.gait.params import GaitParams
    from toeid.params.transmission import JointTransmission
    from toeid.robot import Robot

__all__ = [
    "Shared",
    "SweepPoint",
    "TaskResult",
    "evaluate_heel_off",
    "heel_off_mask",
    "only_results",
    "plan_batch",
    "point_batch",
    "reraise",
    "same_heel_off",
    "walk_for_sweep",
    "with_toe",
]

F64 = NDArray[np.float64]
_T = TypeVar("_T")


@dataclass(frozen=True, eq=False)
class SweepPoint:
    """One (K, C) point of the sweep.

    Attributes:
        stiffness: K [N·m/rad].
        damping: C [N·m·s/rad].
        joints: Joint → heel-off ``peak_torque`` [N·m], ``peak_power`` [W], ``energy`` [J].
        t: Time from the start of the first right heel-off (n,) [s].
        tau: Joint torques over that window (n, n_joints) [N·m].
        power: Joint powers over that window (n, n_joints) [W].
        infeasible_samples: Heel-off samples flagged infeasible.
    """

    stiffness: float
    damping: float
    joints: dict[str, dict[str, float]]
    t: F64
    tau: F64
    power: F64
    infeasible_samples: int


#: What an engine task returns: a planned walk or a point's heel-off measures.
TaskResult = Trajectory | SweepPoint


def walk_for_sweep(robot: Robot, gait: GaitParams) -> Trajectory:
    """The walk without the planner's ZMP/stability pass (the sweep needs q, v, a, contacts)."""
    from toeid.gait.support import phase_labels
    from toeid.gait.walk import solve_walk

    walk = solve_walk(robot, gait)
    contact = {s: np.asarray(walk.feet[s].contact).astype(str) for s in ("r", "l")}
    return Trajectory(
        walk.t, walk.q, walk.v, walk.a, contact, phase_labels(contact["r"], contact["l"])
    )


def heel_off_mask(traj: Trajectory) -> NDArray[np.bool_]:
    """(N,) samples of the right heel-off (right foot on its toe link); refused if none."""
    mask: NDArray[np.bool_] = np.asarray(traj.contact["r"]) == "toe"
    if not mask.any():
        raise ParameterError(
            "the gait has no right heel-off (right foot on its toe link); the sweep needs "
            "heel_off_deg > 0 and a robot with passive toes"
        )
    return mask


def evaluate_heel_off(
    robot: Robot,
    traj: Trajectory,
    mask: NDArray[np.bool_],
    mapping: dict[str, JointTransmission | None],
    ds_split: str,
    friction: float,
) -> SweepPoint:
    """Heel-off measures of one (K, C) point: only the heel-off samples are solved."""
    from toeid.dynamics.energy import sample_weights
    from toeid.dynamics.prediction import predict

    idx = np.flatnonzero(mask)
    sub = dataclasses.replace(
        traj,
        t=traj.t[idx],
        q=traj.q[idx],
        v=traj.v[idx],
        a=traj.a[idx],
        contact={s: traj.contact[s][idx] for s in ("r", "l")},
        phase=traj.phase[idx],
        zmp=None,
        stability_margin=None,
        toe_state={s: v[idx] for s, v in traj.toe_state.items()},
    )
    pred = predict(robot, sub, transmission_map=mapping, ds_split=ds_split, friction=friction)
    # Weights of the whole walk's time base, so the gaps between heel-offs add nothing.
    w = sample_weights(traj.t)[idx]
    tau, power = pred.tau, pred.power
    joints = {
        j: {
            "peak_torque": float(np.abs(tau[:, k]).max()),
            "peak_power": float(np.abs(power[:, k]).max()),
            "energy": float(w @ np.abs(power[:, k])),
        }
        for k, j in enumerate(pred.joints)
    }
    breaks = np.flatnonzero(np.diff(idx) > 1)
    stop = int(breaks[0]) + 1 if len(breaks) else len(idx)
    return SweepPoint(
        stiffness=float(robot.toe_stiffness),
        damping=float(robot.toe_damping),
        joints=joints,
        t=sub.t[:stop] - sub.t[0],
        tau=tau[:stop],
        power=power[:stop],
        infeasible_samples=int(pred.multibody.infeasible.sum()),
    )


@dataclass(frozen=True, eq=False)
class Shared:
    """What the engine ships to its workers once (they never open the robot file)."""

    robot: Robot
    gait: GaitParams
    mapping: dict[str, JointTransmission | None]
    ds_split: str
    friction: float
    traj: Trajectory | None = None  # the one plan every point re-solves, if it serves all


def with_toe(robot: Robot, stiffness: float, damping: float) -> Robot:
    """The robot with the toe's K [N·m/rad] and C [N·m·s/rad]."""
    return dataclasses.replace(robot, toe_stiffness=stiffness, toe_damping=damping)


def plan_batch(
    shared: Shared, batch: Sequence[tuple[int, tuple[float, float]]]
) -> list[tuple[int, TaskResult]]:
    """Engine task: plan the walk at each (K, C)."""
    return [(i, walk_for_sweep(with_toe(shared.robot, k, c), shared.gait)) for i, (k, c) in batch]


def point_batch(
    shared: Shared, batch: Sequence[tuple[int, tuple[float, float]]]
) -> list[tuple[int, TaskResult]]:
    """Engine task: heel-off measures at each (K, C), on the shared plan or re-planned."""
    out: list[tuple[int, TaskResult]] = []
    for i, (k, c) in batch:
        robot = with_toe(shared.robot, k, c)
        traj = shared.traj if shared.traj is not None else walk_for_sweep(robot, shared.gait)
        point = evaluate_heel_off(
            robot, traj, heel_off_mask(traj), shared.mapping, shared.ds_split, shared.friction
        )
        out.append((i, point))
    return out


def reraise(item: tuple[int, tuple[float, float]], err: BaseException) -> NoReturn:
    """A failed point fails the sweep (``toeid predict`` reports the first error)."""
    raise err


def same_heel_off(a: Trajectory, b: Trajectory) -> bool:
    """Whether two plans' heel-off samples agree to 1e-12 (then one plan serves every point)."""
    ma, mb = heel_off_mask(a), heel_off_mask(b)
    if not np.array_equal(ma, mb):
        return False
    return all(
        np.allclose(getattr(a, k)[ma], getattr(b, k)[mb], rtol=0.0, atol=1e-12)
        for k in ("q", "v", "a")
    )


def only_results(kind: type[_T], results: dict[int, TaskResult]) -> dict[int, _T]:
    """The engine's results, each checked to be of the kind its task returns."""
    out: dict[int, _T] = {}
    for i, value in results.items():
        if not isinstance(value, kind):
            raise ToeidError(f"sweep task {i} returned a {type(value).__name__}, not a {kind}")
        out[i] = value
    return out
