"""Result objects of a transmission fit (Eq. 12, Table III) and their two renderings.

The text summary is laid out like the paper's Table III; the entry is the joint's mapping
in ``transmission.yaml`` (schema ``toeid/transmission/1``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar, cast

import numpy as np

from toeid.params.transmission import JointTransmission, TransmissionUnits

__all__ = [
    "PARAM_KEYS",
    "ParameterSpread",
    "SensitivityRow",
    "TransmissionFit",
    "TrialFit",
    "consistency",
]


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
        """Plain mapping for the YAML file (see :func:`_trial_entry`)."""
        return _trial_entry(self)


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

    def param_units(self) -> dict[str, str]:
        """Unit of each parameter symbol (``J``, ``C``, ``B``, ``B+``, ``B-``, ``I0``)."""
        u = "raw" if self.current_unit == "raw" else "A"
        return {"J": f"{u}·s²/rad", "C": f"{u}·s/rad", "B": u, "B+": u, "B-": u, "I0": u}

    def spread_trials(self) -> int:
        """Trials in the spread: those whose own fit identified every parameter."""
        return sum(all(math.isfinite(v) for v in t.params.values()) for t in self.trials)

    def summary(self) -> str:
        """Terminal summary laid out like the paper's Table III, plus diagnostics."""
        return _transmission_summary(self)

    def to_joint(self) -> JointTransmission:
        """The joint's entry of ``transmission.yaml`` (schema ``toeid/transmission/1``)."""
        return _transmission_entry(self)


def consistency(mean: float, sd: float) -> float:
    """Consistency measure of the paper's Table III: sd / |mean| in [%].

    Args:
        mean: Mean of a parameter over trials.
        sd: Its standard deviation over trials.

    Returns:
        100·sd/|mean|, or NaN when the mean is zero.
    """
    return 100.0 * sd / abs(mean) if mean != 0 else math.nan


def _transmission_summary(fit: TransmissionFit) -> str:
    """Terminal summary of a fit laid out like the paper's Table III, plus diagnostics.

    Args:
        fit: The identified transmission.

    Returns:
        Lines of text, without a final newline.
    """
    units = fit.param_units()
    names = list(fit.pooled)
    raw = " (raw driver units)" if fit.current_unit == "raw" else ""
    ki_unit = "N·m/raw unit" if fit.current_unit == "raw" else "N·m/A"
    lines = [
        f"joint '{fit.joint}': {len(fit.trials)} trial(s), Ki = {fit.torque_constant:.6g}"
        f" {ki_unit}, current in {fit.current_unit}{raw}",
        f"filter: {fit.filter} zero-phase, cut-off {fit.cutoff:.3g} Hz"
        f"{' (auto)' if fit.cutoff_auto else ''}, applied in parallel to current and "
        f"regressors; dead zone |θ̇| < {fit.dead_zone:.3g} rad/s"
        f"{' (auto)' if fit.dead_zone_auto else ''}, {100 * fit.kept:.1f} % of samples kept",
        _estimator_line(fit),
        *_inertia_lines(fit, units["J"]),
        "",
        f"{'Per trial':<24}"
        + "".join(f"{n + ' [' + units[n] + ']':>17}" for n in names)
        + f"{'NRMSE':>8}{'ρ1':>7}{'kept':>6}{'rev':>5}{'LOTO':>8}",
    ]
    for tr in fit.trials:
        loto = fit.loto_nrmse.get(tr.name)
        lines.append(
            f"  {_cut(tr.name, 21):<22}"
            + "".join(_num(tr.params[n], 17, ".5g") for n in names)
            + (_num(100 * tr.nrmse, 7, ".2f") + "%" if math.isfinite(tr.nrmse) else f"{'–':>8}")
            + f"{_num(tr.rho1, 7, '.3f')}{100 * tr.kept:>5.0f}%"
            + f"{tr.reversals:>5d}"
            + (f"{100 * loto:>7.2f}%" if loto is not None else f"{'–':>8}")
        )
    if fit.spread:
        lines += [
            "",
            f"Across trials (n = {fit.spread_trials()}; sd with n − 1)",
            f"  {'parameter':<16}{'average':>12}{'sd':>12}{'consistency':>13}"
            f"{'cov. sd':>12}{'sd/cov':>8}",
        ]
        for n, s in fit.spread.items():
            lines.append(
                f"  {n + ' [' + units[n] + ']':<16}{s.mean:>12.5g}{s.sd:>12.4g}"
                f"{s.consistency:>12.2f}%{s.covariance_sd:>12.3g}{s.ratio:>8.1f}"
            )
    lines += [
        "",
        f"Pooled fit over all trials (condition number {fit.condition_number:.3g}, "
        f"NRMSE {100 * fit.pooled_nrmse:.2f} %, residual ρ1 {fit.pooled_rho1:.3f})",
    ]
    for n in names:
        sd = fit.pooled_sd[n]
        lines.append(
            f"  {n + ' [' + units[n] + ']':<16}{fit.pooled[n]:>12.5g} ± {sd:.3g} "
            f"(covariance sd, {consistency(fit.pooled[n], sd):.2f} %)"
        )
    if fit.correlation:
        lines.append(
            "  estimate correlations: "
            + ", ".join(f"{k} {v:+.3f}" for k, v in fit.correlation.items())
        )
    if fit.sensitivity:
        lines += ["", "Sensitivity (pooled fit; change from the chosen setting)"]
        lines.append(
            f"  {'cut-off [Hz]':>12}{'dead zone':>11}" + "".join(f"{n:>12}{'Δ':>8}" for n in names)
        )
        for row in fit.sensitivity:
            lines.append(
                f"  {row.cutoff:>12.3g}{row.dead_zone:>11.3g}"
                + "".join(f"{row.params[n]:>12.5g}{row.change[n]:>+7.1f}%" for n in names)
            )
    head = "pooled fit over all trials" if fit.headline == "pooled" else "mean of trials"
    lines += [
        "",
        f"Headline ({head}{'; J fixed' if fit.inertia_fixed is not None else ''}): "
        + ", ".join(f"{n} = {fit.params[n]:.5g} {units[n]}" for n in fit.params),
        "Torque τ = Ki·I: "
        + ", ".join(
            f"{n} = {fit.torque_constant * fit.params[n]:.5g} {_torque_unit(n)}" for n in fit.params
        ),
    ]
    lines += [f"warning: {w}" for w in fit.warnings]
    lines += [f"not identified: {w}" for w in fit.problems]
    return "\n".join(lines)


