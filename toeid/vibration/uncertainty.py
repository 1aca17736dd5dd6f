"""Uncertainty budget: fit errors, correlated-residual widening, tracking floor, Cramér–Rao.

The total standard uncertainty of ωn and ζ is the fit's white-noise standard error, widened
for correlated residuals, with a systematic tracking floor added in quadrature; it is
propagated into K and C (paper Eq. 1) with their correlation. The Cramér–Rao bound is
quoted beside it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from toeid.errors import ParameterError
from toeid.vibration.damping import CoulombFit
from toeid.vibration.decay import DecayFit, cramer_rao_long_decay

__all__ = [
    "TRACKING_FLOOR",
    "check_inertia",
    "correlation_inflation",
    "cramer_rao_budget",
    "friction_torque",
    "stiffness_and_damping",
    "stiffness_damping_correlation",
    "uncertainty_budget",
]

#: Systematic standard uncertainty of an angle tracked from video, relative to ζ and ωn.
#: Lossy coding (H.264) moves centroids by a few hundredths of a pixel in step with the
#: motion. On 16 generated clips with a known answer (30–240 fps, 320×240 and 640×480,
#: noise 0–6 grey levels, blur 0–50 %; ``bench_decay_accuracy.py --video 16``) ζ was off
#: by −0.8…+0.2 % (rms 0.3 %), 2.4 times its white-noise standard error on average; ωn's
#: errors matched its standard error except on the sample clip (2.5e-5, 3 sd). The total
#: uncertainty adds this floor (about the rms bias) in quadrature.
TRACKING_FLOOR = {"zeta": 0.004, "omega_n": 3e-5}


#: Largest moment of inertia accepted for a toe link [kg·m²] (a whole leg is ~1).
MAX_INERTIA = 100.0


def correlation_inflation(lag1: float) -> float:
    """Factor on white-noise standard errors for AR(1) residuals: √((1 + ρ)/(1 − ρ)), ρ ≥ 0.

    Correlated residuals carry less information than their count suggests; the
    effective number of samples of an AR(1) series is N·(1 − ρ)/(1 + ρ).

    Args:
        lag1: Lag-1 autocorrelation ρ of the fit residuals.

    Returns:
        The factor (1 for ρ ≤ 0).
    """
    rho = min(max(lag1, 0.0), 0.95)
    return math.sqrt((1 + rho) / (1 - rho))


def check_inertia(inertia: float, inertia_sd: float | None = None) -> None:
    """Reject a moment of inertia that is not > 0, or a negative uncertainty.

    Args:
        inertia: J in [kg·m²].
        inertia_sd: Its standard uncertainty in [kg·m²], if given.

    Raises:
        ParameterError: With the value and what to pass instead.
    """
    if not (isinstance(inertia, int | float) and math.isfinite(inertia) and inertia > 0):
        raise ParameterError(
            f"inertia must be > 0 kg·m², got {inertia}; give the toe link's moment of "
            "inertia about the joint, e.g. 1.906e-4",
            key="inertia",
        )
    if inertia > MAX_INERTIA:
        raise ParameterError(
            f"inertia={inertia:g} kg·m² is beyond any toe link (≤ {MAX_INERTIA:g}); give J "
            "in kg·m² (1 g·cm² = 1e-7 kg·m²), e.g. 1.906e-4"
        )
    if inertia_sd is not None and not (math.isfinite(inertia_sd) and 0 <= inertia_sd <= inertia):
        raise ParameterError(
            f"inertia_sd must be between 0 and inertia={inertia:g} kg·m², got {inertia_sd}",
            key="inertia_sd",
        )


def stiffness_and_damping(
    omega_n: float,
    zeta: float,
    inertia: float,
    *,
    omega_n_sd: float = 0.0,
    zeta_sd: float = 0.0,
    cov_zeta_omega_n: float = 0.0,
    inertia_sd: float = 0.0,
) -> tuple[float, float, float, float]:
    """K = J·ωn² and C = 2ζ·√(K·J) = 2ζ·J·ωn (paper Eq. 1), with first-order uncertainty.

    (sd_K/K)² = (sd_J/J)² + 4·(sd_ωn/ωn)²;
    (sd_C/C)² = (sd_J/J)² + (sd_ζ/ζ)² + (sd_ωn/ωn)² + 2·cov(ζ, ωn)/(ζ·ωn).

    Args:
        omega_n: Natural frequency ωn in [rad/s].
        zeta: Damping ratio ζ.
        inertia: J about the joint in [kg·m²].
        omega_n_sd: Standard uncertainty of ωn in [rad/s].
        zeta_sd: Standard uncertainty of ζ.
        cov_zeta_omega_n: Covariance of ζ and ωn in [rad/s].
        inertia_sd: Standard uncertainty of J in [kg·m²].

    Returns:
        (K [N·m/rad], sd of K, C [N·m·s/rad], sd of C).

    Raises:
        ParameterError: J ≤ 0 or a negative uncertainty.
    """
    check_inertia(inertia, inertia_sd)
    stiffness = inertia * omega_n**2
    damping = 2.0 * zeta * inertia * omega_n
    rel_j = inertia_sd / inertia
    rel_w = omega_n_sd / omega_n
    stiffness_sd = stiffness * math.sqrt(rel_j**2 + 4 * rel_w**2)
    if zeta > 0:
        rel_c2 = rel_j**2 + (zeta_sd / zeta) ** 2 + rel_w**2
        rel_c2 += 2 * cov_zeta_omega_n / (zeta * omega_n)
        damping_sd = damping * math.sqrt(max(rel_c2, 0.0))
    else:
        damping_sd = 2.0 * inertia * omega_n * zeta_sd
    return stiffness, stiffness_sd, damping, damping_sd


def stiffness_damping_correlation(
    omega_n: float,
    zeta: float,
    inertia: float,
    *,
    omega_n_sd: float,
    zeta_sd: float,
    cov_zeta_omega_n: float = 0.0,
    inertia_sd: float = 0.0,
) -> float | None:
    """Correlation of the K and C estimates, to first order, as :func:`stiffness_and_damping`.

    With g_K = ∂K/∂(J, ζ, ωn) = (ωn², 0, 2Jωn) and g_C = ∂C/∂(J, ζ, ωn) = (2ζωn, 2Jωn, 2Jζ)
    and Σ the covariance of (J, ζ, ωn) (J independent of the fit):
    ρ = g_K·Σ·g_Cᵀ / √((g_K·Σ·g_Kᵀ)(g_C·Σ·g_Cᵀ)). The variances in the denominator are the
    squares of the sd :func:`stiffness_and_damping` gives for the same arguments.

    Args:
        omega_n: Natural frequency ωn in [rad/s].
        zeta: Damping ratio ζ.
        inertia: J about the joint in [kg·m²].
        omega_n_sd: Standard uncertainty of ωn in [rad/s].
        zeta_sd: Standard uncertainty of ζ.
        cov_zeta_omega_n: Covariance of ζ and ωn in [rad/s].
        inertia_sd: Standard uncertainty of J in [kg·m²].

    Returns:
        ρ in [−1, 1], or None when K or C has no uncertainty (the correlation is undefined).
    """
    grad_k = (omega_n**2, 0.0, 2.0 * inertia * omega_n)
    grad_c = (2.0 * zeta * omega_n, 2.0 * inertia * omega_n, 2.0 * inertia * zeta)
    cov = (
        (inertia_sd**2, 0.0, 0.0),
        (0.0, zeta_sd**2, cov_zeta_omega_n),
        (0.0, cov_zeta_omega_n, omega_n_sd**2),
    )

    def form(a: tuple[float, ...], b: tuple[float, ...]) -> float:
        return sum(a[i] * cov[i][j] * b[j] for i in range(3) for j in range(3))

    var_k, var_c = form(grad_k, grad_k), form(grad_c, grad_c)
    if not (var_k > 0 and var_c > 0):
        return None
    return min(max(form(grad_k, grad_c) / math.sqrt(var_k * var_c), -1.0), 1.0)


def uncertainty_budget(
    omega_n: float,
    zeta: float,
    *,
    omega_n_sd_fit: float,
    zeta_sd_fit: float,
    inflation: float = 1.0,
    tracking_floor: Mapping[str, float] | None = None,
) -> tuple[float, float, dict[str, Any]]:
    """Total standard uncertainty of ωn and ζ: hypot(inflation · fit sd, floor · value).

    Args:
        omega_n: ωn in [rad/s].
        zeta: ζ.
        omega_n_sd_fit: White-noise standard error of ωn from the fit in [rad/s].
        zeta_sd_fit: White-noise standard error of ζ from the fit.
        inflation: Factor for correlated residuals, from :func:`correlation_inflation`.
        tracking_floor: Systematic relative standard uncertainty of ``zeta`` and
            ``omega_n`` (e.g. :data:`TRACKING_FLOOR`), and ``time_scale``, the frame
            times' scale's (on ωn too); None: no floor.

    Returns:
        (sd of ωn [rad/s], sd of ζ, how they are made up: ``omega_n_sd_fit``,
        ``zeta_sd_fit``, ``correlation_inflation``, ``tracking_floor_rel``, ``model``).
    """
    floor = {k: float(v) for k, v in (tracking_floor or {}).items()}
    rel = math.hypot(floor.get("omega_n", 0.0), floor.get("time_scale", 0.0))
    omega_n_sd = math.hypot(inflation * omega_n_sd_fit, rel * omega_n)
    zeta_sd = math.hypot(inflation * zeta_sd_fit, floor.get("zeta", 0.0) * zeta)
    budget: dict[str, Any] = {
        "omega_n_sd_fit": omega_n_sd_fit,
        "zeta_sd_fit": zeta_sd_fit,
        "correlation_inflation": inflation,
        "tracking_floor_rel": floor,
        "model": "sd = hypot(inflation * fit standard error, floor * value)",
    }
    return omega_n_sd, zeta_sd, budget


def friction_torque(
    coulomb: CoulombFit, stiffness: float, stiffness_sd: float
) -> tuple[float, float]:
    """Dry-friction torque F = K · (F/K) with its first-order uncertainty.

    Args:
        coulomb: The viscous + Coulomb fit of an angle signal (``friction`` = F/K in [rad]).
        stiffness: K in [N·m/rad].
        stiffness_sd: Standard uncertainty of K in [N·m/rad].

    Returns:
        (F [N·m], sd of F [N·m]).
    """
    friction = stiffness * coulomb.friction
    rel = math.hypot(
        stiffness_sd / stiffness, coulomb.sd["friction"] / max(coulomb.friction, 1e-300)
    )
    return friction, friction * rel


def cramer_rao_budget(fit: DecayFit, *, duration: float) -> dict[str, Any]:
    """Cramér–Rao bounds of ζ and ωn for a viscous fit, and whether the long-decay formula holds.

    The formula (:func:`toeid.vibration.cramer_rao_long_decay`) assumes the record spans the
    whole decay; at 2 envelope time constants it is 20 % low, at 1 twice too low. For shorter
    records (``applies`` False) the bound for the fitted samples (white noise of the residual
    sd, at the fitted values) is quoted: ``samples_zeta_sd``, ``samples_omega_n_sd``.

    Args:
        fit: The viscous NLS fit.
        duration: Length of the free decay in [s].

    Returns:
        A plain mapping: relative and absolute bounds, the noise, amplitude and sampling rate
        they assume, ``time_constants`` spanned and ``applies``.
    """
    rel_zeta, rel_omega = cramer_rao_long_decay(
        noise_sd=fit.residual_sd,
        amplitude=fit.amplitude,
        zeta=max(fit.zeta, 1e-6),
        omega_n=fit.omega_n,
        sampling_rate=fit.sampling_rate,
    )
    time_constants = float(fit.decay_rate * duration)
    return {
        "formula": "sd(zeta)/zeta = 4 (noise_sd/amplitude) sqrt(zeta omega_n / sampling_rate)",
        "zeta_rel": rel_zeta,
        "omega_n_rel": rel_omega,
        "zeta_sd": rel_zeta * fit.zeta,
        "omega_n_sd": rel_omega * fit.omega_n,
        "noise_sd": fit.residual_sd,
        "amplitude": fit.amplitude,
        "sampling_rate": fit.sampling_rate,
        "time_constants": time_constants,
        "samples_zeta_sd": fit.sd("zeta"),
        "samples_omega_n_sd": fit.sd("omega_n"),
        "applies": time_constants >= 2.0,
    }
