"""Least-squares identification of Eq. 12, I = J·θ̈ + C·θ̇ + B·sgn(θ̇), from bench trials.

Each trial is fitted on its own and all trials together (pooled). The pooled fit
separates C from B even when each trial holds a single plateau speed; the spread of
the per-trial fits is what the paper's Table III reports. Because residuals of real
bench logs are strongly autocorrelated, the covariance σ²(AᵀA)⁻¹ understates the
trial-to-trial spread; both are reported and compared.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from toeid.bench.diagnostics import fit_warnings
from toeid.bench.logs import BenchTrial
from toeid.bench.lsq import Part, Solution, correlations, lag1, part_of, solve_parts
from toeid.bench.results import (
    ParameterSpread,
    SensitivityRow,
    TransmissionFit,
    TrialFit,
    consistency,
)
from toeid.bench.signals import (
    FilterKind,
    TrialRows,
    UniformTrial,
    auto_cutoff,
    build_rows,
    resample_trial,
)
from toeid.errors import DataError, IdentificationError, ParameterError

__all__ = ["FitOptions", "fit_transmission"]

log = logging.getLogger(__name__)

CUTOFF_FACTORS = (0.5, 0.7, 1.4, 2.0)
# An angle whose whole span is at most this many of its smallest steps is jitter.
JITTER_STEPS = 10
# Beyond these the fit is not written (see TransmissionFit.problems).
NRMSE_FAIL = 0.9
J_RELATIVE_SD_FAIL = 0.5
CONDITION_FAIL = 1e4
# A same-sign residual in both directions above this fraction of B is reported.
OFFSET_WARN = 0.05
DEAD_ZONE_FACTORS = (0.0, 0.5, 2.0, 4.0)
# Instrumental variables: the instruments are the regressor filtered at this × cut-off.
IV_CUTOFF_RATIO = 0.5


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
        estimator: ``iv`` (instrumental variables: the regressor filtered at half the
            cut-off as instruments, which removes the downward bias of J from noise in θ̈
            at higher cut-offs) or ``ols`` (least squares).
    """

    cutoff: float | None = None
    filter: FilterKind = "butter"
    dead_zone: float | None = None
    asymmetric: bool = False
    offset: bool = False
    headline: Literal["pooled", "mean"] = "pooled"
    sensitivity: bool = True
    estimator: Literal["ols", "iv"] = "iv"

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
        if self.estimator not in ("ols", "iv"):
            raise ParameterError(f"--estimator must be ols or iv, got {self.estimator!r}")
        if self.headline not in ("pooled", "mean"):
            raise ParameterError(f"--headline must be pooled or mean, got {self.headline!r}")

    def param_names(self) -> list[str]:
        """Parameter names in regressor-column order."""
        names = ["J", "C"] + (["B+", "B-"] if self.asymmetric else ["B"])
        return names + (["I0"] if self.offset else [])


def _columns(rows: TrialRows, options: FitOptions) -> list[NDArray[np.float64]]:
    """Regressor columns of Eq. 12 in parameter order (see FitOptions.param_names)."""
    cols = [rows.qdd, rows.qd]
    cols += [rows.sign_pos, -rows.sign_neg] if options.asymmetric else [rows.sign]
    if options.offset:
        cols.append(np.ones_like(rows.qd))
    return cols


def _mask(rows: TrialRows, dead_zone: float) -> NDArray[np.bool_]:
    return (np.abs(rows.qd) >= dead_zone) & ~rows.edge


def _parts(
    rows: Sequence[TrialRows],
    dead_zone: float,
    options: FitOptions,
    instruments: Sequence[TrialRows] | None = None,
) -> tuple[list[Part], list[NDArray[np.bool_]]]:
    masks = [_mask(r, dead_zone) for r in rows]
    if instruments is None:
        parts = [
            part_of(np.stack([c[m] for c in _columns(r, options)]), r.current[m])
            for r, m in zip(rows, masks, strict=True)
        ]
        return parts, masks
    masks = [m & ~z.edge for m, z in zip(masks, instruments, strict=True)]
    parts = [
        part_of(
            np.stack([c[m] for c in _columns(r, options)]),
            r.current[m],
            np.stack([c[m] for c in _columns(z, options)]),
        )
        for r, z, m in zip(rows, instruments, masks, strict=True)
    ]
    return parts, masks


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
        steps = np.abs(np.diff(trial.angle))
        resolution = float(np.min(steps[steps > 0]))
        if span <= JITTER_STEPS * resolution:
            raise DataError(
                f"trial '{trial.name}' ({trial.path}): no motion, the angle "
                f"({trial.columns.get('angle')}) only jitters over {span / resolution:.0f} "
                f"encoder step(s) ({span:.3g} rad); that joint does not move: choose the "
                "angle column of the joint that moves"
            )
    elif trial.velocity is not None and not np.any(trial.velocity != 0):
        raise DataError(f"trial '{trial.name}' ({trial.path}): no motion, velocity is zero")


