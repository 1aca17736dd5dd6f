"""Box-bounded search over design axes with ``scipy.optimize`` (the optimiser core).

:func:`search` minimises a scalar cost over a box. It searches the logarithm of the toe's
K and C (and of any axis given as a ``log:`` range), with either

- ``differential-evolution`` (:func:`scipy.optimize.differential_evolution`, deferred
  updating: each generation is one batch of evaluations, run in parallel by the caller's
  ``evaluate_many``), or
- ``nelder-mead`` (:func:`scipy.optimize.minimize`, bounded; inherently sequential,
  useful to refine from the base point).

Every evaluated point is cached, so the polish and the reports never recompute one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from toeid.errors import ParameterError

__all__ = [
    "METHODS",
    "SearchResult",
    "SearchSpace",
    "check_search_settings",
    "population_size",
    "search",
]

METHODS = ("differential-evolution", "nelder-mead")

Values = dict[str, float]


#: Most generations or iterations of one search: each runs at least one whole walk
#: (~1 s), so 10,000 are hours of work; more is a run that never ends.
MAX_ITER = 10_000
#: Most candidates per variable: one generation of differential evolution runs this many
#: walks per variable (scipy's default is 15).
MAX_POPSIZE = 1_000


def check_search_settings(*, maxiter: int, popsize: int, seed: int) -> None:
    """Refuse settings the optimisers cannot take, before any point runs.

    Raises:
        ParameterError: ``maxiter`` outside [1, :data:`MAX_ITER`], ``popsize`` outside
            [2, :data:`MAX_POPSIZE`] or a negative ``seed``, each with its keyword as
            ``key``.
    """
    if not 1 <= maxiter <= MAX_ITER:
        raise ParameterError(
            f"maxiter must be >= 1 and <= {MAX_ITER:,} (generations or iterations, each at "
            f"least one walk), got {maxiter:,}",
            key="maxiter",
        )
    if not 2 <= popsize <= MAX_POPSIZE:
        raise ParameterError(
            f"popsize must be >= 2 and <= {MAX_POPSIZE:,} (candidates per variable, each a "
            f"walk every generation), got {popsize:,}",
            key="popsize",
        )
    if seed < 0:
        raise ParameterError(
            f"seed must be a non-negative integer (numpy's generators take no other), got {seed}",
            key="seed",
        )


def population_size(n_variables: int, popsize: int) -> int:
    """Differential evolution's population: ``popsize`` per variable, at least 5."""
    return max(5, popsize * n_variables)


@dataclass(frozen=True)
class SearchSpace:
    """The free variables and their bounds.

    Attributes:
        names: Variable names.
        lower: Lower bounds, in the variables' units.
        upper: Upper bounds.
        log: Whether each variable is searched in log (then its bounds must be > 0).
        fixed: Axes with a single value, held there.
    """

    names: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    log: tuple[bool, ...]
    fixed: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        if not self.names:
            raise ParameterError("nothing to optimise: give at least one axis a range")
        for name, lo, hi, lg in zip(self.names, self.lower, self.upper, self.log, strict=True):
            if not lo < hi:
                raise ParameterError(f"{name}: the bounds [{lo:g}, {hi:g}] are empty", key=name)
            if lg and lo <= 0:
                raise ParameterError(
                    f"{name}: a log search needs bounds > 0, got [{lo:g}, {hi:g}]", key=name
                )

    def to_values(self, x: Sequence[float]) -> Values:
        """Search coordinates → axis values (fixed axes included)."""
        out = dict(self.fixed)
        for name, xi, lg, lo, hi in zip(
            self.names, x, self.log, self.lower, self.upper, strict=True
        ):
            v = math.exp(xi) if lg else float(xi)
            out[name] = min(max(v, lo), hi)  # exp(log(hi)) may round past hi
        return out

    def to_x(self, values: Values) -> list[float]:
        """Axis values → search coordinates."""
        return [
            math.log(values[n]) if lg else float(values[n])
            for n, lg in zip(self.names, self.log, strict=True)
        ]

    def bounds(self) -> list[tuple[float, float]]:
        """Bounds in search coordinates."""
        return [
            (math.log(lo), math.log(hi)) if lg else (lo, hi)
            for lo, hi, lg in zip(self.lower, self.upper, self.log, strict=True)
        ]

    def at_bound(self, values: Values, rel: float = 0.01) -> list[str]:
        """Variables within ``rel`` of the box width (in search coordinates) of a bound."""
        out = []
        for name, (lo, hi), x in zip(self.names, self.bounds(), self.to_x(values), strict=True):
            width = hi - lo
            if x - lo <= rel * width:
                out.append(f"{name} at its lower bound")
            elif hi - x <= rel * width:
                out.append(f"{name} at its upper bound")
        return out


