"""Least-squares identification of Eq. 12, I = J·θ̈ + C·θ̇ + B·sgn(θ̇), from bench trials.

Each trial is fitted on its own and all trials together (pooled). The pooled fit
separates C from B even when each trial holds a single plateau speed; the spread of
the per-trial fits is what the paper's Table III reports. Because residuals of real
bench logs are strongly autocorrelated, the covariance σ²(AᵀA)⁻¹ understates the
trial-to-trial spread; both are reported and compared.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from toeid.bench.logs import BenchTrial
from toeid.bench.results import (
    ParameterSpread,
    SensitivityRow,
    TransmissionFit,
    TrialFit,
    consistency,
)
from toeid.bench.signals import FilterKind, TrialRows, auto_cutoff, build_rows
from toeid.errors import DataError, IdentificationError, ParameterError

__all__ = ["FitOptions", "fit_transmission", "solve_rows"]

log = logging.getLogger(__name__)

CUTOFF_FACTORS = (0.5, 0.7, 1.4, 2.0)
DEAD_ZONE_FACTORS = (0.0, 0.5, 2.0, 4.0)
SPREAD_RATIO_WARN = 3.0
CONDITION_WARN = 100.0
SEPARATION_WARN = 0.95
CB_SEPARATION_WARN = 0.99
DEPENDENT_CONDITION = 1e7


@dataclass(frozen=True)
class FitOptions:
    """How to fit; ``None`` means choose automatically.

    Attributes:
        cutoff: Low-pass cut-off in [Hz]; default 15× the velocity's 99 % bandwidth.
        filter: ``butter`` (zero-phase Butterworth) or ``savgol`` (Savitzky–Golay).
        dead_zone: Samples with |θ̇| below this [rad/s] are left out; default 2 % of
            the 99th-percentile speed.
        asymmetric: Fit B+ and B− separately instead of one B.
        offset: Fit a constant current offset I0.
        headline: ``pooled`` or ``mean`` (of the per-trial fits): which values the
            joint entry carries.
        sensitivity: Refit over a range of cut-offs and dead zones.
    """

    cutoff: float | None = None
    filter: FilterKind = "butter"
    dead_zone: float | None = None
    asymmetric: bool = False
    offset: bool = False
    headline: Literal["pooled", "mean"] = "pooled"
    sensitivity: bool = True

    def __post_init__(self) -> None:
        if self.cutoff is not None and not self.cutoff > 0:
            raise ParameterError(f"--cutoff must be > 0 Hz, got {self.cutoff}")
        if self.dead_zone is not None and not self.dead_zone >= 0:
            raise ParameterError(f"--dead-zone must be ≥ 0 rad/s, got {self.dead_zone}")
        if self.filter not in ("butter", "savgol"):
            raise ParameterError(f"--filter must be butter or savgol, got {self.filter!r}")
        if self.asymmetric and self.offset:
            raise ParameterError(
                "--asymmetric and --offset together are not identifiable: B+, B− and a "
                "current offset I0 give only two currents (I0 + B+ for θ̇ > 0, I0 − B− for "
                "θ̇ < 0); choose one (B± = B ± I0)"
            )
        if self.headline not in ("pooled", "mean"):
            raise ParameterError(f"--headline must be pooled or mean, got {self.headline!r}")

    def param_names(self) -> list[str]:
        """Parameter names in regressor-column order."""
        names = ["J", "C"] + (["B+", "B-"] if self.asymmetric else ["B"])
        return names + (["I0"] if self.offset else [])


@dataclass(frozen=True)
class _Solution:
    params: NDArray[np.float64]
    sd: NDArray[np.float64]
    cov: NDArray[np.float64]
    residuals: tuple[NDArray[np.float64], ...]  # one array per part (trial)
    rms_current: float
    condition: float

    @property
    def nrmse(self) -> float:
        """RMS(residual) / RMS(filtered current) over all rows used."""
        r = np.concatenate(self.residuals)
        rms = float(np.sqrt(np.mean(r**2)))
        return rms / self.rms_current if self.rms_current > 0 else math.nan


@dataclass(frozen=True)
class _Part:
    """One trial's rows kept by the dead zone, with their normal-equation sums."""

    a: NDArray[np.float64]
    y: NDArray[np.float64]
    gram: NDArray[np.float64]
    rhs: NDArray[np.float64]


