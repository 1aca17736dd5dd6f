"""The text summary of a transmission fit, laid out like the paper's Table III."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from toeid.bench.results import TransmissionFit

__all__ = ["consistency", "transmission_summary"]


def consistency(mean: float, sd: float) -> float:
    """Consistency measure of the paper's Table III: sd / |mean| in [%].

    Args:
        mean: Mean of a parameter over trials.
        sd: Its standard deviation over trials.

    Returns:
        100·sd/|mean|, or NaN when the mean is zero.
    """
    return 100.0 * sd / abs(mean) if mean != 0 else math.nan


def transmission_summary(fit: TransmissionFit) -> str:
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