def _unique_names(trials: Sequence[BenchTrial]) -> list[BenchTrial]:
    """Trials named by file stem; logs of the same name in other folders get the folder."""
    out = list(trials)
    seen: dict[tuple[str, str], str] = {}
    for t in out:
        key = (t.name, t.path)
        if key in seen:
            raise DataError(f"the same log is given twice: {t.path} (trial '{t.name}')")
        seen[key] = t.path
    names = [t.name for t in out]
    for k, t in enumerate(out):
        if names.count(t.name) > 1:
            out[k] = dataclasses.replace(t, name=f"{Path(t.path).parent.name}/{t.name}")
    names = [t.name for t in out]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        paths = ", ".join(t.path for t in out if t.name == clash[0])
        raise DataError(f"several trials are named {clash[0]!r} (from {paths}); rename the logs")
    return out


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
        raw = [t.name for t in trials if t.current_unit == "raw"]
        amps = [t.name for t in trials if t.current_unit == "A"]
        raise ParameterError(
            f"trials mix currents in raw driver units ({', '.join(raw[:3])}) and amperes "
            f"({', '.join(amps[:3])}); pass --current-unit raw or A for all of them"
        )
    trials = _unique_names(trials)
    for trial in trials:
        _check_motion(trial)

    uniform = [resample_trial(t) for t in trials]
    cutoff = opts.cutoff if opts.cutoff is not None else auto_cutoff(uniform)
    rows = [build_rows(u, cutoff=cutoff, kind=opts.filter) for u in uniform]
    zrows = None
    if opts.estimator == "iv":
        zcut = IV_CUTOFF_RATIO * cutoff
        zrows = [build_rows(u, cutoff=zcut, kind=opts.filter) for u in uniform]
    gap_notes = []
    for u in uniform:
        gaps = u.long_gaps(cutoff)
        if gaps:
            start, end = max(gaps, key=lambda g: g[1] - g[0])
            gap_notes.append(
                f"trial '{u.name}': {len(gaps)} gap(s) in the timestamps (longest "
                f"{end - start:.3g} s from t = {start:.6g} s); the samples across them are "
                "left out of the fit"
            )
    dead_zone = opts.dead_zone if opts.dead_zone is not None else _pooled_dead_zone(rows)
    parts, masks = _parts(rows, dead_zone, opts, zrows)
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
            sol = solve_parts([part], param_names)
        except IdentificationError as err:
            raise IdentificationError(f"trial '{trial.name}': {err}") from err
        trial_fits.append(
            TrialFit(
                name=trial.name,
                params=dict(zip(param_names, sol.params.tolist(), strict=True)),
                sd=dict(zip(param_names, sol.sd.tolist(), strict=True)),
                nrmse=sol.nrmse,
                rho1=lag1(sol.residuals[0]),
                samples=int(m.sum()),
                kept=float(m.sum() / max(1, (~r.edge).sum())),
                reversals=_reversals(r, m),
                duration=trial.duration,
                path=trial.path,
                sha256=trial.sha256,
                columns=dict(trial.columns),
                dropped_rows=trial.dropped_rows,
                correlation=correlations(sol.cov, param_names),
            )
        )

    pooled = solve_parts(parts, param_names)
    pooled_params = dict(zip(param_names, pooled.params.tolist(), strict=True))
    pooled_sd = dict(zip(param_names, pooled.sd.tolist(), strict=True))
    correlation = correlations(pooled.cov, param_names)
    rho_pooled = float(np.nanmedian([lag1(r) for r in pooled.residuals]))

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
            sol = solve_parts([p for i, p in enumerate(parts) if i != k], param_names)
            resid = held_out.y - held_out.predict(sol.params)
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
            uniform, rows, opts, cutoff=cutoff, dead_zone=dead_zone, base=pooled_params, zrows=zrows
        )

    kept = float(sum(int(m.sum()) for m in masks) / sum(int((~r.edge).sum()) for r in rows))
    warnings += fit_warnings(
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
    warnings += _offset_warning(parts, pooled, pooled_params, opts, trials[0].current_unit)
    warnings += gap_notes
    for trial in trials:
        warnings += [w for w in trial.warnings if w not in warnings]
    for w in warnings:
        log.info(w)  # also in the result and its summary; logged for library callers
    problems = _problems(trials, pooled, pooled_params, correlation)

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
        estimator=opts.estimator,
        instrument_cutoff=IV_CUTOFF_RATIO * float(cutoff) if zrows is not None else None,
        filter=opts.filter,
        dead_zone=float(dead_zone),
        dead_zone_auto=opts.dead_zone is None,
        kept=kept,
        warnings=tuple(warnings),
        problems=tuple(problems),
    )


