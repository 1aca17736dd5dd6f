"""``toeid optimize``: the toe (and gait keys) that minimise a gait's energy, kept stable.

The paper's closing question (§7): which K and C minimise the energy of the gait while
keeping it stable. The free variables are the design's axes with more than one value,
bounded by their smallest and largest value (K and C searched in log). Each candidate is
a full point of :mod:`toeid.sweep.evaluate` (plan → toe ODE → ZMP → dynamics → energy),
a generation's candidates run in parallel on the engine.

Constraints (a candidate that breaks one is ranked after every feasible candidate, by how
far it is from feasible):

- the planner's minimum ZMP margin ≥ ``min_margin`` (default 10 mm);
- no actuator limit violated (peak torque, speed);
- with the ``qp`` double-support split, no infeasible sample (the QP is constrained to be
  physical, so a flagged sample means no physical split exists);
- the point is computed at all (not ``unreachable`` or ``error``).

The result is compared with the identified toe (the design's base point) and with rigid
feet on the optimum's gait, and its sensitivity is the objective's change for K and C
±20 %.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from toeid.errors import ParameterError
from toeid.sweep.axes import TOE_AXES, axis_unit
from toeid.sweep.design import Design
from toeid.sweep.engine import Engine, EngineOptions, Progress
from toeid.sweep.evaluate import SweepInputs, evaluate_point, prepare_inputs
from toeid.sweep.search import METHODS, SearchSpace, search

__all__ = [
    "OBJECTIVES",
    "OptimizeOptions",
    "OptimizeResult",
    "constraint_violation",
    "objective_value",
    "optimize_design",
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
#: Sensitivity step.
_STEP = 0.2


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
                f"--objective {self.objective!r} is not one of {', '.join(OBJECTIVES)}",
                key="objective",
            )
        if self.method not in METHODS:
            raise ParameterError(
                f"--method {self.method!r} is not one of {', '.join(METHODS)}", key="method"
            )
        if not math.isfinite(self.min_margin):
            raise ParameterError(f"--min-margin must be finite, got {self.min_margin}")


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


def _cost(row: dict[str, Any], options: OptimizeOptions, ds_split: str) -> float:
    v = constraint_violation(row, min_margin=options.min_margin, ds_split=ds_split)
    if v["failed"]:
        return _FAILED
    if v["margin"] or v["limits"] or v["ds_infeasible"]:
        return _INFEASIBLE * (1 + 1e3 * v["margin"] + v["limits"] + 1e-3 * v["ds_infeasible"])
    return objective_value(row, options.objective)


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
        sensitivity: ``K-20%`` … ``C+20%`` → {objective, change_pct, feasible}.
        active: The constraints (and bounds) active at the optimum.
        evaluations: Every evaluated row (the search's and the reports').
        iterations: Generations or iterations of the search.
        message: The optimiser's message.
        seconds: Wall time [s].
        where: Where the points ran.
        inputs: The inputs (provenance).
    """

    design: Design
    options: OptimizeOptions
    space: SearchSpace
    optimum: dict[str, Any]
    base: dict[str, Any]
    rigid: dict[str, Any]
    rigid_base: dict[str, Any]
    sensitivity: dict[str, dict[str, Any]]
    active: tuple[str, ...]
    evaluations: tuple[dict[str, Any], ...]
    iterations: int
    message: str
    seconds: float
    where: str
    inputs: SweepInputs

    def objective(self, row: dict[str, Any]) -> float:
        """The objective of a row."""
        return objective_value(row, self.options.objective)

    def saving_pct(self, reference: dict[str, Any]) -> float | None:
        """Objective saving of the optimum against a reference row [%] (positive: lower)."""
        ref = self.objective(reference)
        if not math.isfinite(ref) or ref == 0:
            return None
        return 100.0 * (ref - self.objective(self.optimum)) / ref

    def feasible(self, row: dict[str, Any]) -> bool:
        """Whether a row meets every constraint."""
        v = constraint_violation(
            row, min_margin=self.options.min_margin, ds_split=self.design.ds_split
        )
        return not any(v.values())

    def to_dict(self) -> dict[str, Any]:
        """Content of ``summary.yaml`` (schema ``toeid/optimize-result/1``)."""
        import toeid

        def brief(row: dict[str, Any]) -> dict[str, Any]:
            keys = [*self.design.names, "status", "message", "energy", "bus_energy"]
            out = {k: row.get(k) for k in keys if k in row}
            out["objective"] = self.objective(row)
            out["min_zmp_margin_m"] = row.get("min_zmp_margin_m")
            out["limit_violations"] = row.get("limit_violations")
            out["infeasible_samples"] = row.get("infeasible_samples")
            out["feasible"] = self.feasible(row)
            return out

        return {
            "schema": "toeid/optimize-result/1",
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

        def where(row: dict[str, Any]) -> str:
            return ", ".join(
                f"{n} {row[n]:.4g} {axis_unit(n)}"
                for n in self.design.names
                if isinstance(row.get(n), float) and math.isfinite(row[n])
            )

        def pct(v: float | None) -> str:
            return "–" if v is None else f"{v:+.2f} %"

        lines = [
            f"objective: {OBJECTIVES[self.options.objective]}; ZMP margin >= "
            f"{self.options.min_margin * 1e3:g} mm, no actuator limit"
            + (", no infeasible DS sample (qp)" if self.design.ds_split == "qp" else ""),
            f"{self.options.method}: {len(self.evaluations)} points, {self.iterations} "
            f"iterations, {self.seconds:.0f} s on {self.where} ({self.message})",
            f"optimum: {where(opt)}: {self.objective(opt):.3f} {unit}, ZMP margin "
            f"{opt['min_zmp_margin_m'] * 1e3:.1f} mm"
            + ("" if self.feasible(opt) else " (NO FEASIBLE POINT FOUND)"),
            f"identified toe ({where(self.base)}): {self.objective(self.base):.3f} {unit}; "
            f"saving {pct(self.saving_pct(self.base))}",
            f"rigid feet: {self.objective(self.rigid):.3f} {unit}; saving "
            f"{pct(self.saving_pct(self.rigid))}",
            "sensitivity at the optimum: "
            + ", ".join(
                f"{k} {pct(v['change_pct'])}{'' if v['feasible'] else ' (infeasible)'}"
                for k, v in self.sensitivity.items()
            ),
            "active: " + (", ".join(self.active) if self.active else "none (interior optimum)"),
        ]
        return "\n".join(lines)


def search_space(design: Design, inputs: SweepInputs) -> SearchSpace:
    """Free variables (axes with a range) and fixed axes (one value) of a design."""
    free = [a for a in design.axes if len(a.values) > 1]
    fixed = tuple((a.name, a.values[0]) for a in design.axes if len(a.values) == 1)
    return SearchSpace(
        names=tuple(a.name for a in free),
        lower=tuple(a.bounds[0] for a in free),
        upper=tuple(a.bounds[1] for a in free),
        log=tuple(a.name in TOE_AXES or a.log for a in free),
        fixed=fixed,
    )


def _rows_batch(
    inputs: SweepInputs, batch: Sequence[tuple[int, Any]]
) -> list[tuple[int, dict[str, Any]]]:
    """Engine task: rows of (values, rigid) candidates."""
    return [(i, evaluate_point(inputs, values, rigid=rigid)) for i, (values, rigid) in batch]


def optimize_design(
    design: Design,
    options: OptimizeOptions | None = None,
    *,
    engine: EngineOptions | None = None,
    progress: Callable[[Progress], None] | None = None,
) -> OptimizeResult:
    """Find the toe (and gait keys) minimising the objective under the constraints.

    Args:
        design: The design: axes with a range are free, single values are fixed.
        options: Objective, constraints, optimiser settings.
        engine: Where the candidates run (default: a local cluster on every core).
        progress: Called after each batch of candidates.

    Returns:
        The optimum, its comparisons and sensitivity.

    Raises:
        ParameterError: Nothing free, bad bounds, bad files.
        KeyboardInterrupt: After the futures are cancelled and the cluster closed.
    """
    opts = options or OptimizeOptions()
    inputs = prepare_inputs(design, rigid=True)
    space = search_space(design, inputs)
    base_values = inputs.base_values
    evaluated: list[dict[str, Any]] = []
    start = time.perf_counter()
    eng_opts = engine or EngineOptions()
    with Engine[dict[str, Any]](eng_opts) as eng:
        shared = eng.share(inputs)
        where = (
            "serial"
            if not eng.distributed
            else (eng_opts.address() or f"local cluster ({eng.n_workers} workers)")
        )

        def rows(cands: list[tuple[dict[str, float], bool]]) -> list[dict[str, Any]]:
            items = list(enumerate(cands))

            def lost(item: tuple[int, Any], err: BaseException) -> dict[str, Any]:
                from toeid.sweep.run import failure_row

                return failure_row(inputs, item[1][0], f"{type(err).__name__}: {err}")

            got = eng.run(
                _rows_batch,
                shared,
                items,
                point_seconds=inputs.point_seconds(),
                on_failure=lost,
                progress=progress,
            )
            out = [got[i] for i, _ in items]
            evaluated.extend(out)
            return out

        cache: dict[tuple[tuple[str, float], ...], dict[str, Any]] = {}

        def many(points: list[dict[str, float]]) -> list[float]:
            got = rows([(p, False) for p in points])
            for p, r in zip(points, got, strict=True):
                cache[tuple(sorted(p.items()))] = r
            return [_cost(r, opts, design.ds_split) for r in got]

        start_point = {n: base_values[n] for n in space.names}
        start_point = {
            n: min(max(v, lo), hi)
            for (n, v), lo, hi in zip(start_point.items(), space.lower, space.upper, strict=True)
        }
        found = search(
            many,
            space,
            method=opts.method,
            maxiter=opts.maxiter,
            popsize=opts.popsize,
            tol=opts.tol,
            seed=opts.seed,
            start=start_point,
        )
        optimum = cache[tuple(sorted(found.values.items()))]
        # The references and the ±20 % neighbours, in one parallel batch.
        best = found.values
        refs: list[tuple[dict[str, float], bool]] = [
            (dict(base_values), False),
            ({k: v for k, v in best.items() if k not in TOE_AXES}, True),
            ({k: v for k, v in base_values.items() if k not in TOE_AXES}, True),
        ]
        labels = []
        base_for_toe = {n: best.get(n, base_values.get(n)) for n in ("stiffness", "damping")}
        for name, label in (("stiffness", "K"), ("damping", "C")):
            value = base_for_toe[name]
            if value is None:
                continue
            for sign in (-1, 1):
                p = dict(best)
                p.setdefault("stiffness", float(inputs.robot.toe_stiffness))
                p.setdefault("damping", float(inputs.robot.toe_damping))
                p[name] = value * (1 + sign * _STEP)
                refs.append((p, False))
                labels.append(f"{label}{'+' if sign > 0 else '-'}{int(_STEP * 100)}%")
        got = rows(refs)
        base_row, rigid_row, rigid_base_row = got[0], got[1], got[2]
        f_opt = objective_value(optimum, opts.objective)
        sensitivity: dict[str, dict[str, Any]] = {}
        active = list(space.at_bound(best))
        for label, row in zip(labels, got[3:], strict=True):
            f = objective_value(row, opts.objective)
            v = constraint_violation(row, min_margin=opts.min_margin, ds_split=design.ds_split)
            sensitivity[label] = {
                "objective": f,
                "change_pct": 100.0 * (f - f_opt) / f_opt if f_opt and math.isfinite(f) else None,
                "feasible": not any(v.values()),
                "min_zmp_margin_m": row["min_zmp_margin_m"],
            }
            for key, what in (
                ("margin", f"ZMP margin >= {opts.min_margin * 1e3:g} mm"),
                ("limits", "actuator limits"),
                ("ds_infeasible", "no infeasible DS sample"),
            ):
                if v[key] and f < f_opt and f"{what} (blocks {label})" not in active:
                    active.append(f"{what} (blocks {label})")
        margin_slack = float(optimum["min_zmp_margin_m"]) - opts.min_margin
        if 0 <= margin_slack < 1e-3:
            active.append(
                f"ZMP margin >= {opts.min_margin * 1e3:g} mm (slack {margin_slack * 1e3:.2f} mm)"
            )
    return OptimizeResult(
        design=design,
        options=opts,
        space=space,
        optimum=optimum,
        base=base_row,
        rigid=rigid_row,
        rigid_base=rigid_base_row,
        sensitivity=sensitivity,
        active=tuple(dict.fromkeys(active)),
        evaluations=tuple(evaluated),
        iterations=found.iterations,
        message=found.message,
        seconds=time.perf_counter() - start,
        where=where,
        inputs=inputs,
    )


def write_optimization(out_dir: Any, result: OptimizeResult) -> list[Any]:
    """Write ``summary.yaml`` and ``evaluations.parquet`` (or ``.csv``) atomically."""
    from pathlib import Path

    import pandas as pd

    from toeid.io import atomic_output_dir, write_yaml
    from toeid.sweep.outputs import write_table

    frame = pd.DataFrame(list(result.evaluations))
    frame.insert(0, "evaluation", range(len(frame)))
    frame["objective"] = [result.objective(r) for r in result.evaluations]
    frame["feasible"] = [result.feasible(r) for r in result.evaluations]
    with atomic_output_dir(out_dir) as tmp:
        table = write_table(frame, tmp, stem="evaluations")
        write_yaml(tmp / "summary.yaml", result.to_dict())
    return [Path(out_dir) / table, Path(out_dir) / "summary.yaml"]
