"""What an optimum says about each free parameter: determined by the objective, or not.

An optimiser always returns a point, even along a direction in which the objective does
not change; that point is then arbitrary. :func:`determine_parameters` evaluates, for
each free variable with the others at the optimum, the objective at both bounds, at
interior points between them (evenly in search coordinates: in log for K and C) and at
±20 % (of the value on a log axis, of the bound span on a linear one), and compares its
change over the feasible points with a stated fraction of the optimum's objective
(:data:`UNDETERMINED_FRACTION`, 0.05 %). Below it, the variable is not determined by this
objective within its bounds: the result is the range of values the objective cannot tell
apart from the optimum, not a point. An optimum beside infeasible points is probed
towards them first: a change cannot be read from points the constraints leave out.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from toeid.sweep.axes import axis_unit
from toeid.sweep.search import SearchSpace

__all__ = [
    "EDGE_POINTS",
    "LINE_POINTS",
    "UNDETERMINED_FRACTION",
    "Determination",
    "determine_parameters",
    "edge_values",
    "local_step",
    "parameter_label",
]

#: Objective change (relative to the optimum's) below which a variable is not determined,
#: 0.05 %: on the shipped walk 0.66 J of 1314 J, less than the model's own step choice moves
#: the energy (planner step 5 ms against 1 ms: 1313.09 against 1313.97 J, 0.07 %).
UNDETERMINED_FRACTION = 5e-4
#: Points across each bound, both bounds included (evenly in search coordinates).
LINE_POINTS = 5
#: The local step: ±20 % of the optimum's value on a log axis, of the bound span on a
#: linear one (whose values can be 0 or negative, where a relative step does not move).
LOCAL_STEP = 0.2
#: Points between the optimum and an infeasible nearest neighbour (evenly in search
#: coordinates): three put the nearest a quarter of the way, so a feasible region a
#: quarter as wide as the gap is still seen.
EDGE_POINTS = 3

Values = dict[str, float]


def parameter_label(name: str) -> str:
    """The symbol of a design axis: ``K``, ``C``, else the axis name."""
    return {"stiffness": "K", "damping": "C"}.get(name, name)


@dataclass(frozen=True)
class Determination:
    """What the objective says about one free variable.

    Attributes:
        name: The axis.
        value: The optimum's value.
        bounds: The search bounds (lower, upper).
        change_bound_pct: Largest minus smallest objective over the feasible points
            across the bound, relative to the optimum's objective [%].
        change_local_pct: The same over the optimum and its two :func:`local_step`
            neighbours [%] (``None`` when neither is feasible and apart from the optimum).
        range: The values whose objective is within ``fraction`` of the optimum's (with
            the bounds' points in between): the answer when not determined.
        fraction: The threshold, as a fraction of the optimum's objective.
        better: A value on the line whose objective is lower than the optimum's by more
            than ``fraction``, and by how much [%] (the search had not converged), if any.
        feasible: Smallest and largest feasible value tried (the optimum's included).
        log: Whether the axis is searched in log (its local step is then ±20 % of the
            value, else of the bound span).
    """

    name: str
    value: float
    bounds: tuple[float, float]
    change_bound_pct: float
    change_local_pct: float | None
    range: tuple[float, float]
    fraction: float = UNDETERMINED_FRACTION
    better: tuple[float, float] | None = None
    feasible: tuple[float, float] | None = None
    log: bool = False

    @property
    def pinned(self) -> bool:
        """Whether no value tried but the optimum's meets the constraints."""
        return self.feasible is not None and self.feasible[0] == self.feasible[1]

    @property
    def determined(self) -> bool:
        """Whether ``change_bound_pct`` reaches ``fraction``, or the constraints set the value."""
        return self.pinned or self.change_bound_pct >= 100.0 * self.fraction

    def statement(self) -> str:
        """One line for the summary."""
        label, unit = parameter_label(self.name), axis_unit(self.name)
        lo, hi = self.bounds
        span = f"[{lo:.4g}, {hi:.4g}] {unit}"
        if self.feasible is not None and self.feasible != self.bounds:
            span = (
                f"the feasible [{self.feasible[0]:.4g}, {self.feasible[1]:.4g}] of "
                f"[{lo:.4g}, {hi:.4g}] {unit}"
            )
        step = f"±{100 * LOCAL_STEP:g} %" + ("" if self.log else " of the bound span")
        local = (
            f"{self.change_local_pct:.2g} % over {step}"
            if self.change_local_pct is not None
            else f"no feasible point at {step}"
        )
        where = f"{self.change_bound_pct:.2g} % over {span}, {local}"
        if self.pinned:
            text = (
                f"{label} = {self.value:.4g} {unit} is set by the constraints: no other value "
                f"tried in [{lo:.4g}, {hi:.4g}] {unit} meets them"
            )
        elif self.determined:
            text = f"{label} = {self.value:.4g} {unit} (objective changes {where})"
        else:
            text = (
                f"{label} is not determined by this objective within its bounds: any {label} "
                f"in [{self.range[0]:.4g}, {self.range[1]:.4g}] {unit} is as good (objective "
                f"changes {where}, under {100 * self.fraction:g} %)"
            )
        if self.better is not None:
            text += (
                f"; {label} = {self.better[0]:.4g} {unit} is {self.better[1]:.2g} % lower: the "
                "search had not converged (raise maxiter or popsize)"
            )
        return text

    def to_dict(self) -> dict[str, Any]:
        """Plain content for ``summary.yaml``."""
        return {
            "value": self.value,
            "bounds": list(self.bounds),
            "change_over_bounds_pct": self.change_bound_pct,
            "change_over_20pct_pct": self.change_local_pct,
            "determined": self.determined,
            "range": list(self.range),
            "threshold_pct": 100 * self.fraction,
            "feasible_tried": None if self.feasible is None else list(self.feasible),
            "lower_on_line": None
            if self.better is None
            else {"value": self.better[0], "objective_lower_pct": self.better[1]},
            "statement": self.statement(),
        }


def local_step(value: float, span: float | None) -> tuple[float, float]:
    """The two local neighbours of ``value`` on an axis, before any clipping to its bounds.

    Args:
        value: The optimum's value.
        span: The axis's bound span (upper minus lower) on a linear axis, ``None`` on a
            log one.

    Returns:
        ``value`` minus and plus :data:`LOCAL_STEP` of ``span``, or of ``value`` itself on
        a log axis.
    """
    step = LOCAL_STEP * (value if span is None else span)
    return value - step, value + step


def line_values(space: SearchSpace, name: str, best: Values) -> tuple[list[float], list[float]]:
    """The values of ``name`` tried across its bound and at ``best``'s :func:`local_step`."""
    k = space.names.index(name)
    (lo_x, hi_x), lo, hi, log = space.bounds()[k], space.lower[k], space.upper[k], space.log[k]
    across = []
    for i in range(LINE_POINTS):
        x = lo_x + (hi_x - lo_x) * i / (LINE_POINTS - 1)
        across.append(min(max(math.exp(x) if log else x, lo), hi))
    across[0], across[-1] = lo, hi
    local = [min(max(u, lo), hi) for u in local_step(best[name], None if log else hi - lo)]
    return across, local


def determine_parameters(
    space: SearchSpace,
    best: Values,
    objective: float,
    evaluate: Callable[[list[Values]], Sequence[float]],
    *,
    fraction: float = UNDETERMINED_FRACTION,
) -> dict[str, Determination]:
    """Whether the objective determines each free variable within its bounds.

    The verdict is over the feasible points of each line. Where the optimum's nearest
    line point on a side is infeasible, the line says nothing of that side; a second
    batch then tries :data:`EDGE_POINTS` points between the optimum and it. A variable
    with no other feasible value is set by the constraints: determined.

    Args:
        space: The free variables and bounds.
        best: The optimum's values (every free variable).
        objective: The optimum's objective.
        evaluate: Objective of each of a list of points (run as one batch); infeasible
            points give NaN or inf, and are left out.
        fraction: Relative change below which a variable is not determined.

    Returns:
        Variable → its determination.
    """
    spans = {name: line_values(space, name, best) for name in space.names}
    lines = _evaluate_lines(
        best, evaluate, {name: [*across, *local] for name, (across, local) in spans.items()}
    )
    edges = _evaluate_lines(
        best, evaluate, {name: edge_values(space, name, best, lines[name]) for name in lines}
    )
    out: dict[str, Determination] = {}
    scale = abs(objective) if objective else 1.0
    for name in space.names:
        line = sorted([(best[name], objective), *lines[name], *edges[name]])
        ok = [(v, f) for v, f in line if math.isfinite(f)]
        bound_change = _change(f for _, f in ok)
        local = lines[name][-len(spans[name][1]) :]
        near = [f for v, f in local if v != best[name] and math.isfinite(f)]
        flat = [v for v, f in ok if abs(f - objective) <= fraction * scale]
        low_v, low_f = min(ok, key=lambda vf: vf[1]) if ok else (best[name], objective)
        # lower by more than the threshold: the search stopped short of the line's minimum
        gain = objective - low_f
        k = space.names.index(name)
        out[name] = Determination(
            name=name,
            value=float(best[name]),
            bounds=(space.lower[k], space.upper[k]),
            change_bound_pct=100.0 * bound_change / scale,
            change_local_pct=100.0 * _change([objective, *near]) / scale if near else None,
            range=(min(flat), max(flat)) if flat else (best[name], best[name]),
            fraction=fraction,
            better=(low_v, 100.0 * gain / scale) if gain > fraction * scale else None,
            feasible=(min(v for v, _ in ok), max(v for v, _ in ok)) if ok else None,
            log=space.log[k],
        )
    return out


def edge_values(
    space: SearchSpace, name: str, best: Values, line: Sequence[tuple[float, float]]
) -> list[float]:
    """Values between the optimum and its nearest line point on a side where that is infeasible.

    Args:
        space: The free variables and bounds.
        name: The variable.
        best: The optimum's values.
        line: (value, objective) of the line's points (NaN or inf: infeasible).

    Returns:
        :data:`EDGE_POINTS` values per such side, evenly in search coordinates.
    """
    k = space.names.index(name)
    log, v = space.log[k], best[name]

    def x(value: float) -> float:
        return math.log(value) if log else value

    out: list[float] = []
    for side in (-1, 1):
        beyond = [(abs(x(u) - x(v)), u, f) for u, f in line if (u - v) * side > 0]
        if not beyond:
            continue
        _, u, f = min(beyond)
        if math.isfinite(f):
            continue
        for i in range(1, EDGE_POINTS + 1):
            t = x(v) + (x(u) - x(v)) * i / (EDGE_POINTS + 1)
            out.append(math.exp(t) if log else t)
    return out


def _evaluate_lines(
    best: Values,
    evaluate: Callable[[list[Values]], Sequence[float]],
    values: dict[str, list[float]],
) -> dict[str, list[tuple[float, float]]]:
    """(value, objective) along each variable's line, every point in one batch."""
    points = [{**best, name: v} for name, vs in values.items() for v in vs]
    got = list(evaluate(points)) if points else []
    out: dict[str, list[tuple[float, float]]] = {}
    at = 0
    for name, vs in values.items():
        out[name] = list(zip(vs, got[at : at + len(vs)], strict=True))
        at += len(vs)
    return out


def _change(values: Any) -> float:
    got = [float(v) for v in values]
    return max(got) - min(got) if got else 0.0
