"""Piecewise quintic Hermite splines: keypoints hit exactly, C² at every knot.

Eqs. 2–7 give keypoints only; the paper asks for "smooth spline trajectories with
velocity and acceleration continuity". Each segment here is the quintic that matches
position, velocity and acceleration at both ends, so continuity holds by construction.
Knots whose velocity or acceleration is not prescribed take them from a cubic spline
through the neighbouring keypoints (clamped to the prescribed velocities around them).
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toeid.errors import ParameterError

__all__ = ["Knot", "QuinticSpline", "fit_quintic_spline"]


@dataclass(frozen=True)
class Knot:
    """A keypoint of a trajectory.

    Attributes:
        t: Time [s].
        y: Value (any unit u).
        v: Prescribed velocity [u/s], or None to estimate it.
        a: Prescribed acceleration [u/s²], or None to estimate it.
    """

    t: float
    y: float
    v: float | None = None
    a: float | None = None


class QuinticSpline:
    """A piecewise quintic defined by value, velocity and acceleration at its knots.

    Outside the knot span the spline is continued as the constant end value (the
    ends of a walk are at rest).

    Args:
        t: Knot times, strictly increasing, shape (K,) [s].
        y: Values at the knots (K,).
        v: Velocities at the knots (K,).
        a: Accelerations at the knots (K,).
    """

    def __init__(self, t: ArrayLike, y: ArrayLike, v: ArrayLike, a: ArrayLike) -> None:
        self.t = np.asarray(t, dtype=float)
        y_, v_, a_ = (np.asarray(x, dtype=float) for x in (y, v, a))
        if self.t.ndim != 1 or self.t.size < 2:
            raise ParameterError(f"a spline needs at least 2 knots, got {self.t.size}")
        h = np.diff(self.t)
        if not np.all(h > 0):
            i = int(np.argmin(h))
            raise ParameterError(
                f"spline knots must be strictly increasing; knot {i + 1} at "
                f"{self.t[i + 1]:.6g} s is not after {self.t[i]:.6g} s; check the gait timing"
            )
        p0, p1 = y_[:-1], y_[1:]
        v0, v1 = v_[:-1], v_[1:]
        a0, a1 = a_[:-1], a_[1:]
        dp = p1 - p0
        c = np.empty((h.size, 6))
        c[:, 0] = p0
        c[:, 1] = v0
        c[:, 2] = a0 / 2
        c[:, 3] = (20 * dp - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h**2) / (2 * h**3)
        c[:, 4] = (-30 * dp + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h**2) / (2 * h**4)
        c[:, 5] = (12 * dp - 6 * (v1 + v0) * h - (a0 - a1) * h**2) / (2 * h**5)
        self.coefficients = c
        self.y, self.v, self.a = y_, v_, a_
        self._knots = [float(x) for x in self.t]
        self._rows = [tuple(float(x) for x in row) for row in c]
        self._first = (float(y_[0]), 0.0, 0.0)
        self._last = (float(y_[-1]), 0.0, 0.0)

    def state(self, t: float) -> tuple[float, float, float]:
        """Value, velocity and acceleration at one time (fast scalar path)."""
        knots = self._knots
        if t <= knots[0]:
            return self._first
        if t >= knots[-1]:
            return self._last
        i = bisect.bisect_right(knots, t) - 1
        c0, c1, c2, c3, c4, c5 = self._rows[i]
        x = t - knots[i]
        y = c0 + x * (c1 + x * (c2 + x * (c3 + x * (c4 + x * c5))))
        v = c1 + x * (2 * c2 + x * (3 * c3 + x * (4 * c4 + x * 5 * c5)))
        a = 2 * c2 + x * (6 * c3 + x * (12 * c4 + x * 20 * c5))
        return y, v, a

    def __call__(self, t: ArrayLike, nu: int = 0) -> NDArray[np.float64]:
        """Evaluate the spline or its ``nu``-th derivative.

        Args:
            t: Times [s], any shape.
            nu: Derivative order, 0 to 3.

        Returns:
            Values with the shape of ``t``.
        """
        tt = np.asarray(t, dtype=float)
        flat = tt.ravel()
        i = np.clip(np.searchsorted(self.t, flat, side="right") - 1, 0, self.t.size - 2)
        tau = np.clip(flat, self.t[0], self.t[-1]) - self.t[i]
        c = self.coefficients[i]
        if nu == 0:
            out = c[:, 0] + tau * (
                c[:, 1] + tau * (c[:, 2] + tau * (c[:, 3] + tau * (c[:, 4] + tau * c[:, 5])))
            )
        elif nu == 1:
            out = c[:, 1] + tau * (
                2 * c[:, 2] + tau * (3 * c[:, 3] + tau * (4 * c[:, 4] + tau * 5 * c[:, 5]))
            )
        elif nu == 2:
            out = 2 * c[:, 2] + tau * (6 * c[:, 3] + tau * (12 * c[:, 4] + tau * 20 * c[:, 5]))
        elif nu == 3:
            out = 6 * c[:, 3] + tau * (24 * c[:, 4] + tau * 60 * c[:, 5])
        else:
            raise ValueError(f"derivative order must be 0..3, got {nu}")
        # At the last knot the end values themselves, not the last piece's polynomial
        # at τ = h, which rounds a rest (v = a = 0) to ±1e-17 (a sign for Coulomb
        # friction); the other knots are τ = 0 of their piece, exact already.
        if nu < 3:
            end = (self.y, self.v, self.a)[nu][-1]
            out = np.where(flat == self.t[-1], end, out)
        if nu > 0:
            out = np.where((flat < self.t[0]) | (flat > self.t[-1]), 0.0, out)
        return np.asarray(out.reshape(tt.shape), dtype=np.float64)


def fit_quintic_spline(knots: Sequence[Knot], *, shape: str = "monotone") -> QuinticSpline:
    """Build a C² quintic spline through keypoints.

    The first and last knot default to rest (zero velocity and acceleration) when
    not prescribed. Free interior velocities and accelerations are estimated from
    the keypoints around them: with ``shape="monotone"`` from a shape-preserving
    piecewise cubic (PCHIP: a keypoint that is a local extremum gets zero velocity,
    so the trajectory does not overshoot the keypoints), with ``shape="cubic"`` from
    a cubic spline clamped to the prescribed velocities of the fixed knots.

    Args:
        knots: Keypoints in time order.
        shape: ``"monotone"`` or ``"cubic"``.

    Returns:
        The spline.

    Raises:
        ParameterError: Fewer than 2 knots or times not increasing.
    """
    if len(knots) < 2:
        raise ParameterError(f"a spline needs at least 2 keypoints, got {len(knots)}")
    t = np.array([k.t for k in knots], dtype=float)
    y = np.array([k.y for k in knots], dtype=float)
    v = np.array([np.nan if k.v is None else k.v for k in knots], dtype=float)
    a = np.array([np.nan if k.a is None else k.a for k in knots], dtype=float)
    for end in (0, -1):
        if np.isnan(v[end]):
            v[end] = 0.0
        if np.isnan(a[end]):
            a[end] = 0.0
    if not np.all(np.diff(t) > 0):
        i = int(np.argmin(np.diff(t)))
        raise ParameterError(
            f"keypoint times must increase; {t[i + 1]:.6g} s follows {t[i]:.6g} s; "
            "check the gait timing parameters"
        )
    if shape not in ("monotone", "cubic"):
        raise ValueError(f"shape must be 'monotone' or 'cubic', got {shape!r}")
    free = np.isnan(v) | np.isnan(a)
    i = 0
    while i < t.size:
        if not free[i]:
            i += 1
            continue
        j = i
        while free[j]:
            j += 1
        lo, hi = i - 1, j  # fixed-velocity neighbours (ends are always fixed)
        idx = np.arange(lo, hi + 1)
        tk, yk = t[idx], y[idx]
        if shape == "cubic":
            vel, acc = _clamped_cubic_rates(tk, yk, float(v[lo]), float(v[hi]))
        else:
            vel, acc = _pchip_rates(tk, yk, 1e-9 * (t[hi] - t[lo]))
        for k in range(i, j):
            if np.isnan(v[k]):
                v[k] = float(vel[k - i])
            if np.isnan(a[k]):
                a[k] = float(acc[k - i])
        i = j
    return QuinticSpline(t, y, v, a)


def _clamped_cubic_rates(
    t: NDArray[np.float64], y: NDArray[np.float64], v0: float, v1: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Slope and curvature at the interior knots of the C² cubic through (t, y).

    The cubic spline with end slopes ``v0`` and ``v1`` (SciPy's ``CubicSpline`` with
    ``bc_type=((1, v0), (1, v1))``): its knot slopes s solve
    ``h_k·s_{k−1} + 2(h_{k−1} + h_k)·s_k + h_{k−1}·s_{k+1} = 3(h_k·m_{k−1} + h_{k−1}·m_k)``
    (de Boor, *A Practical Guide to Splines*, 1978, ch. IV), m the chord slopes; the
    curvature at knot k is ``(6·m_k − 4·s_k − 2·s_{k+1}) / h_k``.
    """
    h = np.diff(t)
    m = np.diff(y) / h
    n = t.size
    a = np.zeros((n, n))
    b = np.zeros(n)
    a[0, 0] = a[-1, -1] = 1.0
    b[0], b[-1] = v0, v1
    for k in range(1, n - 1):
        a[k, k - 1], a[k, k], a[k, k + 1] = h[k], 2.0 * (h[k - 1] + h[k]), h[k - 1]
        b[k] = 3.0 * (h[k] * m[k - 1] + h[k - 1] * m[k])
    slope = np.linalg.solve(a, b)
    inner = slice(1, n - 1)
    curvature = (6.0 * m[inner] - 4.0 * slope[inner] - 2.0 * slope[2:]) / h[inner]
    return np.asarray(slope[inner], dtype=np.float64), np.asarray(curvature, dtype=np.float64)


