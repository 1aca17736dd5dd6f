"""Least squares (or instrumental variables) for Eq. 12 via per-trial normal-equation sums.

Summing each trial's AᵀA and Aᵀy once makes the per-trial, pooled and leave-one-out
fits cheap. Columns are scaled to unit norm before solving, which keeps the normal
equations well conditioned and makes the reported condition number scale-free.

With instruments Z (the same regressor filtered at a lower cut-off), the estimate is
β = (ZᵀA)⁻¹ Zᵀy: noise and unmodelled motion in the high band of θ̈ (encoder
quantisation, speed ripple the current does not drive) are uncorrelated with Z, so
they no longer pull J towards zero as ordinary least squares does (errors in variables).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.errors import IdentificationError

__all__ = ["Part", "Solution", "correlations", "lag1", "part_of", "solve_parts", "solve_rows"]

DEPENDENT_CONDITION = 1e7


@dataclass(frozen=True)
class Solution:
    """A least-squares solution over one or more parts.

    Attributes:
        params: (p,) parameters.
        sd: (p,) covariance-based sd, σ²(AᵀA)⁻¹ with σ² = RSS/(n − p).
        cov: (p, p) covariance.
        residuals: One residual array per part (trial).
        rms_current: RMS of the fitted current over all rows.
        condition: 2-norm condition number of the regressor with unit-norm columns.
    """

    params: NDArray[np.float64]
    sd: NDArray[np.float64]
    cov: NDArray[np.float64]
    residuals: tuple[NDArray[np.float64], ...]  # one array per part (trial)
    rms_current: float
    condition: float

    @property
    def nrmse(self) -> float:
        """RMS(residual) / RMS(filtered current) over all rows used."""
        r = np.concatenate(self.residuals)
        rms = float(np.sqrt(np.mean(r**2)))
        return rms / self.rms_current if self.rms_current > 0 else math.nan


def _dot(x: NDArray[np.float64], y: NDArray[np.float64]) -> float:
    # einsum instead of BLAS: threaded BLAS dots on a busy machine cost milliseconds
    # each, einsum's plain loop microseconds.
    return float(np.einsum("i,i->", x, y))


@dataclass(frozen=True)
class Part:
    """One trial's rows kept by the dead zone, with their normal-equation sums.

    Attributes:
        cols: (p, n) regressor, one contiguous row per column of A.
        y: (n,) current.
        gram: (p, p) AᵀA.
        rhs: (p,) Aᵀy.
        za: (p, p) ZᵀA with instruments Z, or ``None`` for least squares.
        zz: (p, p) ZᵀZ, or ``None``.
        zy: (p,) Zᵀy, or ``None``.
    """

    cols: NDArray[np.float64]
    y: NDArray[np.float64]
    gram: NDArray[np.float64]
    rhs: NDArray[np.float64]
    za: NDArray[np.float64] | None = None
    zz: NDArray[np.float64] | None = None
    zy: NDArray[np.float64] | None = None

    def predict(self, params: NDArray[np.float64]) -> NDArray[np.float64]:
        """Model current A·params, (n,)."""
        out: NDArray[np.float64] = np.multiply(params[0], self.cols[0])
        for k in range(1, len(params)):
            out += params[k] * self.cols[k]
        return out


def part_of(
    cols: NDArray[np.float64],
    y: NDArray[np.float64],
    instruments: NDArray[np.float64] | None = None,
) -> Part:
    """Regressor columns (p, n) and current (n,) with their sums AᵀA and Aᵀy.

    Args:
        cols: (p, n) regressor columns.
        y: (n,) current.
        instruments: (p, n) instrument columns Z, for an instrumental-variable fit.

    Returns:
        The part with its sums (and ZᵀA, ZᵀZ, Zᵀy with instruments).
    """
    cols = np.ascontiguousarray(cols, dtype=float)
    p = cols.shape[0]
    gram = np.empty((p, p))
    for i in range(p):
        for j in range(i, p):
            gram[i, j] = gram[j, i] = _dot(cols[i], cols[j])
    rhs = np.array([_dot(c, y) for c in cols])
    if instruments is None:
        return Part(cols=cols, y=y, gram=gram, rhs=rhs)
    z = np.ascontiguousarray(instruments, dtype=float)
    za = np.array([[_dot(z[i], cols[j]) for j in range(p)] for i in range(p)])
    zz = np.array([[_dot(z[i], z[j]) for j in range(p)] for i in range(p)])
    zy = np.array([_dot(c, y) for c in z])
    return Part(cols=cols, y=y, gram=gram, rhs=rhs, za=za, zz=zz, zy=zy)


def solve_parts(parts: Sequence[Part], names: Sequence[str]) -> Solution:
    """Least squares over the stacked parts via column-scaled normal equations.

    Summing per-trial AᵀA and Aᵀy makes the pooled, per-trial and leave-one-out fits
    cheap; scaling the columns to unit norm keeps the normal equations well conditioned
    (the squared condition number of the scaled regressor stays small for any
    informative bench motion, and is reported).
    """
    n = sum(p.y.size for p in parts)
    k = len(names)
    if n <= k:
        raise IdentificationError(
            f"only {n} usable samples for {k} parameters; log more motion or lower dead_zone"
        )
    gram = np.sum([p.gram for p in parts], axis=0)
    rhs = np.sum([p.rhs for p in parts], axis=0)
    diag = np.diag(gram).copy()
    if np.any(diag <= 0):
        bad = names[int(np.flatnonzero(diag <= 0)[0])]
        raise IdentificationError(
            f"the regressor column of {bad} is zero: the motion does not excite it (B+ and "
            "B- need motion both ways); log such motion or drop asymmetric=True / offset=True"
        )
    norms = np.sqrt(diag)
    scaled = gram / np.outer(norms, norms)
    eig = np.linalg.eigvalsh(scaled)
    condition = float(np.sqrt(eig[-1] / eig[0])) if eig[0] > 0 else math.inf
    if not condition < DEPENDENT_CONDITION:
        hint = (
            "; for constant-speed friction tests fix J with inertia=VALUE (datasheet or "
            "an earlier dynamic test) so only the friction is fitted"
            if "J" in names
            else "; C and B need trials at two or more different speeds"
        )
        raise IdentificationError(
            f"the regressor columns {', '.join(names)} are linearly dependent (condition "
            f"number {condition:.3g}); the motion cannot identify them all: excite more, or "
            f"drop offset=True / asymmetric=True{hint}"
        )
    inv = np.linalg.inv(scaled)
    sums = [(p.za, p.zz, p.zy) for p in parts]
    iv = [(a, b, c) for a, b, c in sums if a is not None and b is not None and c is not None]
    if iv and len(iv) == len(parts):
        # Instrumental variables, same column scaling: β = (ZᵀA)⁻¹Zᵀy and
        # cov = σ² (ZᵀA)⁻¹ ZᵀZ (ZᵀA)⁻ᵀ.
        za = np.sum([a for a, _, _ in iv], axis=0) / np.outer(norms, norms)
        zz = np.sum([b for _, b, _ in iv], axis=0) / np.outer(norms, norms)
        zy = np.sum([c for _, _, c in iv], axis=0) / norms
        try:
            za_inv = np.linalg.inv(za)
        except np.linalg.LinAlgError as err:
            raise IdentificationError(
                "the instruments do not correlate with the regressor; use estimator='ols'"
            ) from err
        params = (za_inv @ zy) / norms
        inv = za_inv @ zz @ za_inv.T
    else:
        params = (inv @ (rhs / norms)) / norms
    residuals = tuple(p.y - p.predict(params) for p in parts)
    rss = sum(_dot(r, r) for r in residuals)
    cov = rss / (n - k) * inv / np.outer(norms, norms)
    yy = sum(_dot(p.y, p.y) for p in parts)
    return Solution(
        params=params,
        sd=np.sqrt(np.clip(np.diag(cov), 0, None)),
        cov=cov,
        residuals=residuals,
        rms_current=math.sqrt(yy / n),
        condition=condition,
    )


def solve_rows(
    a: NDArray[np.float64], y: NDArray[np.float64], names: Sequence[str]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
    """Ordinary least squares with covariance and a scale-free condition number.

    Args:
        a: (n, p) regressor.
        y: (n,) measured (filtered) current.
        names: The p parameter names, for error messages.

    Returns:
        Parameters (p,), their covariance σ²(AᵀA)⁻¹ (p, p) with σ² = RSS/(n − p),
        residuals (n,), and the 2-norm condition number of ``a`` with unit-norm columns.

    Raises:
        IdentificationError: Fewer rows than parameters, a zero or dependent column.
    """
    sol = solve_parts([part_of(np.asarray(a, dtype=float).T, y)], names)
    return sol.params, sol.cov, sol.residuals[0], sol.condition


def lag1(r: NDArray[np.float64]) -> float:
    """Lag-1 autocorrelation of a residual series (NaN if undefined)."""
    if r.size < 3:
        return math.nan
    r = r - r.mean()
    den = _dot(r, r)
    return _dot(r[:-1], r[1:]) / den if den > 0 else math.nan


def correlations(cov: NDArray[np.float64], names: Sequence[str]) -> dict[str, float]:
    """Pairwise correlations of the estimates, keyed ``"J~C"`` etc."""
    d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    corr = cov / np.outer(d, d)
    out: dict[str, float] = {}
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            out[f"{names[i]}~{names[j]}"] = float(corr[i, j])
    return out
