"""Result objects of a transmission fit (Eq. 12, Table III).

Their text summary is laid out by :mod:`toeid.bench.summary`, their
``transmission.yaml`` entry by :mod:`toeid.bench.entry`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

from toeid.bench.entry import transmission_entry, trial_entry
from toeid.bench.summary import transmission_summary
from toeid.params.transmission import JointTransmission

__all__ = ["ParameterSpread", "SensitivityRow", "TransmissionFit", "TrialFit"]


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
        """Plain mapping for the YAML file (see :func:`toeid.bench.entry.trial_entry`)."""
        return trial_entry(self)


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
        return transmission_summary(self)

    def to_joint(self) -> JointTransmission:
        """The joint's entry of ``transmission.yaml`` (schema ``toeid/transmission/1``)."""
        return transmission_entry(self)