def _pchip_rates(
    t: NDArray[np.float64], y: NDArray[np.float64], eps: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Slope and curvature at the interior knots of the PCHIP through (t, y).

    Fritsch–Carlson slopes as SciPy's ``PchipInterpolator``: zero where the chord slopes
    change sign or vanish, else their weighted harmonic mean (F. N. Fritsch and J.
    Butland, SIAM J. Sci. Stat. Comput. 5, 1984). PCHIP is only C¹: the curvature is
    the mean of the pieces' second derivatives ``eps`` [s] either side of the knot.
    """
    h = np.diff(t)
    m = np.diff(y) / h
    if t.size < 3:
        return np.zeros(0), np.zeros(0)
    w1 = 2.0 * h[1:] + h[:-1]
    w2 = h[1:] + 2.0 * h[:-1]
    flat = (np.sign(m[1:]) != np.sign(m[:-1])) | (m[1:] == 0) | (m[:-1] == 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        mean = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
    d = np.zeros(t.size)
    d[1:-1] = np.where(flat, 0.0, 1.0 / np.where(flat, 1.0, mean))
    d[0] = _pchip_end(h[0], h[1], m[0], m[1])
    d[-1] = _pchip_end(h[-1], h[-2], m[-1], m[-2])
    # piece k on [t_k, t_k+1]: y'' = 6·c3·s + 2·c2 with s = time − t_k
    tt = (d[:-1] + d[1:] - 2.0 * m) / h
    c3, c2 = tt / h, (m - d[:-1]) / h - tt
    k = np.arange(1, t.size - 1)
    left = 6.0 * c3[k - 1] * ((t[k] - eps) - t[k - 1]) + 2.0 * c2[k - 1]
    right = 6.0 * c3[k] * ((t[k] + eps) - t[k]) + 2.0 * c2[k]
    return d[1:-1], 0.5 * (left + right)


def _pchip_end(h0: float, h1: float, m0: float, m1: float) -> float:
    """PCHIP's end slope: the one-sided three-point estimate, kept shape-preserving."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > 3.0 * abs(m0):
        return 3.0 * m0
    return float(d)
