"""Damping diagnosis: viscous, dry (Coulomb) or quadratic, from the per-cycle amplitudes.

Viscous damping removes a constant *ratio* of the amplitude per cycle, Coulomb friction a
constant *amount* (4·F/K per cycle), quadratic (air) drag an amount growing as A². The
model is chosen among their combinations by BIC (:mod:`toeid.vibration.dampmodel`); the
straight line ΔA = slope·A + intercept (intercept ≈ 4·F/K, slope ≈ 1 − e^(−δ)) is kept as
the start of the viscous + Coulomb time-domain fit (Den Hartog, *Mechanical Vibrations*,
§2.8).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from toeid.vibration.dampmodel import (
    MECHANISM,
    STRONG_EVIDENCE,
    DampingModel,
    select_damping_model,
)
from toeid.vibration.decrement import Extrema, leading_swings
from toeid.vibration.lsq import solve_least_squares
from toeid.vibration.relations import damped_omega

__all__ = [
    "CoulombFit",
    "DampingDiagnosis",
    "coulomb_decay",
    "diagnose_damping",
    "fit_coulomb_viscous",
]

FloatArray = NDArray[np.float64]
Verdict = Literal[
    "viscous",
    "coulomb",
    "quadratic",
    "viscous+coulomb",
    "viscous+quadratic",
    "coulomb+quadratic",
    "viscous+coulomb+quadratic",
    "undetermined",
]
#: Verdicts whose headline comes from the viscous + Coulomb time-domain fit.
COULOMB_VERDICTS = ("coulomb", "viscous+coulomb")


@dataclass(frozen=True)
class DampingDiagnosis:
    """Per-cycle amplitudes and frequencies, and the ΔA-on-A regression.

    Attributes:
        t: Mid-times of the half-cycles in [s], shape (M,).
        amplitude: Half peak-to-peak amplitude of each half-cycle (signal unit), shape (M,).
        frequency: Angular frequency of each half-cycle π/Δt in [rad/s], shape (M,).
        loss: Amplitude loss over one full cycle, A[j] − A[j+2], shape (M−2,).
        slope: Regression slope of ``loss`` on ``amplitude[:-2]`` (viscous part, 1 − e^(−δ)).
        slope_sd: Standard error of the slope.
        intercept: Regression intercept (Coulomb part, 4·F/K) in the signal unit.
        intercept_sd: Standard error of the intercept.
        verdict: The terms of the model chosen by BIC joined by ``+`` (``viscous``,
            ``coulomb``, ``quadratic``, ``viscous+coulomb``, …), or ``undetermined``
            (too few cycles).
        reason: One sentence explaining the verdict.
        model: The model selection behind the verdict (None when undetermined).
    """

    t: FloatArray
    amplitude: FloatArray
    frequency: FloatArray
    loss: FloatArray
    slope: float
    slope_sd: float
    intercept: float
    intercept_sd: float
    verdict: Verdict
    reason: str
    model: DampingModel | None = None

    @property
    def amplitude_dependent(self) -> bool:
        """True when the decay is not a constant ratio per cycle."""
        return self.verdict not in ("viscous", "undetermined")

    def cycles(self) -> list[dict[str, float]]:
        """Per-half-cycle rows for YAML: time [s], amplitude, angular frequency [rad/s]."""
        return [
            {"t": float(t), "amplitude": float(a), "frequency": float(f)}
            for t, a, f in zip(self.t, self.amplitude, self.frequency, strict=True)
        ]


def diagnose_damping(extrema: Extrema, *, min_amplitude: float) -> DampingDiagnosis:
    """Regress the per-cycle amplitude loss on the amplitude.

    Amplitudes are half the peak-to-peak swing between successive extrema, which does not
    depend on the rest angle. With both a viscous (ratio r = e^(−δ) per cycle) and a
    Coulomb (4·F/K per cycle) term, A[j+2] = r·A[j] − 4F/K, so
    ΔA = A[j] − A[j+2] = (1 − r)·A[j] + 4F/K.

    Args:
        extrema: Alternating extrema relative to the rest value.
        min_amplitude: Half-cycles at or below this amplitude are noise and not used.

    Returns:
        The diagnosis.
    """
    t_mid = 0.5 * (extrema.t[1:] + extrema.t[:-1])
    amp = 0.5 * np.abs(np.diff(extrema.value))
    freq = math.pi / np.diff(extrema.t) if extrema.t.size > 1 else np.empty(0)
    period = 2 * float(np.median(np.diff(extrema.t[:8]))) if extrema.t.size > 1 else 1.0
    keep = leading_swings(extrema.t, extrema.value, threshold=min_amplitude, period=period)
    t_mid, amp, freq = t_mid[:keep], amp[:keep], np.asarray(freq[:keep], dtype=float)
    loss = amp[:-2] - amp[2:] if amp.size > 2 else np.empty(0)
    if loss.size < 4:
        return DampingDiagnosis(
            t_mid,
            amp,
            freq,
            loss,
            math.nan,
            math.nan,
            math.nan,
            math.nan,
            "undetermined",
            f"only {amp.size} half-cycles above the noise; at least 6 are needed to tell "
            "viscous, Coulomb and quadratic damping apart",
        )
    a = amp[:-2]
    design = np.column_stack([np.ones_like(a), a])
    coef, *_ = np.linalg.lstsq(design, loss, rcond=None)
    resid = loss - design @ coef
    dof = max(loss.size - 2, 1)
    s2 = float(resid @ resid) / dof
    cov = s2 * np.linalg.pinv(design.T @ design)
    intercept, slope = float(coef[0]), float(coef[1])
    intercept_sd, slope_sd = (float(math.sqrt(max(v, 0.0))) for v in np.diag(cov))
    model = select_damping_model(np.asarray(extrema.value[: keep + 1], dtype=float))
    if model is None:
        verdict: Verdict = "undetermined"
        reason = "too few turning points above the noise to compare damping models"
    else:
        verdict = model.chosen.name  # type: ignore[assignment]
        runner = model.runner_up()
        how = f"BIC weight {model.chosen.weight:.2f}"
        if runner is not None:
            how += f"; next {runner.name.replace('+', ' + ')} {runner.weight:.2f}"
            if runner.bic < model.chosen.bic:
                how += (
                    f", too little better to leave the viscous model: BIC by "
                    f"{model.chosen.bic - runner.bic:.1f} < {STRONG_EVIDENCE:g}"
                )
        terms = " + ".join(MECHANISM[k] for k in model.chosen.terms)
        reason = f"{terms} ({how})"
    return DampingDiagnosis(
        t_mid, amp, freq, loss, slope, slope_sd, intercept, intercept_sd, verdict, reason, model
    )


def coulomb_decay(
    t: FloatArray,
    *,
    theta_eq: float,
    x0: float,
    t0: float,
    omega_n: float,
    zeta: float,
    friction: float,
) -> FloatArray:
    """Free decay from rest with viscous and Coulomb damping (piecewise exact solution).

    Solves θ̈ + 2ζωn·θ̇ + ωn²·(θ − θ_eq) + ωn²·c·sgn(θ̇) = 0 with c = F/K, starting at rest at
    θ(t0) = θ_eq + x0. Each half-cycle is a viscous swing of length π/ωd about the
    equilibrium shifted by ±c; the joint sticks at the first turning point with |x| ≤ c.
    For t < t0 the first half-cycle is extended backwards.

    Args:
        t: Times in [s], shape (N,).
        theta_eq: Rest angle in [rad] (or signal unit).
        x0: Initial deflection from rest at t0 (signal unit).
        t0: Instant of release (zero velocity) in [s].
        omega_n: Natural frequency ωn in [rad/s].
        zeta: Viscous damping ratio ζ.
        friction: c = F/K, the Coulomb friction torque over the stiffness (signal unit, ≥ 0).

    Returns:
        θ(t), shape (N,).
    """
    t = np.asarray(t, dtype=float)
    out = np.empty_like(t)
    omega_d = damped_omega(omega_n, zeta)
    alpha = zeta * omega_n
    half = math.pi / omega_d
    k = np.floor((t - t0) / half).astype(np.int64)
    k = np.maximum(k, 0)
    n_half = int(k.max()) + 1 if k.size else 0
    x = x0
    stuck_at: float | None = None
    starts: list[tuple[float, float] | None] = []
    for _ in range(n_half):
        if stuck_at is not None or abs(x) <= friction:
            stuck_at = x if stuck_at is None else stuck_at
            starts.append(None)
            continue
        centre = math.copysign(friction, x)
        starts.append((centre, x - centre))
        x = centre - (x - centre) * math.exp(-alpha * half)
    for j in range(n_half):
        sel = k == j
        if not np.any(sel):
            continue
        seg = starts[j]
        if seg is None:
            out[sel] = stuck_at if stuck_at is not None else x
            continue
        centre, y0 = seg
        tau = t[sel] - (t0 + j * half)
        out[sel] = centre + y0 * np.exp(-alpha * tau) * (
            np.cos(omega_d * tau) + alpha / omega_d * np.sin(omega_d * tau)
        )
    return theta_eq + out


@dataclass(frozen=True)
class CoulombFit:
    """Least-squares fit of :func:`coulomb_decay` (viscous + Coulomb model).

    Attributes:
        theta_eq: Rest value (signal unit).
        x0: Deflection at release (signal unit).
        t0: Release instant in [s].
        omega_n: Natural frequency ωn in [rad/s].
        zeta: Viscous damping ratio ζ of the mixed model.
        friction: c = F/K (signal unit).
        sd: Standard errors of the above, by name.
        residual_sd: Residual standard deviation (signal unit).
        r_squared: 1 − RSS/TSS.
    """

    theta_eq: float
    x0: float
    t0: float
    omega_n: float
    zeta: float
    friction: float
    sd: dict[str, float] = field(default_factory=dict)
    residual_sd: float = math.nan
    r_squared: float = math.nan

    def evaluate(self, t: FloatArray) -> FloatArray:
        """Model value at absolute times ``t`` in [s]."""
        return coulomb_decay(
            t,
            theta_eq=self.theta_eq,
            x0=self.x0,
            t0=self.t0,
            omega_n=self.omega_n,
            zeta=self.zeta,
            friction=self.friction,
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain mapping for YAML."""
        return {
            "theta_eq": self.theta_eq,
            "natural_frequency": self.omega_n,
            "damping_ratio": self.zeta,
            "friction_over_stiffness": self.friction,
            "sd": dict(self.sd),
            "residual_sd": self.residual_sd,
            "r_squared": self.r_squared,
        }


