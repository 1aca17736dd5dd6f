"""A small bounded nonlinear least-squares solver (Levenberg–Marquardt).

The decay, Coulomb and damping-model fits have at most a handful of parameters and a
few thousand residuals. This solver minimises ½·‖f(x)‖² over a box lo ≤ x ≤ hi by
Levenberg–Marquardt steps with Marquardt's scaling (each parameter weighed by the
largest norm its Jacobian column has had, as MINPACK's ``lmder`` does), and handles the
bounds by an active set: a parameter on a bound whose gradient pushes it outward is
held there for the step, and each trial point is projected back into the box. The
damping parameter follows the gain ratio (Nielsen's update: K. Madsen, H. B. Nielsen,
O. Tingleff, "Methods for non-linear least squares problems", 2004, §3.2).

It answers the same minimum as ``scipy.optimize.least_squares(..., bounds=...,
x_scale="jac")`` on these problems (``tests/test_vibration_lsq.py``) without importing
SciPy's optimisation package, which costs a command more than the fit itself.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["LsqResult", "solve_least_squares"]

FloatArray = NDArray[np.float64]

#: Forward-difference step, relative to max(1, |x|): √(machine ε), the step whose
#: truncation and rounding errors are about equal for a smooth residual.
_FD_STEP = math.sqrt(np.finfo(float).eps)
#: Initial damping relative to the largest scaled curvature (Madsen et al., τ).
_MU0 = 1e-3
#: Least gain ratio for a step to be taken.
_ACCEPT = 1e-4


class LsqResult(NamedTuple):
    """A least-squares solution.

    Attributes:
        x: The parameters at the minimum, shape (n,).
        fun: Residuals f(x), shape (m,).
        jac: Jacobian ∂f/∂x at ``x``, shape (m, n).
        cost: ½·‖f(x)‖².
        status: Why it stopped: 1 gradient (``gtol``), 2 cost change (``ftol``),
            3 step size (``xtol``), 0 evaluation budget spent (``max_nfev``).
        nfev: Residual evaluations, forward differences not counted.
    """

    x: FloatArray
    fun: FloatArray
    jac: FloatArray
    cost: float
    status: int
    nfev: int


def _forward_jacobian(
    fun: Callable[[FloatArray], FloatArray], x: FloatArray, f: FloatArray, upper: FloatArray
) -> FloatArray:
    """∂f/∂x by forward differences, stepping backwards where a step would pass ``upper``."""
    jac = np.empty((f.size, x.size))
    for j in range(x.size):
        h = _FD_STEP * max(1.0, abs(float(x[j])))
        if x[j] + h > upper[j]:
            h = -h
        xh = x.copy()
        xh[j] += h
        jac[:, j] = (np.asarray(fun(xh), dtype=float) - f) / (xh[j] - x[j])
    return jac


def solve_least_squares(
    fun: Callable[[FloatArray], Any],
    x0: FloatArray,
    *,
    jac: Callable[[FloatArray], FloatArray] | Literal[True] | None = None,
    bounds: tuple[FloatArray, FloatArray] | None = None,
    xtol: float = 1e-8,
    ftol: float = 1e-8,
    gtol: float = 1e-8,
    max_nfev: int | None = None,
) -> LsqResult:
    """Minimise ½·‖fun(x)‖² over lo ≤ x ≤ hi by bounded Levenberg–Marquardt.

    Args:
        fun: Residuals, f(x) of shape (m,) for x of shape (n,), m ≥ n; with
            ``jac=True`` the pair (f(x), ∂f/∂x), where one call gives both (residuals
            batched over the difference steps): a taken step then needs no second call.
        x0: Start, shape (n,); clipped into the bounds.
        jac: ∂f/∂x, shape (m, n); True when ``fun`` returns it with the residuals (as
            SciPy's ``minimize`` takes it); forward differences when None.
        bounds: (lo, hi), each shape (n,), ±inf for no bound; None for none.
        xtol: Stop when a taken step is below ``xtol``·(xtol + ‖x‖) in the scaled
            parameters.
        ftol: Stop when a taken step lowers the cost by less than ``ftol`` of it and
            the linear model predicted no more.
        gtol: Stop when every free parameter's gradient is below ``gtol`` times the
            norms of its Jacobian column and of the residuals (the cosine between
            them, as MINPACK's test).
        max_nfev: Most residual evaluations; 100·n when None.

    Returns:
        The solution and why the solver stopped.

    Raises:
        ValueError: Bounds of another shape than ``x0`` or with lo > hi.
    """
    x = np.asarray(x0, dtype=float).copy()
    n = x.size
    if bounds is None:
        lower, upper = np.full(n, -np.inf), np.full(n, np.inf)
    else:
        lower = np.broadcast_to(np.asarray(bounds[0], dtype=float), (n,)).copy()
        upper = np.broadcast_to(np.asarray(bounds[1], dtype=float), (n,)).copy()
    if np.any(lower > upper):
        raise ValueError(f"each lower bound must be <= its upper bound, got {lower} > {upper}")
    budget = 100 * n if max_nfev is None else max_nfev
    x = np.clip(x, lower, upper)

    def evaluate(x: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """f(x), with ∂f/∂x when ``fun`` gives both."""
        if jac is True:
            f, j = fun(x)
            return np.asarray(f, dtype=float), np.asarray(j, dtype=float)
        return np.asarray(fun(x), dtype=float), None

    def jacobian(x: FloatArray, f: FloatArray) -> FloatArray:
        if callable(jac):
            return np.asarray(jac(x), dtype=float)
        return _forward_jacobian(fun, x, f, upper)

    f, J_at = evaluate(x)
    nfev = 1
    cost = 0.5 * float(f @ f)
    J = J_at if J_at is not None else jacobian(x, f)
    scale = np.zeros(n)
    mu = -1.0
    nu = 2.0
    status = 0
    while True:
        a = J.T @ J
        g = J.T @ f
        col = np.sqrt(np.diag(a))
        scale = np.maximum(scale, col)
        d = np.where(scale > 0, scale, 1.0)
        # Held on a bound: the parameters there whose descent would leave the box.
        held = ((x <= lower) & (g > 0)) | ((x >= upper) & (g < 0))
        free = ~held
        fnorm = math.sqrt(2.0 * cost)
        if fnorm == 0.0 or not free.any():
            status = 1
            break
        cos = np.abs(g[free]) / (fnorm * np.where(col[free] > 0, col[free], 1.0))
        if float(cos.max()) <= gtol:
            status = 1
            break
        if mu < 0:
            mu = _MU0 * float(np.max(np.diag(a) / d**2))
            mu = mu if mu > 0 else _MU0
        af = a[np.ix_(free, free)]
        df2 = d[free] ** 2
        taken = False
        while nfev < budget:
            try:
                hf = np.linalg.solve(af + mu * np.diag(df2), -g[free])
            except np.linalg.LinAlgError:
                mu *= nu
                nu *= 2.0
                continue
            step = np.zeros(n)
            step[free] = hf
            trial = np.clip(x + step, lower, upper)
            s = trial - x
            predicted = -float(g @ s) - 0.5 * float(s @ a @ s)
            f_new, J_new = evaluate(trial)
            nfev += 1
            cost_new = 0.5 * float(f_new @ f_new)
            actual = cost - cost_new
            small_step = math.sqrt(float(np.sum((d * s) ** 2))) <= xtol * (
                xtol + math.sqrt(float(np.sum((d * x) ** 2)))
            )
            if predicted > 0 and math.isfinite(cost_new) and actual / predicted > _ACCEPT:
                rho = actual / predicted
                mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
                nu = 2.0
                x, f, cost = trial, f_new, cost_new
                J = J_new if J_new is not None else jacobian(x, f)
                taken = True
                if actual <= ftol * (cost + actual) and predicted <= ftol * (cost + actual):
                    status = 2
                elif small_step:
                    status = 3
                break
            if small_step:
                # No step the box allows lowers the cost: x is the minimum.
                status = 3
                break
            mu *= nu
            nu *= 2.0
        if status or not taken:
            break
    return LsqResult(x=x, fun=f, jac=J, cost=cost, status=status, nfev=nfev)
