"""Result objects of a transmission fit, their Table III-like summary and YAML entry."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from toeid.params.transmission import JointTransmission, TransmissionUnits

__all__ = ["ParameterSpread", "SensitivityRow", "TransmissionFit", "TrialFit", "consistency"]


def consistency(mean: float, sd: float) -> float:
    """Consistency measure of the paper's Table III: sd / |mean| in [%].

    Args:
        mean: Mean of a parameter over trials.
        sd: Its standard deviation over trials.

    Returns:
        100·sd/|mean|, or NaN when the mean is zero.
    """
    return 100.0 * sd / abs(mean) if mean != 0 else math.nan


@dataclass(frozen=True)
class TrialFit:
    """Least-squares fit of one trial (Eq. 12).

    Attributes:
        name: Trial label.
        params: Parameter name (``J``, ``C``, ``B`` or ``B+``/``B-``, ``I0``) → value
            in [current unit·s²/rad], [current unit·s/rad], [current unit].
        sd: Covariance-based sd of each parameter, σ²(AᵀA)⁻¹ with σ² = RSS/(n − p).
        nrmse: RMS(residual) / RMS(filtered current) over the samples used.
        rho1: Lag-1 autocorrelation of the residuals.
        samples: Samples used (outside the dead zone and the filter edges).
        kept: Fraction of the trial's samples kept by the dead zone.
        reversals: Velocity reversals (sign changes outside the dead zone).
        duration: Trial length in [s].
        path: Source log.
        sha256: SHA-256 of the source log.
        columns: Columns used and their units.
        dropped_rows: Rows dropped for missing values.
        correlation: Correlation of this trial's estimates, e.g. ``C~B``.
    """

    name: str
    params: dict[str, float]
    sd: dict[str, float]
    nrmse: float
    rho1: float
    samples: int
    kept: float
    reversals: int
    duration: float
    path: str
    sha256: str
    columns: dict[str, str] = field(default_factory=dict)
    dropped_rows: int = 0
    correlation: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain mapping for the YAML file."""
        return {
            "name": self.name,
            "file": self.path,
            "sha256": self.sha256,
            "columns": dict(self.columns),
            "dropped_rows": self.dropped_rows,
            "duration_s": self.duration,
            **{_KEY[k]: v for k, v in self.params.items()},
            "covariance_sd": {_KEY[k]: v for k, v in self.sd.items()},
            "estimate_correlation": dict(self.correlation),
            "nrmse": self.nrmse,
            "residual_lag1_autocorrelation": self.rho1,
            "samples_used": self.samples,
            "fraction_kept": self.kept,
            "reversals": self.reversals,
        }


_KEY = {"J": "inertia", "C": "viscous", "B": "coulomb", "B+": "coulomb_positive"}
_KEY |= {"B-": "coulomb_negative", "I0": "offset"}


@dataclass(frozen=True)
class ParameterSpread:
    """Across-trial statistics of one parameter (Table III).

    Attributes:
        mean: Mean over the trials.
        sd: Sample standard deviation over the trials, with n − 1 in the denominator.
        sd_population: Standard deviation with n in the denominator.
        consistency: sd / |mean| in [%] (with the n − 1 sd).
        covariance_sd: Median covariance-based sd of a single trial's fit.
        ratio: sd / covariance_sd: ≈ 1 for white residuals, ≫ 1 when correlated.
    """

    mean: float
    sd: float
    sd_population: float
    consistency: float
    covariance_sd: float
    ratio: float


@dataclass(frozen=True)
class SensitivityRow:
    """Pooled fit for one filter cut-off and dead zone.

    Attributes:
        cutoff: Cut-off in [Hz].
        dead_zone: Velocity dead zone in [rad/s].
        params: Pooled parameters.
        change: Relative change of each parameter from the chosen setting, in [%].
    """

    cutoff: float
    dead_zone: float
    params: dict[str, float]
    change: dict[str, float]


