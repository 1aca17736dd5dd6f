"""What an optimum says about each free parameter: determined by the objective, or not.

An optimiser always returns a point, even along a direction in which the objective does
not change; that point is then arbitrary. :func:`determine_parameters` evaluates, for
each free variable with the others at the optimum, the objective at both bounds, at
interior points between them (evenly in search coordinates: in log for K and C) and at
±20 %, and compares its change with a stated fraction of the optimum's objective
(:data:`UNDETERMINED_FRACTION`, 0.05 %). Below it, the variable is not determined by this
objective within its bounds: the result is the range of values the objective cannot tell
apart from the optimum, not a point.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from toeid.sweep.axes import axis_unit
from toeid.sweep.search import SearchSpace

__all__ = [
    "LINE_POINTS",
    "UNDETERMINED_FRACTION",
    "Determination",
    "determine_parameters",
    "parameter_label",
]

#: Objective change (relative to the optimum's) below which a variable is not determined,
#: 0.05 %: on the shipped walk 0.66 J of 1314 J, less than the model's own step choice moves
#: the energy (planner step 5 ms against 1 ms: 1313.09 against 1313.97 J, 0.07 %).
UNDETERMINED_FRACTION = 5e-4
#: Points across each bound, both bounds included (evenly in search coordinates).
LINE_POINTS = 5
#: The local step, ±20 % of the optimum's value.
LOCAL_STEP = 0.2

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
        change_bound_pct: Largest minus smallest objective over the points across the
            bound, relative to the optimum's objective [%].
        change_local_pct: The same over the optimum and its ±20 % neighbours [%].
        determined: Whether ``change_bound_pct`` reaches ``fraction``.
        range: The values whose objective is within ``fraction`` of the optimum's (with
            the bounds' points in between): the answer when not determined.
        fraction: The threshold, as a fraction of the optimum's objective.
        better: A value on the line whose objective is lower than the optimum's by more
            than ``fraction``, and by how much [%] (the search had not converged), if any.
    """

    name: str
    value: float
    bounds: tuple[float, float]
    change_bound_pct: float
    change_local_pct: float
    determined: bool
    range: tuple[float, float]
    fraction: float = UNDETERMINED_FRACTION
    better: tuple[float, float] | None = None

    def statement(self) -> str:
        """One line for the summary."""
        label, unit = parameter_label(self.name), axis_unit(self.name)
        lo, hi = self.bounds
        where = (
            f"{self.change_bound_pct:.2g} % over [{lo:.4g}, {hi:.4g}] {unit}, "
            f"{self.change_local_pct:.2g} % over ±{100 * LOCAL_STEP:g} %"
        )
        if self.determined:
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
            "lower_on_line": None
            if self.better is None
            else {"value": self.better[0], "objective_lower_pct": self.better[1]},
            "statement": self.statement(),
        }


def line_values(space: SearchSpace, name: str, best: Values) -> tuple[list[float], list[float]]:
    """The values of ``name`` tried across its bound and at ±20 % of ``best``'s."""
    k = space.names.index(name)
    (lo_x, hi_x), lo, hi, log = space.bounds()[k], space.lower[k], space.upper[k], space.log[k]
    across = []
    for i in range(LINE_POINTS):
        x = lo_x + (hi_x - lo_x) * i / (LINE_POINTS - 1)
        across.append(min(max(math.exp(x) if log else x, lo), hi))
    across[0], across[-1] = lo, hi
    v = best[name]
    local = [min(max(v * (1 + s * LOCAL_STEP), lo), hi) for s in (-1, 1)]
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
    points: list[Values] = []
    spans: dict[str, tuple[list[float], list[float]]] = {}
    for name in space.names:
        across, local = line_values(space, name, best)
        spans[name] = (across, local)
        points += [{**best, name: v} for v in (*across, *local)]
    values = list(evaluate(points))
    out: dict[str, Determination] = {}
    at = 0
    for name in space.names:
        across, local = spans[name]
        f_across = values[at : at + len(across)]
        f_local = values[at + len(across) : at + len(across) + len(local)]
        at += len(across) + len(local)
        line = sorted(
            [
                (best[name], objective),
                *zip(across, f_across, strict=True),
                *zip(local, f_local, strict=True),
            ]
        )
        ok = [(v, f) for v, f in line if math.isfinite(f)]
        bound_change = _change(f for _, f in ok)
        local_change = _change([objective, *(f for f in f_local if math.isfinite(f))])
        scale = abs(objective) if objective else 1.0
        flat = [v for v, f in ok if abs(f - objective) <= fraction * scale]
        low_v, low_f = min(ok, key=lambda vf: vf[1]) if ok else (best[name], objective)
        # lower by more than the threshold: the search stopped short of the line's minimum
        gain = objective - low_f
        better = (low_v, 100.0 * gain / scale) if gain > fraction * scale else None
        out[name] = Determination(
            name=name,
            value=float(best[name]),
            bounds=(space.lower[space.names.index(name)], space.upper[space.names.index(name)]),
            change_bound_pct=100.0 * bound_change / scale,
            change_local_pct=100.0 * local_change / scale,
            determined=bound_change >= fraction * scale,
            range=(min(flat), max(flat)) if flat else (best[name], best[name]),
            fraction=fraction,
            better=better,
        )
    return out


def _change(values: Any) -> float:
    got = [float(v) for v in values]
    return max(got) - min(got) if got else 0.0
