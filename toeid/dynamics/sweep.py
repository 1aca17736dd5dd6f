"""Parametric K–C sweep over the heel-off phase (paper §6.5, Figs. 15–18, Table IV).

For each (K, C) point the right leg's heel-off samples (right foot on its toe link) are
predicted: peak torque, peak power and energy per joint, and the first heel-off window's
time series for the plots. See :func:`sweep_toe` for when the walk is re-planned per
point (in parallel on the local cores) and when one plan serves every point.
"""

from __future__ import annotations

import dataclasses
import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.options import walk_seconds
from toeid.dynamics.trajectory import Trajectory
from toeid.errors import ParameterError, ToeidError

if TYPE_CHECKING:
    import pandas as pd

    from toeid.gait.params import GaitParams
    from toeid.params.transmission import JointTransmission
    from toeid.robot import Robot

__all__ = ["SweepPoint", "SweepResult", "sweep_toe"]

logger = logging.getLogger(__name__)

#: Relative change below which Table IV shows "–".
TREND_THRESHOLD = 0.02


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


@dataclass(frozen=True, eq=False)
class SweepResult:
    """The sweep and its Table IV-style summary.

    Attributes:
        joint_names: Joint order of the series.
        points: All points, K-major.
        base_stiffness: K of the toe file/robot [N·m/rad] (the C sweep is taken at the
            swept K nearest to it).
        base_damping: C of the toe file/robot [N·m·s/rad] (the K sweep is taken at the
            swept C nearest to it).
    """

    joint_names: tuple[str, ...]
    points: tuple[SweepPoint, ...]
    base_stiffness: float
    base_damping: float

    @property
    def stiffness(self) -> tuple[float, ...]:
        """Swept K values [N·m/rad]."""
        return tuple(sorted({p.stiffness for p in self.points}))

    @property
    def damping(self) -> tuple[float, ...]:
        """Swept C values [N·m·s/rad]."""
        return tuple(sorted({p.damping for p in self.points}))

    def point(self, stiffness: float, damping: float) -> SweepPoint:
        """The point at (K, C)."""
        for p in self.points:
            if p.stiffness == stiffness and p.damping == damping:
                return p
        raise KeyError((stiffness, damping))

    def line(self, vary: str) -> tuple[SweepPoint, ...]:
        """Points along K (at the C nearest the base) or along C (at the K nearest the base)."""
        if vary == "stiffness":
            c = min(self.damping, key=lambda x: abs(x - self.base_damping))
            return tuple(self.point(k, c) for k in self.stiffness)
        k = min(self.stiffness, key=lambda x: abs(x - self.base_stiffness))
        return tuple(self.point(k, c) for c in self.damping)

    def trends(self) -> dict[str, dict[str, dict[str, str]]]:
        """Table IV: joint → ``torque``/``power`` → ``K``/``C`` → ↑, ↓ or –.

        The arrow compares the heel-off peak at the largest swept value with the one at
        the smallest; changes under 2 % show –.
        """
        out: dict[str, dict[str, dict[str, str]]] = {
            j: {"torque": {}, "power": {}} for j in self.joint_names
        }
        for label, vary in (("K", "stiffness"), ("C", "damping")):
            pts = self.line(vary)
            for j in self.joint_names:
                for what, key in (("torque", "peak_torque"), ("power", "peak_power")):
                    lo, hi = pts[0].joints[j][key], pts[-1].joints[j][key]
                    change = (hi - lo) / lo if lo else 0.0
                    if len(pts) < 2 or abs(change) < TREND_THRESHOLD:
                        arrow = "–"
                    else:
                        arrow = "↑" if change > 0 else "↓"
                    out[j][what][label] = arrow
        return out

    def to_dict(self) -> dict[str, object]:
        """Plain content for ``summary.yaml`` (no time series)."""
        return {
            "phase": "right leg heel-off (right foot on its toe link)",
            "stiffness": list(self.stiffness),
            "damping": list(self.damping),
            "base": {"stiffness": self.base_stiffness, "damping": self.base_damping},
            "points": [
                {
                    "stiffness": p.stiffness,
                    "damping": p.damping,
                    "infeasible_samples": p.infeasible_samples,
                    "joints": p.joints,
                }
                for p in self.points
            ],
            "table_iv": self.trends(),
        }

    def to_frame(self) -> pd.DataFrame:
        """One row per point and joint: K, C, peak torque, peak power, energy."""
        import pandas as pd

        rows = [
            {"stiffness": p.stiffness, "damping": p.damping, "joint": j, **m}
            for p in self.points
            for j, m in p.joints.items()
        ]
        return pd.DataFrame(rows)

    def summary(self) -> str:
        """Table IV-style lines: per joint, effect of large K and large C."""
        tr = self.trends()
        lines = [
            f"K–C sweep over the right heel-off: K {list(self.stiffness)} N·m/rad, "
            f"C {list(self.damping)} N·m·s/rad ({len(self.points)} points)",
            "heel-off peaks, largest vs smallest swept value (– under 2 %); r_ = the leg in "
            "heel-off, l_ = the stance leg",
            f"{'joint':<14}{'torque K':>9}{'torque C':>9}{'power K':>9}{'power C':>9}",
        ]
        for j in self.joint_names:
            row = tr[j]
            lines.append(
                f"{j:<14}{row['torque']['K']:>9}{row['torque']['C']:>9}"
                f"{row['power']['K']:>9}{row['power']['C']:>9}"
            )
        lines.append(
            "paper (SURENA III, Table IV, for reference): large K lowers the heel-off knee's "
            "and the stance hip's torque and power and raises both ankles'; large C lowers "
            "the stance hip's and slightly raises the heel-off ankle's"
        )
        return "\n".join(lines)


