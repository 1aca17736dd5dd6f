"""One design point: plan → toe ODE → ZMP check → inverse dynamics → energy, as a table row.

This module is the only place where the sweep calls the planner (:func:`toeid.gait.plan_walk`)
and the dynamics (:func:`toeid.dynamics.predict` and its :class:`~toeid.dynamics.Prediction`),
so a change of their names is adapted here alone.

A point never raises: an unreachable stride becomes a row with status ``unreachable``, a
walk whose ZMP leaves the support polygon a row with status ``unstable`` (its energies are
still computed, so the trade-off stays visible), and anything else a row with status
``error`` and the message. A row is a :class:`toeid.sweep.row.SweepRow`; its columns are
listed in :mod:`toeid.sweep.row`.
"""

from __future__ import annotations

import dataclasses
import math
import pickle
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from toeid.dynamics.groups import group_energies
from toeid.errors import KinematicsError, ParameterError, ToeidError
from toeid.sweep.axes import GAIT_AXES
from toeid.sweep.row import (
    PHASES,
    GroupEnergy,
    JointMeasures,
    Measures,
    PointStatus,
    SweepRow,
)
from toeid.sweep.row import row_columns as columns_of

if TYPE_CHECKING:
    from toeid.gait import GaitParams
    from toeid.params import ToeJointParams, TransmissionFile
    from toeid.robot import Robot
    from toeid.sweep.design import Design

__all__ = [
    "SweepInputs",
    "evaluate_batch",
    "evaluate_point",
    "failure_row",
    "prepare_inputs",
    "row_columns",
]


@dataclass(frozen=True, eq=False)
class SweepInputs:
    """Everything a worker needs, read once by the caller and shipped to the workers.

    Workers never open the user's files: the robot (with its Pinocchio model), the gait
    and the checked transmission map travel with this object.

    Attributes:
        robot: The robot with the base toe's K and C.
        gait: The base gait.
        transmission_map: Joint → transmission entry (checked against the robot).
        axes: Axis names of the design, in order.
        ds_split: Double-support split.
        friction: Friction coefficient μ.
        dt: Planner step [s] (``None``: the gait's).
        rigid_robot: The same robot with its toes locked (for rigid-feet references).
        sources: Input file → SHA-256 (provenance).
        toe_robots: Toe length [m] → the robot with that toe
            (:func:`toeid.robot.with_toe_length`), one per distinct value of a
            ``toe_length`` axis, built once and shipped with the rest.
        toe: The design's toe file as read (its stated uncertainty, for draws).
        transmission: The design's transmission file as read (the same).
    """

    robot: Robot
    gait: GaitParams
    transmission_map: dict[str, Any]
    axes: tuple[str, ...]
    ds_split: str = "pinv"
    friction: float = 0.6
    dt: float | None = None
    rigid_robot: Robot | None = None
    sources: dict[str, str] = field(default_factory=dict)
    toe_robots: dict[float, Robot] = field(default_factory=dict)
    toe: ToeJointParams | None = None
    transmission: TransmissionFile | None = None

    def robot_with_toe(self, length: float | None) -> Robot:
        """The robot with a toe of ``length`` [m] (``None``: the base robot).

        Lengths of the design's axis are looked up; any other (an optimiser's candidate)
        is built here.
        """
        if length is None:
            return self.robot
        found = self.toe_robots.get(length)
        if found is not None:
            return found
        from toeid.robot import with_toe_length

        return with_toe_length(self.robot, length)

    @property
    def base_values(self) -> dict[str, float]:
        """Every axis at its base value (the toe file's K, C and the gait file's keys)."""
        out: dict[str, float] = {}
        for name in self.axes:
            if name == "stiffness":
                out[name] = float(self.robot.toe_stiffness)
            elif name == "damping":
                out[name] = float(self.robot.toe_damping)
            elif name == "toe_length":
                out[name] = float(self.robot.foot.toe_length)
            else:
                out[name] = float(getattr(self.gait, name))
        return out

    @property
    def joints(self) -> tuple[str, ...]:
        """Actuated joints (columns of the per-joint measures)."""
        return tuple(self.robot.actuated_joints)

    def point_seconds(self) -> float:
        """Rough cost of one point on one core [s] (for batching), at least 50 ms."""
        from toeid.dynamics.options import walk_seconds

        dt = self.dt if self.dt is not None else self.gait.dt
        return max(0.05, walk_seconds(self.gait.duration, dt))