def fit_coulomb_viscous(
    t: FloatArray,
    theta: FloatArray,
    *,
    theta_eq: float,
    x0: float,
    t0: float,
    omega_n: float,
    zeta: float,
    friction: float,
) -> CoulombFit:
    """Fit the viscous + Coulomb decay to samples starting at a turning point.

    Args:
        t: Times in [s], shape (N,), from the first turning point (release) on.
        theta: Signal, shape (N,).
        theta_eq: Initial guess of the rest value.
        x0: Initial guess of the deflection at ``t0``.
        t0: Initial guess of the turning-point time in [s].
        omega_n: Initial guess of ωn in [rad/s].
        zeta: Initial guess of ζ (viscous part).
        friction: Initial guess of c = F/K.

    Returns:
        The fit.
    """

    def resid(p: FloatArray) -> FloatArray:
        return (
            coulomb_decay(
                t, theta_eq=p[0], x0=p[1], t0=p[2], omega_n=p[3], zeta=p[4], friction=p[5]
            )
            - theta
        )

    period = 2 * math.pi / omega_n
    p0 = np.array([theta_eq, x0, t0, omega_n, max(zeta, 1e-5), max(friction, 1e-9)])
    lower = np.array([-np.inf, -np.inf, t0 - period / 4, 0.5 * omega_n, 0.0, 0.0])
    upper = np.array([np.inf, np.inf, t0 + period / 4, 2.0 * omega_n, 0.9, abs(x0)])
    p0 = np.clip(p0, lower + 1e-12, upper - 1e-12)
    res = solve_least_squares(resid, p0, bounds=(lower, upper), max_nfev=400)
    n = theta.size
    rss = float(res.fun @ res.fun)
    s2 = rss / max(n - 6, 1)
    cov = s2 * np.linalg.pinv(res.jac.T @ res.jac)
    names = ("theta_eq", "x0", "t0", "omega_n", "zeta", "friction")
    sd = {name: float(math.sqrt(max(cov[i, i], 0.0))) for i, name in enumerate(names)}
    tss = float(np.sum((theta - theta.mean()) ** 2))
    p = res.x
    return CoulombFit(
        theta_eq=float(p[0]),
        x0=float(p[1]),
        t0=float(p[2]),
        omega_n=float(p[3]),
        zeta=float(p[4]),
        friction=float(p[5]),
        sd=sd,
        residual_sd=math.sqrt(s2),
        r_squared=1 - rss / tss if tss > 0 else 0.0,
    )
