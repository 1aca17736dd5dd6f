"""One row of a sweep's table: a design point's status and typed measures.

A :class:`SweepRow` is what :func:`toeid.sweep.evaluate.evaluate_point` returns and what
the objectives, the summary, the plots and the Pareto front read, by field. Its
:meth:`SweepRow.to_dict` is the flat table row of ``points.parquet`` (column names in
:func:`row_columns`), and :meth:`SweepRow.from_dict` reads such a row back (a checkpoint).

Columns, in table order:

- the axis values (one column per axis, in the axis' unit);
- ``status``, ``message``;
- ``energy`` (∫|P| dt), ``positive_work``, ``net_work``, ``bus_energy`` (∫max(ΣP, 0) dt)
  and ``energy_DS`` / ``energy_SS_stance`` / ``energy_SS_swing`` of the whole robot [J];
- per joint group (both legs: ``hip_yaw`` … ``ankle_roll``) ``energy_<group>`` and
  ``energy_<group>_<phase>`` [J];
- per joint ``positive_work_<joint>`` [J], ``peak_torque_<joint>`` [N·m],
  ``peak_power_<joint>`` [W];
- ``min_zmp_margin_m`` (planner's ZMP, signed distance into the support polygon),
  ``unstable_samples``, ``infeasible_samples`` (contact forces that pull, leave the
  friction cone or put a CoP outside its contact), ``samples``, ``limit_violations``
  (number of joint/kind violations) and ``limit_violation`` (the first, as text).

A point with no numbers (``unreachable``, ``error``) has NaN in every measure column.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from toeid.dynamics.groups import joint_group, joint_groups
from toeid.errors import ParameterError

__all__ = [
    "PHASES",
    "GroupEnergy",
    "JointMeasures",
    "Measures",
    "PointStatus",
    "SweepRow",
    "check_groups",
    "row_columns",
]

#: Energy phases of the dynamics (``toeid.dynamics.energy.PHASES``).
PHASES = ("DS", "SS_stance", "SS_swing")


class PointStatus(enum.StrEnum):
    """What became of a design point (the ``status`` column)."""

    OK = "ok"
    """Computed, and the planner's ZMP stays inside the support polygon."""
    UNSTABLE = "unstable"
    """Computed, but the ZMP leaves the support polygon."""
    UNREACHABLE = "unreachable"
    """The planner's leg kinematics cannot reach the stride: no numbers."""
    ERROR = "error"
    """Anything else failed: no numbers, the reason in the message."""

    @property
    def computed(self) -> bool:
        """Whether the point has numbers."""
        return self in (PointStatus.OK, PointStatus.UNSTABLE)


def row_columns(axes: Sequence[str], joints: Sequence[str]) -> list[str]:
    """The columns of a row, in table order.

    Args:
        axes: The design's axis names.
        joints: The robot's actuated joints.
    """
    cols = [*axes, "status", "message"]
    cols += ["energy", "positive_work", "net_work", "bus_energy"]
    cols += [f"energy_{ph}" for ph in PHASES]
    for g in joint_groups(joints):
        cols += [f"energy_{g}", *(f"energy_{g}_{ph}" for ph in PHASES)]
    for j in joints:
        cols += [f"positive_work_{j}", f"peak_torque_{j}", f"peak_power_{j}"]
    cols += [
        "min_zmp_margin_m",
        "unstable_samples",
        "infeasible_samples",
        "samples",
        "limit_violations",
        "limit_violation",
    ]
    return cols


@dataclass(frozen=True)
class JointMeasures:
    """One joint over the walk.

    Attributes:
        positive_work: ∫max(P, 0) dt [J].
        peak_torque: max |τ| [N·m].
        peak_power: max |P| [W].
    """

    positive_work: float
    peak_torque: float
    peak_power: float


@dataclass(frozen=True)
class GroupEnergy:
    """A joint group's ∫|P| dt, both legs.

    Attributes:
        energy: Over the walk [J].
        phases: Phase (:data:`PHASES`) → over that phase [J].
    """

    energy: float
    phases: dict[str, float]


@dataclass(frozen=True)
class Measures:
    """The numbers of a computed point (whole robot, per group, per joint, stability).

    Attributes:
        energy: ∫|P| dt of every joint [J].
        positive_work: ∫max(P, 0) dt [J].
        net_work: ∫P dt [J].
        bus_energy: Shared-bus energy ∫max(ΣP, 0) dt [J].
        phases: Phase → the whole robot's ∫|P| dt over it [J].
        groups: Joint group → its energy.
        joints: Actuated joint → its measures, in the robot's order.
        min_zmp_margin_m: The planner's smallest ZMP margin [m].
        unstable_samples: Samples with the ZMP outside the support polygon.
        infeasible_samples: Samples whose contact forces are not physical.
        samples: Samples of the walk.
        limit_violations: Joint/kind pairs over an actuator limit.
        limit_violation: The first of them, as text (empty: none).
    """

    energy: float
    positive_work: float
    net_work: float
    bus_energy: float
    phases: dict[str, float]
    groups: dict[str, GroupEnergy]
    joints: dict[str, JointMeasures]
    min_zmp_margin_m: float
    unstable_samples: int
    infeasible_samples: int
    samples: int
    limit_violations: int
    limit_violation: str

    def group_joints(self, name: str) -> list[JointMeasures]:
        """The measures of the joints in group ``name`` (both legs).

        Raises:
            ParameterError: The robot has no such group (the message lists its groups).
        """
        check_groups((name,), self.groups)
        return [m for j, m in self.joints.items() if joint_group(j) == name]


