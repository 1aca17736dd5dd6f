"""Toe stiffness and damping from a free decay: the pipeline behind ``toeid video``.

θ(t) → free-decay segment (release, end in the noise) → nonlinear least-squares fit with
standard errors and the Cramér–Rao bound → the paper's log decrement (Eq. 1) beside it →
damping diagnosis (viscous or Coulomb) → K = J·ωn², C = 2ζ·√(K·J) with uncertainty.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from toeid.errors import IdentificationError, ParameterError
from toeid.vibration.damping import (
    CoulombFit,
    DampingDiagnosis,
    diagnose_damping,
    fit_coulomb_viscous,
)
from toeid.vibration.decay import DecayFit, cramer_rao_long_decay, fit_free_decay
from toeid.vibration.decrement import Extrema, LogDecrement, find_extrema, log_decrement
from toeid.vibration.segment import (
    Release,
    decay_end,
    early_period,
    find_disturbance,
    find_release,
)

__all__ = [
    "TRACKING_FLOOR",
    "ToeIdentification",
    "check_inertia",
    "correlation_inflation",
    "identify_toe",
    "stiffness_and_damping",
]

FloatArray = NDArray[np.float64]
Quantity = Literal["angle", "displacement"]

log = logging.getLogger(__name__)

#: Fewest samples per cycle before the fit and the decrement lose accuracy.
MIN_SAMPLES_PER_CYCLE = 8
#: Highest frequency, as a fraction of the frame rate, before aliasing is a risk.
MAX_FREQUENCY_RATIO = 0.4
#: Motion blur length [px] above which centroids smear noticeably.
MAX_BLUR_PX = 3.0
#: Fewest cycles above the noise for a trustworthy decrement and damping diagnosis.
MIN_CYCLES = 3
#: Systematic standard uncertainty of an angle tracked from video, relative to ζ and ωn.
#: Lossy coding (H.264) moves centroids by a few hundredths of a pixel in step with the
#: motion. On 16 generated clips with a known answer (30–240 fps, 320×240 and 640×480,
#: noise 0–6 grey levels, blur 0–50 %; ``bench_decay_accuracy.py --video 16``) ζ was off
#: by −0.8…+0.2 % (rms 0.3 %), 2.4 times its white-noise standard error on average; ωn's
#: errors matched its standard error except on the sample clip (2.5e-5, 3 sd). The total
#: uncertainty adds this floor (about the rms bias) in quadrature.
TRACKING_FLOOR = {"zeta": 0.004, "omega_n": 3e-5}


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
            f"--inertia must be > 0 kg·m², got {inertia}; give the toe link's moment of "
            "inertia about the joint, e.g. 1.906e-4"
        )
    if inertia_sd is not None and not (math.isfinite(inertia_sd) and inertia_sd >= 0):
        raise ParameterError(f"--inertia-sd must be >= 0 kg·m², got {inertia_sd}")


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


@dataclass(frozen=True)
class ToeIdentification:
    """Everything ``toeid video`` identifies from one free decay.

    Headline values (``omega_n``, ``zeta``, ``stiffness``, ``damping``) come from the
    viscous NLS fit, or from the viscous + Coulomb fit when the damping diagnosis finds an
    amplitude-dependent decay (``method`` says which).

    Attributes:
        quantity: ``angle`` (signal in [rad]) or ``displacement`` (signal in [px]).
        t: All input times in [s], shape (N,).
        theta: All input samples (signal unit), shape (N,).
        start_index: First sample of the free decay.
        end_index: One past the last sample of the free decay.
        release: The detected release, or None when ``start`` was given.
        fit: The viscous NLS fit.
        decrement: The paper's Eq. 1 block, or None if fewer than two peaks.
        extrema: Refined extrema of the decay (relative to the rest value).
        diagnosis: Per-cycle amplitudes and the ΔA-on-A regression.
        coulomb: The viscous + Coulomb fit, when the decay is amplitude-dependent.
        method: ``nls`` or ``nls-coulomb-viscous``.
        omega_n: ωn in [rad/s].
        omega_n_sd: Its total standard uncertainty in [rad/s]: the fit's standard error
            (inflated for correlated residuals) and the tracking floor in quadrature.
        zeta: ζ.
        zeta_sd: Its total standard uncertainty (as ``omega_n_sd``).
        inertia: J in [kg·m²].
        inertia_sd: Its uncertainty in [kg·m²] (as given; 0 if not).
        stiffness: K in [N·m/rad].
        stiffness_sd: Its uncertainty.
        damping: C in [N·m·s/rad] (viscous part).
        damping_sd: Its uncertainty.
        coulomb_friction: Dry-friction torque F in [N·m] (angle signals only), or None.
        coulomb_friction_sd: Its uncertainty in [N·m], or None.
        cramer_rao: Relative Cramér–Rao bounds of ζ and ωn and the noise they assume.
        sampling_rate: Median sampling rate in [Hz].
        warnings: Human-readable warnings about the data.
        input_warnings: Warnings of the tracking or the track file (already logged there).
        rest_angle_known: False when the angle was derived from a displacement (a lever
            arm), so that its offset is not the toe's absolute rest angle.
        displacement_unit: Unit of a displacement signal (``px`` from a video, the track
            file's position unit otherwise).
        uncertainty: How ``omega_n_sd`` and ``zeta_sd`` are made up: ``omega_n_sd_fit``,
            ``zeta_sd_fit`` (white-noise standard errors), ``correlation_inflation``,
            ``tracking_floor_rel`` ({} when no floor applies).
    """

    quantity: Quantity
    t: FloatArray
    theta: FloatArray
    start_index: int
    end_index: int
    release: Release | None
    fit: DecayFit
    decrement: LogDecrement | None
    extrema: Extrema
    diagnosis: DampingDiagnosis
    coulomb: CoulombFit | None
    method: str
    omega_n: float
    omega_n_sd: float
    zeta: float
    zeta_sd: float
    inertia: float
    inertia_sd: float
    stiffness: float
    stiffness_sd: float
    damping: float
    damping_sd: float
    coulomb_friction: float | None
    coulomb_friction_sd: float | None
    cramer_rao: dict[str, Any]
    sampling_rate: float
    warnings: tuple[str, ...] = field(default_factory=tuple)
    rest_angle_known: bool = True
    input_warnings: tuple[str, ...] = ()
    uncertainty: dict[str, Any] = field(default_factory=dict)
    displacement_unit: str = "px"

    def _bound(self, name: str, value: float) -> str:
        """The long-decay Cramér–Rao bound, or for a short record the one of its samples."""
        cr = self.cramer_rao
        if cr.get("applies", True):
            return f"[Cramér–Rao ±{value:.2g}]"
        return (
            f"[Cramér–Rao ±{cr[f'samples_{name}_sd']:.2g} for these samples, only "
            f"{cr['time_constants']:.2g} decay time constants]"
        )

    def _uncertainty_line(self) -> str | None:
        """How the ± values are made up, when they are more than the fit's standard errors."""
        u = self.uncertainty
        if "zeta_sd_fit" not in u:
            return None
        floor = u.get("tracking_floor_rel", {})
        inflate = float(u.get("correlation_inflation", 1.0))
        if inflate <= 1.005 and not floor:
            return None
        text = f"  ± = fit (ωn ±{u['omega_n_sd_fit']:.2g}, ζ ±{u['zeta_sd_fit']:.2g})"
        if inflate > 1.005:
            text += f" ×{inflate:.2f} for correlated residuals"
        if floor:
            text += (
                f", ⊕ tracking floor {100 * floor.get('zeta', 0.0):.2g} % on ζ, "
                f"{floor.get('omega_n', 0.0):.2g} on ωn (coded-video centroid bias)"
            )
        return text

    @property
    def t_start(self) -> float:
        """First time of the free decay in [s]."""
        return float(self.t[self.start_index])

    @property
    def t_end(self) -> float:
        """Last time of the free decay in [s]."""
        return float(self.t[self.end_index - 1])

    @property
    def unit(self) -> str:
        """Unit of the signal: ``rad``, or the displacement's (``px`` from a video)."""
        return "rad" if self.quantity == "angle" else self.displacement_unit

    def _fmt_amp(self, value: float) -> str:
        if self.quantity == "angle":
            return f"{math.degrees(value):.3g}°"
        return f"{value:.3g} {self.displacement_unit}"

    def summary(self) -> str:
        """A short report a person can read."""
        fit = self.fit
        how = "after the detected release" if self.release and self.release.held else "given"
        if self.release is not None and not self.release.held:
            how = "from the first sample (no hold found)"
        lines = [
            f"free decay: {self.t_start:.3f}–{self.t_end:.3f} s ({how}), "
            f"{self.end_index - self.start_index} samples at {self.sampling_rate:.4g} fps, "
            f"{self.quantity} signal",
            f"  natural frequency ωn = {self.omega_n:.4f} ± {self.omega_n_sd:.2g} rad/s "
            f"({self.omega_n / (2 * math.pi):.4f} Hz)   "
            f"{self._bound('omega_n', self.cramer_rao['omega_n_rel'] * self.omega_n)}",
            f"  damping ratio     ζ  = {self.zeta:.5f} ± {self.zeta_sd:.2g}   "
            f"{self._bound('zeta', self.cramer_rao['zeta_rel'] * self.zeta)}",
            f"  stiffness         K  = {self.stiffness:.4g} ± {self.stiffness_sd:.2g} N·m/rad "
            f"(J = {self.inertia:.4g} kg·m²)",
            f"  damping           C  = {self.damping:.4g} ± {self.damping_sd:.2g} N·m·s/rad",
        ]
        note = self._uncertainty_line()
        if note is not None:
            lines.append(note)
        if self.coulomb is not None:
            if self.coulomb_friction is not None:
                assert self.coulomb_friction_sd is not None
                lines.append(
                    f"  Coulomb friction  F  = {self.coulomb_friction:.3g} ± "
                    f"{self.coulomb_friction_sd:.2g} N·m "
                    f"(F/K = {self._fmt_amp(self.coulomb.friction)})"
                )
            else:
                lines.append(
                    f"  Coulomb friction  F/K = {self._fmt_amp(self.coulomb.friction)} "
                    "(pass --lever to turn it into a torque)"
                )
        if self.quantity == "displacement":
            lines.append(
                "  displacement signal: ωn, ζ, K and C need no angle; amplitudes and friction "
                f"are in {self.displacement_unit} (pass --lever, or --pivot, for an angle)"
            )
        if self.quantity == "angle" and self.rest_angle_known:
            lines.append(
                f"  rest angle {math.degrees(fit.theta_eq):.3f}° (removed), "
                f"swing {self._fmt_amp(fit.amplitude)} at the start"
            )
        d = self.decrement
        if d is not None:
            lines.append(
                f"  log decrement (Eq. 1): n = {d.n_cycles} cycle{'s' if d.n_cycles != 1 else ''}, "
                f"T = {d.period:.5f} s, "
                f"δ = {d.delta:.4f} → ωn = {d.omega_n:.4f} rad/s, ζ = {d.zeta:.5f}"
            )
        else:
            lines.append("  log decrement (Eq. 1): not available (fewer than two clean peaks)")
        lines.append(
            f"  R² = {fit.r_squared:.4f}, residual sd {self._fmt_amp(fit.residual_sd)} "
            "(a perfect model scores only ≈ 0.97 with 0.5° noise on a 10° decay, and R² "
            "cannot tell viscous from Coulomb damping)"
        )
        diag = self.diagnosis
        if self.coulomb is not None:
            lines.append(
                f"  damping model: {diag.verdict.upper()}, amplitude-dependent decay — "
                f"{diag.reason}; the headline ζ and C are the viscous part of a viscous + "
                f"Coulomb fit (a pure viscous fit gives ζ = {fit.zeta:.5f})"
            )
        else:
            lines.append(f"  damping model: {diag.verdict} — {diag.reason}")
        lines.extend(f"warning: {w}" for w in self.warnings)
        return "\n".join(lines)

    def to_toe_yaml(self) -> dict[str, Any]:
        """The ``toe_joint`` mapping of ``toe.yaml`` (schema ``toeid/toe/1``), SI units."""
        fit = self.fit
        diag = self.diagnosis
        damping_model: dict[str, Any] = {
            "verdict": diag.verdict,
            "amplitude_dependent": diag.amplitude_dependent,
            "reason": diag.reason,
            "regression": {
                "slope": diag.slope,
                "slope_sd": diag.slope_sd,
                "intercept": diag.intercept,
                "intercept_sd": diag.intercept_sd,
                "unit": self.unit,
                "model": "loss_per_cycle = slope * amplitude + intercept",
            },
            "viscous_fit_damping_ratio": fit.zeta,
        }
        if self.coulomb is not None:
            damping_model["coulomb_viscous_fit"] = {**self.coulomb.to_dict(), "unit": self.unit}
        out: dict[str, Any] = {
            "stiffness": self.stiffness,
            "damping": self.damping,
            "inertia": self.inertia,
            "natural_frequency": self.omega_n,
            "damping_ratio": self.zeta,
            "r_squared": fit.r_squared,
            "stiffness_sd": self.stiffness_sd,
            "damping_sd": self.damping_sd,
            "inertia_sd": self.inertia_sd,
            "natural_frequency_sd": self.omega_n_sd,
            "damping_ratio_sd": self.zeta_sd,
            "rest_angle": fit.theta_eq
            if self.quantity == "angle" and self.rest_angle_known
            else None,
            "method": self.method,
            "coulomb_friction": self.coulomb_friction,
            "coulomb_friction_sd": self.coulomb_friction_sd,
            "fit": {
                "quantity": self.quantity,
                "unit": self.unit,
                "t_start": self.t_start,
                "t_end": self.t_end,
                "n_samples": fit.n_samples,
                "sampling_rate": self.sampling_rate,
                "release_detected": bool(self.release and self.release.held),
                "amplitude": fit.amplitude,
                "theta_eq": fit.theta_eq,
                "residual_sd": fit.residual_sd,
                "residual_lag1_autocorrelation": fit.residual_lag1,
                "uncertainty": dict(self.uncertainty),
            },
            "cramer_rao": dict(self.cramer_rao),
            "log_decrement": self.decrement.to_dict() if self.decrement else {},
            "damping_model": damping_model,
            "cycles": diag.cycles(),
            "warnings": [*self.input_warnings, *self.warnings],
        }
        return out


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
                "pass --roi or --marker to track them, or --start/--end to skip the gap"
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
        raise ParameterError(f"--end ({end} s) must be after --start ({start} s)")
    if start is not None:
        lo = int(np.searchsorted(t, start, side="left"))
    if end is not None:
        hi = int(np.searchsorted(t, end, side="right"))
    if hi - lo < 20:
        raise ParameterError(
            f"--start/--end keep {max(hi - lo, 0)} samples of the {t[0]:.3f}–{t[-1]:.3f} s "
            "record; widen the window"
        )
    return lo, hi


def _sampling_warnings(
    fit: DecayFit,
    cycles: float,
    blur_px: float | None,
    *,
    amplitude_dependent: bool,
    record_s: float | None = None,
) -> list[str]:
    out = []
    freq = fit.omega_d / (2 * math.pi)
    fs = fit.sampling_rate
    per_cycle = fs / freq
    if per_cycle < MIN_SAMPLES_PER_CYCLE:
        out.append(
            f"only {per_cycle:.1f} samples per cycle ({freq:.3g} Hz at {fs:.4g} fps); the log "
            f"decrement is unreliable below {MIN_SAMPLES_PER_CYCLE}, film at "
            f"≥ {MIN_SAMPLES_PER_CYCLE * freq:.0f} fps (or pass --fps if the clip is slow motion)"
        )
    if freq > MAX_FREQUENCY_RATIO * fs:
        out.append(
            f"frequency {freq:.3g} Hz is above {MAX_FREQUENCY_RATIO} × frame rate "
            f"({fs:.4g} fps): it may be an alias of {fs - freq:.3g} Hz or higher; film faster"
        )
    if blur_px is not None and blur_px > MAX_BLUR_PX:
        out.append(
            f"motion blur of {blur_px:.1f} px at the fastest frames smears the markers; "
            "use a shorter exposure (more light, higher shutter speed)"
        )
    if cycles < MIN_CYCLES and record_s is not None:
        period = 2 * math.pi / fit.omega_d
        out.append(
            f"only {cycles:.1f} cycles above the noise (need ≥ {MIN_CYCLES}): the clip ends "
            f"{record_s:.2f} s after the release while the toe still swings; ζ and the damping "
            f"diagnosis are poorly determined, film at least {MIN_CYCLES * period:.2f} s "
            "of free decay"
        )
    elif cycles < MIN_CYCLES and fit.zeta > 0.1:
        out.append(
            f"only {cycles:.1f} cycles above the noise (need ≥ {MIN_CYCLES}): a heavily damped "
            f"toe (ζ = {fit.zeta:.2f}) rings only a few cycles; the fit uses them all, but the "
            "log decrement and the damping diagnosis are poorly determined (a larger release "
            "angle or less tracking noise adds cycles)"
        )
    elif cycles < MIN_CYCLES:
        out.append(
            f"only {cycles:.1f} cycles above the noise (need ≥ {MIN_CYCLES}); ζ and the "
            "damping diagnosis are poorly determined, release from a larger angle"
        )
    if fit.residual_lag1 > 0.5 and not amplitude_dependent:
        out.append(
            f"fit residuals are correlated (lag-1 autocorrelation {fit.residual_lag1:.2f}): the "
            "model misses part of the motion, so the standard errors are optimistic"
        )
    return out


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

    Returns:
        The identification.

    Raises:
        ParameterError: J ≤ 0, a negative uncertainty, or an empty --start/--end window.
        IdentificationError: No usable free oscillation in the signal.
    """
    check_inertia(inertia, inertia_sd)
    j_sd = 0.0 if inertia_sd is None else float(inertia_sd)
    t_all = np.asarray(t, dtype=float)
    x_all = np.asarray(theta, dtype=float)
    t_all, x_all = _validate(t_all, x_all)
    lo, hi = _window(t_all, start, end)
    release: Release | None = None
    if start is None:
        sub = find_release(t_all[lo:hi], x_all[lo:hi])
        release = Release(sub.index + lo, sub.time, sub.held, sub.hold_level)
        lo = release.index
        if hi - lo < 20:
            raise IdentificationError(
                f"the release was found at {release.time:.3f} s, leaving {hi - lo} samples; "
                "the clip ends too soon after release, or pass --start"
            )
    disturbed_at: float | None = None
    if end is None:
        cut = find_disturbance(
            t_all[:hi], x_all[:hi], start=lo, period=early_period(t_all[:hi], x_all[:hi], lo)
        )
        if cut is not None and cut - lo >= 20:
            hi, disturbed_at = cut, float(t_all[cut])
    hi_free = hi  # the end of the free decay before it sinks into the noise
    fit = fit_free_decay(t_all[lo:hi], x_all[lo:hi])
    period = 2 * math.pi / fit.omega_d
    extrema = find_extrema(t_all[lo:hi], x_all[lo:hi] - fit.theta_eq, period=period)
    t_stop_found: float | None = None
    if end is None:
        t_stop = decay_end(extrema.t, extrema.value, noise_sd=fit.residual_sd, period=period)
        t_stop_found = t_stop
        if t_stop is not None:
            new_hi = int(np.searchsorted(t_all, t_stop, side="right"))
            if new_hi < hi - 2 and new_hi - lo >= 20:
                hi = new_hi
                fit = fit_free_decay(t_all[lo:hi], x_all[lo:hi])
                period = 2 * math.pi / fit.omega_d
                extrema = find_extrema(t_all[lo:hi], x_all[lo:hi] - fit.theta_eq, period=period)
    noise_floor = 3.0 * fit.residual_sd
    diagnosis = diagnose_damping(extrema, min_amplitude=noise_floor)
    x0 = x_all[lo] - fit.theta_eq
    side = 1 if x0 >= 0 else -1
    try:
        decrement: LogDecrement | None = log_decrement(
            extrema,
            side=side,
            min_amplitude=noise_floor,
            unit="rad" if quantity == "angle" else "px",
        )
    except IdentificationError as err:
        decrement_problem: str | None = str(err)
        decrement = None
    else:
        decrement_problem = None
    cycles = diagnosis.amplitude.size / 2.0
    # Turning points above the noise; the release after a hold is one.
    turning = int(np.count_nonzero(np.abs(extrema.value) > noise_floor))
    turning += int(bool(release and release.held))
    if turning < 2:
        raise IdentificationError(
            f"no oscillation: fewer than two turning points rise above the noise "
            f"({3 * fit.residual_sd:.3g} {'rad' if quantity == 'angle' else 'px'}) between "
            f"{t_all[lo]:.3f} and {t_all[hi - 1]:.3f} s; check the markers move with the toe "
            "or pass --start/--end"
        )
    # The decay still rings when the record ends: more clip, not a larger swing, helps.
    cut_short = hi >= t_all.size and end is None and disturbed_at is None
    if cut_short and t_stop_found is not None:
        cut_short = False
    warnings = _sampling_warnings(
        fit,
        cycles,
        blur_px,
        amplitude_dependent=diagnosis.amplitude_dependent,
        record_s=float(t_all[hi - 1] - t_all[lo]) if cut_short else None,
    )
    if decrement_problem is not None:
        warnings.append(decrement_problem)
    if disturbed_at is not None:
        warnings.append(
            f"the free decay is disturbed at {disturbed_at:.3f} s (the mean angle shifts or the "
            "swing grows: toe touched or rig moved?); only the samples before are used, "
            "pass --end to choose"
        )

    omega_n, zeta = fit.omega_n, fit.zeta
    inflate = correlation_inflation(fit.residual_lag1)
    omega_n_sd, zeta_sd = inflate * fit.sd("omega_n"), inflate * fit.sd("zeta")
    cov_zw = inflate**2 * fit.cov("zeta", "omega_n")
    method = "nls"
    coulomb: CoulombFit | None = None
    if diagnosis.amplitude_dependent and diagnosis.verdict != "amplitude-dependent":
        coulomb = _fit_coulomb(
            t_all[lo:hi],
            x_all[lo:hi],
            fit,
            extrema,
            diagnosis,
            from_rest=bool(release and release.held),
        )
        if end is None and hi < hi_free and coulomb.residual_sd < 0.8 * fit.residual_sd:
            # The viscous fit's residuals hold the model error of a dry-friction decay,
            # so "sunk into the noise" came too early: look again with the Coulomb noise.
            hi, extrema, diagnosis, coulomb = _extend_coulomb(
                t_all, x_all, lo, hi, hi_free, fit, extrema, diagnosis, coulomb, release
            )
        omega_n, zeta = coulomb.omega_n, coulomb.zeta
        omega_n_sd, zeta_sd = coulomb.sd["omega_n"], coulomb.sd["zeta"]
        cov_zw = 0.0
        inflate = 1.0  # the Coulomb fit models what made the viscous residuals correlated
        method = "nls-coulomb-viscous"
    if diagnosis.amplitude_dependent:
        warnings.append(
            f"the decay is amplitude-dependent ({diagnosis.verdict}): {diagnosis.reason}; "
            "one viscous ζ does not describe this toe"
        )

    floor = {k: float(v) for k, v in (tracking_floor or {}).items()}
    uncertainty: dict[str, Any] = {
        "omega_n_sd_fit": omega_n_sd,
        "zeta_sd_fit": zeta_sd,
        "correlation_inflation": inflate,
        "tracking_floor_rel": floor,
        "model": "sd = hypot(inflation * fit standard error, floor * value)",
    }
    if inflate != 1.0:
        uncertainty["omega_n_sd_fit"] = omega_n_sd / inflate
        uncertainty["zeta_sd_fit"] = zeta_sd / inflate
    omega_n_sd = math.hypot(omega_n_sd, floor.get("omega_n", 0.0) * omega_n)
    zeta_sd = math.hypot(zeta_sd, floor.get("zeta", 0.0) * zeta)
    stiffness, stiffness_sd, damping, damping_sd = stiffness_and_damping(
        omega_n,
        zeta,
        inertia,
        omega_n_sd=omega_n_sd,
        zeta_sd=zeta_sd,
        cov_zeta_omega_n=cov_zw,
        inertia_sd=j_sd,
    )
    friction: float | None = None
    friction_sd: float | None = None
    if coulomb is not None and quantity == "angle":
        friction = stiffness * coulomb.friction
        rel = math.hypot(
            stiffness_sd / stiffness, coulomb.sd["friction"] / max(coulomb.friction, 1e-300)
        )
        friction_sd = friction * rel
    rel_zeta, rel_omega = cramer_rao_long_decay(
        noise_sd=fit.residual_sd,
        amplitude=fit.amplitude,
        zeta=max(fit.zeta, 1e-6),
        omega_n=fit.omega_n,
        sampling_rate=fit.sampling_rate,
    )
    cramer_rao: dict[str, Any] = {
        "formula": "sd(zeta)/zeta = 4 (noise_sd/amplitude) sqrt(zeta omega_n / sampling_rate)",
        "zeta_rel": rel_zeta,
        "omega_n_rel": rel_omega,
        "zeta_sd": rel_zeta * fit.zeta,
        "omega_n_sd": rel_omega * fit.omega_n,
        "noise_sd": fit.residual_sd,
        "amplitude": fit.amplitude,
        "sampling_rate": fit.sampling_rate,
        # The formula assumes the record spans the whole decay; at 2 envelope time
        # constants it is 20 % low, at 1 twice too low. For shorter records the bound for
        # the fitted samples (white noise of the residual sd, at the fitted values) is used.
        "time_constants": float(fit.decay_rate * (t_all[hi - 1] - t_all[lo])),
        "samples_zeta_sd": fit.sd("zeta"),
        "samples_omega_n_sd": fit.sd("omega_n"),
    }
    cramer_rao["applies"] = cramer_rao["time_constants"] >= 2.0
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
        coulomb_friction=friction,
        coulomb_friction_sd=friction_sd,
        cramer_rao=cramer_rao,
        sampling_rate=fit.sampling_rate,
        warnings=tuple(warnings),
        uncertainty=uncertainty,
    )


def _fit_coulomb(
    t: FloatArray,
    x: FloatArray,
    fit: DecayFit,
    extrema: Extrema,
    diagnosis: DampingDiagnosis,
    *,
    from_rest: bool,
) -> CoulombFit:
    """Fit the viscous + Coulomb model from a turning point: the release, else the first peak."""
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
        zeta=delta / math.sqrt(4 * math.pi**2 + delta**2),
        friction=max(intercept / 4.0, 0.0),
    )


def _extend_coulomb(
    t: FloatArray,
    x: FloatArray,
    lo: int,
    hi: int,
    hi_free: int,
    fit: DecayFit,
    extrema: Extrema,
    diagnosis: DampingDiagnosis,
    coulomb: CoulombFit,
    release: Release | None,
) -> tuple[int, Extrema, DampingDiagnosis, CoulombFit]:
    """Move the decay's end to where the Coulomb model says the joint sticks.

    The viscous fit's residuals hold the model error of a dry-friction decay, so its
    noise estimate ends the decay too early; the last swings are the ones that tell
    dry friction from viscous damping. The joint sticks off its rest angle (within F/K),
    so "the swing sinks below the noise" is no test either: the model's own stop is.

    Returns the new (end index, extrema, diagnosis, Coulomb fit), or the old ones when
    the longer segment does not hold more amplitude-dependent cycles.
    """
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
    longer = _fit_coulomb(
        t[lo:new_hi], x[lo:new_hi], fit, ext, diag, from_rest=bool(release and release.held)
    )
    return new_hi, ext, diag, longer
