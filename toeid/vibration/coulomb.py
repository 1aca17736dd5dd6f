"""The viscous + Coulomb refit of a decay the damping diagnosis finds amplitude-dependent."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from toeid.vibration.damping import (
    CoulombFit,
    DampingDiagnosis,
    diagnose_damping,
    fit_coulomb_viscous,
)
from toeid.vibration.decay import DecayFit
from toeid.vibration.decrement import Extrema, find_extrema
from toeid.vibration.relations import zeta_from_decrement

__all__ = ["extend_coulomb", "fit_coulomb"]

FloatArray = NDArray[np.float64]


def fit_coulomb(
    t: FloatArray,
    x: FloatArray,
    fit: DecayFit,
    extrema: Extrema,
    diagnosis: DampingDiagnosis,
    *,
    from_rest: bool,
) -> CoulombFit:
    """Fit the viscous + Coulomb model from a turning point: the release, else the first peak.

    The start values come from the viscous fit (ωn, rest value) and the diagnosis's
    ΔA-on-A regression (ζ from its slope, F/K = intercept / 4).

    Args:
        t: Times of the free decay in [s], shape (N,).
        x: Its samples (signal unit), shape (N,).
        fit: The viscous NLS fit of the same samples.
        extrema: Refined extrema of the decay (relative to the rest value).
        diagnosis: The damping diagnosis of these extrema.
        from_rest: True when the decay starts at rest (the release after a hold).

    Returns:
        The viscous + Coulomb fit.
    """
    if from_rest or extrema.t.size == 0:
        t0, x0 = float(t[0]), float(x[0] - fit.theta_eq)
        keep = np.ones(t.size, dtype=bool)
    else:
        t0, x0 = float(extrema.t[0]), float(extrema.value[0])
        keep = t >= t0
    intercept = diagnosis.intercept if math.isfinite(diagnosis.intercept) else 0.0
    slope = diagnosis.slope if math.isfinite(diagnosis.slope) else 0.0
    delta = -math.log(1.0 - slope) if 0 < slope < 1 else 1e-4
    return fit_coulomb_viscous(
        t[keep],
        x[keep],
        theta_eq=fit.theta_eq,
        x0=x0,
        t0=t0,
        omega_n=fit.omega_n,
        zeta=zeta_from_decrement(delta),
        friction=max(intercept / 4.0, 0.0),
    )


def extend_coulomb(
    t: FloatArray,
    x: FloatArray,
    span: tuple[int, int, int],
    fit: DecayFit,
    extrema: Extrema,
    diagnosis: DampingDiagnosis,
    coulomb: CoulombFit,
    *,
    from_rest: bool,
) -> tuple[int, Extrema, DampingDiagnosis, CoulombFit]:
    """Move the decay's end to where the Coulomb model says the joint sticks.

    The viscous fit's residuals hold the model error of a dry-friction decay, so its
    noise estimate ends the decay too early; the last swings are the ones that tell
    dry friction from viscous damping. The joint sticks off its rest angle (within F/K),
    so "the swing sinks below the noise" is no test either: the model's own stop is.

    Args:
        t: All sample times in [s], shape (N,).
        x: All samples (signal unit), shape (N,).
        span: (first sample of the decay, its current end, the end of the free decay
            before it was cut at the noise), as indices into ``t``.
        fit: The viscous NLS fit.
        extrema: Extrema of the current segment.
        diagnosis: Their damping diagnosis.
        coulomb: The viscous + Coulomb fit of the current segment.
        from_rest: True when the decay starts at rest (the release after a hold).

    Returns:
        The new (end index, extrema, diagnosis, Coulomb fit), or the old ones when the
        longer segment does not hold more amplitude-dependent cycles.
    """
    lo, hi, hi_free = span
    period = 2 * math.pi / coulomb.omega_n
    model = coulomb.evaluate(t[lo:hi_free])
    moving = np.flatnonzero(np.abs(np.diff(model)) > 1e-9 * max(abs(coulomb.x0), 1e-300))
    if moving.size == 0:
        return hi, extrema, diagnosis, coulomb
    t_stop = float(t[lo + int(moving[-1]) + 1]) + 0.5 * period
    new_hi = min(int(np.searchsorted(t, t_stop, side="right")), hi_free)
    if new_hi <= hi + 2:
        return hi, extrema, diagnosis, coulomb
    ext = find_extrema(t[lo:new_hi], x[lo:new_hi] - coulomb.theta_eq, period=period)
    diag = diagnose_damping(ext, min_amplitude=3.0 * coulomb.residual_sd)
    if not diag.amplitude_dependent or diag.amplitude.size <= diagnosis.amplitude.size:
        return hi, extrema, diagnosis, coulomb
    longer = fit_coulomb(t[lo:new_hi], x[lo:new_hi], fit, ext, diag, from_rest=from_rest)
    return new_hi, ext, diag, longer
