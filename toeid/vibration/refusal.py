"""When a free decay gives no ωn and ζ: too few cycles, a growing swing, an alias, a drift.

Each check raises :class:`toeid.errors.IdentificationError` with one line saying what
the data lack and what to try; an identification that passes them all has at least
two cycles above the noise, a swing that shrinks, and a frequency the samples pin down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.errors import IdentificationError
from toeid.vibration.damping import DampingDiagnosis
from toeid.vibration.decay import DecayFit, refit_free_decay
from toeid.vibration.decrement import LogDecrement
from toeid.vibration.noise import NoiseFloor
from toeid.vibration.quality import MAX_FREQUENCY_RATIO
from toeid.vibration.uncertainty import correlation_inflation

__all__ = [
    "LIMITS",
    "RefusalLimits",
    "check_alias",
    "check_cycles",
    "check_drift",
    "check_frequency",
    "check_growth",
    "check_motion",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class RefusalLimits:
    """Where the checks of this module draw their lines.

    Attributes:
        min_cycles: Fewest cycles (pairs of half-cycles whose swing is above 3 noise
            sd) that give a number. From one cycle a fit can place ωn and ζ almost
            anywhere: a heavily damped "decay" of one swing fits a drift or a jolt as
            well as a toe (a cantilever that rang at 36.7 rad/s, tracked in its noise,
            gave ωn 3.9 rad/s and ζ 0.54 from half a cycle).
        min_amplitude_sd: Smallest fitted amplitude, in measured noise sd.
        nyquist_fraction: Highest fitted frequency as a fraction of the Nyquist limit
            (0.96: 2.08 samples a cycle); above it the fit follows frame-to-frame
            flicker, not a toe.
        alias_ratio: Frequency, as a fraction of the sampling rate, above which the
            alias at rate − frequency is fitted too: 0.4, where a sampled swing of
            f and of fs − f differ by less than a fifth of the sampling rate.
        alias_chi2: How much worse (ΔRSS in units of the fit's residual variance) the
            alias must fit for the data to rule it out: 25, five standard deviations.
            On evenly spaced samples the alias fits exactly as well (ΔRSS = 0); only
            uneven frame times tell the two apart.
        growth: Envelope growth over the fitted window above which a swing grows
            (1.2: 20 %); a steady swing (a driven pendulum) stays near 1.
        growth_sigmas: Standard errors by which the growth rate must exceed zero.
        drift_half_cycles: Half-cycles above the noise below which correlated residuals
            mean a drift, not a decay.
        drift_lag1: Lag-1 autocorrelation of the fit residuals above which they are
            correlated (white noise: ≈ 0).
    """

    min_cycles: float = 2.0
    min_amplitude_sd: float = 4.0
    nyquist_fraction: float = 0.96
    alias_ratio: float = MAX_FREQUENCY_RATIO
    alias_chi2: float = 25.0
    growth: float = 1.2
    growth_sigmas: float = 3.0
    drift_half_cycles: int = 4
    drift_lag1: float = 0.5


#: The limits :func:`toeid.vibration.identify_toe` applies.
LIMITS = RefusalLimits()


def check_frequency(fit: DecayFit, limits: RefusalLimits = LIMITS) -> None:
    """Refuse a fitted frequency at the Nyquist limit: frame-to-frame flicker or noise.

    Args:
        fit: The viscous fit.
        limits: The limits.

    Raises:
        IdentificationError: The damped frequency is above ``nyquist_fraction`` of the
            Nyquist limit.
    """
    nyquist = 0.5 * fit.sampling_rate
    freq = fit.omega_d / (2 * math.pi)
    if not freq < limits.nyquist_fraction * nyquist:
        raise IdentificationError(
            f"no oscillation: the fit lands at {freq:.4g} Hz, at the Nyquist limit "
            f"({nyquist:.4g} Hz at {fit.sampling_rate:.4g} fps), so it fits frame-to-frame "
            "flicker or noise; check that the markers move with the toe, or film faster "
            "than twice its frequency"
        )


def _alias_start(fit: DecayFit) -> FloatArray:
    """The fit's parameters moved to its alias at fs − fd, same envelope.

    At τ_k = k/fs, cos((2π·fs − ωd)·τ_k − φ) = cos(ωd·τ_k + φ): the alias with the
    opposite phase and the same decay rate ζωn matches every evenly spaced sample.
    """
    omega_d = 2 * math.pi * fit.sampling_rate - fit.omega_d
    rate = fit.decay_rate
    omega_n = math.hypot(omega_d, rate)
    return np.array([fit.theta_eq, fit.amplitude, rate / omega_n, omega_n, -fit.phase])


def check_alias(
    t: FloatArray, x: FloatArray, fit: DecayFit, limits: RefusalLimits = LIMITS
) -> float | None:
    """Refuse a frequency near the frame rate unless the data rule out its alias.

    Above ``alias_ratio`` × the sampling rate, a toe at fd and one at fs − fd leave
    the same evenly spaced samples; the alias is fitted from the fit's own parameters
    moved to fs − fd, and must leave a residual worse by ``alias_chi2`` residual
    variances (uneven frame times can show that; a constant frame rate never does).

    Args:
        t: Sample times of the fitted window in [s], shape (N,).
        x: Its samples, shape (N,).
        fit: The viscous fit of those samples.
        limits: The limits.

    Returns:
        None below ``alias_ratio`` × the sampling rate, else how much worse the alias
        fits (ΔRSS over the residual variance).

    Raises:
        IdentificationError: The alias fits as well, or better.
    """
    fs = fit.sampling_rate
    freq = fit.omega_d / (2 * math.pi)
    if freq <= limits.alias_ratio * fs:
        return None
    alias = refit_free_decay(t, x, _alias_start(fit), zeta_min=0.0)
    alias_freq = alias.omega_d / (2 * math.pi)
    worse = (alias.rss - fit.rss) / max(fit.residual_sd**2, 1e-300)
    if worse > limits.alias_chi2:
        return worse
    if worse < -limits.alias_chi2:
        how = "fits better, so the toe rings faster than half the frame rate"
    else:
        how = "fits as well, so the samples cannot tell which the toe rings at"
    raise IdentificationError(
        f"frequency {freq:.4g} Hz is {freq / fs:.2f} × the frame rate ({fs:.4g} fps), above "
        f"{limits.alias_ratio}: its alias at {alias_freq:.4g} Hz {how} (ΔRSS "
        f"{0.0 if abs(worse) < 0.05 else worse:.1f} residual variances, "
        f"{limits.alias_chi2:g} would rule it out); film at ≥ "
        f"{2.5 * max(freq, alias_freq):.0f} fps (or pass fps= if the clip is slow motion)"
    )


def check_motion(
    fit: DecayFit, floor: NoiseFloor, unit: str, limits: RefusalLimits = LIMITS
) -> None:
    """Refuse a decay whose swing does not rise clearly above the measured noise.

    Args:
        fit: The viscous fit.
        floor: The measured noise floor.
        unit: Unit of the signal, for the message.
        limits: The limits.

    Raises:
        IdentificationError: The fitted amplitude is under ``min_amplitude_sd`` noise sd.
    """
    if fit.amplitude < limits.min_amplitude_sd * floor.sd:
        raise IdentificationError(
            f"no oscillation above the noise: fitted amplitude {fit.amplitude:.3g} {unit} is "
            f"{fit.amplitude / max(floor.sd, 1e-300):.2g}× the noise sd {floor.sd:.3g} {unit} "
            f"measured in the {floor.source} ({floor.t_start:.3f}–{floor.t_end:.3f} s); check "
            "the markers move with the toe or pass start= and end="
        )


def check_growth(
    t: FloatArray,
    x: FloatArray,
    fit: DecayFit,
    decrement: LogDecrement | None,
    limits: RefusalLimits = LIMITS,
) -> None:
    """Refuse a swing that grows: no free decay does (a clip played backwards, a drive).

    The viscous fit keeps ζ ≥ 0, so a growing swing lands on ζ = 0. When its ζ is
    not clearly above 0, the fit is repeated with ζ free to go negative; a growth rate
    ``growth_sigmas`` standard errors (widened for correlated residuals) below zero that
    grows the envelope by more than ``growth`` over the window is refused.

    Args:
        t: Sample times of the fitted window in [s], shape (N,).
        x: Its samples, shape (N,).
        fit: The viscous fit of those samples.
        decrement: The log decrement of the same window, if there is one (for the message).
        limits: The limits.

    Raises:
        IdentificationError: The swing grows.
    """
    if fit.zeta > limits.growth_sigmas * fit.sd("zeta"):
        return
    free = refit_free_decay(t, x, fit.parameters, zeta_min=-0.99)
    rate = free.decay_rate
    # sd of ζωn from the covariance of ζ and ωn (first order).
    var = (
        free.omega_n**2 * free.cov("zeta", "zeta")
        + free.zeta**2 * free.cov("omega_n", "omega_n")
        + 2 * free.zeta * free.omega_n * free.cov("zeta", "omega_n")
    )
    rate_sd = math.sqrt(max(var, 0.0)) * correlation_inflation(free.residual_lag1)
    span = float(t[-1] - t[0])
    factor = math.exp(-rate * span)
    if not (rate + limits.growth_sigmas * rate_sd < 0 and factor > limits.growth):
        return
    by_decrement = (
        f", the log decrement δ = {decrement.delta:.3g} (ζ = {decrement.zeta:.3g})"
        if decrement is not None and decrement.delta < 0
        else ""
    )
    raise IdentificationError(
        f"the swing grows between {t[0]:.3f} and {t[-1]:.3f} s (×{factor:.3g}: a fit that "
        f"lets it grow gives ζ = {free.zeta:.3g} ± {abs(rate_sd / free.omega_n):.2g}"
        f"{by_decrement}), and a free decay only shrinks; check that the clip runs forwards "
        "in time and that nothing drives the toe, or pass start= and end= around its decay"
    )


def check_drift(
    fit: DecayFit, diagnosis: DampingDiagnosis, unit: str, limits: RefusalLimits = LIMITS
) -> None:
    """Refuse a record that drifts rather than rings.

    A smooth drift (a loose camera, a sliding marker) fits a heavily damped "decay"
    of a swing or two, and the fit's residuals are then strongly correlated (lag-1
    autocorrelation near 1), where a decay's are white however few its swings (a
    heavily damped toe in heavy noise).

    Args:
        fit: The viscous fit.
        diagnosis: The damping diagnosis (its half-cycles above the noise).
        unit: Unit of the signal, for the message.
        limits: The limits.

    Raises:
        IdentificationError: Fewer than ``drift_half_cycles`` half-cycles above the noise
            and residuals correlated above ``drift_lag1``.
    """
    half = int(diagnosis.amplitude.size)
    if half < limits.drift_half_cycles and fit.residual_lag1 > limits.drift_lag1:
        raise IdentificationError(
            f"no free decay: {half} half-cycle(s) above the noise and the fit's residuals "
            f"are correlated (lag-1 autocorrelation {fit.residual_lag1:.2f}), so the signal "
            f"drifts rather than rings (best fit ζ {fit.zeta:.2f}, amplitude "
            f"{fit.amplitude:.3g} {unit}); check that the markers move with the toe and "
            "that the camera stands still, or pass start= and end= around the ringing"
        )


def check_cycles(
    half: int,
    *,
    window: tuple[float, float],
    threshold: float,
    unit: str,
    period: float,
    still_swings: bool,
    chosen_end: bool = False,
    limits: RefusalLimits = LIMITS,
) -> float:
    """Refuse a free decay with fewer than ``min_cycles`` cycles above the noise.

    Args:
        half: Half-cycles from the start whose swing is above ``threshold``
            (:func:`toeid.vibration.decrement.leading_swings` over the samples).
        window: First and last time of the free decay in [s].
        threshold: Smallest swing that counts (3 noise sd, signal unit).
        unit: Unit of the signal, for the message.
        period: Oscillation period in [s].
        still_swings: The record ends while the toe still swings (more record helps).
        chosen_end: The window ends where ``end=`` says, not where the swing sinks.
        limits: The limits.

    Returns:
        The cycles above the noise (half-cycles / 2).

    Raises:
        IdentificationError: Fewer than ``min_cycles``.
    """
    cycles = half / 2.0
    if cycles >= limits.min_cycles:
        return cycles
    t0, t1 = window
    wanted = (limits.min_cycles + 1) * period  # edge half-cycles count for no swing
    if chosen_end and t1 - t0 < wanted:
        why = f"start= and end= keep {t1 - t0:.2f} s, {(t1 - t0) / period:.1f} periods"
        fix = f"widen them to at least {wanted:.2f} s of free decay"
    elif still_swings:
        why = f"the record ends {t1 - t0:.2f} s after the release while the toe still swings"
        fix = f"record at least {wanted:.2f} s after the release"
    else:
        why = "the swing sinks into the noise"
        fix = (
            "pass start= and end= around the ringing, release the toe from a larger angle, "
            "or film at a higher frame rate with less tracking noise"
        )
    raise IdentificationError(
        f"only {cycles:.1f} cycles above the noise ({half} half-cycle(s) swinging more than "
        f"{threshold:.3g} {unit}, 3 × the noise sd, between {t0:.3f} and {t1:.3f} s); ωn "
        f"and ζ need at least {limits.min_cycles:g}: {why}; {fix}"
    )