def _offset_warning(
    parts: Sequence[Part],
    pooled: Solution,
    params: dict[str, float],
    opts: FitOptions,
    unit: str,
) -> list[str]:
    """A residual of one sign in both directions: asymmetric Coulomb friction or an offset.

    With B+ ≠ B− (or a current offset I0) the symmetric model leaves
    I0 = (B+ − B−)/2 in the residual whichever way the joint turns.
    """
    if opts.asymmetric or opts.offset:
        return []
    res = np.concatenate(pooled.residuals)
    sign = np.concatenate([p.cols[2] for p in parts])
    pos, neg = res[sign > 0.5], res[sign < -0.5]
    if pos.size == 0 or neg.size == 0:
        return []
    mp, mn, b = float(pos.mean()), float(neg.mean()), abs(params["B"])
    i0 = 0.5 * (mp + mn)
    if mp * mn <= 0 or abs(i0) < OFFSET_WARN * b:
        return []
    return [
        f"the residual current averages {mp:+.3g} {unit} for θ̇ > 0 and {mn:+.3g} {unit} for "
        f"θ̇ < 0 ({100 * abs(i0) / b:.0f} % of B): the Coulomb friction is asymmetric "
        f"(B+ − B− ≈ {2 * i0:.3g} {unit}) or the current has an offset; refit with "
        "--asymmetric (or --offset)"
    ]


def _problems(
    trials: Sequence[BenchTrial],
    pooled: Solution,
    params: dict[str, float],
    correlation: dict[str, float],
) -> list[str]:
    """Reasons the pooled fit identifies nothing trustworthy (then it is not written)."""
    out: list[str] = []
    if pooled.nrmse > NRMSE_FAIL:
        cols = trials[0].columns
        motion = cols.get("angle") or cols.get("velocity")
        out.append(
            f"the model explains almost none of the current (pooled NRMSE "
            f"{100 * pooled.nrmse:.1f} %): is the current column ({cols.get('current')}) the "
            f"current of the joint whose motion is {motion}?"
        )
    j, sd_j = params["J"], float(pooled.sd[0])
    if j <= 0 or sd_j > J_RELATIVE_SD_FAIL * abs(j):
        out.append(
            f"J is not identifiable from these logs (J = {j:.3g} ± {sd_j:.2g}, covariance "
            "sd): the motion has too little acceleration that speed does not explain "
            "(constant-speed or constant-acceleration moves); log sine sweeps or speed steps"
        )
    if pooled.condition > CONDITION_FAIL:
        pair, r = max(correlation.items(), key=lambda kv: abs(kv[1]))
        out.append(
            f"the regressor columns are nearly collinear (condition number "
            f"{pooled.condition:.3g}, {pair} correlation {r:+.4f}): the motion cannot tell "
            "these parameters apart; log a wider range of speeds and accelerations"
        )
    return out


def _sensitivity(
    trials: Sequence[UniformTrial],
    rows: Sequence[TrialRows],
    opts: FitOptions,
    *,
    cutoff: float,
    dead_zone: float,
    base: dict[str, float],
    zrows: Sequence[TrialRows] | None,
) -> list[SensitivityRow]:
    names = opts.param_names()
    nyquist = min(0.5 / r.dt for r in rows)

    def row(fc: float, dz: float, rr: Sequence[TrialRows]) -> SensitivityRow | None:
        try:
            sol = solve_parts(_parts(rr, dz, opts, zrows)[0], names)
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
