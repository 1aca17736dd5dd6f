"""Amplitude-dependent damping: viscous, Coulomb and quadratic terms chosen by BIC.

The three classical mechanisms in the decay of x (angle or displacement from rest),

    ẍ + 2ζωn·ẋ + ωn²·(x + c·sgn ẋ) + β·ẋ·|ẋ| = 0

(viscous ζ, Coulomb c = F/K, quadratic drag β, torque J·β·θ̇|θ̇|), act on each half-cycle
independently of ωn. In the polar form x + c·sgn ẋ = −r·cos φ, ẋ/ωn = r·sin φ the
half-cycle is φ: 0 → π with

    dr/dφ = −r·sin φ·g / (1 − cos φ·g),   g = 2ζ·sin φ + β·r·sin² φ,

which maps one turning point's amplitude to the next exactly (integrated with RK4), at
any damping level: a per-cycle ratio of 0.3 is no approximation (the first-order
"ΔA ∝ A, const, A²" loss of Den Hartog, *Mechanical Vibrations*, §2.8–2.9, is the small-damping
limit). Every non-empty subset of the terms is fitted to the turning-point amplitudes
(each predicted from the one before, with a common rest offset) and the subset with the
smallest Bayesian information criterion is the best; the BIC weights (approximate posterior
probabilities) say how sure the choice is. The viscous model (the linear toe of the
paper) stays the choice unless the best beats it strongly, by a BIC difference of 6 or
more (a Bayes factor of about 20, "strong" in Kass and Raftery, *J. Am. Stat. Assoc.*
90, 1995): over a few cycles, noise and tracking errors make an exponential decay look
linear now and then (the smallest BIC chose friction for 10 of 60 short viscous decays in
white noise; the viscous part of that fit is then far off). The equivalent damping ratio
ζ(A) is that of a viscous decay with the same half-cycle ratio from amplitude A.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.vibration.lsq import solve_least_squares
from toeid.vibration.relations import zeta_from_decrement

__all__ = [
    "STRONG_EVIDENCE",
    "DampingCandidate",
    "DampingModel",
    "half_cycle_map",
    "select_damping_model",
]

FloatArray = NDArray[np.float64]

TERMS = ("viscous", "coulomb", "quadratic")
#: The BIC margin by which a model with friction or drag must beat the viscous one.
STRONG_EVIDENCE = 6.0
#: Names of the mechanisms in messages.
MECHANISM = {
    "viscous": "viscous damping",
    "coulomb": "dry (Coulomb) friction",
    "quadratic": "quadratic drag",
}
#: RK4 steps over a half-cycle: 2e-5 relative error at a ratio of 0.3 per cycle (far
#: below the noise of a tracked turning point), 1e-8 at ζ = 0.02.
_RK_STEPS = 12
#: φ at the steps' ends and midpoints, 0, ½·π/steps, π/steps, … π.
_NODES = [j / 2 * math.pi / _RK_STEPS for j in range(2 * _RK_STEPS + 1)]
_SIN = np.array([math.sin(phi) for phi in _NODES])
_COS = [math.cos(phi) for phi in _NODES]


def half_cycle_map(
    amplitude: FloatArray,
    *,
    zeta: float | FloatArray,
    friction: float | FloatArray,
    drag: float | FloatArray,
) -> FloatArray:
    """Amplitude at the next turning point, from turning-point amplitudes.

    The coefficients may be arrays that broadcast against ``amplitude`` (several
    parameter sets in one call).

    Args:
        amplitude: |x| at a turning point (signal unit), shape (M,).
        zeta: Viscous ζ.
        friction: c = F/K (signal unit).
        drag: β (1/signal unit).

    Returns:
        |x| at the next turning point (broadcast shape); a joint that cannot move
        (|x| ≤ c) keeps its amplitude.
    """
    a = np.asarray(amplitude, dtype=float)
    r = np.maximum(a - friction, 0.0)
    h = math.pi / _RK_STEPS
    # g(φ, r) = 2ζ·sin φ + β·sin² φ·r: its two coefficients at every node, once.
    z, b = np.asarray(zeta, dtype=float), np.asarray(drag, dtype=float)
    nodes = _SIN.reshape(-1, *([1] * max(z.ndim, b.ndim)))
    zs, bs = 2 * z * nodes, b * nodes * nodes

    def slope(rr: FloatArray, i: int) -> FloatArray:
        """−dr/dφ at node i (the sign is put back where the steps are summed)."""
        g = zs[i] + bs[i] * rr
        out: FloatArray = rr * _SIN[i] * g / np.maximum(1.0 - _COS[i] * g, 0.05)
        return out

    for j in range(0, 2 * _RK_STEPS, 2):
        k1 = slope(r, j)
        k2 = slope(r - h / 2 * k1, j + 1)
        k3 = slope(r - h / 2 * k2, j + 1)
        k4 = slope(r - h * k3, j + 2)
        r = np.maximum(r - h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), 0.0)
    return np.where(a > friction, r - friction, a)


def _zeta_of_ratio(ratio: float) -> float:
    """ζ of a viscous decay whose amplitude falls by ``ratio`` over half a cycle."""
    delta = -2.0 * math.log(min(max(ratio, 1e-12), 1.0))
    return zeta_from_decrement(delta)


@dataclass(frozen=True)
class DampingCandidate:
    """One damping model fitted to the turning-point amplitudes.

    Attributes:
        terms: The model's terms, a subset of ``viscous``, ``coulomb``, ``quadratic``.
        coefficients: By term: ``viscous`` ζ [1], ``coulomb`` c = F/K [signal unit],
            ``quadratic`` β [1/signal unit].
        covariance: Their covariance, in the order of ``terms``.
        offset: Fitted rest offset of the extrema (signal unit).
        rss: Residual sum of squares of the predicted amplitudes.
        aicc: Small-sample Akaike information criterion.
        bic: Bayesian information criterion.
        weight: BIC weight among the candidates.
    """

    terms: tuple[str, ...]
    coefficients: dict[str, float]
    covariance: FloatArray
    offset: float
    rss: float
    aicc: float
    bic: float
    weight: float

    @property
    def name(self) -> str:
        """The terms joined by ``+``: ``viscous``, ``coulomb``, ``viscous+quadratic``, …."""
        return "+".join(self.terms)

    def sd(self, term: str) -> float:
        """Standard error of one coefficient (0 for a term the model lacks)."""
        if term not in self.terms:
            return 0.0
        i = self.terms.index(term)
        return float(math.sqrt(max(self.covariance[i, i], 0.0)))

    def _params(self, coef: dict[str, float]) -> dict[str, float]:
        return {
            "zeta": coef.get("viscous", 0.0),
            "friction": coef.get("coulomb", 0.0),
            "drag": coef.get("quadratic", 0.0),
        }

    def _zeta(self, amplitude: float, coef: dict[str, float]) -> float:
        nxt = float(half_cycle_map(np.array([amplitude]), **self._params(coef))[0])
        return _zeta_of_ratio(nxt / amplitude)

    def _gradient(self, amplitude: float) -> FloatArray:
        grad = np.zeros(len(self.terms))
        for i, term in enumerate(self.terms):
            step = max(1e-6, 1e-4 * abs(self.coefficients[term]), 1e-3 * self.sd(term))
            up = {**self.coefficients, term: self.coefficients[term] + step}
            down = {**self.coefficients, term: max(self.coefficients[term] - step, 0.0)}
            grad[i] = (self._zeta(amplitude, up) - self._zeta(amplitude, down)) / (
                up[term] - down[term]
            )
        return grad

    def zeta_at(self, amplitude: float) -> tuple[float, float]:
        """Equivalent viscous ζ of the half-cycle from ``amplitude``, with its standard error."""
        g = self._gradient(amplitude)
        sd = float(math.sqrt(max(float(g @ self.covariance @ g), 0.0)))
        return self._zeta(amplitude, self.coefficients), sd

    def zeta_difference(self, a_high: float, a_low: float) -> tuple[float, float]:
        """ζ(a_high) − ζ(a_low) and its standard error (the two share coefficients)."""
        g = self._gradient(a_high) - self._gradient(a_low)
        diff = self._zeta(a_high, self.coefficients) - self._zeta(a_low, self.coefficients)
        return diff, float(math.sqrt(max(float(g @ self.covariance @ g), 0.0)))

    def cycle_losses(self, amplitude: FloatArray) -> dict[str, FloatArray]:
        """Each term's amplitude loss per cycle at ``amplitude`` (small-damping split)."""
        a = np.asarray(amplitude, dtype=float)
        c = self.coefficients
        parts = {
            "viscous": 2 * math.pi * c.get("viscous", 0.0) * a,
            "coulomb": np.full(a.shape, 4 * c.get("coulomb", 0.0)),
            "quadratic": 8 / 3 * c.get("quadratic", 0.0) * a**2,
        }
        return {k: parts[k] for k in self.terms}

    def physical_coefficients(self, *, inertia: float | None = None) -> dict[str, Any]:
        """The terms with standard errors and units.

        Args:
            inertia: J in [kg·m²] for an angle signal, to turn the drag into a torque
                coefficient; None for a displacement.

        Returns:
            ``viscous``: ζ; ``coulomb``: c = F/K (signal unit); ``quadratic``: β
            (1/signal unit) and, with J, J·β [N·m·s²/rad²].
        """
        out: dict[str, Any] = {}
        c = self.coefficients
        if "viscous" in self.terms:
            out["viscous"] = {"damping_ratio": c["viscous"], "damping_ratio_sd": self.sd("viscous")}
        if "coulomb" in self.terms:
            out["coulomb"] = {
                "friction_over_stiffness": c["coulomb"],
                "friction_over_stiffness_sd": self.sd("coulomb"),
            }
        if "quadratic" in self.terms:
            block = {"drag": c["quadratic"], "drag_sd": self.sd("quadratic")}
            if inertia is not None:
                block["drag_torque_coefficient"] = inertia * c["quadratic"]
                block["drag_torque_coefficient_sd"] = inertia * self.sd("quadratic")
            out["quadratic"] = block
        return out


