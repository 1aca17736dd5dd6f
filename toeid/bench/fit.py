"""Identification of Eq. 12, I = J·θ̈ + C·θ̇ + B·sgn(θ̇), from bench trials (IV or OLS).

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
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from toeid.bench.diagnostics import fit_problems, fit_warnings, offset_warning
from toeid.bench.logs import BenchTrial
from toeid.bench.lsq import Solution, correlations, lag1, solve_parts
from toeid.bench.options import IV_CUTOFF_RATIO, FitOptions
from toeid.bench.regressor import auto_dead_zone, count_reversals, make_parts
from toeid.bench.results import (
    ParameterSpread,
    SensitivityRow,
    TransmissionFit,
    TrialFit,
    consistency,
)
from toeid.bench.sensitivity import sensitivity_table
from toeid.bench.signals import TrialRows, auto_cutoff, build_rows, resample_trial
from toeid.errors import DataError, IdentificationError, ParameterError
from toeid.params.transmission import check_joint_name

__all__ = ["FitOptions", "fit_transmission"]  # FitOptions re-exported from options.py

log = logging.getLogger(__name__)

# An angle whose whole span is at most this many of its smallest steps is jitter.
JITTER_STEPS = 10
# Fewest samples of a trial: fewer cannot tell motion from jitter, nor hold a swing.
MIN_SAMPLES = 5 * JITTER_STEPS


def _check_motion(trial: BenchTrial) -> None:
    n = trial.t.size
    if n < MIN_SAMPLES:
        raise DataError(
            f"trial '{trial.name}' ({trial.path}) has {n} samples over {trial.duration:.3g} s; "
            f"a fit needs at least {MIN_SAMPLES}, over swings of the joint both ways: log "
            "longer"
        )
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
    contents: dict[tuple[str, str], str] = {}  # (SHA-256, trial in its file) → path
    for t in out:
        key = (t.name, t.path)
        if key in seen:
            raise DataError(f"the same log is given twice: {t.path} (trial '{t.name}')")
        seen[key] = t.path
        stem = Path(t.path).stem
        content = (t.sha256, t.name[len(stem) :] if t.name.startswith(stem) else t.name)
        if t.sha256 and content in contents:
            raise DataError(
                f"{contents[content]} and {t.path} hold the same bytes (SHA-256 "
                f"{t.sha256[:12]}…): a copy is not an independent trial (it shrinks the spread "
                "over trials and the pooled sd); give each log once"
            )
        contents[content] = t.path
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


def _trial_fit(
    trial: BenchTrial,
    r: TrialRows,
    m: NDArray[np.bool_],
    names: list[str],
    sol: Solution | None,
) -> TrialFit:
    """One trial's fit; ``sol=None`` when its own C and B are not separable (NaN values)."""
    if sol is None:
        params = sd = dict.fromkeys(names, math.nan)
        nrmse = rho1 = math.nan
        corr: dict[str, float] = {}
    else:
        params = dict(zip(names, sol.params.tolist(), strict=True))
        sd = dict(zip(names, sol.sd.tolist(), strict=True))
        nrmse, rho1 = sol.nrmse, lag1(sol.residuals[0])
        corr = correlations(sol.cov, names)
    return TrialFit(
        name=trial.name,
        params=dict(params),
        sd=dict(sd),
        nrmse=nrmse,
        rho1=rho1,
        samples=int(m.sum()),
        kept=float(m.sum() / max(1, (~r.edge).sum())),
        reversals=count_reversals(r, m),
        duration=trial.duration,
        path=trial.path,
        sha256=trial.sha256,
        columns=dict(trial.columns),
        dropped_rows=trial.dropped_rows,
        correlation=corr,
    )


def check_ki(ki: float) -> None:
    """Refuse a torque constant Ki that is not a positive finite number.

    Raises:
        ParameterError: Ki ≤ 0, NaN or infinite.
    """
    if not ki > 0 or not math.isfinite(ki):
        raise ParameterError(
            f"ki must be a positive number [N·m per current unit], got {ki}", key="ki"
        )


