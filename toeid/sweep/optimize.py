"""``toeid optimize``: the toe (and gait keys) that minimise a gait's energy, kept stable.

The paper's closing question (§7): which K and C minimise the energy of the gait while
keeping it stable. The free variables are the design's axes with more than one value,
bounded by their smallest and largest value (K and C searched in log; a toe length
linearly, unless given as a ``log:`` range). Each candidate is
a full point of :mod:`toeid.sweep.evaluate` (plan → toe ODE → ZMP → dynamics → energy),
a generation's candidates run in parallel on the engine.

Constraints (a candidate that breaks one is ranked after every feasible candidate, by how
far it is from feasible):

- the planner's minimum ZMP margin ≥ ``min_margin`` (default 10 mm);
- no actuator limit violated (peak torque, speed);
- with the ``qp`` double-support split, no infeasible sample (the QP is constrained to be
  physical, so a flagged sample means no physical split exists);
- the point is computed at all (not ``unreachable`` or ``error``).

A search in which no candidate meets every constraint has no optimum: it is refused
(:class:`InfeasibleError`, naming the constraint and the best value reached) and nothing
is written.

The result is compared with the identified toe (the design's base point) and with rigid
feet on the optimum's gait, and its sensitivity is the objective's change for K and C
±20 % (the toe file's values when the design does not search them) and for every other
free variable ±20 % of its value when it is searched in log, else ±20 % of its bound span
(within the bounds: a relative step does not move a value of 0).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

from toeid.errors import InfeasibleError
from toeid.parallel.engine import Engine, EngineOptions, Progress
from toeid.sweep.axes import TOE_AXES, axis_unit
from toeid.sweep.design import Design
from toeid.sweep.determined import (
    LINE_POINTS,
    LOCAL_STEP,
    Determination,
    determine_parameters,
    local_step,
    parameter_label,
)
from toeid.sweep.evaluate import SweepInputs, evaluate_point, failure_row, prepare_inputs
from toeid.sweep.objectives import (
    OBJECTIVES,
    OptimizeOptions,
    candidate_cost,
    check_objective,
    constraint_violation,
    objective_value,
)
from toeid.sweep.optimum import OptimizeResult, write_optimization
from toeid.sweep.row import SweepRow
from toeid.sweep.saving import SavingInterval, pair_batch, saving_draws, saving_interval
from toeid.sweep.search import SearchSpace, population_size, search

__all__ = [
    "OBJECTIVES",
    "OptimizeOptions",
    "OptimizeResult",
    "check_feasible",
    "constraint_violation",
    "objective_value",
    "optimize_design",
    "search_space",
    "write_optimization",
]

#: Axes always searched in log (K and C span decades).
_LOG_AXES = ("stiffness", "damping")

#: The references run with the neighbours: the identified toe, rigid feet on the
#: optimum's gait and on the base gait.
_REFERENCES = 3


def search_space(design: Design) -> SearchSpace:
    """Free variables (axes with a range) and fixed axes (one value) of a design."""
    free = [a for a in design.axes if len(a.values) > 1]
    fixed = tuple((a.name, a.values[0]) for a in design.axes if len(a.values) == 1)
    return SearchSpace(
        names=tuple(a.name for a in free),
        lower=tuple(a.bounds[0] for a in free),
        upper=tuple(a.bounds[1] for a in free),
        log=tuple(a.name in _LOG_AXES or a.log for a in free),
        fixed=fixed,
    )


def _toed(points: list[dict[str, float]]) -> list[tuple[dict[str, float], bool]]:
    """Candidates on the toed robot."""
    return [(p, False) for p in points]


def _feasible_objective(row: SweepRow, opts: OptimizeOptions, design: Design) -> float:
    """A row's objective, NaN when it breaks a constraint (it tells nothing of the optimum)."""
    v = constraint_violation(row, min_margin=opts.min_margin, ds_split=design.ds_split)
    return math.nan if any(v.values()) else objective_value(row, opts.objective)