@dataclass(frozen=True)
class DampingModel:
    """The chosen damping model of a decay and the candidates it was chosen from.

    Attributes:
        extrema: Signed turning-point values relative to the rest value (signal unit),
            shape (M,), alternating, all clearly above the noise.
        candidates: Every fitted subset, smallest BIC first.
        chosen: The viscous candidate, or the one with the smallest BIC where that beats
            the viscous one by at least :data:`STRONG_EVIDENCE`.
    """

    extrema: FloatArray
    candidates: tuple[DampingCandidate, ...]
    chosen: DampingCandidate

    @property
    def amplitude_range(self) -> tuple[float, float]:
        """(smallest, largest) turning-point amplitude a half-cycle was fitted from."""
        a = np.abs(self.extrema[:-1] - self.chosen.offset)
        return float(a.min()), float(a.max())

    def runner_up(self) -> DampingCandidate | None:
        """The best candidate by BIC other than the chosen one, if any."""
        return next((c for c in self.candidates if c is not self.chosen), None)

    def zeta_table(self, levels: int = 5) -> list[dict[str, float]]:
        """Equivalent ζ at ``levels`` amplitudes spaced geometrically over the fitted range."""
        lo, hi = self.amplitude_range
        grid = np.geomspace(hi, lo, levels) if 0 < lo < hi and levels > 1 else np.array([hi])
        rows = []
        for a in grid:
            zeta, sd = self.chosen.zeta_at(float(a))
            rows.append({"amplitude": float(a), "damping_ratio": zeta, "damping_ratio_sd": sd})
        return rows

    def varies(self, *, k: float = 2.0) -> bool:
        """True when ζ at the largest and smallest amplitude differ by more than k sd."""
        if self.chosen.terms == ("viscous",):
            return False
        lo, hi = self.amplitude_range
        diff, sd = self.chosen.zeta_difference(hi, lo)
        return abs(diff) > k * sd and abs(diff) > 1e-6

    def shares(self) -> dict[str, float]:
        """Each term's share of the amplitude lost over the fitted half-cycles."""
        a = np.abs(self.extrema[:-1] - self.chosen.offset)
        parts = {k: float(np.sum(v)) for k, v in self.chosen.cycle_losses(a).items()}
        total = sum(parts.values())
        return {k: v / total if total > 0 else 0.0 for k, v in parts.items()}

    def dominant(self) -> str:
        """The term that removes the most amplitude over the fitted half-cycles."""
        shares = self.shares()
        return max(shares, key=lambda k: shares[k])