@dataclass(frozen=True)
class SearchResult:
    """What the search found.

    Attributes:
        values: The best point's axis values.
        cost: Its cost.
        evaluations: Distinct points evaluated.
        iterations: Generations (differential evolution) or iterations (Nelder–Mead).
        message: The optimiser's message.
        method: The method used.
    """

    values: Values
    cost: float
    evaluations: int
    iterations: int
    message: str
    method: str


def search(
    evaluate_many: Callable[[list[Values]], list[float]],
    space: SearchSpace,
    *,
    method: str = "differential-evolution",
    maxiter: int = 30,
    popsize: int = 10,
    tol: float = 1e-3,
    seed: int = 0,
    start: Values | None = None,
) -> SearchResult:
    """Minimise a cost over the box.

    Args:
        evaluate_many: Cost of each of a list of points (the caller runs them in
            parallel); called once per generation.
        space: The variables and bounds.
        method: ``differential-evolution`` or ``nelder-mead``.
        maxiter: Generations (differential evolution) or iterations (Nelder–Mead), at
            most.
        popsize: Differential evolution's population per variable.
        tol: Relative convergence tolerance of the population's cost spread.
        seed: Seed of differential evolution's generator.
        start: Nelder–Mead's start (default the box centre); differential evolution
            puts it in its initial population.

    Returns:
        The best point.

    Raises:
        ParameterError: Unknown method or bad settings.
    """
    from scipy import optimize
    from scipy.stats import qmc

    if method not in METHODS:
        raise ParameterError(f"method {method!r} is not one of {', '.join(METHODS)}")
    check_search_settings(maxiter=maxiter, popsize=popsize, seed=seed)
    cache: dict[tuple[float, ...], float] = {}

    def key(x: Sequence[float]) -> tuple[float, ...]:
        values = space.to_values(x)
        return tuple(values[n] for n in space.names)

    def fill(xs: Sequence[Sequence[float]]) -> None:
        todo: dict[tuple[float, ...], Values] = {}
        for x in xs:
            k = key(x)
            if k not in cache and k not in todo:
                todo[k] = space.to_values(x)
        if todo:
            costs = evaluate_many(list(todo.values()))
            cache.update(zip(todo, (float(c) for c in costs), strict=True))

    def cost(x: Sequence[float]) -> float:
        k = key(x)
        if k not in cache:
            fill([x])
        return cache[k]

    def parallel_map(
        func: Callable[[Sequence[float]], float], xs: Iterable[Sequence[float]]
    ) -> list[float]:
        items = list(xs)
        fill(items)
        return [func(x) for x in items]

    bounds = space.bounds()
    if method == "differential-evolution":
        n = len(bounds)
        rng = np.random.default_rng(seed)
        init = qmc.LatinHypercube(d=n, rng=rng).random(population_size(n, popsize))
        lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
        population = lo + init * (hi - lo)
        if start is not None:
            population[0] = np.clip(space.to_x(start), lo, hi)
        res = optimize.differential_evolution(
            cost,
            bounds,
            maxiter=maxiter,
            init=population,
            tol=tol,
            rng=rng,
            polish=False,
            updating="deferred",
            workers=parallel_map,
        )
        iterations = int(res.nit)
    else:
        x0 = space.to_x(start) if start is not None else [0.5 * (lo_ + hi_) for lo_, hi_ in bounds]
        # A simplex a tenth of the box wide (scipy's default, 5 % of x0, is nothing at
        # log K = 0), stepping inwards from x0.
        simplex = [list(x0)]
        for d, (lo_, hi_) in enumerate(bounds):
            vertex = list(x0)
            step = 0.1 * (hi_ - lo_)
            vertex[d] = x0[d] + step if x0[d] + step <= hi_ else x0[d] - step
            simplex.append(vertex)
        res = optimize.minimize(
            cost,
            x0,
            method="Nelder-Mead",
            bounds=bounds,
            options={
                "maxiter": maxiter,
                "xatol": 1e-4,
                "fatol": tol,
                "initial_simplex": np.array(simplex),
            },
        )
        iterations = int(res.nit)
    best = min(cache, key=lambda k: cache[k])
    values = {**dict(space.fixed), **dict(zip(space.names, best, strict=True))}
    return SearchResult(
        values=values,
        cost=cache[best],
        evaluations=len(cache),
        iterations=iterations,
        message=str(res.message),
        method=method,
    )