def _part_of(a: NDArray[np.float64], y: NDArray[np.float64]) -> _Part:
    return _Part(a=a, y=y, gram=a.T @ a, rhs=a.T @ y)


def _design(rows: TrialRows, options: FitOptions) -> NDArray[np.float64]:
    cols = [rows.qdd, rows.qd]
    cols += [rows.sign_pos, -rows.sign_neg] if options.asymmetric else [rows.sign]
    if options.offset:
        cols.append(np.ones_like(rows.qd))
    return np.column_stack(cols)


def _mask(rows: TrialRows, dead_zone: float) -> NDArray[np.bool_]:
    return (np.abs(rows.qd) >= dead_zone) & ~rows.edge


def _parts(
    rows: Sequence[TrialRows], dead_zone: float, options: FitOptions
) -> tuple[list[_Part], list[NDArray[np.bool_]]]:
    masks = [_mask(r, dead_zone) for r in rows]
    parts = [
        _part_of(_design(r, options)[m], r.current[m]) for r, m in zip(rows, masks, strict=True)
    ]
    return parts, masks


def _solve_parts(parts: Sequence[_Part], names: Sequence[str]) -> _Solution:
    """Least squares over the stacked parts via column-scaled normal equations.

    Summing per-trial AᵀA and Aᵀy makes the pooled, per-trial and leave-one-out fits
    cheap; scaling the columns to unit norm keeps the normal equations well conditioned
    (the squared condition number of the scaled regressor stays small for any
    informative bench motion, and is reported).
    """
    n = sum(p.y.size for p in parts)
    k = len(names)
    if n <= k:
        raise IdentificationError(
            f"only {n} usable samples for {k} parameters; log more motion or lower --dead-zone"
        )
    gram = np.sum([p.gram for p in parts], axis=0)
    rhs = np.sum([p.rhs for p in parts], axis=0)
    diag = np.diag(gram).copy()
    if np.any(diag <= 0):
        bad = names[int(np.flatnonzero(diag <= 0)[0])]
        raise IdentificationError(
            f"the regressor column of {bad} is zero: the motion does not excite it"
        )
    norms = np.sqrt(diag)
    scaled = gram / np.outer(norms, norms)
    eig = np.linalg.eigvalsh(scaled)
    condition = float(np.sqrt(eig[-1] / eig[0])) if eig[0] > 0 else math.inf
    if not condition < DEPENDENT_CONDITION:
        raise IdentificationError(
            f"the regressor columns {', '.join(names)} are linearly dependent (condition "
            f"number {condition:.3g}); the motion cannot identify them all: excite more, or "
            "drop --offset / --asymmetric"
        )
    inv = np.linalg.inv(scaled)
    params = (inv @ (rhs / norms)) / norms
    residuals = tuple(p.y - p.a @ params for p in parts)
    rss = float(sum(r @ r for r in residuals))
    cov = rss / (n - k) * inv / np.outer(norms, norms)
    yy = float(sum(p.y @ p.y for p in parts))
    return _Solution(
        params=params,
        sd=np.sqrt(np.clip(np.diag(cov), 0, None)),
        cov=cov,
        residuals=residuals,
        rms_current=math.sqrt(yy / n),
        condition=condition,
    )


