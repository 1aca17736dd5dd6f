"""Least-squares identification of Eq. 12, I = J·θ̈ + C·θ̇ + B·sgn(θ̇), from bench trials.

Each trial is fitted on its own and all trials together (pooled). The pooled fit
separates C from B even when each trial holds a single plateau speed; the spread of
the per-trial fits is what the paper's Table III reports. Because residuals of real
bench logs are strongly autocorrelated, the covariance σ²(AᵀA)⁻¹ understates the
trial-to-trial spread; both are reported and compared.
"""

from __future__ import annotations

import itertools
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
    residual: NDArray[np.float64]
    rms_current: float
    condition: float


def _design(rows: TrialRows, options: FitOptions) -> NDArray[np.float64]:
    cols = [rows.qdd, rows.qd]
    cols += [rows.sign_pos, -rows.sign_neg] if options.asymmetric else [rows.sign]
    if options.offset:
        cols.append(np.ones_like(rows.qd))
    return np.column_stack(cols)


def _mask(rows: TrialRows, dead_zone: float) -> NDArray[np.bool_]:
    return (np.abs(rows.qd) >= dead_zone) & ~rows.edge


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
        residuals (n,), and the condition number of ``a`` with unit-norm columns.

    Raises:
        IdentificationError: Fewer rows than parameters, or an all-zero column.
    """
    n, p = a.shape
    if n <= p:
        raise IdentificationError(
            f"only {n} usable samples for {p} parameters; log more motion or lower --dead-zone"
        )
    norms = np.linalg.norm(a, axis=0)
    if np.any(norms == 0):
        bad = names[int(np.flatnonzero(norms == 0)[0])]
        raise IdentificationError(
            f"the regressor column of {bad} is zero: the motion does not excite it"
        )
    scaled = a / norms
    x, *_ = np.linalg.lstsq(scaled, y, rcond=None)
    params = x / norms
    residual = y - a @ params
    sigma2 = float(residual @ residual) / (n - p)
    try:
        inv = np.linalg.inv(scaled.T @ scaled)
    except np.linalg.LinAlgError:
        inv = np.full((p, p), np.inf)
    cov = sigma2 * inv / np.outer(norms, norms)
    condition = float(np.linalg.cond(scaled))
    return params, cov, residual, condition


def _solve(
    rows: Sequence[TrialRows], masks: Sequence[NDArray[np.bool_]], options: FitOptions
) -> _Solution:
    a = np.concatenate([_design(r, options)[m] for r, m in zip(rows, masks, strict=True)])
    y = np.concatenate([r.current[m] for r, m in zip(rows, masks, strict=True)])
    params, cov, residual, condition = solve_rows(a, y, options.param_names())
    return _Solution(
        params=params,
        sd=np.sqrt(np.clip(np.diag(cov), 0, None)),
        cov=cov,
        residual=residual,
        rms_current=float(np.sqrt(np.mean(y**2))),
        condition=condition,
    )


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
    masks = [_mask(r, dead_zone) for r in rows]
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
    trial_solutions: list[_Solution] = []
    for trial, r, m in zip(trials, rows, masks, strict=True):
        try:
            sol = _solve([r], [m], opts)
        except IdentificationError as err:
            raise IdentificationError(f"trial '{trial.name}': {err}") from err
        trial_solutions.append(sol)
        trial_fits.append(
            TrialFit(
                name=trial.name,
                params=dict(zip(param_names, sol.params.tolist(), strict=True)),
                sd=dict(zip(param_names, sol.sd.tolist(), strict=True)),
                nrmse=_nrmse(sol),
                rho1=_lag1(sol.residual),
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

    pooled = _solve(rows, masks, opts)
    pooled_params = dict(zip(param_names, pooled.params.tolist(), strict=True))
    pooled_sd = dict(zip(param_names, pooled.sd.tolist(), strict=True))
    correlation = _correlations(pooled.cov, param_names)
    offsets = np.cumsum([0] + [int(m.sum()) for m in masks])
    rho_pooled = float(
        np.nanmedian([_lag1(pooled.residual[a:b]) for a, b in itertools.pairwise(offsets)])
    )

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
        for k, (r, m) in enumerate(zip(rows, masks, strict=True)):
            others = [i for i in range(len(rows)) if i != k]
            sol = _solve([rows[i] for i in others], [masks[i] for i in others], opts)
            a = _design(r, opts)[m]
            resid = r.current[m] - a @ sol.params
            rms = float(np.sqrt(np.mean(r.current[m] ** 2)))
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
        pooled_nrmse=_nrmse(pooled),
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


def _nrmse(sol: _Solution) -> float:
    rms = float(np.sqrt(np.mean(sol.residual**2)))
    return rms / sol.rms_current if sol.rms_current > 0 else math.nan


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
    settings: list[tuple[float, float, Sequence[TrialRows]]] = []
    for f in CUTOFF_FACTORS:
        fc = cutoff * f
        if fc >= 0.8 * nyquist:
            continue
        try:
            settings.append(
                (fc, dead_zone, [build_rows(t, cutoff=fc, kind=opts.filter) for t in trials])
            )
        except (DataError, ParameterError):
            continue
    settings.insert(
        sum(1 for f in CUTOFF_FACTORS if f < 1 and cutoff * f < 0.8 * nyquist),
        (cutoff, dead_zone, rows),
    )
    settings += [
        (cutoff, dead_zone * f, rows) for f in DEAD_ZONE_FACTORS if dead_zone > 0 or f == 0.0
    ]
    out: list[SensitivityRow] = []
    seen: set[tuple[float, float]] = set()
    for fc, dz, rr in settings:
        if (fc, dz) in seen:
            continue
        seen.add((fc, dz))
        try:
            sol = _solve(rr, [_mask(r, dz) for r in rr], opts)
        except IdentificationError:
            continue
        params = dict(zip(names, sol.params.tolist(), strict=True))
        change = {
            n: 100.0 * (params[n] - base[n]) / abs(base[n]) if base[n] != 0 else math.nan
            for n in names
        }
        out.append(SensitivityRow(cutoff=fc, dead_zone=dz, params=params, change=change))
    return out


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