def _start(terms: tuple[str, ...], a: FloatArray) -> list[float]:
    """Start values: each term alone would explain the median half-cycle loss."""
    a1, a2 = a[:-1], a[1:]
    loss = float(np.median(a1 - a2))
    ratio = float(np.median(a2 / a1))
    solo = {
        "viscous": min(max(_zeta_of_ratio(ratio), 1e-4), 0.5),
        "coulomb": max(loss / 2, 1e-12 * float(a.max())),
        "quadratic": max(float(np.median((a1 - a2) / a1**2)) * 0.75, 1e-9 / float(a.max())),
    }
    share = 1.0 / len(terms)
    return [share * solo[t] for t in terms]


def select_damping_model(extrema: FloatArray) -> DampingModel | None:
    """Fit every combination of viscous, Coulomb and quadratic terms and choose by BIC.

    Args:
        extrema: Signed values of successive, alternating turning points relative to the
            rest value (signal unit), shape (M,), all clearly above the noise. A common
            offset (an error in the rest value) is fitted too.

    Returns:
        The model, or None with fewer than 6 turning points.
    """
    e = np.asarray(extrema, dtype=float)
    m = e.size
    n = m - 1
    if m < 6:
        return None
    a = np.abs(e)
    scale = float(a.max())
    fitted: list[DampingCandidate] = []
    for r in range(1, len(TERMS) + 1):
        for terms in itertools.combinations(TERMS, r):
            k = len(terms) + 1
            if n - k < 2:
                continue

            upper = {"viscous": 0.9, "coulomb": scale, "quadratic": 50.0 / scale}
            scale_p = np.array([scale] + [upper[t] * 1e-3 for t in terms])

            def many(p: FloatArray, terms: tuple[str, ...] = terms) -> FloatArray:
                """Residuals for parameter rows p (P, 1 + k): shape (P, n)."""
                col = {t: p[:, 1 + i : 2 + i] for i, t in enumerate(terms)}
                zero = np.zeros((p.shape[0], 1))
                mags = np.abs(e[None, :] - p[:, :1])
                pred = half_cycle_map(
                    mags[:, :-1],
                    zeta=col.get("viscous", zero),
                    friction=col.get("coulomb", zero),
                    drag=col.get("quadratic", zero),
                )
                return np.asarray(pred - mags[:, 1:], dtype=float)

            def with_jac(
                p: FloatArray,
                many: Callable[[FloatArray], FloatArray] = many,
                scale_p: FloatArray = scale_p,
            ) -> tuple[FloatArray, FloatArray]:
                """Residuals at p and their forward differences, from one batched map."""
                step = 1e-7 * np.maximum(np.abs(p), scale_p)
                rows = np.vstack([p, p + np.diag(step)])
                r = many(rows)
                return r[0], np.asarray(((r[1:] - r[0]) / step[:, None]).T, dtype=float)

            lo = np.array([-0.5 * float(a.min())] + [0.0] * len(terms))
            hi = np.array([0.5 * float(a.min())] + [upper[t] for t in terms])
            p0 = np.clip(np.array([0.0, *_start(terms, a)]), lo, hi)
            res = solve_least_squares(with_jac, p0, jac=True, bounds=(lo, hi), max_nfev=200)
            rss = max(float(res.fun @ res.fun), n * (1e-12 * scale) ** 2)
            cov = rss / (n - k) * np.linalg.pinv(res.jac.T @ res.jac)
            loglik = n * math.log(rss / n)
            aicc = loglik + 2 * k + (2 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.inf)
            fitted.append(
                DampingCandidate(
                    terms=terms,
                    coefficients={t: float(c) for t, c in zip(terms, res.x[1:], strict=True)},
                    covariance=cov[1:, 1:],
                    offset=float(res.x[0]),
                    rss=rss,
                    aicc=aicc,
                    bic=loglik + k * math.log(n),
                    weight=0.0,
                )
            )
    if not fitted:
        return None
    best = min(c.bic for c in fitted)
    raw = [math.exp(-0.5 * (c.bic - best)) for c in fitted]
    total = sum(raw)
    ranked = sorted(
        (replace(c, weight=w / total) for c, w in zip(fitted, raw, strict=True)),
        key=lambda c: c.bic,
    )
    viscous = next(c for c in ranked if c.terms == ("viscous",))  # fitted from 6 points on
    strong = viscous.bic - ranked[0].bic >= STRONG_EVIDENCE
    return DampingModel(
        extrema=e, candidates=tuple(ranked), chosen=ranked[0] if strong else viscous
    )
