"""Warnings about a transmission fit: correlated residuals, poor excitation, separability."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from toeid.bench.lsq import Solution
from toeid.bench.results import ParameterSpread, SensitivityRow, TrialFit
from toeid.bench.signals import TrialRows

__all__ = ["fit_warnings"]

SPREAD_RATIO_WARN = 3.0
CONDITION_WARN = 100.0
SEPARATION_WARN = 0.95
CB_SEPARATION_WARN = 0.99
FRAGILE_PERCENT = 10.0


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
    big = {n: s.ratio for n, s in spread.items() if s.ratio > SPREAD_RATIO_WARN}
    if big:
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
    if abs(jc) > SEPARATION_WARN or rel_j > 0.3 or pooled_params["J"] <= 0:
        what = "J is not positive" if pooled_params["J"] <= 0 else f"J~C correlation {jc:+.3f}"
        out.append(
            f"the data cannot separate J from C and B ({what}, J = "
            f"{pooled_params['J']:.3g} ± {pooled.sd[0]:.2g}); excite with changing "
            "accelerations (e.g. sine sweeps), not constant-speed or constant-acceleration moves"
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