@dataclass(frozen=True)
class TransmissionFit:
    """Identified transmission of one joint with its diagnostics (Eq. 12, Table III).

    Attributes:
        joint: Joint name.
        torque_constant: Ki in [N·m per current unit].
        current_unit: ``A`` or ``raw``.
        headline: ``pooled`` (one fit over all trials) or ``mean`` (mean of trials):
            where ``params`` come from.
        params: Headline parameters (with the fixed J when ``inertia_fixed`` is set).
        pooled: Pooled-fit parameters (fitted ones only; no ``J`` when it is fixed).
        pooled_sd: Covariance-based sd of the pooled fit.
        pooled_nrmse: NRMSE of the pooled fit over all trials.
        pooled_rho1: Lag-1 residual autocorrelation of the pooled fit (median of trials).
        correlation: Correlation of parameter estimates from the pooled covariance,
            e.g. ``J~C``.
        condition_number: 2-norm condition number of the pooled regressor with unit-norm
            columns (scale-free; ≫ 100 means the columns are nearly collinear).
        trials: Per-trial fits.
        spread: Parameter → across-trial statistics (needs ≥ 2 trials).
        loto_nrmse: Trial → NRMSE when predicted by a pooled fit of the other trials.
        sensitivity: Pooled parameters over a range of cut-offs and dead zones.
        cutoff: Filter cut-off used in [Hz].
        cutoff_auto: Whether the cut-off was chosen automatically.
        estimator: ``ols`` or ``iv`` (instrumental variables).
        instrument_cutoff: Cut-off of the instruments in [Hz] (``iv`` only).
        inertia_fixed: J given by the user in [current unit·s²/rad] and not fitted
            (``None``: J was fitted).
        inertia_source: Where the fixed J comes from, as the user stated it.
        filter: ``butter`` or ``savgol``.
        dead_zone: Velocity dead zone in [rad/s].
        dead_zone_auto: Whether the dead zone was chosen automatically.
        kept: Fraction of samples kept over all trials.
        warnings: Warnings about the data or the fit.
        problems: Why the fit identifies nothing trustworthy (empty when it does); a
            fit with problems is not written unless forced.
    """

    joint: str
    torque_constant: float
    current_unit: Literal["A", "raw"]
    headline: Literal["pooled", "mean"]
    params: dict[str, float]
    pooled: dict[str, float]
    pooled_sd: dict[str, float]
    pooled_nrmse: float
    pooled_rho1: float
    correlation: dict[str, float]
    condition_number: float
    trials: tuple[TrialFit, ...]
    spread: dict[str, ParameterSpread]
    loto_nrmse: dict[str, float]
    sensitivity: tuple[SensitivityRow, ...]
    cutoff: float
    cutoff_auto: bool
    filter: str
    dead_zone: float
    dead_zone_auto: bool
    kept: float
    warnings: tuple[str, ...] = ()
    problems: tuple[str, ...] = ()
    estimator: Literal["ols", "iv"] = "ols"
    instrument_cutoff: float | None = None
    inertia_fixed: float | None = None
    inertia_source: str | None = None

    def _units(self) -> dict[str, str]:
        u = "raw" if self.current_unit == "raw" else "A"
        return {"J": f"{u}·s²/rad", "C": f"{u}·s/rad", "B": u, "B+": u, "B-": u, "I0": u}

    def summary(self) -> str:
        """Terminal summary laid out like the paper's Table III, plus diagnostics."""
        units = self._units()
        names = list(self.pooled)
        raw = " (raw driver units)" if self.current_unit == "raw" else ""
        ki_unit = "N·m/raw unit" if self.current_unit == "raw" else "N·m/A"
        lines = [
            f"joint '{self.joint}': {len(self.trials)} trial(s), Ki = {self.torque_constant:.6g}"
            f" {ki_unit}, current in {self.current_unit}{raw}",
            f"filter: {self.filter} zero-phase, cut-off {self.cutoff:.3g} Hz"
            f"{' (auto)' if self.cutoff_auto else ''}, applied in parallel to current and "
            f"regressors; dead zone |θ̇| < {self.dead_zone:.3g} rad/s"
            f"{' (auto)' if self.dead_zone_auto else ''}, {100 * self.kept:.1f} % of samples kept",
            self._estimator_line(),
            *self._inertia_lines(units["J"]),
            "",
            f"{'Per trial':<24}"
            + "".join(f"{n + ' [' + units[n] + ']':>17}" for n in names)
            + f"{'NRMSE':>8}{'ρ1':>7}{'kept':>6}{'rev':>5}{'LOTO':>8}",
        ]
        for tr in self.trials:
            loto = self.loto_nrmse.get(tr.name)
            lines.append(
                f"  {_cut(tr.name, 21):<22}"
                + "".join(_num(tr.params[n], 17, ".5g") for n in names)
                + (_num(100 * tr.nrmse, 7, ".2f") + "%" if math.isfinite(tr.nrmse) else f"{'–':>8}")
                + f"{_num(tr.rho1, 7, '.3f')}{100 * tr.kept:>5.0f}%"
                + f"{tr.reversals:>5d}"
                + (f"{100 * loto:>7.2f}%" if loto is not None else f"{'–':>8}")
            )
        if self.spread:
            lines += [
                "",
                f"Across trials (n = {self._n_spread()}; sd with n − 1)",
                f"  {'parameter':<16}{'average':>12}{'sd':>12}{'consistency':>13}"
                f"{'cov. sd':>12}{'sd/cov':>8}",
            ]
            for n, s in self.spread.items():
                lines.append(
                    f"  {n + ' [' + units[n] + ']':<16}{s.mean:>12.5g}{s.sd:>12.4g}"
                    f"{s.consistency:>12.2f}%{s.covariance_sd:>12.3g}{s.ratio:>8.1f}"
                )
        lines += [
            "",
            f"Pooled fit over all trials (condition number {self.condition_number:.3g}, "
            f"NRMSE {100 * self.pooled_nrmse:.2f} %, residual ρ1 {self.pooled_rho1:.3f})",
        ]
        for n in names:
            sd = self.pooled_sd[n]
            lines.append(
                f"  {n + ' [' + units[n] + ']':<16}{self.pooled[n]:>12.5g} ± {sd:.3g} "
                f"(covariance sd, {consistency(self.pooled[n], sd):.2f} %)"
            )
        if self.correlation:
            lines.append(
                "  estimate correlations: "
                + ", ".join(f"{k} {v:+.3f}" for k, v in self.correlation.items())
            )
        if self.sensitivity:
            lines += ["", "Sensitivity (pooled fit; change from the chosen setting)"]
            lines.append(
                f"  {'cut-off [Hz]':>12}{'dead zone':>11}"
                + "".join(f"{n:>12}{'Δ':>8}" for n in names)
            )
            for row in self.sensitivity:
                lines.append(
                    f"  {row.cutoff:>12.3g}{row.dead_zone:>11.3g}"
                    + "".join(f"{row.params[n]:>12.5g}{row.change[n]:>+7.1f}%" for n in names)
                )
        head = "pooled fit over all trials" if self.headline == "pooled" else "mean of trials"
        lines += [
            "",
            f"Headline ({head}{'; J fixed' if self.inertia_fixed is not None else ''}): "
            + ", ".join(f"{n} = {self.params[n]:.5g} {units[n]}" for n in self.params),
            "Torque τ = Ki·I: "
            + ", ".join(
                f"{n} = {self.torque_constant * self.params[n]:.5g} {_torque_unit(n)}"
                for n in self.params
            ),
        ]
        lines += [f"warning: {w}" for w in self.warnings]
        lines += [f"not identified: {w}" for w in self.problems]
        return "\n".join(lines)

    def _estimator_line(self) -> str:
        if self.estimator == "iv":
            return (
                "estimator: instrumental variables (instruments: the regressor filtered at "
                f"{self.instrument_cutoff:.3g} Hz): noise in θ̈ above that no longer biases J low"
            )
        return (
            "estimator: least squares; noise in θ̈ biases J low, more so at higher cut-offs "
            "(the default --estimator iv removes that bias)"
        )

    def _n_spread(self) -> int:
        """Trials in the spread: those whose own fit identified every parameter."""
        return sum(all(math.isfinite(v) for v in t.params.values()) for t in self.trials)

    def _inertia_lines(self, unit: str) -> list[str]:
        if self.inertia_fixed is None:
            return []
        return [
            f"inertia: J = {self.inertia_fixed:.5g} {unit} fixed, not fitted (source: "
            f"{self.inertia_source or 'not stated; pass --inertia-source'}); only "
            + ", ".join(self.pooled)
            + " are fitted, to the current less J·θ̈ (NRMSE relative to that current)"
        ]

    def to_joint(self) -> JointTransmission:
        """The joint's entry of ``transmission.yaml`` (schema ``toeid/transmission/1``)."""
        p = self.params
        raw = self.current_unit == "raw"
        units = TransmissionUnits(
            current="raw" if raw else "A",
            torque_constant="N·m/raw" if raw else "N·m/A",
            inertia=self._units()["J"],
            viscous=self._units()["C"],
            coulomb=self._units()["B"],
        )
        asym = "B+" in p
        coulomb = 0.5 * (p["B+"] + p["B-"]) if asym else p["B"]
        spread = {
            "statistic": "sample sd over trials (n - 1 denominator); consistency = sd/|mean|",
            "n_trials": self._n_spread(),
            **{
                _KEY[k]: {
                    "mean": s.mean,
                    "sd": s.sd,
                    "sd_population": s.sd_population,
                    "consistency_percent": s.consistency,
                    "median_covariance_sd": s.covariance_sd,
                    "sd_over_covariance_sd": s.ratio,
                }
                for k, s in self.spread.items()
            },
        }
        fit = {
            "headline": self.headline,
            "model": "I = J*qdd + C*qd + B*sgn(qd)"
            + (" with B+ / B- " if asym else "")
            + (" + I0" if "I0" in p else "")
            + (" with J fixed (not fitted)" if self.inertia_fixed is not None else ""),
            "inertia_fixed": self.inertia_fixed is not None,
            "inertia_source": (self.inertia_source or "not stated")
            if self.inertia_fixed is not None
            else None,
            "pooled": {_KEY[k]: v for k, v in self.pooled.items()},
            "pooled_covariance_sd": {_KEY[k]: v for k, v in self.pooled_sd.items()},
            "pooled_nrmse": self.pooled_nrmse,
            "pooled_residual_lag1_autocorrelation": self.pooled_rho1,
            "estimate_correlation": dict(self.correlation),
            "condition_number": self.condition_number,
            "condition_number_note": "2-norm, regressor columns scaled to unit norm",
            "leave_one_trial_out_nrmse": dict(self.loto_nrmse),
            "estimator": self.estimator,
            "instrument_cutoff_hz": self.instrument_cutoff,
            "filter": self.filter,
            "cutoff_hz": self.cutoff,
            "cutoff_auto": self.cutoff_auto,
            "dead_zone_rad_s": self.dead_zone,
            "dead_zone_auto": self.dead_zone_auto,
            "fraction_kept": self.kept,
            "nrmse_definition": "RMS(residual) / RMS(filtered current)",
        }
        sensitivity = [
            {
                "cutoff_hz": r.cutoff,
                "dead_zone_rad_s": r.dead_zone,
                **{_KEY[k]: v for k, v in r.params.items()},
            }
            for r in self.sensitivity
        ]
        return JointTransmission(
            torque_constant=self.torque_constant,
            inertia=p["J"],
            viscous=p["C"],
            coulomb=coulomb,
            coulomb_positive=p.get("B+"),
            coulomb_negative=p.get("B-"),
            offset=p.get("I0"),
            units=units,
            trials=[_finite(t.to_dict()) for t in self.trials],
            spread=_finite(spread),
            fit=_finite(fit),
            sensitivity=_finite(sensitivity),
            warnings=[*self.warnings, *(f"not identified: {w}" for w in self.problems)],
        )


def _torque_unit(name: str) -> str:
    return {"J": "kg·m²", "C": "N·m·s/rad"}.get(name, "N·m")


def _num(value: float, width: int, spec: str) -> str:
    """A number right-aligned in ``width``, or a dash when it is NaN (not identified)."""
    return f"{value:>{width}{spec}}" if math.isfinite(value) else f"{'–':>{width}}"


def _cut(text: str, width: int) -> str:
    return text if len(text) <= width else "…" + text[-(width - 1) :]


def _finite(value: Any) -> Any:
    """Replace NaN by None so the YAML stays readable and loadable."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    if isinstance(value, float | np.floating) and not math.isfinite(float(value)):
        return None
    return value
