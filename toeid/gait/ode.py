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
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Dop853Solution", "brent_root", "dop853"]

EPS = sys.float_info.epsilon
_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0
_EXPONENT = -1.0 / 8.0  # −1 / (error estimator order 7 + 1)

#: Stage times (fractions of the step) of the 12 stages, the end point and the 3
#: stages of the dense output.
_C = (
    0.0,
    0.05260015195876773,
    0.0789002279381516,
    0.1183503419072274,
    0.2816496580927726,
    0.3333333333333333,
    0.25,
    0.3076923076923077,
    0.6512820512820513,
    0.6,
    0.8571428571428571,
    1.0,
    1.0,
    0.1,
    0.2,
    0.7777777777777778,
)
#: Row s of A: (column, coefficient) of the stages that stage s combines (0 ≤ s < 16).
_A = (
    (),
    ((0, 0.05260015195876773),),
    ((0, 0.0197250569845379), (1, 0.0591751709536137)),
    ((0, 0.02958758547680685), (2, 0.08876275643042054)),
    ((0, 0.2413651341592667), (2, -0.8845494793282861), (3, 0.924834003261792)),
    ((0, 0.037037037037037035), (3, 0.17082860872947386), (4, 0.12546768756682242)),
    ((0, 0.037109375), (3, 0.17025221101954405), (4, 0.06021653898045596), (5, -0.017578125)),
    (
        (0, 0.03709200011850479),
        (3, 0.17038392571223998),
        (4, 0.10726203044637328),
        (5, -0.015319437748624402),
        (6, 0.008273789163814023),
    ),
    (
        (0, 0.6241109587160757),
        (3, -3.3608926294469414),
        (4, -0.868219346841726),
        (5, 27.59209969944671),
        (6, 20.154067550477894),
        (7, -43.48988418106996),
    ),
    (
        (0, 0.47766253643826434),
        (3, -2.4881146199716677),
        (4, -0.590290826836843),
        (5, 21.230051448181193),
        (6, 15.279233632882423),
        (7, -33.28821096898486),
        (8, -0.020331201708508627),
    ),
    (
        (0, -0.9371424300859873),
        (3, 5.186372428844064),
        (4, 1.0914373489967295),
        (5, -8.149787010746927),
        (6, -18.52006565999696),
        (7, 22.739487099350505),
        (8, 2.4936055526796523),
        (9, -3.0467644718982196),
    ),
    (
        (0, 2.273310147516538),
        (3, -10.53449546673725),
        (4, -2.0008720582248625),
        (5, -17.9589318631188),
        (6, 27.94888452941996),
        (7, -2.8589982771350235),
        (8, -8.87285693353063),
        (9, 12.360567175794303),
        (10, 0.6433927460157636),
    ),
    (
        (0, 0.054293734116568765),
        (5, 4.450312892752409),
        (6, 1.8915178993145003),
        (7, -5.801203960010585),
        (8, 0.3111643669578199),
        (9, -0.1521609496625161),
        (10, 0.20136540080403034),
        (11, 0.04471061572777259),
    ),
    (
        (0, 0.056167502283047954),
        (6, 0.25350021021662483),
        (7, -0.2462390374708025),
        (8, -0.12419142326381637),
        (9, 0.15329179827876568),
        (10, 0.00820105229563469),
        (11, 0.007567897660545699),
        (12, -0.008298),
    ),
    (
        (0, 0.03183464816350214),
        (5, 0.028300909672366776),
        (6, 0.053541988307438566),
        (7, -0.05492374857139099),
        (10, -0.00010834732869724932),
        (11, 0.0003825710908356584),
        (12, -0.00034046500868740456),
        (13, 0.1413124436746325),
    ),
    (
        (0, -0.42889630158379194),
        (5, -4.697621415361164),
        (6, 7.683421196062599),
        (7, 4.06898981839711),
        (8, 0.3567271874552811),
        (12, -0.0013990241651590145),
        (13, 2.9475147891527724),
        (14, -9.15095847217987),
    ),
)
_E3 = (
    (0, -0.18980075407240762),
    (5, 4.450312892752409),
    (6, 1.8915178993145003),
    (7, -5.801203960010585),
    (8, -0.4226823213237919),
    (9, -0.1521609496625161),
    (10, 0.20136540080403034),
    (11, 0.02265179219836082),
)
_E5 = (
    (0, 0.01312004499419488),
    (5, -1.2251564463762044),
    (6, -0.4957589496572502),
    (7, 1.6643771824549864),
    (8, -0.35032884874997366),
    (9, 0.3341791187130175),
    (10, 0.08192320648511571),
    (11, -0.022355307863886294),
)
_D = (
    (
        (0, -8.428938276109013),
        (5, 0.5667149535193777),
        (6, -3.0689499459498917),
        (7, 2.38466765651207),
        (8, 2.117034582445028),
        (9, -0.871391583777973),
        (10, 2.2404374302607883),
        (11, 0.6315787787694688),
        (12, -0.08899033645133331),
        (13, 18.148505520854727),
        (14, -9.194632392478356),
        (15, -4.436036387594894),
    ),
    (
        (0, 10.427508642579134),
        (5, 242.28349177525817),
        (6, 165.20045171727028),
        (7, -374.5467547226902),
        (8, -22.113666853125306),
        (9, 7.733432668472264),
        (10, -30.674084731089398),
        (11, -9.332130526430229),
        (12, 15.697238121770845),
        (13, -31.139403219565178),
        (14, -9.35292435884448),
        (15, 35.81684148639408),
    ),
    (
        (0, 19.985053242002433),
        (5, -387.0373087493518),
        (6, -189.17813819516758),
        (7, 527.8081592054236),
        (8, -11.57390253995963),
        (9, 6.8812326946963),
        (10, -1.0006050966910838),
        (11, 0.7777137798053443),
        (12, -2.778205752353508),
        (13, -60.19669523126412),
        (14, 84.32040550667716),
        (15, 11.99229113618279),
    ),
    (
        (0, -25.69393346270375),
        (5, -154.18974869023643),
        (6, -231.5293791760455),
        (7, 357.6391179106141),
        (8, 93.40532418362432),
        (9, -37.45832313645163),
        (10, 104.0996495089623),
        (11, 29.8402934266605),
        (12, -43.53345659001114),
        (13, 96.32455395918828),
        (14, -39.17726167561544),
        (15, -149.72683625798564),
    ),
)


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


