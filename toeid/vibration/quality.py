"""Warnings about the data behind an identification: sampling, blur, cycles, disturbance, model.

Each warning says what limits the result and how to film or pass options to do better.
"""

from __future__ import annotations

import math

from toeid.vibration.damping import DampingDiagnosis
from toeid.vibration.decay import DecayFit

__all__ = [
    "MAX_BLUR_PX",
    "MAX_FREQUENCY_RATIO",
    "MIN_CYCLES",
    "MIN_SAMPLES_PER_CYCLE",
    "decay_warnings",
]

#: Fewest samples per cycle before the fit and the decrement lose accuracy.
MIN_SAMPLES_PER_CYCLE = 8
#: Highest frequency, as a fraction of the frame rate, before aliasing is a risk.
MAX_FREQUENCY_RATIO = 0.4
#: Motion blur length [px] above which centroids smear noticeably.
MAX_BLUR_PX = 3.0
#: Fewest cycles above the noise for a trustworthy decrement and damping diagnosis.
MIN_CYCLES = 3


def decay_warnings(
    fit: DecayFit,
    diagnosis: DampingDiagnosis,
    *,
    cycles: float,
    blur_px: float | None = None,
    record_s: float | None = None,
    decrement_problem: str | None = None,
    disturbed_at: float | None = None,
    alias_ruled_out: float | None = None,
    stalled: tuple[float, float, float, float, float, str] | None = None,
) -> list[str]:
    """Human-readable warnings about a free decay and its fit, most basic first.

    Args:
        fit: The viscous NLS fit.
        diagnosis: The damping diagnosis.
        cycles: Cycles above the noise.
        blur_px: Motion blur length at the fastest frames in [px], if known.
        record_s: Length of the free decay in [s] when the record ends while the toe still
            swings, else None.
        decrement_problem: Why the log decrement is not available, if it is not.
        disturbed_at: Time in [s] where the free decay is disturbed and cut, if it is.
        alias_ruled_out: How much worse the alias at fs − f fits (ΔRSS over the residual
            variance), when the frequency is above :data:`MAX_FREQUENCY_RATIO` × the
            frame rate (it is refused unless the frame times rule the alias out).
        stalled: When the window ends at a half-cycle too long for its swing
            (:func:`toeid.vibration.segment.stalled_swing`): its start [s], length
            [periods], swing, the noise sd, the window's end [s] and the signal unit;
            said from :data:`MIN_SAMPLES_PER_CYCLE` samples a cycle on.

    Returns:
        The warnings, one sentence each.
    """
    out: list[str] = []
    freq = fit.omega_d / (2 * math.pi)
    fs = fit.sampling_rate
    per_cycle = fs / freq
    if per_cycle < MIN_SAMPLES_PER_CYCLE:
        out.append(
            f"only {per_cycle:.1f} samples per cycle ({freq:.3g} Hz at {fs:.4g} fps); the log "
            f"decrement is unreliable below {MIN_SAMPLES_PER_CYCLE}, film at "
            f"≥ {MIN_SAMPLES_PER_CYCLE * freq:.0f} fps (or pass fps= if the clip is slow motion)"
        )
    if freq > MAX_FREQUENCY_RATIO * fs:
        ruled = (
            f"the uneven frame times rule out its alias at {fs - freq:.3g} Hz (which fits "
            f"worse by {alias_ruled_out:.3g} residual variances)"
            if alias_ruled_out is not None
            else f"it may be an alias of {fs - freq:.3g} Hz or higher"
        )
        out.append(
            f"frequency {freq:.3g} Hz is above {MAX_FREQUENCY_RATIO} × frame rate "
            f"({fs:.4g} fps): {ruled}; film faster"
        )
    if blur_px is not None and blur_px > MAX_BLUR_PX:
        out.append(
            f"motion blur of {blur_px:.1f} px at the fastest frames smears the markers; "
            "use a shorter exposure (more light, higher shutter speed)"
        )
    if cycles < MIN_CYCLES:
        few = f"only {cycles:.1f} cycles above the noise (need ≥ {MIN_CYCLES})"
        if record_s is not None:
            period = 2 * math.pi / fit.omega_d
            out.append(
                f"{few}: the clip ends {record_s:.2f} s after the release while the toe still "
                "swings; ζ and the damping diagnosis are poorly determined, film at least "
                f"{MIN_CYCLES * period:.2f} s of free decay"
            )
        elif fit.zeta > 0.1:
            out.append(
                f"{few}: a heavily damped toe (ζ = {fit.zeta:.2f}) rings only a few cycles; the "
                "fit uses them all, but the log decrement and the damping diagnosis are poorly "
                "determined (a larger release angle or less tracking noise adds cycles)"
            )
        else:
            out.append(
                f"{few}; ζ and the damping diagnosis are poorly determined, release from a "
                "larger angle"
            )
    if fit.residual_lag1 > 0.5 and not diagnosis.amplitude_dependent:
        out.append(
            f"fit residuals are correlated (lag-1 autocorrelation {fit.residual_lag1:.2f}): the "
            "model misses part of the motion, so the standard errors are optimistic"
        )
    if decrement_problem is not None:
        out.append(decrement_problem)
    # Sampled under MIN_SAMPLES_PER_CYCLE a cycle, turning points fall between frames and
    # a long half-cycle is the sampling's, not frames lost (the real 30 fps cantilever)
    if stalled is not None and per_cycle >= MIN_SAMPLES_PER_CYCLE:
        t0, length, swing, noise, t_end, unit = stalled
        out.append(
            f"the fit ends at {t_end:.3f} s: the half-cycle from {t0:.3f} s lasts {length:.2f} "
            f"periods while it swings {swing:.3g} {unit} ({swing / noise:.0f} noise sd), which "
            "no free decay does; frames there may be repeated or missing unseen (look at the "
            "clip there), or pass end= to fit beyond it"
        )
    if disturbed_at is not None:
        out.append(
            f"the free decay is disturbed at {disturbed_at:.3f} s (the mean angle shifts or the "
            "swing grows: toe touched or rig moved?); only the samples before are used, "
            "pass end= to choose"
        )
    if diagnosis.amplitude_dependent:
        out.append(
            f"the decay is amplitude-dependent ({diagnosis.verdict}): {diagnosis.reason}; "
            "one viscous ζ does not describe this toe"
        )
    return out