def sweep_toe(
    robot_file: str | os.PathLike[str] | None,
    gait: GaitParams,
    stiffness: Sequence[float],
    damping: Sequence[float],
    *,
    base_stiffness: float,
    base_damping: float,
    transmission_map: dict[str, JointTransmission | None] | None = None,
    ds_split: str = "pinv",
    friction: float = 0.6,
    workers: int | None = None,
    replan: bool | None = None,
) -> SweepResult:
    """Sweep the toe's K and C over a grid and summarise the right leg's heel-off.

    In heel-off both toe links lie flat, so the planned motion there does not depend on
    K and C (only the swinging toe's Eq. 9 angle does); K and C then act through the bent
    toe's −K(q − q0) − C·q̇. With ``replan=None`` the walk is planned at the base (K, C)
    and at the largest swept (K, C), in parallel; if their heel-offs agree to 1e-12 every
    point re-solves that one plan's heel-off samples, otherwise (or with ``replan=True``)
    every point re-plans its walk, the points running in parallel.

    The points run on :class:`toeid.parallel.Engine` (the engine of ``toeid sweep``): a
    local Dask cluster, the cluster named by ``TOEID_SCHEDULER``, or this process with
    ``workers=1``; the robot is loaded here once and shipped to the workers.

    Args:
        robot_file: Robot file (``None`` for the shipped robot), read once here.
        gait: Gait parameters (:class:`toeid.gait.GaitParams`).
        stiffness: K values [N·m/rad].
        damping: C values [N·m·s/rad].
        base_stiffness: The identified K [N·m/rad] (reference line of the C sweep).
        base_damping: The identified C [N·m·s/rad] (reference line of the K sweep).
        transmission_map: Joint → transmission entry
            (:func:`~toeid.dynamics.transmission.map_transmission`); ``None`` for none.
        ds_split: Double-support split.
        friction: Friction coefficient μ.
        workers: Worker processes; ``None`` uses every local core, 1 runs here.
        replan: ``True`` re-plans every point; ``False`` reuses the base plan unchecked;
            ``None`` checks as above.

    Returns:
        The sweep.

    Raises:
        ParameterError: Empty or non-positive values, or no heel-off in the gait.
    """
    from toeid.parallel.engine import Engine, EngineOptions
    from toeid.robot import load_robot

    ks = sorted({float(k) for k in stiffness})
    cs = sorted({float(c) for c in damping})
    if not ks or not cs:
        raise ParameterError("the sweep needs at least one stiffness and one damping value")
    if min(ks) <= 0 or min(cs) < 0:
        raise ParameterError(
            f"sweep values must be K > 0 and C >= 0, got K {ks} and C {cs}", key="sweep"
        )
    robot = load_robot(None if robot_file is None else Path(robot_file))
    shared = Shared(robot, gait, transmission_map or {}, ds_split, friction)
    grid = list(enumerate((k, c) for k in ks for c in cs))
    plan_seconds = walk_seconds(gait.duration, gait.dt)
    options = EngineOptions(workers=workers, task_seconds=plan_seconds)
    points: dict[int, SweepPoint] = {}
    with Engine[TaskResult](options) as engine:
        handle = engine.share(shared)
        if replan is not True:
            jobs = [(0, (base_stiffness, base_damping)), (1, (ks[-1], cs[-1]))]
            if replan is False:
                jobs = jobs[:1]
            trajs = only_results(
                Trajectory,
                engine.run(plan_batch, handle, jobs, point_seconds=plan_seconds),
            )
            if replan is False or same_heel_off(trajs[0], trajs[1]):
                one_plan = dataclasses.replace(shared, traj=trajs[0])
                # Each point re-solves only the heel-off samples: cheap, so one task each
                # for a few workers at most.
                points = only_results(
                    SweepPoint,
                    engine.run(
                        point_batch,
                        engine.share(one_plan),
                        grid,
                        point_seconds=0.1 * plan_seconds,
                    ),
                )
            else:
                logger.warning(
                    "the planned heel-off changes with K and C; re-planning every sweep point"
                )
        if not points:
            points = only_results(
                SweepPoint,
                engine.run(point_batch, handle, grid, point_seconds=plan_seconds),
            )
    ordered = tuple(points[i] for i, _ in grid)
    names = tuple(ordered[0].joints)
    return SweepResult(names, ordered, float(base_stiffness), float(base_damping))