def _combine(
    y: Sequence[float], k: list[Sequence[float]], row: tuple[tuple[int, float], ...], h: float
) -> list[float]:
    return [yj + h * sum(c * k[i][j] for i, c in row) for j, yj in enumerate(y)]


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
    t, y = float(t0), [float(v) for v in y0]
    f = list(fun(t, y))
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
            k: list[Sequence[float]] = [f]
            for s in range(1, 12):
                k.append(fun(t + _C[s] * h, _combine(y, k, _A[s], h)))
            y_new = _combine(y, k, _A[12], h)
            f_new = list(fun(t_new, y_new))
            k.append(f_new)
            e5 = e3 = 0.0
            for j in range(n):
                scale = atol + max(abs(y[j]), abs(y_new[j])) * rtol
                e5 += (sum(c * k[i][j] for i, c in _E5) / scale) ** 2
                e3 += (sum(c * k[i][j] for i, c in _E3) / scale) ** 2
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
            k.append(fun(t + _C[s] * h, _combine(y, k, _A[s], h)))
        dy = [y_new[j] - y[j] for j in range(n)]
        rows = [dy, [h * f[j] - dy[j] for j in range(n)]]
        rows.append([2.0 * dy[j] - h * (f_new[j] + f[j]) for j in range(n)])
        rows += [[h * sum(c * k[i][j] for i, c in d) for j in range(n)] for d in _D]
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