def _estimator_line(fit: TransmissionFit) -> str:
    if fit.estimator == "iv":
        return (
            "estimator: instrumental variables (instruments: the regressor filtered at "
            f"{fit.instrument_cutoff:.3g} Hz): noise in θ̈ above that no longer biases J low"
        )
    return (
        "estimator: least squares; noise in θ̈ biases J low, more so at higher cut-offs "
        "(the default estimator='iv' removes that bias)"
    )


def _inertia_lines(fit: TransmissionFit, unit: str) -> list[str]:
    if fit.inertia_fixed is None:
        return []
    return [
        f"inertia: J = {fit.inertia_fixed:.5g} {unit} fixed, not fitted (source: "
        f"{fit.inertia_source or 'not stated; pass inertia_source=TEXT'}); only "
        + ", ".join(fit.pooled)
        + " are fitted, to the current less J·θ̈ (NRMSE relative to that current)"
    ]


def _torque_unit(name: str) -> str:
    return {"J": "kg·m²", "C": "N·m·s/rad"}.get(name, "N·m")


def _num(value: float, width: int, spec: str) -> str:
    """A number right-aligned in ``width``, or a dash when it is NaN (not identified)."""
    return f"{value:>{width}{spec}}" if math.isfinite(value) else f"{'–':>{width}}"


def _cut(text: str, width: int) -> str:
    return text if len(text) <= width else "…" + text[-(width - 1) :]


PARAM_KEYS = {
    "J": "inertia",
    "C": "viscous",
    "B": "coulomb",
    "B+": "coulomb_positive",
    "B-": "coulomb_negative",
    "I0": "offset",
}
"""Parameter symbol of Eq. 12 → its key in ``transmission.yaml``."""