def check_feasible(
    found: SweepRow, evaluated: Sequence[SweepRow], opts: OptimizeOptions, design: Design
) -> None:
    """Refuse a search whose best candidate breaks a constraint: it found no optimum.

    Args:
        found: The search's best candidate.
        evaluated: Every candidate evaluated.
        opts: The objective and constraints.
        design: The design (its split, its file for the message).

    Raises:
        InfeasibleError: ``found`` breaks a constraint; the message names the first it
            breaks, the best value any candidate reached and where, and what to change.
    """
    v = constraint_violation(found, min_margin=opts.min_margin, ds_split=design.ds_split)
    if not any(v.values()):
        return
    computed = [(r, r.measures) for r in evaluated if r.measures is not None and r.status.computed]
    tried = f"{len(evaluated)} designs tried"
    axes = f"widen the axes of {design.path}"
    if v["failed"] or not computed:
        raise InfeasibleError(
            f"no design could be computed ({tried}; the last: {found.message}); {axes}",
            row=found,
        )

    def at(row: SweepRow) -> str:
        return ", ".join(
            f"{n} {row.values[n]:.4g} {axis_unit(n)}".rstrip()
            for n in design.names
            if math.isfinite(row.values[n])
        )

    if v["margin"]:
        best, m = max(computed, key=lambda rm: float(rm[1].min_zmp_margin_m))
        message = (
            f"no design meets ZMP margin >= {opts.min_margin * 1e3:g} mm (best "
            f"{m.min_zmp_margin_m * 1e3:.1f} mm at {at(best)}, {tried}); lower "
            f"min_margin or {axes}"
        )
    elif v["limits"]:
        best, m = min(computed, key=lambda rm: float(rm[1].limit_violations))
        message = (
            f"no design stays within the actuator limits (fewest {m.limit_violations:g} "
            f"violated at {at(best)}, {tried}); {axes} (a slower gait) or raise the limits "
            "in the robot file"
        )
    else:
        best, m = min(computed, key=lambda rm: float(rm[1].infeasible_samples))
        message = (
            f"no design has a physical double-support split (fewest {m.infeasible_samples:g} "
            f"infeasible samples at {at(best)}, {tried}); {axes} or raise the friction"
        )
    raise InfeasibleError(message, row=best)


#: Times the determination's lines are drawn again through a better point they found.
_RECENTRE = 3


def _best_evaluated(
    space: SearchSpace, evaluated: list[SweepRow], opts: OptimizeOptions, design: Design
) -> SweepRow | None:
    """The feasible toed point within the bounds with the lowest objective, if any."""
    inside = [
        row
        for row in evaluated
        if all(
            math.isfinite(v := row.values.get(n, math.nan)) and lo <= v <= hi
            for n, lo, hi in zip(space.names, space.lower, space.upper, strict=True)
        )
        and math.isfinite(_feasible_objective(row, opts, design))
    ]
    return min(inside, key=lambda r: candidate_cost(r, opts, design.ds_split), default=None)


def _sensitivity_axes(space: SearchSpace) -> tuple[str, ...]:
    """The axes of the sensitivity: K and C, searched or not, then every other free variable."""
    return (*_LOG_AXES, *(n for n in space.names if n not in _LOG_AXES))


