"""The result of ``toeid optimize``: the optimum, its references, sensitivity and writer."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from toeid.sweep.axes import axis_unit
from toeid.sweep.design import Design
from toeid.sweep.determined import Determination
from toeid.sweep.evaluate import SweepInputs
from toeid.sweep.objectives import (
    OBJECTIVES,
    OptimizeOptions,
    constraint_violation,
    objective_value,
    saving_pct,
)
from toeid.sweep.row import SweepRow
from toeid.sweep.saving import SavingInterval
from toeid.sweep.search import SearchSpace

__all__ = ["OPTIMIZE_RESULT_SCHEMA", "OptimizeResult", "write_optimization"]

OPTIMIZE_RESULT_SCHEMA = "toeid/optimize-result/1"


@dataclass(frozen=True, eq=False)
class OptimizeResult:
    """The optimum and how it compares.

    Attributes:
        design: The design.
        options: The settings.
        space: The free variables and bounds.
        optimum: The optimum's row.
        base: The identified toe's row (every axis at its base value).
        rigid: Rigid feet on the optimum's gait.
        rigid_base: Rigid feet on the base gait.
        sensitivity: ``K-20%`` … ``C+20%`` (±20 % of the value), ``heel_off_deg-20%span``
            … (±20 % of a linear variable's bound span) → {objective, change_pct,
            feasible, min_zmp_margin_m}.
        active: The constraints (and bounds) active at the optimum.
        evaluations: Every evaluated row (the search's and the reports').
        iterations: Generations or iterations of the search.
        message: The optimiser's message.
        seconds: Wall time [s].
        where: Where the points ran.
        inputs: The inputs (provenance).
        determination: Free variable → whether the objective determines it within its
            bounds (:func:`toeid.sweep.determined.determine_parameters`).
        saving: The saving against the identified toe over the design's ``uncertainty``
            paired draws (``None`` without that key).
    """

    design: Design
    options: OptimizeOptions
    space: SearchSpace
    optimum: SweepRow
    base: SweepRow
    rigid: SweepRow
    rigid_base: SweepRow
    sensitivity: dict[str, dict[str, Any]]
    active: tuple[str, ...]
    evaluations: tuple[SweepRow, ...]
    iterations: int
    message: str
    seconds: float
    where: str
    inputs: SweepInputs
    determination: dict[str, Determination] = field(default_factory=dict)
    saving: SavingInterval | None = None

    @property
    def undetermined(self) -> dict[str, tuple[float, float]]:
        """Free variables the objective does not determine → the range it cannot tell apart."""
        return {n: d.range for n, d in self.determination.items() if not d.determined}

    def objective(self, row: SweepRow) -> float:
        """The objective of a row."""
        return objective_value(row, self.options.objective)

    def saving_pct(self, reference: SweepRow) -> float | None:
        """Objective saving of the optimum against a reference row [%] (positive: lower)."""
        return saving_pct(self.objective(reference), self.objective(self.optimum))

    def feasible(self, row: SweepRow) -> bool:
        """Whether a row meets every constraint."""
        v = constraint_violation(
            row, min_margin=self.options.min_margin, ds_split=self.design.ds_split
        )
        return not any(v.values())

    def to_dict(self) -> dict[str, Any]:
        """Content of ``summary.yaml`` (schema ``toeid/optimize-result/1``)."""
        import toeid

        def brief(row: SweepRow) -> dict[str, Any]:
            m = row.measures
            return {
                **{n: row.values[n] for n in self.design.names},
                "status": row.status.value,
                "message": row.message,
                "energy": row.energy,
                "bus_energy": row.bus_energy,
                "objective": self.objective(row),
                "min_zmp_margin_m": row.min_zmp_margin_m,
                "limit_violations": math.nan if m is None else m.limit_violations,
                "infeasible_samples": math.nan if m is None else m.infeasible_samples,
                "feasible": self.feasible(row),
            }

        return {
            "schema": OPTIMIZE_RESULT_SCHEMA,
            "objective": {
                "name": self.options.objective,
                "what": OBJECTIVES[self.options.objective],
            },
            "constraints": {
                "min_zmp_margin_m": self.options.min_margin,
                "actuator_limits": "no violation",
                "ds_infeasible_samples": "0 (qp split)"
                if self.design.ds_split == "qp"
                else "not constrained (split is not qp)",
            },
            "search": {
                "method": self.options.method,
                "variables": {
                    n: {"lower": lo, "upper": hi, "log": lg}
                    for n, lo, hi, lg in zip(
                        self.space.names,
                        self.space.lower,
                        self.space.upper,
                        self.space.log,
                        strict=True,
                    )
                },
                "fixed": dict(self.space.fixed),
                "evaluations": len(self.evaluations),
                "iterations": self.iterations,
                "message": self.message,
                "seed": self.options.seed,
            },
            "optimum": brief(self.optimum),
            "identified_toe": brief(self.base),
            "rigid_feet": brief(self.rigid),
            "rigid_feet_base_gait": brief(self.rigid_base),
            "saving_pct": {
                "vs_identified_toe": self.saving_pct(self.base),
                "vs_rigid_feet": self.saving_pct(self.rigid),
            },
            "sensitivity": self.sensitivity,
            **({} if self.saving is None else {"saving_uncertainty": self.saving.to_dict()}),
            "determination": {n: d.to_dict() for n, d in self.determination.items()},
            "undetermined": {n: list(r) for n, r in self.undetermined.items()},
            "active_constraints": list(self.active),
            "run": {"seconds": self.seconds, "where": self.where},
            "options": {
                "ds_split": self.design.ds_split,
                "friction": self.design.friction,
                "dt": self.design.dt,
            },
            "provenance": {
                "toeid_version": toeid.__version__,
                "design": str(self.design.path),
                "inputs": dict(self.inputs.sources),
            },
        }

    def summary(self) -> str:
        """Terminal summary."""
        unit = "W" if self.options.objective == "peak-knee-power" else "J"
        opt = self.optimum

        def where(row: SweepRow, ranges: dict[str, tuple[float, float]] | None = None) -> str:
            ranges = ranges or {}
            return ", ".join(
                f"{n} {ranges[n][0]:.4g}…{ranges[n][1]:.4g} {axis_unit(n)} (not determined)"
                if n in ranges
                else f"{n} {row.values[n]:.4g} {axis_unit(n)}"
                for n in self.design.names
                if math.isfinite(row.values[n])
            )

        def pct(v: float | None) -> str:
            return "–" if v is None else f"{v:+.2f} %"

        lines = [
            f"objective: {OBJECTIVES[self.options.objective]}; ZMP margin >= "
            f"{self.options.min_margin * 1e3:g} mm, no actuator limit"
            + (", no infeasible DS sample (qp)" if self.design.ds_split == "qp" else ""),
            f"{self.options.method}: {len(self.evaluations)} points, {self.iterations} "
            f"iterations, {self.seconds:.0f} s on {self.where} ({self.message})",
            f"optimum: {where(opt, self.undetermined)}: {self.objective(opt):.3f} {unit}, "
            f"ZMP margin {opt.min_zmp_margin_m * 1e3:.1f} mm",
            f"identified toe ({where(self.base)}): {self.objective(self.base):.3f} {unit}; "
            f"saving {pct(self.saving_pct(self.base))}",
            f"rigid feet: {self.objective(self.rigid):.3f} {unit}; saving "
            f"{pct(self.saving_pct(self.rigid))}",
            "sensitivity at the optimum (±20 % of the value, or of the bound span where "
            "labelled span): "
            + ", ".join(
                f"{k} {pct(v['change_pct'])}{'' if v['feasible'] else ' (infeasible)'}"
                for k, v in self.sensitivity.items()
            ),
            "active: " + (", ".join(self.active) if self.active else "none (interior optimum)"),
        ]
        if self.saving is not None:
            lines.append(self.saving.statement())
        for d in self.determination.values():
            lines.append(d.statement())
        return "\n".join(lines)


def write_optimization(out_dir: str | os.PathLike[str], result: OptimizeResult) -> list[Path]:
    """Write ``summary.yaml`` and ``evaluations.parquet`` (or ``.csv``) atomically."""
    import pandas as pd

    from toeid.io import atomic_output_dir, write_yaml
    from toeid.sweep.outputs import write_table

    frame = pd.DataFrame([r.to_dict() for r in result.evaluations])
    frame.insert(0, "evaluation", range(len(frame)))
    frame["objective"] = [result.objective(r) for r in result.evaluations]
    frame["feasible"] = [result.feasible(r) for r in result.evaluations]
    with atomic_output_dir(out_dir) as tmp:
        table = write_table(frame, tmp, stem="evaluations")
        write_yaml(tmp / "summary.yaml", result.to_dict())
    return [Path(out_dir) / table, Path(out_dir) / "summary.yaml"]