def solve_rows(
    a: NDArray[np.float64], y: NDArray[np.float64], names: Sequence[str]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
    """Ordinary least squares with covariance and a scale-free condition number.

    Args:
        a: (n, p) regressor.
        y: (n,) measured (filtered) current.
        names: The p parameter names, for error messages.

    Returns:
        Parameters (p,), their covariance σ²(AᵀA)⁻¹ (p, p) with σ² = RSS/(n − p),
        residuals (n,), and the 2-norm condition number of ``a`` with unit-norm columns.

    Raises:
        IdentificationError: Fewer rows than parameters, a zero or dependent column.
    """
    sol = _solve_parts([_part_of(a, y)], names)
    return sol.params, sol.cov, sol.residuals[0], sol.condition


def _lag1(r: NDArray[np.float64]) -> float:
    if r.size < 3:
        return math.nan
    r = r - r.mean()
    den = float(r @ r)
    return float(r[:-1] @ r[1:]) / den if den > 0 else math.nan


def _reversals(rows: TrialRows, mask: NDArray[np.bool_]) -> int:
    s = np.sign(rows.qd[mask])
    return int(np.count_nonzero(s[1:] != s[:-1]))


def _check_motion(trial: BenchTrial) -> None:
    if trial.angle is not None:
        span = float(np.ptp(trial.angle))
        if span == 0.0:
            raise DataError(
                f"trial '{trial.name}' ({trial.path}): no motion, the angle "
                f"({trial.columns.get('angle')}) is constant; is it the right column?"
            )
    elif trial.velocity is not None and not np.any(trial.velocity != 0):
        raise DataError(f"trial '{trial.name}' ({trial.path}): no motion, velocity is zero")


def _pooled_dead_zone(rows: Sequence[TrialRows]) -> float:
    speeds = np.concatenate([np.abs(r.qd[~r.edge]) for r in rows])
    return 0.02 * float(np.percentile(speeds, 99))


def fit_transmission(
    trials: Sequence[BenchTrial],
    *,
    ki: float,
    joint: str = "joint",
    options: FitOptions | None = None,
) -> TransmissionFit:
    """Identify J, C, B (Eq. 12) of one joint from one or more bench trials.

    Args:
        trials: The trials (see :func:`toeid.bench.read_bench_log`), all in the same
            current unit.
        ki: Torque constant Ki = motor torque constant × gear ratio, in
            [N·m per current unit] (τ = Ki·I).
        joint: Joint name for the result.
        options: Filter, dead zone and model options.

    Returns:
        Per-trial and pooled fits with statistics, validation and warnings.

    Raises:
        ParameterError: Bad Ki or options, mixed current units.
        DataError: A trial does not move, or is too short for the filter.
        IdentificationError: Too few usable samples, or a regressor column is zero.
    """
    opts = options or FitOptions()
    if not ki > 0 or not math.isfinite(ki):
        raise ParameterError(f"--ki must be a positive number [N·m per current unit], got {ki}")
    if not trials:
        raise DataError("no trials to fit; pass at least one bench log")
    units = {t.current_unit for t in trials}
    if len(units) > 1:
        raise ParameterError(
            "trials mix currents in amperes and raw driver units; pass --current-unit"
        )
    names = [t.name for t in trials]
    if len(set(names)) != len(names):
        raise DataError(f"two trials have the same name: {names}; rename a log")
    for trial in trials:
        _check_motion(trial)

    cutoff = opts.cutoff if opts.cutoff is not None else auto_cutoff(list(trials))
    rows = [build_rows(t, cutoff=cutoff, kind=opts.filter) for t in trials]
    dead_zone = opts.dead_zone if opts.dead_zone is not None else _pooled_dead_zone(rows)
    parts, masks = _parts(rows, dead_zone, opts)
    param_names = opts.param_names()
    warnings: list[str] = []

    for trial, r in zip(trials, rows, strict=True):
        if not np.any(np.abs(r.qd[~r.edge]) > dead_zone):
            raise DataError(
                f"trial '{trial.name}': no motion beyond the {dead_zone:.3g} rad/s dead zone "
                f"(peak speed {np.max(np.abs(r.qd)):.3g} rad/s); lower --dead-zone or check "
                "the angle column and its unit"
            )

    trial_fits: list[TrialFit] = []
    for trial, r, m, part in zip(trials, rows, masks, parts, strict=True):
        try:
            sol = _solve_parts([part], param_names)
        except IdentificationError as err:
            raise IdentificationError(f"trial '{trial.name}': {err}") from err
        trial_fits.append(
            TrialFit(
                name=trial.name,
                params=dict(zip(param_names, sol.params.tolist(), strict=True)),
                sd=dict(zip(param_names, sol.sd.tolist(), strict=True)),
                nrmse=sol.nrmse,
                rho1=_lag1(sol.residuals[0]),
                samples=int(m.sum()),
                kept=float(m.sum() / max(1, (~r.edge).sum())),
                reversals=_reversals(r, m),
                duration=trial.duration,
                path=trial.path,
                sha256=trial.sha256,
                columns=dict(trial.columns),
                dropped_rows=trial.dropped_rows,
                correlation=_correlations(sol.cov, param_names),
            )
        )

    pooled = _solve_parts(parts, param_names)
    pooled_params = dict(zip(param_names, pooled.params.tolist(), strict=True))
    pooled_sd = dict(zip(param_names, pooled.sd.tolist(), strict=True))
    correlation = _correlations(pooled.cov, param_names)
    rho_pooled = float(np.nanmedian([_lag1(r) for r in pooled.residuals]))

    spread: dict[str, ParameterSpread] = {}
    if len(trials) >= 2:
        values = np.array([[tf.params[n] for n in param_names] for tf in trial_fits])
        sds = np.array([[tf.sd[n] for n in param_names] for tf in trial_fits])
        for k, n in enumerate(param_names):
            sd = float(np.std(values[:, k], ddof=1))
            cov_sd = float(np.median(sds[:, k]))
            spread[n] = ParameterSpread(
                mean=float(np.mean(values[:, k])),
                sd=sd,
                sd_population=float(np.std(values[:, k], ddof=0)),
                consistency=consistency(float(np.mean(values[:, k])), sd),
                covariance_sd=cov_sd,
                ratio=sd / cov_sd if cov_sd > 0 else math.inf,
            )

    loto: dict[str, float] = {}
    if len(trials) >= 2:
        for k, held_out in enumerate(parts):
            sol = _solve_parts([p for i, p in enumerate(parts) if i != k], param_names)
            resid = held_out.y - held_out.a @ sol.params
            rms = float(np.sqrt(np.mean(held_out.y**2)))
            loto[trials[k].name] = float(np.sqrt(np.mean(resid**2))) / rms if rms > 0 else math.nan

    if opts.headline == "mean" and spread:
        headline_params = {n: spread[n].mean for n in param_names}
    else:
        headline_params = dict(pooled_params)
    headline: Literal["pooled", "mean"] = "mean" if opts.headline == "mean" and spread else "pooled"

    sensitivity: list[SensitivityRow] = []
    if opts.sensitivity:
        sensitivity = _sensitivity(
            trials, rows, opts, cutoff=cutoff, dead_zone=dead_zone, base=pooled_params
        )

    kept = float(sum(int(m.sum()) for m in masks) / sum(int((~r.edge).sum()) for r in rows))
    warnings += _warnings(
        trials=trial_fits,
        spread=spread,
        pooled=pooled,
        pooled_params=pooled_params,
        correlation=correlation,
        rows=rows,
        dead_zone=dead_zone,
        kept=kept,
        sensitivity=sensitivity,
    )
    for trial in trials:
        warnings += [w for w in trial.warnings if w not in warnings]
    for w in warnings:
        log.info(w)  # also in the result and its summary; logged for library callers

    return TransmissionFit(
        joint=joint,
        torque_constant=float(ki),
        current_unit=trials[0].current_unit,
        headline=headline,
        params=headline_params,
        pooled=pooled_params,
        pooled_sd=pooled_sd,
        pooled_nrmse=pooled.nrmse,
        pooled_rho1=rho_pooled,
        correlation=correlation,
        condition_number=pooled.condition,
        trials=tuple(trial_fits),
        spread=spread,
        loto_nrmse=loto,
        sensitivity=tuple(sensitivity),
        cutoff=float(cutoff),
        cutoff_auto=opts.cutoff is None,
        filter=opts.filter,
        dead_zone=float(dead_zone),
        dead_zone_auto=opts.dead_zone is None,
        kept=kept,
        warnings=tuple(warnings),
    )


def _correlations(cov: NDArray[np.float64], names: Sequence[str]) -> dict[str, float]:
    d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    corr = cov / np.outer(d, d)
    out: dict[str, float] = {}
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            out[f"{names[i]}~{names[j]}"] = float(corr[i, j])
    return out


def _sensitivity(
    trials: Sequence[BenchTrial],
    rows: Sequence[TrialRows],
    opts: FitOptions,
    *,
    cutoff: float,
    dead_zone: float,
    base: dict[str, float],
) -> list[SensitivityRow]:
    names = opts.param_names()
    nyquist = min(0.5 / r.dt for r in rows)

    def row(fc: float, dz: float, rr: Sequence[TrialRows]) -> SensitivityRow | None:
        try:
            sol = _solve_parts(_parts(rr, dz, opts)[0], names)
        except IdentificationError:
            return None
        params = dict(zip(names, sol.params.tolist(), strict=True))
        change = {
            n: 100.0 * (params[n] - base[n]) / abs(base[n]) if base[n] != 0 else math.nan
            for n in names
        }
        return SensitivityRow(cutoff=fc, dead_zone=dz, params=params, change=change)

    out: list[SensitivityRow | None] = [row(cutoff, dead_zone, rows)]
    for f in CUTOFF_FACTORS:
        fc = cutoff * f
        if fc >= 0.8 * nyquist:
            continue
        try:
            # One cut-off at a time, so only one extra set of filtered rows is alive.
            refiltered = [build_rows(t, cutoff=fc, kind=opts.filter) for t in trials]
        except (DataError, ParameterError):
            continue
        out.append(row(fc, dead_zone, refiltered))
        del refiltered
    by_cutoff = sorted((r for r in out if r is not None), key=lambda r: r.cutoff)
    zones = [row(cutoff, dead_zone * f, rows) for f in DEAD_ZONE_FACTORS if dead_zone > 0 or f == 0]
    return by_cutoff + [r for r in zones if r is not None]


def _warnings(
    *,
    trials: Sequence[TrialFit],
    spread: dict[str, ParameterSpread],
    pooled: _Solution,
    pooled_params: dict[str, float],
    correlation: dict[str, float],
    rows: Sequence[TrialRows],
    dead_zone: float,
    kept: float,
    sensitivity: Sequence[SensitivityRow],
) -> list[str]:
    out: list[str] = []
    big = {n: s.ratio for n, s in spread.items() if s.ratio > SPREAD_RATIO_WARN}
    if big:
        rho = float(np.nanmedian([t.rho1 for t in trials]))
        out.append(
            "trial-to-trial sd is "
            + ", ".join(f"{r:.0f}× ({n})" for n, r in big.items())
            + f" the covariance sd of one fit; residuals are correlated (lag-1 "
            f"autocorrelation {rho:.2f}), so the covariance sd understates the uncertainty: "
            "quote the spread over trials"
        )
    if pooled.condition > CONDITION_WARN:
        out.append(
            f"poor excitation: regressor condition number {pooled.condition:.3g} "
            f"(> {CONDITION_WARN:g}); add motion with more acceleration and speed variety"
        )
    few = [t.name for t in trials if t.reversals < 2]
    if few:
        out.append(
            f"poor excitation: fewer than 2 velocity reversals in {len(few)} trial(s) "
            f"({', '.join(few[:3])}{', …' if len(few) > 3 else ''}); B is then hard to "
            "tell from an offset"
        )
    p95 = float(np.percentile(np.concatenate([np.abs(r.qd[~r.edge]) for r in rows]), 95))
    if dead_zone > 0 and (p95 < 3.0 * dead_zone or kept < 0.3):
        out.append(
            f"poor excitation: velocity barely leaves the {dead_zone:.3g} rad/s dead zone "
            f"(95th percentile speed {p95:.3g} rad/s, {100 * kept:.0f} % of samples kept)"
        )
    jc = correlation.get("J~C", 0.0)
    rel_j = pooled.sd[0] / abs(pooled.params[0]) if pooled.params[0] != 0 else math.inf
    if abs(jc) > SEPARATION_WARN or rel_j > 0.3 or pooled_params["J"] <= 0:
        out.append(
            f"the data cannot separate J from C (estimate correlation {jc:+.3f}, J = "
            f"{pooled_params['J']:.3g} ± {pooled.sd[0]:.2g}); excite with changing "
            "accelerations (e.g. sine sweeps), not constant-acceleration ramps"
        )
    for n in ("C", "B", "B+", "B-"):
        if n in pooled_params and pooled_params[n] < 0:
            out.append(f"{n} = {pooled_params[n]:.3g} < 0 is not physical; check the signs")
    cb = [t.name for t in trials if abs(t.correlation.get("C~B", 0.0)) > CB_SEPARATION_WARN]
    if len(trials) > 1 and len(cb) == len(trials):
        out.append(
            "no single trial separates C from B (each holds too narrow a speed range, "
            f"|C~B estimate correlation| > {CB_SEPARATION_WARN}); the pooled fit does, so "
            "use the pooled headline values"
        )
    moves = [(n, max(abs(r.change[n]) for r in sensitivity)) for n in pooled_params if sensitivity]
    fragile = [(n, v) for n, v in moves if v > 10.0]
    if fragile:
        out.append(
            "the result depends on the filter / dead-zone choice: "
            + ", ".join(f"{n} moves up to {v:.0f} %" for n, v in fragile)
            + " over the sensitivity table"
        )
    return out
