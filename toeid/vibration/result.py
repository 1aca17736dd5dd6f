"""The result of :func:`toeid.vibration.identify_toe`: a report and the ``toe.yaml`` mapping."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from toeid.vibration.damping import CoulombFit, DampingDiagnosis
from toeid.vibration.dampreport import damping_model_block, damping_model_lines
from toeid.vibration.decay import DecayFit
from toeid.vibration.decrement import Extrema, LogDecrement
from toeid.vibration.noise import NoiseFloor
from toeid.vibration.segment import Release

__all__ = ["Quantity", "ToeIdentification"]

FloatArray = NDArray[np.float64]
Quantity = Literal["angle", "displacement"]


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
        stiffness_damping_correlation: Correlation of the K and C estimates, first order
            from the covariance of (J, ζ, ωn) behind ``stiffness_sd`` and ``damping_sd``
            (:func:`toeid.vibration.uncertainty.stiffness_damping_correlation`); None when
            either sd is 0.
        coulomb_friction: Dry-friction torque F in [N·m] (angle signals only), or None.
        coulomb_friction_sd: Its uncertainty in [N·m], or None.
        cramer_rao: Relative Cramér–Rao bounds of ζ and ωn and the noise they assume.
        sampling_rate: Sampling rate in [Hz] (mean step, gaps left out).
        warnings: Human-readable warnings about the data.
        input_warnings: Warnings of the tracking or the track file (already logged there).
        rest_angle_known: False when the angle was derived from a displacement (a lever
            arm), so that its offset is not the toe's absolute rest angle.
        displacement_unit: Unit of a displacement signal (``px`` from a video, the track
            file's position unit otherwise).
        uncertainty: How ``omega_n_sd`` and ``zeta_sd`` are made up: ``omega_n_sd_fit``,
            ``zeta_sd_fit`` (white-noise standard errors), ``correlation_inflation``,
            ``tracking_floor_rel`` ({} when no floor applies).
        noise: The noise floor the decay window and the cycles were judged against.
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
    stiffness_damping_correlation: float | None
    coulomb_friction: float | None
    coulomb_friction_sd: float | None
    cramer_rao: dict[str, Any]
    sampling_rate: float
    warnings: tuple[str, ...] = field(default_factory=tuple)
    rest_angle_known: bool = True
    input_warnings: tuple[str, ...] = ()
    uncertainty: dict[str, Any] = field(default_factory=dict)
    displacement_unit: str = "px"
    noise: NoiseFloor | None = None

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
        if floor.get("time_scale"):
            text += (
                f", ⊕ time scale {100 * floor['time_scale']:.2g} % on ωn (the capture rate "
                "given, fps, over jittered frame times)"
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

    @property
    def _coef_unit(self) -> str:
        return "rad" if self.quantity == "angle" else self.displacement_unit

    def _r_squared_line(self) -> str:
        """R² with what a perfect model would score on this signal's own noise."""
        fit = self.fit
        seg = self.theta[self.start_index : self.end_index]
        seg = seg[np.isfinite(seg)]
        var = float(np.var(seg)) if seg.size else 0.0
        sd = self.noise.sd if self.noise is not None else fit.residual_sd
        text = f"  R² = {fit.r_squared:.4f}, residual sd {self._fmt_amp(fit.residual_sd)}"
        if var > 0:
            cap = 1.0 - sd**2 / var
            what = "angle" if self.quantity == "angle" else "displacement"
            text += (
                f" (noise of {self._fmt_amp(sd)} on this {what}'s spread of "
                f"{self._fmt_amp(var**0.5)} caps a perfect model at R² ≈ {cap:.4f}; R² cannot "
                "tell viscous, Coulomb and quadratic damping apart)"
            )
        return text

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
                    "(pass lever= to turn it into a torque)"
                )
        if self.quantity == "displacement":
            lines.append(
                "  displacement signal: ωn, ζ, K and C need no angle; amplitudes and friction "
                f"are in {self.displacement_unit} (pass lever=, or pivot=, for an angle)"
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
        lines.append(self._r_squared_line())
        if self.noise is not None:
            nf = self.noise
            lines.append(
                f"  noise floor sd {self._fmt_amp(nf.sd)} ({nf.source}, "
                f"{nf.t_start:.3f}–{nf.t_end:.3f} s): the window keeps the cycles above "
                f"{self._fmt_amp(3 * nf.sd)}"
            )
        diag = self.diagnosis
        if self.coulomb is not None:
            lines.append(
                f"  damping model: {diag.verdict}, amplitude-dependent decay — "
                f"{diag.reason}; the headline ζ and C are the viscous part of a viscous + "
                f"Coulomb fit (a pure viscous fit gives ζ = {fit.zeta:.5f})"
            )
        else:
            lines.append(f"  damping model: {diag.verdict} — {diag.reason}")
        lines.extend(
            damping_model_lines(diag, unit=self._coef_unit, fmt=self._fmt_amp, zeta=self.zeta)
        )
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
        damping_model.update(
            damping_model_block(
                diag,
                unit=self.unit,
                inertia=self.inertia if self.quantity == "angle" else None,
                fmt=self._fmt_amp,
            )
        )
        return {
            "stiffness": self.stiffness,
            "damping": self.damping,
            "inertia": self.inertia,
            "natural_frequency": self.omega_n,
            "damping_ratio": self.zeta,
            "r_squared": fit.r_squared,
            "stiffness_sd": self.stiffness_sd,
            "damping_sd": self.damping_sd,
            "stiffness_damping_correlation": self.stiffness_damping_correlation,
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
                "noise_floor": self.noise.to_dict() if self.noise is not None else {},
            },
            "cramer_rao": dict(self.cramer_rao),
            "log_decrement": self.decrement.to_dict() if self.decrement else {},
            "damping_model": damping_model,
            "cycles": diag.cycles(),
            "warnings": [*self.input_warnings, *self.warnings],
        }