def prepare_inputs(design: Design, *, rigid: bool = False) -> SweepInputs:
    """Read the design's files once (robot, gait, toe, transmission) for the workers.

    Args:
        design: The design.
        rigid: Also load the rigid-foot robot (for the optimiser's reference).

    Returns:
        The inputs.

    Raises:
        ParameterError: A bad file, or a transmission that does not fit the robot.
        ModelError: A robot the dynamics cannot use.
    """
    from toeid.dynamics import map_transmission
    from toeid.gait import read_gait_file
    from toeid.io import sha256_file
    from toeid.params import read_toe_file, read_transmission_file
    from toeid.robot import load_robot, with_toe_length

    toe = read_toe_file(design.toe).toe_joint if design.toe is not None else None
    robot = load_robot(design.robot, toe=toe)
    if robot.rigid_feet:
        raise ParameterError(
            f"{design.path}:robot: {robot.name} has rigid feet; a toe sweep needs passive toes",
            key="robot",
        )
    transmission = (
        read_transmission_file(design.transmission) if design.transmission is not None else None
    )
    mapping = map_transmission(
        transmission,
        robot.actuated_joints,
        passive=robot.toe_joints,
        path=str(design.transmission or "transmission.yaml"),
    )
    gait = read_gait_file(design.gait)
    if design.dt is not None:
        gait = dataclasses.replace(gait, dt=design.dt)
    lengths = [v for a in design.axes if a.name == "toe_length" for v in a.values]
    toe_robots = {}
    for length in lengths:
        try:
            toe_robots[length] = with_toe_length(robot, length)
        except ParameterError as err:
            raise ParameterError(
                f"{design.path}:axes.toe_length: {err}", key="axes.toe_length"
            ) from None
    return SweepInputs(
        robot=robot,
        gait=gait,
        transmission_map=mapping,
        axes=design.names,
        ds_split=design.ds_split,
        friction=design.friction,
        dt=design.dt,
        rigid_robot=load_robot(design.robot, rigid_feet=True) if rigid else None,
        sources={str(p): sha256_file(p) for p in design.inputs()},
        toe_robots=toe_robots,
        toe=toe,
        transmission=transmission,
    )


def row_columns(inputs: SweepInputs) -> list[str]:
    """The columns of a row, in table order (:func:`toeid.sweep.row.row_columns`)."""
    return columns_of(inputs.axes, inputs.joints)


def evaluate_point(
    inputs: SweepInputs, values: dict[str, float], *, rigid: bool = False
) -> SweepRow:
    """Evaluate one point: plan, toe ODE, ZMP check, inverse dynamics, energy.

    Args:
        inputs: The shared inputs.
        values: Axis → value; axes not given stay at their base value.
        rigid: Use the rigid-foot robot (``values`` may then hold only gait keys).

    Returns:
        The row (NaN for every axis not in ``values``).
    """
    axes = {name: float(values.get(name, math.nan)) for name in inputs.axes}
    try:
        status, message, measures = _measure(inputs, values, rigid=rigid)
        return SweepRow(axes, status, message, inputs.joints, measures)
    except KinematicsError as err:
        return SweepRow(axes, PointStatus.UNREACHABLE, str(err), inputs.joints)
    except ToeidError as err:
        return SweepRow(axes, PointStatus.ERROR, str(err), inputs.joints)
    except Exception as err:  # a point is a row, never a crash of the sweep
        return SweepRow(axes, PointStatus.ERROR, f"{type(err).__name__}: {err}", inputs.joints)


def failure_row(inputs: SweepInputs, values: dict[str, float], err: BaseException) -> SweepRow:
    """The row of a point whose task failed (status ``error``), naming the failure.

    Args:
        inputs: The prepared sweep.
        values: The point's axis values.
        err: What the task raised.
    """
    axes = {k: float(values.get(k, math.nan)) for k in inputs.axes}
    reason = f"the task failed: {type(err).__name__}: {err}"
    return SweepRow(axes, PointStatus.ERROR, reason, inputs.joints, failed_task=True)