def _check_torque_trials(trials: Sequence[BenchTrial], ki: float) -> None:
    """Refuse a torque logged as the current unless Ki = 1 and every trial logs one."""
    torques = [t for t in trials if t.current_is_torque]
    if not torques:
        return
    first = torques[0]
    where = f"{first.path}: trial '{first.name}': the current column ({first.columns['current']})"
    if ki != 1:
        raise ParameterError(
            f"{where} is a torque column: pass ki=1 (τ = Ki·I with the torque as I), got ki={ki:g}",
            key="ki",
        )
    if len(torques) < len(trials):
        other = next(t for t in trials if not t.current_is_torque)
        raise ParameterError(
            f"{where} is a torque column and trial '{other.name}' logs a current; with "
            "ki=1 fit the trials that log a torque on their own",
            key="ki",
        )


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
        options: Filter, dead zone and model options; ``options.inertia`` fixes J so
            only the friction is fitted (constant-speed tests: the pooled fit separates
            C from B across trials at different plateau speeds).

    Returns:
        Per-trial and pooled fits with statistics, validation and warnings.

    Raises:
        ParameterError: Bad Ki or options, mixed current units, a torque logged as the
            current with Ki ≠ 1 or beside trials that log a current.
        DataError: A trial does not move, or is too short for the filter.
        IdentificationError: Too few usable samples, or a regressor column is zero.
    """
    opts = options or FitOptions()
    check_joint_name(joint)
    check_ki(ki)
    if not trials:
        raise DataError("no trials to fit; pass at least one bench log")
    units = {t.current_unit for t in trials}
    if len(units) > 1:
        raw = [t.name for t in trials if t.current_unit == "raw"]
        amps = [t.name for t in trials if t.current_unit == "A"]
        raise ParameterError(
            f"trials mix currents in raw driver units ({', '.join(raw[:3])}) and amperes "
            f"({', '.join(amps[:3])}); pass current_unit='raw' or current_unit='A' for all of them"
        )
    _check_torque_trials(trials, ki)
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
    dead_zone = opts.dead_zone if opts.dead_zone is not None else auto_dead_zone(rows)
    parts, masks = make_parts(rows, dead_zone, opts, zrows)
    param_names = opts.param_names()
    warnings: list[str] = []

    for trial, r in zip(trials, rows, strict=True):
        if not np.any(np.abs(r.qd[~r.edge]) > dead_zone):
            raise DataError(
                f"trial '{trial.name}': no motion beyond the {dead_zone:.3g} rad/s dead zone "
                f"(peak speed {np.max(np.abs(r.qd)):.3g} rad/s); lower dead_zone or check "
                "the angle column and its unit"
            )

    trial_fits: list[TrialFit] = []
    single_speed: list[str] = []
    for trial, r, m, part in zip(trials, rows, masks, parts, strict=True):
        try:
            sol = solve_parts([part], param_names)
        except IdentificationError as err:
            if opts.inertia is None or len(trials) < 2:
                raise IdentificationError(f"trial '{trial.name}': {err}") from err
            # J fixed, one plateau speed in this trial: C and B only separate across trials.
            single_speed.append(trial.name)
            trial_fits.append(_trial_fit(trial, r, m, param_names, None))
            continue
        trial_fits.append(_trial_fit(trial, r, m, param_names, sol))

    pooled = solve_parts(parts, param_names)
    pooled_params = dict(zip(param_names, pooled.params.tolist(), strict=True))
    pooled_sd = dict(zip(param_names, pooled.sd.tolist(), strict=True))
    correlation = correlations(pooled.cov, param_names)
    rho_pooled = float(np.nanmedian([lag1(r) for r in pooled.residuals]))

    spread: dict[str, ParameterSpread] = {}
    separated = [tf for tf in trial_fits if tf.name not in single_speed]
    if len(separated) >= 2:
        values = np.array([[tf.params[n] for n in param_names] for tf in separated])
        sds = np.array([[tf.sd[n] for n in param_names] for tf in separated])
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
            try:
                sol = solve_parts([p for i, p in enumerate(parts) if i != k], param_names)
            except IdentificationError:
                loto[trials[k].name] = math.nan  # the other trials alone identify nothing
                continue
            resid = held_out.y - held_out.predict(sol.params)
            rms = float(np.sqrt(np.mean(held_out.y**2)))
            loto[trials[k].name] = float(np.sqrt(np.mean(resid**2))) / rms if rms > 0 else math.nan

    if opts.headline == "mean" and spread:
        headline_params = {n: spread[n].mean for n in param_names}
    else:
        headline_params = dict(pooled_params)
    if opts.inertia is not None:
        headline_params = {"J": float(opts.inertia), **headline_params}
    headline: Literal["pooled", "mean"] = "mean" if opts.headline == "mean" and spread else "pooled"

    sensitivity: list[SensitivityRow] = []
    if opts.sensitivity:
        sensitivity = sensitivity_table(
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
    warnings += offset_warning(parts, pooled, pooled_params, opts, trials[0].current_unit)
    if single_speed:
        warnings.append(
            f"{len(single_speed)} of {len(trials)} trial(s) hold a single speed "
            f"({', '.join(single_speed[:3])}{', …' if len(single_speed) > 3 else ''}): with J "
            "fixed their C and B are not separable on their own (left empty per trial, and "
            "out of the spread); the pooled fit separates them across the plateau speeds"
        )
    warnings += gap_notes
    for trial in trials:
        warnings += [w for w in trial.warnings if w not in warnings]
    for w in warnings:
        log.info(w)  # also in the result and its summary; logged for library callers
    problems = fit_problems(trials, pooled, pooled_params, correlation, ki=ki)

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
        inertia_fixed=None if opts.inertia is None else float(opts.inertia),
        inertia_source=opts.inertia_source,
    )
