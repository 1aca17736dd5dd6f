"""Parametric K–C sweep over the heel-off phase (paper §6.5, Figs. 15–18, Table IV).

Each (K, C) point re-plans the walk (the swinging toe's Eq. 9 angle depends on K and C),
predicts it, and keeps the right leg's heel-off samples (right foot on its toe link):
peak torque, peak power and energy per joint, and the first heel-off window's time series
for the plots. Points run in parallel on the local cores.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError

__all__ = ["SweepPoint", "SweepResult", "sweep_toe"]

F64 = NDArray[np.float64]

#: Relative change below which Table IV shows "–".
TREND_THRESHOLD = 0.02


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

    def to_dict(self) -> dict[str, Any]:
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

    def to_frame(self) -> Any:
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
            f"{'joint':<14}{'torque K':>9}{'torque C':>9}{'power K':>9}{'power C':>9}",
        ]
        for j in self.joint_names:
            row = tr[j]
            lines.append(
                f"{j:<14}{row['torque']['K']:>9}{row['torque']['C']:>9}"
                f"{row['power']['K']:>9}{row['power']['C']:>9}"
            )
        return "\n".join(lines)


@functools.lru_cache(maxsize=4)
def _load(robot_file: str | None) -> Any:
    from toeid.robot import load_robot

    return load_robot(robot_file)


def _point(args: tuple[Any, ...]) -> SweepPoint:
    robot_file, stiffness, damping, gait, mapping, ds_split, friction = args
    from toeid.dynamics.prediction import predict
    from toeid.dynamics.trajectory import Trajectory, phase_labels
    from toeid.gait.walk import solve_walk

    robot = dataclasses.replace(_load(robot_file), toe_stiffness=stiffness, toe_damping=damping)
    # The walk without its ZMP/stability pass: the sweep needs q, v, a and the contacts.
    walk = solve_walk(robot, gait)
    contact = {s: np.asarray(walk.feet[s].contact).astype(str) for s in ("r", "l")}
    traj = Trajectory(walk.t, walk.q, walk.v, walk.a, contact, phase_labels(contact))
    pred = predict(
        robot,
        traj,
        transmission_map=mapping,
        ds_split=ds_split,
        friction=friction,
    )
    mask = np.asarray(traj.contact["r"]) == "toe"
    if not mask.any():
        raise ParameterError(
            "the gait has no right heel-off (right foot on its toe link); the sweep needs "
            "heel_off_deg > 0 and a robot with passive toes"
        )
    table = pred.joint_table(mask)
    joints = {
        j: {k: row[k] for k in ("peak_torque", "peak_power", "energy")} for j, row in table.items()
    }
    start = int(np.argmax(mask))
    stop = start + int(np.argmin(mask[start:])) if not mask[start:].all() else len(mask)
    window = slice(start, stop)
    return SweepPoint(
        stiffness=float(stiffness),
        damping=float(damping),
        joints=joints,
        t=traj.t[window] - traj.t[start],
        tau=pred.tau[window],
        power=pred.power[window],
        infeasible_samples=int(pred.multibody.infeasible[mask].sum()),
    )


def sweep_toe(
    robot_file: str | os.PathLike[str] | None,
    gait: Any,
    stiffness: Sequence[float],
    damping: Sequence[float],
    *,
    base_stiffness: float,
    base_damping: float,
    transmission_map: dict[str, Any] | None = None,
    ds_split: str = "pinv",
    friction: float = 0.6,
    workers: int | None = None,
) -> SweepResult:
    """Sweep the toe's K and C over a grid and summarise the heel-off phase.

    Args:
        robot_file: Robot file (``None`` for the shipped robot); each worker loads it.
        gait: Gait parameters (:class:`toeid.gait.GaitParams`).
        stiffness: K values [N·m/rad].
        damping: C values [N·m·s/rad].
        base_stiffness: The identified K [N·m/rad] (reference line of the C sweep).
        base_damping: The identified C [N·m·s/rad] (reference line of the K sweep).
        transmission_map: Joint → transmission entry
            (:func:`~toeid.dynamics.transmission.map_transmission`); ``None`` for none.
        ds_split: Double-support split.
        friction: Friction coefficient μ.
        workers: Processes; ``None`` uses every local core (at most one per point).

    Returns:
        The sweep.

    Raises:
        ParameterError: Empty or non-positive values, or no heel-off in the gait.
    """
    ks = sorted({float(k) for k in stiffness})
    cs = sorted({float(c) for c in damping})
    if not ks or not cs:
        raise ParameterError("the sweep needs at least one stiffness and one damping value")
    if min(ks) <= 0 or min(cs) < 0:
        raise ParameterError(
            f"sweep values must be K > 0 and C >= 0, got K {ks} and C {cs}", key="sweep"
        )
    path = None if robot_file is None else str(robot_file)
    jobs = [(path, k, c, gait, transmission_map or {}, ds_split, friction) for k in ks for c in cs]
    n_workers = min(workers or os.cpu_count() or 1, len(jobs))
    if n_workers <= 1:
        points = [_point(job) for job in jobs]
    else:
        with ProcessPoolExecutor(max_workers=n_workers) as pool:
            points = list(pool.map(_point, jobs))
    names = tuple(points[0].joints)
    return SweepResult(names, tuple(points), float(base_stiffness), float(base_damping))