def _neighbours(
    space: SearchSpace, best: dict[str, float], toe: dict[str, float]
) -> list[tuple[str, dict[str, float]]]:
    """The local points of the sensitivity, labelled (``K-20%``, ``heel_off_deg+20%span``).

    K and C move ±20 % from the optimum's value, or the toe file's (``toe``) when the design
    does not search them; so does another variable searched in log. A step past a bound
    is taken as it is (a lower objective there shows what the bound holds back). A
    linear variable moves ±20 % of its bound span, within the bounds; a step the bound
    leaves at the optimum is not sent.
    """
    centre = {**toe, **best}
    pct = f"{int(100 * LOCAL_STEP)}%"
    out = []
    for name in _sensitivity_axes(space):
        k = space.names.index(name) if name in space.names else None
        v = centre[name]
        if k is None or space.log[k]:
            steps, suffix = local_step(v, None), pct
        else:
            lo, hi = space.lower[k], space.upper[k]
            down, up = local_step(v, hi - lo)
            steps, suffix = (max(down, lo), min(up, hi)), f"{pct}span"
        for sign, u in zip("-+", steps, strict=True):
            if u != v:
                out.append((f"{parameter_label(name)}{sign}{suffix}", {**centre, name: u}))
    return out


def _largest_batch(space: SearchSpace, opts: OptimizeOptions, design: Design) -> int:
    """The most points one engine run of :func:`optimize_design` gets.

    A generation of differential evolution (Nelder–Mead asks for one point at a time), the
    references with the sensitivity's neighbours, the determination's lines, the paired
    draws.
    """
    n = len(space.names)
    generation = population_size(n, opts.popsize) if opts.method != "nelder-mead" else 1
    neighbours = _REFERENCES + 2 * len(_sensitivity_axes(space))
    return max(generation, neighbours, (LINE_POINTS + 2) * n, design.uncertainty or 0)


def _rows_batch(
    inputs: SweepInputs, batch: Sequence[tuple[int, Any]]
) -> list[tuple[int, SweepRow]]:
    """Engine task: rows of (values, rigid) candidates."""
    return [(i, evaluate_point(inputs, values, rigid=rigid)) for i, (values, rigid) in batch]