def check_groups(needed: Sequence[str], groups: Sequence[str] | Mapping[str, Any]) -> None:
    """Refuse when a joint group in ``needed`` is not among the robot's ``groups``.

    Raises:
        ParameterError: Naming the missing groups and those the robot has.
    """
    missing = [g for g in needed if g not in groups]
    if missing:
        raise ParameterError(
            f"the robot has no joint group {', '.join(missing)} (its groups: "
            f"{', '.join(groups)}); choose an objective over groups it has",
            key="objective",
        )


@dataclass(frozen=True)
class SweepRow:
    """A design point and what became of it.

    Attributes:
        values: Axis → value, for every axis of the design (NaN where the point leaves
            it unset, e.g. K of a rigid-foot reference).
        status: What became of the point.
        message: Why it is not ``ok`` (empty when it is).
        joints: The robot's actuated joints (the per-joint columns).
        measures: The numbers (``None`` when the status has none).
        failed_task: The point's task failed on every worker (a task failure, not the
            point's own error); its ``limit_violation`` column is empty, not NaN.
    """

    values: dict[str, float]
    status: PointStatus
    message: str
    joints: tuple[str, ...]
    measures: Measures | None = None
    failed_task: bool = False

    @property
    def energy(self) -> float:
        """∫|P| dt of every joint [J] (NaN without numbers)."""
        return math.nan if self.measures is None else self.measures.energy

    @property
    def bus_energy(self) -> float:
        """Shared-bus energy [J] (NaN without numbers)."""
        return math.nan if self.measures is None else self.measures.bus_energy

    @property
    def min_zmp_margin_m(self) -> float:
        """The planner's smallest ZMP margin [m] (NaN without numbers)."""
        return math.nan if self.measures is None else self.measures.min_zmp_margin_m

    def to_dict(self) -> dict[str, Any]:
        """The flat table row, every column of :func:`row_columns` in order."""
        out: dict[str, Any] = dict(self.values)
        out["status"] = self.status.value
        out["message"] = self.message
        m = self.measures
        if m is None:
            columns = row_columns((), self.joints)[2:]
            out.update(dict.fromkeys(columns, math.nan))
            if self.failed_task:
                out["limit_violation"] = ""
            return out
        out.update(
            energy=m.energy,
            positive_work=m.positive_work,
            net_work=m.net_work,
            bus_energy=m.bus_energy,
            **{f"energy_{ph}": m.phases[ph] for ph in PHASES},
        )
        for g, e in m.groups.items():
            out[f"energy_{g}"] = e.energy
            out.update({f"energy_{g}_{ph}": e.phases[ph] for ph in PHASES})
        for j, jm in m.joints.items():
            out[f"positive_work_{j}"] = jm.positive_work
            out[f"peak_torque_{j}"] = jm.peak_torque
            out[f"peak_power_{j}"] = jm.peak_power
        out.update(
            min_zmp_margin_m=m.min_zmp_margin_m,
            unstable_samples=m.unstable_samples,
            infeasible_samples=m.infeasible_samples,
            samples=m.samples,
            limit_violations=m.limit_violations,
            limit_violation=m.limit_violation,
        )
        return out

    @classmethod
    def from_dict(
        cls, row: Mapping[str, Any], axes: Sequence[str], joints: Sequence[str]
    ) -> SweepRow:
        """The row of a flat table row (:meth:`to_dict`'s inverse).

        Args:
            row: Column → value, every column of :func:`row_columns`.
            axes: The design's axis names.
            joints: The robot's actuated joints.
        """
        status = PointStatus(row["status"])
        values = {a: row[a] for a in axes}
        if not status.computed:
            failed = row["limit_violation"] == ""
            return cls(values, status, row["message"], tuple(joints), failed_task=failed)
        measures = Measures(
            energy=row["energy"],
            positive_work=row["positive_work"],
            net_work=row["net_work"],
            bus_energy=row["bus_energy"],
            phases={ph: row[f"energy_{ph}"] for ph in PHASES},
            groups={
                g: GroupEnergy(row[f"energy_{g}"], {ph: row[f"energy_{g}_{ph}"] for ph in PHASES})
                for g in joint_groups(joints)
            },
            joints={
                j: JointMeasures(
                    row[f"positive_work_{j}"], row[f"peak_torque_{j}"], row[f"peak_power_{j}"]
                )
                for j in joints
            },
            min_zmp_margin_m=row["min_zmp_margin_m"],
            unstable_samples=row["unstable_samples"],
            infeasible_samples=row["infeasible_samples"],
            samples=row["samples"],
            limit_violations=row["limit_violations"],
            limit_violation=row["limit_violation"],
        )
        return cls(values, status, row["message"], tuple(joints), measures)
