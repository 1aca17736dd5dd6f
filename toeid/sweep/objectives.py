"""Objectives and constraints of ``toeid optimize``, read from a sweep row's fields.

Constraints (a candidate that breaks one is ranked after every feasible candidate, by how
far it is from feasible): the planner's minimum ZMP margin ≥ ``min_margin``; no actuator
limit violated; with the ``qp`` double-support split, no infeasible sample (the QP is
constrained to be physical, so a flagged sample means no physical split exists); the
point computed at all (not ``unreachable`` or ``error``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from toeid.dynamics.groups import joint_groups
from toeid.errors import ParameterError
from toeid.sweep.row import SweepRow, check_groups
from toeid.sweep.search import METHODS, check_search_settings

__all__ = [
    "OBJECTIVES",
    "OBJECTIVE_GROUPS",
    "OptimizeOptions",
    "candidate_cost",
    "check_objective",
    "constraint_violation",
    "objective_value",
    "saving_pct",
]

#: Objective name → description.
OBJECTIVES: dict[str, str] = {
    "energy": "total ∫|P| dt of every joint [J]",
    "knee-ankle": "∫|P| dt of the knees and ankles, both legs [J]",
    "peak-knee-power": "largest |P| of either knee [W]",
    "bus": "shared-bus energy ∫max(ΣP, 0) dt [J]",
}

#: Objective → the joint groups it reads (the robot must have every one).
OBJECTIVE_GROUPS: dict[str, tuple[str, ...]] = {
    "energy": (),
    "knee-ankle": ("knee", "ankle_pitch", "ankle_roll"),
    "peak-knee-power": ("knee",),
    "bus": (),
}

#: Cost of an infeasible candidate: above any feasible objective, then by violation.
_INFEASIBLE = 1e9
#: Cost of a candidate with no numbers (unreachable, error).
_FAILED = 1e12


@dataclass(frozen=True)
class OptimizeOptions:
    """Settings of ``toeid optimize``.

    Attributes:
        objective: One of :data:`OBJECTIVES`.
        min_margin: Smallest acceptable ZMP margin [m].
        method: ``differential-evolution`` or ``nelder-mead``.
        maxiter: Generations / iterations.
        popsize: Differential evolution's population per variable.
        tol: Convergence tolerance.
        seed: Seed of differential evolution.
    """

    objective: str = "energy"
    min_margin: float = 0.010
    method: str = "differential-evolution"
    maxiter: int = 20
    popsize: int = 8
    tol: float = 1e-5
    seed: int = 0

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ParameterError(
                f"objective {self.objective!r} is not one of {', '.join(OBJECTIVES)}",
                key="objective",
            )
        if self.method not in METHODS:
            raise ParameterError(
                f"method {self.method!r} is not one of {', '.join(METHODS)}", key="method"
            )
        if not math.isfinite(self.min_margin):
            raise ParameterError(
                f"min_margin must be finite, got {self.min_margin}", key="min_margin"
            )
        check_search_settings(maxiter=self.maxiter, popsize=self.popsize, seed=self.seed)


def check_objective(objective: str, joints: Sequence[str]) -> None:
    """Refuse an objective over joint groups the robot does not have (before any work).

    Args:
        objective: One of :data:`OBJECTIVES`.
        joints: The robot's actuated joints.

    Raises:
        ParameterError: A group the objective reads is missing; the message lists the
            robot's groups.
    """
    try:
        check_groups(OBJECTIVE_GROUPS[objective], joint_groups(joints))
    except ParameterError as err:
        raise ParameterError(f"objective {objective!r}: {err}", key="objective") from None


def objective_value(row: SweepRow, objective: str) -> float:
    """The objective of a row (NaN when the point has no numbers).

    Raises:
        ParameterError: The objective reads a joint group the row's robot does not have.
    """
    m = row.measures
    if m is None:
        return math.nan
    if objective == "energy":
        return float(m.energy)
    if objective == "bus":
        return float(m.bus_energy)
    check_objective(objective, row.joints)
    if objective == "knee-ankle":
        return math.fsum(float(m.groups[g].energy) for g in OBJECTIVE_GROUPS[objective])
    return max(float(j.peak_power) for j in m.group_joints("knee"))


def saving_pct(reference: float, value: float) -> float | None:
    """Saving of ``value`` against ``reference`` [%] (positive: lower); None when undefined.

    Undefined: a reference that is zero or not finite, or a value that is not finite
    (a point without numbers).
    """
    if not (math.isfinite(reference) and math.isfinite(value)) or reference == 0:
        return None
    return 100.0 * (reference - value) / reference


def constraint_violation(row: SweepRow, *, min_margin: float, ds_split: str) -> dict[str, float]:
    """Each constraint's violation (0 when met).

    Returns:
        ``margin`` [m] below ``min_margin``, ``limits`` (violated joint limits),
        ``ds_infeasible`` (flagged samples, ``qp`` only), ``failed`` (1 when no numbers).
    """
    m = row.measures
    if m is None or not row.status.computed:
        return {"margin": 0.0, "limits": 0.0, "ds_infeasible": 0.0, "failed": 1.0}
    return {
        "margin": max(0.0, min_margin - float(m.min_zmp_margin_m)),
        "limits": float(m.limit_violations),
        "ds_infeasible": float(m.infeasible_samples) if ds_split == "qp" else 0.0,
        "failed": 0.0,
    }


def candidate_cost(row: SweepRow, options: OptimizeOptions, ds_split: str) -> float:
    """What the optimiser minimises: the objective if feasible, else a ranked penalty.

    An infeasible candidate costs 1e9 × (1 + 1000·margin shortfall [m] + violated limits +
    0.001·infeasible DS samples), above every feasible objective; one with no numbers 1e12.
    """
    v = constraint_violation(row, min_margin=options.min_margin, ds_split=ds_split)
    if v["failed"]:
        return _FAILED
    if v["margin"] or v["limits"] or v["ds_infeasible"]:
        return _INFEASIBLE * (1 + 1e3 * v["margin"] + v["limits"] + 1e-3 * v["ds_infeasible"])
    return objective_value(row, options.objective)