def optimize_design(
    design: Design,
    options: OptimizeOptions | None = None,
    *,
    engine: EngineOptions | None = None,
    progress: Callable[[Progress], None] | None = None,
    inputs: SweepInputs | None = None,
) -> OptimizeResult:
    """Find the toe (and gait keys) minimising the objective under the constraints.

    Args:
        design: The design: axes with a range are free, single values are fixed.
        options: Objective, constraints, optimiser settings.
        engine: Where the candidates run (default: a local cluster on every core).
        progress: Called after each batch of candidates.
        inputs: The design's files as read by ``prepare_inputs(design, rigid=True)``
            (default: read here).

    Returns:
        The optimum, its comparisons and sensitivity.

    Raises:
        ParameterError: Nothing free, bad bounds, bad files, an objective over joint
            groups the robot does not have.
        InfeasibleError: No candidate met every constraint (see :func:`check_feasible`).
        KeyboardInterrupt: After the futures are cancelled and the cluster closed.
    """
    opts = options or OptimizeOptions()
    inputs = inputs or prepare_inputs(design, rigid=True)
    check_objective(opts.objective, inputs.joints)
    space = search_space(design)
    base_values = inputs.base_values
    evaluated: list[SweepRow] = []
    start = time.perf_counter()
    with Engine[Any](engine, points=_largest_batch(space, opts, design)) as eng:
        shared = eng.share(inputs)
        where = eng.where

        def rows(cands: list[tuple[dict[str, float], bool]]) -> list[SweepRow]:
            items = list(enumerate(cands))

            got = eng.run(
                _rows_batch,
                shared,
                items,
                point_seconds=inputs.point_seconds(),
                on_failure=lambda item, err: failure_row(inputs, item[1][0], err),
                progress=progress,
            )
            out = [got[i] for i, _ in items]
            evaluated.extend(out)
            return out

        cache: dict[tuple[tuple[str, float], ...], SweepRow] = {}

        def many(points: list[dict[str, float]]) -> list[float]:
            got = rows([(p, False) for p in points])
            for p, r in zip(points, got, strict=True):
                cache[tuple(sorted(p.items()))] = r
            return [candidate_cost(r, opts, design.ds_split) for r in got]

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
        check_feasible(optimum, evaluated, opts, design)
        best = found.values

        def determine() -> dict[str, Determination]:
            return determine_parameters(
                space,
                best,
                objective_value(optimum, opts.objective),
                lambda points: [_feasible_objective(r, opts, design) for r in rows(_toed(points))],
            )

        # The determination's lines reach every bound: a point on them may beat the
        # search's own optimum (an objective that falls towards a bound the search
        # stopped short of). The optimum is the best feasible point evaluated, and the
        # lines are drawn again through it (a few times at most: a search far from
        # converged is said by the determination's own "better" point).
        for _ in range(_RECENTRE):
            determination = determine()
            better = _best_evaluated(space, evaluated, opts, design)
            cost = candidate_cost(optimum, opts, design.ds_split)
            if better is None or candidate_cost(better, opts, design.ds_split) >= cost:
                break
            optimum, best = better, {n: better.values[n] for n in space.names}
        else:
            determination = determine()
        # The references and the sensitivity's neighbours, in one parallel batch.
        refs: list[tuple[dict[str, float], bool]] = [
            (dict(base_values), False),
            ({k: v for k, v in best.items() if k not in TOE_AXES}, True),
            ({k: v for k, v in base_values.items() if k not in TOE_AXES}, True),
        ]
        toe = {
            "stiffness": float(inputs.robot.toe_stiffness),
            "damping": float(inputs.robot.toe_damping),
        }
        moves = _neighbours(space, best, toe)
        labels = [label for label, _ in moves]
        got = rows(refs + [(p, False) for _, p in moves])
        base_row, rigid_row, rigid_base_row = got[0], got[1], got[2]
        f_opt = objective_value(optimum, opts.objective)
        sensitivity: dict[str, dict[str, Any]] = {}
        active = list(space.at_bound(best))
        for label, row in zip(labels, got[len(refs) :], strict=True):
            f = objective_value(row, opts.objective)
            v = constraint_violation(row, min_margin=opts.min_margin, ds_split=design.ds_split)
            sensitivity[label] = {
                "objective": f,
                "change_pct": 100.0 * (f - f_opt) / f_opt if f_opt and math.isfinite(f) else None,
                "feasible": not any(v.values()),
                "min_zmp_margin_m": row.min_zmp_margin_m,
            }
            for key, what in (
                ("margin", f"ZMP margin >= {opts.min_margin * 1e3:g} mm"),
                ("limits", "actuator limits"),
                ("ds_infeasible", "no infeasible DS sample"),
            ):
                if v[key] and f < f_opt and f"{what} (blocks {label})" not in active:
                    active.append(f"{what} (blocks {label})")
        saving = None
        if design.uncertainty is not None:
            saving = _saving(eng, shared, inputs, design, opts, best, base_values)
        margin_slack = float(optimum.min_zmp_margin_m) - opts.min_margin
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
        determination=determination,
        evaluations=tuple(evaluated),
        iterations=found.iterations,
        message=found.message,
        seconds=time.perf_counter() - start,
        where=where,
        inputs=inputs,
        saving=saving,
    )


def _saving(
    eng: Engine[Any],
    shared: object,
    inputs: SweepInputs,
    design: Design,
    opts: OptimizeOptions,
    best: dict[str, float],
    base_values: dict[str, float],
) -> SavingInterval:
    """The optimum's saving against the identified toe over the design's paired draws."""
    pairs, drawn = saving_draws(
        inputs,
        optimum=best,
        base=base_values,
        draws=design.uncertainty or 0,
        seed=opts.seed,
        toe=inputs.toe,
        transmission=inputs.transmission,
        transmission_path=str(design.transmission or "transmission.yaml"),
    )

    got = eng.run(
        pair_batch,
        shared,
        list(enumerate(pairs)),
        point_seconds=2 * inputs.point_seconds(),
    )
    rows = [got[i] for i in range(len(pairs))]
    return saving_interval(rows, opts.objective, drawn=drawn, seed=opts.seed)