def evaluate_batch(
    inputs: SweepInputs, batch: Sequence[tuple[int, tuple[float, ...]]]
) -> list[tuple[int, SweepRow]]:
    """Evaluate a task's points (the function the engine ships to the workers).

    Args:
        inputs: The shared inputs.
        batch: (point index, axis values in ``inputs.axes`` order) pairs.

    Returns:
        (point index, row) pairs, in the order given.
    """
    return [
        (i, evaluate_point(inputs, dict(zip(inputs.axes, vals, strict=True)))) for i, vals in batch
    ]


def copy_inputs(inputs: SweepInputs) -> SweepInputs:
    """The inputs as a worker receives them (pickled and loaded).

    A serial run evaluates on this copy, so serial and distributed runs use bit-identical
    inputs whatever the pickling of the robot model does.
    """
    out: SweepInputs = pickle.loads(pickle.dumps(inputs, protocol=pickle.HIGHEST_PROTOCOL))
    return out


def _measure(
    inputs: SweepInputs, values: dict[str, float], *, rigid: bool
) -> tuple[PointStatus, str, Measures]:
    from toeid.dynamics import Trajectory, predict
    from toeid.gait import plan_walk
    from toeid.sweep.design import gait_at

    if rigid:
        if inputs.rigid_robot is None:
            raise ToeidError("no rigid-foot robot was prepared for this sweep")
        robot = inputs.rigid_robot
    else:
        toe = {k: float(values[k]) for k in ("stiffness", "damping") if k in values}
        length = values.get("toe_length")
        robot = inputs.robot_with_toe(None if length is None else float(length))
        if toe:
            robot = dataclasses.replace(
                robot,
                toe_stiffness=toe.get("stiffness", robot.toe_stiffness),
                toe_damping=toe.get("damping", robot.toe_damping),
            )
    gait = gait_at(inputs.gait, {k: v for k, v in values.items() if k in GAIT_AXES})
    walk = plan_walk(robot, gait)
    traj = Trajectory.from_gait(walk)
    pred = predict(
        robot,
        traj,
        transmission_map=inputs.transmission_map,
        ds_split=inputs.ds_split,
        friction=inputs.friction,
    )
    totals = pred.totals()
    table = pred.joint_table()
    phases = pred.phase_energy()
    groups = {
        g: GroupEnergy(energy, per_phase)
        for g, (energy, per_phase) in group_energies(pred.joints, table, phases).items()
    }
    margin = walk.margin
    unstable = walk.stability.unstable
    feas = pred.feasibility()
    violations = pred.violations()
    measures = Measures(
        energy=totals["energy"],
        positive_work=totals["positive_work"],
        net_work=totals["net_work"],
        bus_energy=totals["bus_energy_regenerative"],
        phases={ph: totals[f"energy_{ph}"] for ph in PHASES},
        groups=groups,
        joints={
            j: JointMeasures(
                table[j]["positive_work"], table[j]["peak_torque"], table[j]["peak_power"]
            )
            for j in pred.joints
        },
        min_zmp_margin_m=float(margin.min()),
        unstable_samples=int(unstable.sum()),
        infeasible_samples=int(feas["infeasible_samples"]),
        samples=int(feas["samples"]),
        limit_violations=len(violations),
        limit_violation=_violation_text(violations[0]) if violations else "",
    )
    if walk.stable:
        return PointStatus.OK, "", measures
    first = walk.stability.intervals[0] if walk.stability.intervals else None
    where = (
        f"{first[0]:.3f}–{first[1]:.3f} s: {first[2]}"
        if first is not None
        else f"{int(unstable.sum())} samples"
    )
    message = f"ZMP outside the support (min margin {margin.min() * 1e3:.1f} mm), first at {where}"
    return PointStatus.UNSTABLE, message, measures


def _violation_text(v: dict[str, Any]) -> str:
    return (
        f"{v['joint']} {v['kind']} peak {v['peak']:.4g} > {v['limit']:.4g} {v['unit']} "
        f"from t = {v['first_time_s']:.3f} s"
    )
