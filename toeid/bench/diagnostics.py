"""Warnings about a transmission fit: correlated residuals, poor excitation, separability."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from toeid.bench.lsq import Part, Solution
from toeid.bench.options import FitOptions
from toeid.bench.results import ParameterSpread, SensitivityRow, TrialFit
from toeid.bench.signals import TrialRows
from toeid.bench.trial import BenchTrial

__all__ = ["fit_problems", "fit_warnings", "offset_warning"]

SPREAD_RATIO_WARN = 3.0
CONDITION_WARN = 100.0
SEPARATION_WARN = 0.95
CB_SEPARATION_WARN = 0.99
FRAGILE_PERCENT = 10.0
# Beyond these the fit is not written (see TransmissionFit.problems).
NRMSE_FAIL = 0.9
J_RELATIVE_SD_FAIL = 0.5
CONDITION_FAIL = 1e4
# A same-sign residual in both directions above this fraction of B is reported.
OFFSET_WARN = 0.05
# Trials whose sorted J splits into two groups this far apart (relative to J), each
# group this many times tighter than the gap, are of two set-ups.
GROUP_GAP_WARN = 0.1
GROUP_TIGHTNESS = 5.0


def _two_groups(trials: Sequence[TrialFit]) -> str | None:
    """A warning when the trials' J falls into two groups far apart (two joints, two loads).

    The trials are sorted by J and split at the widest gap; each side needs two trials
    at least, and the gap must be :data:`GROUP_GAP_WARN` of J and
    :data:`GROUP_TIGHTNESS` times the wider side's own range.
    """
    fits = sorted((t for t in trials if math.isfinite(t.params.get("J", math.nan))), key=_j)
    if len(fits) < 4:
        return None
    js = np.array([_j(t) for t in fits])
    k = int(np.argmax(np.diff(js))) + 1
    low, high = js[:k], js[k:]
    if min(low.size, high.size) < 2:
        return None
    gap = float(high[0] - low[-1])
    within = max(float(np.ptp(low)), float(np.ptp(high)))
    if gap < GROUP_GAP_WARN * float(np.abs(js).max()) or gap < GROUP_TIGHTNESS * within:
        return None

    def named(side: Sequence[TrialFit]) -> str:
        ids = {id(u) for u in side}
        names = [t.name for t in trials if id(t) in ids]  # in the given order
        return ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")

    m_low, m_high = float(np.mean(low)), float(np.mean(high))
    return (
        f"the trials fall into two groups: J ≈ {m_low:.4g} ({named(fits[:k])}) and J ≈ "
        f"{m_high:.4g} ({named(fits[k:])}), {100 * (m_high - m_low) / m_high:.0f} % apart and "
        "far beyond each group's own spread: are they all of this joint, with one gear and "
        "one load? fit each group on its own"
    )


def _j(trial: TrialFit) -> float:
    return float(trial.params["J"])


def fit_warnings(
    *,
    trials: Sequence[TrialFit],
    spread: dict[str, ParameterSpread],
    pooled: Solution,
    pooled_params: dict[str, float],
    correlation: dict[str, float],
    rows: Sequence[TrialRows],
    dead_zone: float,
    kept: float,
    sensitivity: Sequence[SensitivityRow],
) -> list[str]:
    """Warnings about the data and the fit, each one line with the numbers and a remedy.

    Covers: trial spread far above the covariance sd (correlated residuals, with the
    lag-1 autocorrelation), poor excitation (condition number, reversals, speed barely
    above the dead zone), J not separable from C, unphysical signs, per-trial C/B not
    separable, and results that move much over the sensitivity table.
    """
    out: list[str] = []
    groups = _two_groups(trials)
    if groups is not None:
        out.append(groups)
    big = {n: s.ratio for n, s in spread.items() if s.ratio > SPREAD_RATIO_WARN}
    if big and groups is None:
        rho = float(np.nanmedian([t.rho1 for t in trials]))
        out.append(
            "trial-to-trial sd is "
            + ", ".join(f"{r:.0f}× ({n})" for n, r in big.items())
            + f" the covariance sd of one fit; residuals are correlated (lag-1 "
            f"autocorrelation {rho:.3f}), so the covariance sd understates the uncertainty: "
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
    poor_j = abs(jc) > SEPARATION_WARN or rel_j > 0.3 or pooled_params.get("J", 1.0) <= 0
    if "J" in pooled_params and poor_j:  # nothing to separate when J is fixed
        what = "J is not positive" if pooled_params["J"] <= 0 else f"J~C correlation {jc:+.3f}"
        out.append(
            f"the data cannot separate J from C and B ({what}, J = "
            f"{pooled_params['J']:.3g} ± {pooled.sd[0]:.2g}); excite with changing "
            "accelerations (e.g. sine sweeps), not constant-speed or constant-acceleration "
            "moves; or fix J with inertia=VALUE"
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
    fragile = [(n, v) for n, v in moves if v > FRAGILE_PERCENT]
    if fragile:
        out.append(
            "the result depends on the filter / dead-zone choice: "
            + ", ".join(f"{n} moves up to {v:.0f} %" for n, v in fragile)
            + " over the sensitivity table"
        )
    return out


def offset_warning(
    parts: Sequence[Part],
    pooled: Solution,
    params: dict[str, float],
    opts: FitOptions,
    unit: str,
) -> list[str]:
    """A residual of one sign in both directions: asymmetric Coulomb friction or an offset.

    With B+ ≠ B− (or a current offset I0) the symmetric model leaves
    I0 = (B+ − B−)/2 in the residual whichever way the joint turns.

    Args:
        parts: The pooled fit's parts (the column of B is the filtered sgn(θ̇)).
        pooled: The pooled solution.
        params: Its parameters by name.
        opts: Fit options (nothing to say when B± or I0 are fitted).
        unit: Current unit, for the message.

    Returns:
        The warning, or nothing.
    """
    if opts.asymmetric or opts.offset:
        return []
    res = np.concatenate(pooled.residuals)
    column = opts.param_names().index("B")  # filtered sgn(θ̇)
    sign = np.concatenate([p.cols[column] for p in parts])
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
        "asymmetric=True (or offset=True)"
    ]


def fit_problems(
    trials: Sequence[BenchTrial],
    pooled: Solution,
    params: dict[str, float],
    correlation: dict[str, float],
    *,
    ki: float,
) -> list[str]:
    """Reasons the pooled fit identifies nothing trustworthy (then it is not written).

    Args:
        trials: The trials (for the column names).
        pooled: The pooled solution.
        params: Its parameters by name.
        correlation: Its estimate correlations.
        ki: Torque constant [N·m per current unit], to state J in [kg·m²].

    Returns:
        One line per reason: pooled NRMSE over 90 %, J ≤ 0 or its covariance sd over
        50 % of J (when J is fitted; a J and C that come out sharply negative together
        say the current's sign is opposite to the angle's), condition number over 1e4.
    """
    out: list[str] = []
    if pooled.nrmse > NRMSE_FAIL:
        cols = trials[0].columns
        motion = cols.get("angle") or cols.get("velocity")
        out.append(
            f"the model explains almost none of the current (pooled NRMSE "
            f"{100 * pooled.nrmse:.1f} %): is the current column ({cols.get('current')}) the "
            f"current of the joint whose motion is {motion}?"
        )
    j, sd_j = params.get("J"), float(pooled.sd[0])
    sharp = j is not None and sd_j <= J_RELATIVE_SD_FAIL * abs(j)
    if j is not None and j < 0 and sharp and params["C"] < 0:
        # Eq. 12 with I → −I: every parameter changes sign, and is as well determined.
        also = "do C and B" if params.get("B", params.get("B+", 0.0)) < 0 else "does C"
        out.append(
            f"J comes out negative ({ki * j:.4g} ± {ki * sd_j:.2g} kg·m²), and so {also}: "
            "the current's sign is opposite to the angle's (a common driver convention); "
            "negate one of them: multiply the current column (or the angle column) by −1 "
            "in the log"
        )
    elif j is not None and (j <= 0 or not sharp):
        out.append(
            f"J is not identifiable from these logs (J = {j:.3g} ± {sd_j:.2g}, covariance "
            "sd): the motion has too little acceleration that speed does not explain "
            "(constant-speed or constant-acceleration moves); log sine sweeps or speed steps, "
            "or, for constant-speed friction tests, fix J with inertia=VALUE (from a "
            "datasheet or an earlier dynamic test) so only C and B are fitted"
        )
    if pooled.condition > CONDITION_FAIL:
        pair, r = max(correlation.items(), key=lambda kv: abs(kv[1]))
        more = (
            "log a wider range of speeds and accelerations"
            if j is not None
            else "log plateau trials at several clearly different speeds"
        )
        out.append(
            f"the regressor columns are nearly collinear (condition number "
            f"{pooled.condition:.3g}, {pair} correlation {r:+.4f}): the motion cannot tell "
            f"these parameters apart; {more}"
        )
    return out