def _transmission_entry(fit: TransmissionFit) -> JointTransmission:
    """The joint's entry of ``transmission.yaml`` (schema ``toeid/transmission/1``).

    Args:
        fit: The identified transmission.

    Returns:
        The entry, with NaN (not identified) written as ``None``.
    """
    p = fit.params
    raw = fit.current_unit == "raw"
    units = TransmissionUnits(
        current="raw" if raw else "A",
        torque_constant="N·m/raw" if raw else "N·m/A",
        inertia=fit.param_units()["J"],
        viscous=fit.param_units()["C"],
        coulomb=fit.param_units()["B"],
    )
    asym = "B+" in p
    coulomb = 0.5 * (p["B+"] + p["B-"]) if asym else p["B"]
    spread = {
        "statistic": "sample sd over trials (n - 1 denominator); consistency = sd/|mean|",
        "n_trials": fit.spread_trials(),
        **{
            PARAM_KEYS[k]: {
                "mean": s.mean,
                "sd": s.sd,
                "sd_population": s.sd_population,
                "consistency_percent": s.consistency,
                "median_covariance_sd": s.covariance_sd,
                "sd_over_covariance_sd": s.ratio,
            }
            for k, s in fit.spread.items()
        },
    }
    method = {
        "headline": fit.headline,
        "model": "I = J*qdd + C*qd + B*sgn(qd)"
        + (" with B+ / B- " if asym else "")
        + (" + I0" if "I0" in p else "")
        + (" with J fixed (not fitted)" if fit.inertia_fixed is not None else ""),
        "inertia_fixed": fit.inertia_fixed is not None,
        "inertia_source": (fit.inertia_source or "not stated")
        if fit.inertia_fixed is not None
        else None,
        "pooled": {PARAM_KEYS[k]: v for k, v in fit.pooled.items()},
        "pooled_covariance_sd": {PARAM_KEYS[k]: v for k, v in fit.pooled_sd.items()},
        "pooled_nrmse": fit.pooled_nrmse,
        "pooled_residual_lag1_autocorrelation": fit.pooled_rho1,
        "estimate_correlation": dict(fit.correlation),
        "condition_number": fit.condition_number,
        "condition_number_note": "2-norm, regressor columns scaled to unit norm",
        "leave_one_trial_out_nrmse": dict(fit.loto_nrmse),
        "estimator": fit.estimator,
        "instrument_cutoff_hz": fit.instrument_cutoff,
        "filter": fit.filter,
        "cutoff_hz": fit.cutoff,
        "cutoff_auto": fit.cutoff_auto,
        "dead_zone_rad_s": fit.dead_zone,
        "dead_zone_auto": fit.dead_zone_auto,
        "fraction_kept": fit.kept,
        "nrmse_definition": "RMS(residual) / RMS(filtered current)",
    }
    sensitivity = [
        {
            "cutoff_hz": r.cutoff,
            "dead_zone_rad_s": r.dead_zone,
            **{PARAM_KEYS[k]: v for k, v in r.params.items()},
        }
        for r in fit.sensitivity
    ]
    return JointTransmission(
        torque_constant=fit.torque_constant,
        inertia=p["J"],
        viscous=p["C"],
        coulomb=coulomb,
        coulomb_positive=p.get("B+"),
        coulomb_negative=p.get("B-"),
        offset=p.get("I0"),
        units=units,
        trials=[_finite(_trial_entry(t)) for t in fit.trials],
        spread=_finite(spread),
        fit=_finite(method),
        sensitivity=_finite(sensitivity),
        warnings=[*fit.warnings, *(f"not identified: {w}" for w in fit.problems)],
    )


def _trial_entry(trial: TrialFit) -> dict[str, Any]:
    """One trial's mapping in the ``trials`` list of ``transmission.yaml``.

    Args:
        trial: The trial's fit.

    Returns:
        Plain values, keyed as the file names them.
    """
    return {
        "name": trial.name,
        "file": trial.path,
        "sha256": trial.sha256,
        "columns": dict(trial.columns),
        "dropped_rows": trial.dropped_rows,
        "duration_s": trial.duration,
        **{PARAM_KEYS[k]: v for k, v in trial.params.items()},
        "covariance_sd": {PARAM_KEYS[k]: v for k, v in trial.sd.items()},
        "estimate_correlation": dict(trial.correlation),
        "nrmse": trial.nrmse,
        "residual_lag1_autocorrelation": trial.rho1,
        "samples_used": trial.samples,
        "fraction_kept": trial.kept,
        "reversals": trial.reversals,
    }


_Tree = TypeVar("_Tree", dict[str, Any], list[dict[str, Any]])


def _finite(tree: _Tree) -> _Tree:
    """Replace NaN by None so the YAML stays readable and loadable."""
    return cast(_Tree, _none_for_nan(tree))


def _none_for_nan(value: object) -> object:
    if isinstance(value, dict):
        return {k: _none_for_nan(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_none_for_nan(v) for v in value]
    if isinstance(value, float | np.floating) and not math.isfinite(float(value)):
        return None
    return value
