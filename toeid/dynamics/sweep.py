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
from typing import TYPE_CHECKING

from toeid.dynamics.heeloff import (
    Shared,
    SweepPoint,
    TaskResult,
    only_results,
    plan_batch,
    point_batch,
    reraise,
    same_heel_off,
)
from toeid.dynamics.options import walk_seconds
from toeid.dynamics.trajectory import Trajectory
from toeid.errors import ParameterError

if TYPE_CHECKING:
    import pandas as pd

    from toeid.gait.params import GaitParams
    from toeid.params.transmission import JointTransmission

__all__ = ["SweepPoint", "SweepResult", "sweep_toe"]

logger = logging.getLogger(__name__)

#: Relative change below which Table IV shows "–".
TREND_THRESHOLD = 0.02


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
                engine.run(
                    plan_batch, handle, jobs, point_seconds=plan_seconds, on_failure=reraise
                ),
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
                        on_failure=reraise,
                    ),
                )
            else:
                logger.warning(
                    "the planned heel-off changes with K and C; re-planning every sweep point"
                )
        if not points:
            points = only_results(
                SweepPoint,
                engine.run(
                    point_batch, handle, grid, point_seconds=plan_seconds, on_failure=reraise
                ),
            )
    ordered = tuple(points[i] for i, _ in grid)
    names = tuple(ordered[0].joints)
    return SweepResult(names, ordered, float(base_stiffness), float(base_damping))
