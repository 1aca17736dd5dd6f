"""Objectives and constraints of ``toeid optimize``, read from a sweep row.

Constraints (a candidate that breaks one is ranked after every feasible candidate, by how
far it is from feasible): the planner's minimum ZMP margin ≥ ``min_margin``; no actuator
limit violated; with the ``qp`` double-support split, no infeasible sample (the QP is
constrained to be physical, so a flagged sample means no physical split exists); the
point computed at all (not ``unreachable`` or ``error``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from toeid.errors import ParameterError
from toeid.sweep.search import METHODS, check_search_settings

__all__ = [
    "OBJECTIVES",
    "OptimizeOptions",
    "candidate_cost",
    "constraint_violation",
    "objective_value",
]

#: Objective name → description.
OBJECTIVES: dict[str, str] = {
    "energy": "total ∫|P| dt of every joint [J]",
    "knee-ankle": "∫|P| dt of the knees and ankles, both legs [J]",
    "peak-knee-power": "largest |P| of either knee [W]",
    "bus": "shared-bus energy ∫max(ΣP, 0) dt [J]",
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


def objective_value(row: dict[str, Any], objective: str) -> float:
    """The objective of a row (NaN when the point has no numbers)."""
    if objective == "energy":
        return float(row["energy"])
    if objective == "bus":
        return float(row["bus_energy"])
    if objective == "knee-ankle":
        keys = [k for k in ("energy_knee", "energy_ankle_pitch", "energy_ankle_roll") if k in row]
        return math.fsum(float(row[k]) for k in keys)
    knees = [float(v) for k, v in row.items() if k.startswith("peak_power_") and "knee" in k]
    return max(knees) if knees else math.nan


def constraint_violation(
    row: dict[str, Any], *, min_margin: float, ds_split: str
) -> dict[str, float]:
    """Each constraint's violation (0 when met).

    Returns:
        ``margin`` [m] below ``min_margin``, ``limits`` (violated joint limits),
        ``ds_infeasible`` (flagged samples, ``qp`` only), ``failed`` (1 when no numbers).
    """
    if row["status"] in ("unreachable", "error"):
        return {"margin": 0.0, "limits": 0.0, "ds_infeasible": 0.0, "failed": 1.0}
    return {
        "margin": max(0.0, min_margin - float(row["min_zmp_margin_m"])),
        "limits": float(row["limit_violations"]),
        "ds_infeasible": float(row["infeasible_samples"]) if ds_split == "qp" else 0.0,
        "failed": 0.0,
    }


def candidate_cost(row: dict[str, Any], options: OptimizeOptions, ds_split: str) -> float:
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
