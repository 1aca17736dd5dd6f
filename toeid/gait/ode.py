"""DOP853 and Brent's root finder for small ODE systems, in plain Python floats.

Eq. 9 of the toe is a two-state ODE integrated to 1e-10 over a few hundred steps.
``scipy.integrate.solve_ivp`` does the same arithmetic on NumPy arrays of two
elements, whose per-call overhead (and SciPy's ~0.5 s import) cost more than the
arithmetic; here each stage is a few float operations.

- :func:`dop853`: the explicit Runge–Kutta method of order 8 of Dormand and Prince with
  its order-5 and order-3 error estimates and its 7th-order dense output (Hairer,
  Nørsett and Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., Springer
  1993, §II.5 and §II.6; the coefficients of the DOP853 code), with the step-size
  control of SciPy's ``DOP853`` (safety 0.9, step changes within [0.2, 10]) and a
  terminal event located on the dense output.
- :func:`brent_root`: Brent's method (R. P. Brent, *Algorithms for Minimization without
  Derivatives*, 1973, ch. 4) in the form of SciPy's ``brentq``.
- :func:`radau`: SciPy's implicit Radau IIA for a stiff system (an overdamped toe),
  imported only then.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from operator import mul
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from toeid.gait._dop853 import E3 as _E3
from toeid.gait._dop853 import E5 as _E5
from toeid.gait._dop853 import A as _A
from toeid.gait._dop853 import C as _C
from toeid.gait._dop853 import D as _D

__all__ = ["Dop853Solution", "Flight", "brent_root", "dop853", "radau"]

F64 = NDArray[np.float64]

EPS = sys.float_info.epsilon
_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0
_EXPONENT = -1.0 / 8.0  # −1 / (error estimator order 7 + 1)

Rhs = Callable[[float, Sequence[float]], Sequence[float]]


@dataclass(frozen=True)
class Dop853Solution:
    """An integration: where it stopped and a continuous solution up to there.

    Attributes:
        t: Time where the integration stopped [s].
        y: State there.
        status: 0 the end time was reached, 1 the terminal event occurred,
            -1 the step size fell below round-off.
        message: Why it stopped.
        steps: Accepted steps.
    """

    t: float
    y: tuple[float, ...]
    status: int
    message: str
    steps: int
    _t0: NDArray[np.float64]
    _h: NDArray[np.float64]
    _y0: NDArray[np.float64]
    _f: NDArray[np.float64]

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """The dense output at times ``t`` (K,) within the integrated span: (n, K)."""
        tt = np.asarray(t, dtype=np.float64)
        if self._h.size == 0:
            return np.repeat(np.asarray(self.y, dtype=np.float64)[:, None], tt.size, axis=1)
        ends = self._t0 + self._h
        k = np.clip(np.searchsorted(ends, tt, side="left"), 0, self._h.size - 1)
        x = ((tt - self._t0[k]) / self._h[k])[:, None]
        f = self._f[k]  # (K, 7, n)
        y = np.zeros((tt.size, f.shape[2]))
        for i in range(f.shape[1]):
            y += f[:, f.shape[1] - 1 - i]
            y *= x if i % 2 == 0 else 1.0 - x
        y += self._y0[k]
        return np.asarray(y.T, dtype=np.float64)


def _dense(row: tuple[tuple[int, float], ...], length: int) -> tuple[float, ...]:
    """A tableau row as coefficients of stages 0 … length − 1 (zeros where it has none).

    ``sum(map(mul, dense, stages))`` adds the same products in the same order as a sum
    over the row's nonzero entries (adding 0.0 leaves a float sum unchanged), at C
    speed.
    """
    out = [0.0] * length
    for i, c in row:
        out[i] = c
    return tuple(out)


_A_DENSE = tuple(_dense(row, max(s, 1)) for s, row in enumerate(_A))
_E5_DENSE = _dense(_E5, 12)
_E3_DENSE = _dense(_E3, 12)
_D_DENSE = tuple(_dense(row, 16) for row in _D)


def dop853(
    fun: Rhs,
    t0: float,
    y0: Sequence[float],
    t_end: float,
    *,
    rtol: float,
    atol: float,
    first_step: float,
    event: Callable[[float, Sequence[float]], float] | None = None,
) -> Dop853Solution:
    """Integrate ``y' = fun(t, y)`` from ``t0`` to ``t_end`` (forward) with DOP853.

    Args:
        fun: Right-hand side; takes a time [s] and the state, returns the derivative.
        t0: Start time [s].
        y0: Initial state.
        t_end: End time [s] (≥ ``t0``).
        rtol: Relative tolerance of the local error.
        atol: Absolute tolerance of the local error.
        first_step: First step to try [s].
        event: A function of (t, y) whose crossing from ≥ 0 to ≤ 0 ends the
            integration (located on the dense output to 4 machine epsilons).

    Returns:
        The solution.
    """
    n = len(y0)
    span = range(n)
    t, y = float(t0), [float(v) for v in y0]
    f = [float(v) for v in fun(t, y)]
    starts: list[float] = []
    steps: list[float] = []
    olds: list[list[float]] = []
    dense: list[list[list[float]]] = []

    def result(status: int, message: str, t_stop: float, y_stop: Sequence[float]) -> Dop853Solution:
        return Dop853Solution(
            t=t_stop,
            y=tuple(float(v) for v in y_stop),
            status=status,
            message=message,
            steps=len(steps),
            _t0=np.asarray(starts, dtype=np.float64),
            _h=np.asarray(steps, dtype=np.float64),
            _y0=np.asarray(olds, dtype=np.float64).reshape(-1, n),
            _f=np.asarray(dense, dtype=np.float64).reshape(-1, 7, n),
        )

    if not t_end > t:
        return result(0, "the end time was reached", t, y)
    g = event(t, y) if event is not None else 0.0
    h_abs = min(float(first_step), t_end - t)
    while True:
        min_step = 10.0 * abs(math.nextafter(t, math.inf) - t)
        h_abs = max(h_abs, min_step)
        rejected = False
        while True:
            if h_abs < min_step:
                return result(-1, "the step size fell below round-off", t, y)
            t_new = min(t + h_abs, t_end)
            h = t_new - t
            h_abs = abs(h)
            # k[j]: component j of the stage derivatives, stage by stage
            k = [[f[j]] for j in span]
            for s in range(1, 12):
                row = _A_DENSE[s]
                stage = fun(t + _C[s] * h, [y[j] + h * sum(map(mul, row, k[j])) for j in span])
                for j in span:
                    k[j].append(float(stage[j]))
            row = _A_DENSE[12]
            y_new = [y[j] + h * sum(map(mul, row, k[j])) for j in span]
            f_new = [float(v) for v in fun(t_new, y_new)]
            for j in span:
                k[j].append(f_new[j])
            e5 = e3 = 0.0
            for j in span:
                scale = atol + max(abs(y[j]), abs(y_new[j])) * rtol
                e5 += (sum(map(mul, _E5_DENSE, k[j])) / scale) ** 2
                e3 += (sum(map(mul, _E3_DENSE, k[j])) / scale) ** 2
            if e5 == 0.0 and e3 == 0.0:
                error = 0.0
            else:
                error = h_abs * e5 / math.sqrt((e5 + 0.01 * e3) * n)
            if error < 1.0:
                factor = (
                    _MAX_FACTOR if error == 0.0 else min(_MAX_FACTOR, _SAFETY * error**_EXPONENT)
                )
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(_MIN_FACTOR, _SAFETY * error**_EXPONENT)
            rejected = True
        for s in range(13, 16):
            row = _A_DENSE[s]
            stage = fun(t + _C[s] * h, [y[j] + h * sum(map(mul, row, k[j])) for j in span])
            for j in span:
                k[j].append(float(stage[j]))
        dy = [y_new[j] - y[j] for j in span]
        rows = [dy, [h * f[j] - dy[j] for j in span]]
        rows.append([2.0 * dy[j] - h * (f_new[j] + f[j]) for j in span])
        rows += [[h * sum(map(mul, d, k[j])) for j in span] for d in _D_DENSE]
        starts.append(t)
        steps.append(h)
        olds.append(y)
        dense.append(rows)
        t_old, t, y, f = t, t_new, y_new, f_new
        if event is not None:
            g_new = event(t, y)
            if g >= 0.0 and g_new <= 0.0:
                step = result(0, "", t, y)

                def along(tt: float, step: Dop853Solution = step) -> float:
                    return event(tt, step(np.array([tt]))[:, 0].tolist())

                root = brent_root(along, t_old, t, xtol=4 * EPS, rtol=4 * EPS)
                y_root = step(np.array([root]))[:, 0].tolist()
                return result(1, "a termination event occurred", root, y_root)
            g = g_new
        if t >= t_end:
            return result(0, "the end time was reached", t, y)


def brent_root(
    f: Callable[[float], float],
    a: float,
    b: float,
    *,
    xtol: float = 2e-12,
    rtol: float = 4 * EPS,
    maxiter: int = 100,
) -> float:
    """A root of ``f`` in [a, b], where ``f(a)`` and ``f(b)`` differ in sign.

    Args:
        f: The function.
        a: One end of the bracket.
        b: The other end.
        xtol: Absolute tolerance on the root.
        rtol: Relative tolerance on the root.
        maxiter: Most iterations.

    Returns:
        The root, within ``xtol + rtol·|root|``.

    Raises:
        ValueError: ``f(a)`` and ``f(b)`` have the same sign, or no convergence.
    """
    xpre, xcur = float(a), float(b)
    fpre, fcur = f(xpre), f(xcur)
    xblk = fblk = spre = scur = 0.0
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError(f"f({a!r}) = {fpre!r} and f({b!r}) = {fcur!r} have the same sign")
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)  # secant
            else:  # inverse quadratic interpolation
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = f(xcur)
    raise ValueError(f"no root found in [{a!r}, {b!r}] after {maxiter} iterations")


class Flight(Protocol):
    """An integration to an event: where it stopped and the state (n, K) at times (K,)."""

    @property
    def t(self) -> float:
        """Where the integration stopped [s]."""

    @property
    def status(self) -> int:
        """0 the end time was reached, 1 the terminal event occurred, < 0 a failure."""

    @property
    def message(self) -> str:
        """Why it stopped."""

    def __call__(self, t: F64) -> F64:
        """The state at times ``t`` (K,) within the integrated span: shape (n, K)."""


@dataclass(frozen=True)
class _RadauFlight:
    t: float
    status: int
    message: str
    sol: Callable[[F64], F64]

    def __call__(self, t: F64) -> F64:
        return np.asarray(self.sol(t), dtype=np.float64)


def radau(
    rhs: Callable[[float, Sequence[float]], list[float]],
    jac: Callable[[float, Sequence[float]], list[list[float]]],
    event: Callable[[float, Sequence[float]], float],
    t0: float,
    y0: Sequence[float],
    t_end: float,
    *,
    rtol: float,
    atol: float,
) -> Flight:
    """Integrate a stiff system with SciPy's Radau IIA (L-stable, implicit) to an event.

    For an overdamped toe, whose fast mode an explicit method must resolve however
    smooth the motion is; ``event`` ends the integration where it crosses from ≥ 0 to
    ≤ 0, as in :func:`dop853`.

    Args:
        rhs: Right-hand side (t, y) → y'.
        jac: Its Jacobian (t, y) → ∂y'/∂y.
        event: The terminal event (t, y) → float.
        t0: Start time [s].
        y0: Initial state.
        t_end: End time [s].
        rtol: Relative tolerance (at least 1e-7: Radau's error estimate is of lower
            order, and a tighter one only multiplies its steps).
        atol: Absolute tolerance (at least 1e-9).

    Returns:
        The solution.
    """
    from scipy.integrate import solve_ivp

    event.terminal = True  # type: ignore[attr-defined]
    event.direction = -1  # type: ignore[attr-defined]
    sol = solve_ivp(
        rhs,
        (t0, t_end),
        list(y0),
        rtol=max(rtol, 1e-7),
        atol=max(atol, 1e-9),
        dense_output=True,
        events=event,
        method="Radau",
        jac=jac,
    )
    return _RadauFlight(float(sol.t[-1]), int(sol.status), str(sol.message), sol.sol)
