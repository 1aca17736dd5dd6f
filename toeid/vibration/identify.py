"""Toe stiffness and damping from a free decay: the pipeline behind ``toeid video``.

θ(t) → free-decay segment (release, end in the noise) → nonlinear least-squares fit with
standard errors and the Cramér–Rao bound → the paper's log decrement (Eq. 1) beside it →
damping diagnosis (viscous or Coulomb) → K = J·ωn², C = 2ζ·√(K·J) with uncertainty.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from numpy.typing import NDArray

from toeid.errors import IdentificationError, ParameterError
from toeid.vibration.coulomb import extend_coulomb, fit_coulomb
from toeid.vibration.damping import (
    COULOMB_VERDICTS,
    CoulombFit,
    diagnose_damping,
)
from toeid.vibration.decay import DecayFit, fit_free_decay
from toeid.vibration.decrement import (
    Extrema,
    LogDecrement,
    find_extrema,
    leading_swings,
    log_decrement,
)
from toeid.vibration.noise import SHORTEST_TAIL, NoiseFloor, measure_noise_floor
from toeid.vibration.quality import decay_warnings
from toeid.vibration.refusal import (
    check_alias,
    check_cycles,
    check_drift,
    check_frequency,
    check_growth,
    check_motion,
)
from toeid.vibration.result import Quantity, ToeIdentification
from toeid.vibration.sampling import sampling_rate
from toeid.vibration.segment import (
    Release,
    decay_end,
    early_period,
    find_disturbance,
    find_release,
    stalled_swing,
    sunk_index,
)
from toeid.vibration.uncertainty import (
    TRACKING_FLOOR,
    check_inertia,
    correlation_inflation,
    cramer_rao_budget,
    friction_torque,
    stiffness_and_damping,
    stiffness_damping_correlation,
    uncertainty_budget,
)

# Re-exported: callers import the result and the budget names from this module too.
__all__ = [
    "TRACKING_FLOOR",
    "ToeIdentification",
    "check_inertia",
    "correlation_inflation",
    "identify_toe",
    "stiffness_and_damping",
]

FloatArray = NDArray[np.float64]

log = logging.getLogger(__name__)

#: Samples beyond which the record is cut near where the swing sinks into the noise
#: before the first fit (a million-sample track is mostly noise after the decay).
LONG_RECORD = 50_000


def _validate(t: FloatArray, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
    if t.ndim != 1 or theta.shape != t.shape:
        raise IdentificationError(
            f"time and signal must be 1-D of equal length, got {t.shape} and {theta.shape}"
        )
    good = np.isfinite(t) & np.isfinite(theta)
    lost = int(t.size - good.sum())
    if lost:
        if lost > 0.2 * t.size:
            raise IdentificationError(
                f"{lost} of {t.size} samples are missing (markers lost); "
                "pass roi= or marker= to track them, or start= and end= to skip the gap"
            )
        log.warning(
            "%d samples without a measurement (markers lost or bridged) are left out of the fit",
            lost,
        )
        t, theta = t[good], theta[good]
    if t.size < 20:
        raise IdentificationError(
            f"only {t.size} samples; a free decay needs at least 20 (film longer or faster)"
        )
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.argmax(dt <= 0))
        raise IdentificationError(
            f"time must increase; sample {i + 1} at {t[i + 1]:.6g} s does not follow "
            f"{t[i]:.6g} s (check the time column / time base)"
        )
    return t, theta


def _window(t: FloatArray, start: float | None, end: float | None) -> tuple[int, int]:
    lo, hi = 0, t.size
    if start is not None and end is not None and not end > start:
        raise ParameterError(f"end={end} s must be after start={start} s", key="end")
    if start is not None:
        lo = int(np.searchsorted(t, start, side="left"))
    if end is not None:
        hi = int(np.searchsorted(t, end, side="right"))
    if hi - lo < 20:
        raise ParameterError(
            f"start= and end= keep {max(hi - lo, 0)} samples of the {t[0]:.3f}–{t[-1]:.3f} s "
            "record; widen the window"
        )
    return lo, hi


def _fit_segment(t: FloatArray, x: FloatArray, tick: float) -> tuple[DecayFit, Extrema]:
    """The viscous fit of a segment and its extrema (relative to the fitted rest value)."""
    fit = fit_free_decay(t, x, tick=tick)
    return fit, find_extrema(t, x - fit.theta_eq, period=2 * math.pi / fit.omega_d)


def _check_start_not_held(t: FloatArray, x: FloatArray, start: float, tick: float) -> None:
    """Refuse a ``start`` a quarter period or more before the toe is let go.

    The samples before the release are the toe held still: no free decay fits them.
    """
    if t.size < 20:
        return  # the window's own checks refuse it
    release = find_release(t, x)
    per = early_period(t, x, release.index) * sampling_rate(t, tick)
    if release.held and release.index >= max(5, 0.25 * per):
        raise ParameterError(
            f"start={start:g} s is {release.time - start:.3f} s before the release at "
            f"{release.time:.3f} s: the toe is held still until then, and a free decay "
            f"starts when it is let go; pass start={release.time:.3f} or later, or leave it "
            "out to start at the release",
            key="start",
        )


def _noise_floor(
    t: FloatArray, x: FloatArray, lo: int, hi: int, fit: DecayFit, release: Release | None
) -> NoiseFloor:
    """The noise where the motion has died out: the record's tail, else the hold.

    A fit's residual is no stand-in: it holds the fit's own model error, and a
    record that is no decay at all (a smooth drift) fits its own residual well.

    Raises:
        IdentificationError: Neither a tail of 16 samples (a third of the record at
            most) nor a hold before the release.
    """
    hold = None
    if release is not None and release.held:
        hold = (release.hold_sd, float(t[0]), release.time)
    floor = measure_noise_floor(t[lo:hi], x[lo:hi], omega=fit.omega_d, hold=hold)
    if floor is None:
        raise IdentificationError(
            f"no stretch to measure the noise on: the free decay has {hi - lo} samples "
            f"({t[lo]:.3f}–{t[hi - 1]:.3f} s), fewer than the {3 * SHORTEST_TAIL} that hold "
            "a still tail, and no hold before the release; record until the toe has come to "
            "rest, or hold it still for a moment before releasing it"
        )
    return floor


def identify_toe(
    t: FloatArray,
    theta: FloatArray,
    *,
    inertia: float,
    inertia_sd: float | None = None,
    start: float | None = None,
    end: float | None = None,
    quantity: Quantity = "angle",
    blur_px: float | None = None,
    tracking_floor: dict[str, float] | None = None,
    tick: float = 0.0,
) -> ToeIdentification:
    """Identify the toe's ωn, ζ, K and C from a free decay θ(t).

    Args:
        t: Sample times in [s], shape (N,), increasing.
        theta: Absolute angle of the toe in [rad] (``quantity="angle"``) or a displacement
            in [px] (``quantity="displacement"``), shape (N,). The rest value is fitted and
            removed; NaN samples (lost markers) are left out.
        inertia: J, the toe link's moment of inertia about the joint, in [kg·m²].
        inertia_sd: Standard uncertainty of J in [kg·m²], propagated into K and C.
        start: First time of the free decay in [s]; default: detected release.
        end: Last time of the free decay in [s]; default: where it sinks into the noise.
        quantity: What ``theta`` is.
        blur_px: Motion blur length at the fastest frames in [px], for a warning.
        tracking_floor: Systematic relative standard uncertainty of ``zeta`` and
            ``omega_n`` from the tracking (e.g. :data:`TRACKING_FLOOR` for a video), added
            in quadrature to the fit's standard errors; None: the signal is exact but for
            its white noise.
        tick: Resolution of ``t`` [s] (a video stream's time base; 0 if unknown): a
            960 fps clip in 1 ms ticks steps by 1 and 2 ms, at 960 fps, not 1000.

    Returns:
        The identification.

    Raises:
        ParameterError: J ≤ 0, a negative uncertainty, or an empty ``start``–``end`` window.
        IdentificationError: No usable free oscillation in the signal.
    """
    check_inertia(inertia, inertia_sd)
    j_sd = 0.0 if inertia_sd is None else float(inertia_sd)
    unit = "rad" if quantity == "angle" else "px"
    t_all, x_all = _validate(np.asarray(t, dtype=float), np.asarray(theta, dtype=float))
    lo, hi = _window(t_all, start, end)
    release: Release | None = None
    if start is None:
        sub = find_release(t_all[lo:hi], x_all[lo:hi])
        release = Release(sub.index + lo, sub.time, sub.held, sub.hold_level, sub.hold_sd)
        lo = release.index
        if hi - lo < 20:
            raise IdentificationError(
                f"the release was found at {release.time:.3f} s, leaving {hi - lo} samples; "
                "the clip ends too soon after release, or pass start="
            )
    else:
        _check_start_not_held(t_all[lo:hi], x_all[lo:hi], start, tick)
    from_rest = bool(release and release.held)
    disturbed_at: float | None = None
    if end is None:
        period = early_period(t_all[:hi], x_all[:hi], lo)
        cut = find_disturbance(t_all[:hi], x_all[:hi], start=lo, period=period)
        if cut is not None and cut - lo >= 20:
            hi, disturbed_at = cut, float(t_all[cut])
        if hi - lo > LONG_RECORD:
            fs = 1.0 / float(np.median(np.diff(t_all[lo:hi])))
            sunk = sunk_index(x_all[:hi], start=lo, period_samples=round(period * fs))
            if sunk is not None and sunk - lo >= 20:
                hi = sunk
    hi_free = hi  # the end of the free decay before it sinks into the noise
    fit, extrema = _fit_segment(t_all[lo:hi], x_all[lo:hi], tick)
    check_frequency(fit)
    # With an end the still tail may lie after the window: the record's noise is measured
    # on all of it from the window's start.
    floor = _noise_floor(t_all, x_all, lo, hi if end is None else t_all.size, fit, release)
    t_stop: float | None = None
    stalled: tuple[float, float, float] | None = None
    if end is None:
        t_stop = decay_end(
            extrema.t,
            extrema.value,
            noise_sd=floor.sd,
            period=2 * math.pi / fit.omega_d,
            t_last=float(t_all[hi - 1]),
        )
        if t_stop is not None:
            new_hi = int(np.searchsorted(t_all, t_stop, side="right"))
            if new_hi < hi - 2 and new_hi - lo >= 20:
                stalled = stalled_swing(
                    extrema.t, extrema.value, noise_sd=floor.sd, period=2 * math.pi / fit.omega_d
                )
                hi = new_hi
                fit, extrema = _fit_segment(t_all[lo:hi], x_all[lo:hi], tick)
                check_frequency(fit)
    noise_floor = 3.0 * floor.sd
    diagnosis = diagnose_damping(extrema, min_amplitude=noise_floor)
    side = 1 if x_all[lo] - fit.theta_eq >= 0 else -1
    try:
        decrement: LogDecrement | None = log_decrement(
            extrema, side=side, min_amplitude=noise_floor, unit=unit
        )
    except IdentificationError as err:
        decrement_problem: str | None = str(err)
        decrement = None
    else:
        decrement_problem = None
    # A growing swing first: played backwards, its segments can look like anything else.
    check_growth(t_all[lo:hi], x_all[lo:hi], fit, decrement)
    check_motion(fit, floor, unit)
    check_drift(fit, diagnosis, unit)
    # Turning points above the noise; the release after a hold is one.
    turning = int(np.count_nonzero(np.abs(extrema.value) > noise_floor)) + int(from_rest)
    if turning < 2:
        raise IdentificationError(
            f"no oscillation: fewer than two turning points rise above the noise "
            f"({noise_floor:.3g} {unit}) between {t_all[lo]:.3f} and {t_all[hi - 1]:.3f} s; "
            "check the markers move with the toe or pass start= and end="
        )
    # The decay still rings when the record ends: more clip, not a larger swing, helps.
    cut_short = end is None and disturbed_at is None and t_stop is None and hi >= t_all.size
    period = 2 * math.pi / fit.omega_d
    half = leading_swings(
        extrema.t, extrema.value, threshold=noise_floor, period=period, samples=t_all[lo:hi]
    )
    cycles = check_cycles(
        half,
        window=(float(t_all[lo]), float(t_all[hi - 1])),
        threshold=noise_floor,
        unit=unit,
        period=period,
        still_swings=cut_short,
        chosen_end=end is not None,
    )
    alias_ruled_out = check_alias(t_all[lo:hi], x_all[lo:hi], fit)

    omega_n, zeta = fit.omega_n, fit.zeta
    omega_n_sd_fit, zeta_sd_fit = fit.sd("omega_n"), fit.sd("zeta")
    inflate = correlation_inflation(fit.residual_lag1)
    cov_zw = inflate**2 * fit.cov("zeta", "omega_n")
    method = "nls"
    coulomb: CoulombFit | None = None
    if diagnosis.verdict in COULOMB_VERDICTS:
        coulomb = fit_coulomb(
            t_all[lo:hi], x_all[lo:hi], fit, extrema, diagnosis, from_rest=from_rest
        )
        if end is None and hi < hi_free and coulomb.residual_sd < 0.8 * fit.residual_sd:
            # The viscous fit's residuals hold the model error of a dry-friction decay,
            # so "sunk into the noise" came too early: look again with the Coulomb noise.
            hi, extrema, diagnosis, coulomb = extend_coulomb(
                t_all,
                x_all,
                (lo, hi, hi_free),
                fit,
                extrema,
                diagnosis,
                coulomb,
                from_rest=from_rest,
            )
        omega_n, zeta = coulomb.omega_n, coulomb.zeta
        omega_n_sd_fit, zeta_sd_fit = coulomb.sd["omega_n"], coulomb.sd["zeta"]
        cov_zw = 0.0  # the Coulomb fit states sd, not their covariance: ζ, ωn independent
        inflate = 1.0  # the Coulomb fit models what made the viscous residuals correlated
        method = "nls-coulomb-viscous"
    warnings = decay_warnings(
        fit,
        diagnosis,
        cycles=cycles,
        blur_px=blur_px,
        record_s=float(t_all[hi - 1] - t_all[lo]) if cut_short else None,
        decrement_problem=decrement_problem,
        disturbed_at=disturbed_at,
        alias_ruled_out=alias_ruled_out,
        stalled=None if stalled is None else (*stalled, floor.sd, float(t_all[hi - 1]), unit),
    )

    omega_n_sd, zeta_sd, uncertainty = uncertainty_budget(
        omega_n,
        zeta,
        omega_n_sd_fit=omega_n_sd_fit,
        zeta_sd_fit=zeta_sd_fit,
        inflation=inflate,
        tracking_floor=tracking_floor,
    )
    spread = {
        "omega_n_sd": omega_n_sd,
        "zeta_sd": zeta_sd,
        "cov_zeta_omega_n": cov_zw,
        "inertia_sd": j_sd,
    }
    stiffness, stiffness_sd, damping, damping_sd = stiffness_and_damping(
        omega_n, zeta, inertia, **spread
    )
    friction: float | None = None
    friction_sd: float | None = None
    if coulomb is not None and quantity == "angle":
        friction, friction_sd = friction_torque(coulomb, stiffness, stiffness_sd)
    return ToeIdentification(
        quantity=quantity,
        t=t_all,
        theta=x_all,
        start_index=lo,
        end_index=hi,
        release=release,
        fit=fit,
        decrement=decrement,
        extrema=extrema,
        diagnosis=diagnosis,
        coulomb=coulomb,
        method=method,
        omega_n=omega_n,
        omega_n_sd=omega_n_sd,
        zeta=zeta,
        zeta_sd=zeta_sd,
        inertia=float(inertia),
        inertia_sd=j_sd,
        stiffness=stiffness,
        stiffness_sd=stiffness_sd,
        damping=damping,
        damping_sd=damping_sd,
        stiffness_damping_correlation=stiffness_damping_correlation(
            omega_n, zeta, inertia, **spread
        ),
        coulomb_friction=friction,
        coulomb_friction_sd=friction_sd,
        cramer_rao=cramer_rao_budget(fit, duration=float(t_all[hi - 1] - t_all[lo])),
        sampling_rate=fit.sampling_rate,
        warnings=tuple(warnings),
        uncertainty=uncertainty,
        noise=floor,
    )
