"""The toed and the rigid-foot walk side by side: the headline numbers of each run.

``toeid simulate --compare-rigid`` simulates the same gait on both robots. Each run's
headline (whether it walked, the help it needed, energy, ZMP, tracking, sliding) is
taken from the run's comparison, so the two columns are the same measures of the same
plan on the two feet.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from toeid.io.aligned import aligned
from toeid.simulate.fall import Fall

__all__ = ["headline", "side_by_side", "toes_vs_rigid"]

RUNS = ("assisted", "free")


def headline(
    comparison: Mapping[str, Mapping[str, Any]], fall: Fall | None
) -> dict[str, dict[str, Any]]:
    """Per run (``assisted``, ``free``): the numbers worth comparing across robots.

    Args:
        comparison: Run → :func:`~toeid.simulate.compare.compare_run` of one robot's walk.
        fall: Where its free run fell, or ``None``.

    Returns:
        Run → metric → value: ``walked_whole_plan`` and ``fall_time_s`` (free run),
        ``peak_help_over_mg``, ``peak_help_50ms_over_mg`` and ``rms_help_over_mg``
        (assisted run), and for both ``energy_simulated_J``, ``energy_predicted_J``,
        ``energy_change_pct``, ``zmp_rms_difference_m``, ``worst_tracking_rms_deg``,
        ``sliding_samples``.
    """
    out: dict[str, dict[str, Any]] = {}
    for name in RUNS:
        c = comparison[name]
        row: dict[str, Any] = {}
        if name == "free":
            row["walked_whole_plan"] = fall is None
            row["fall_time_s"] = None if fall is None else fall.time
        else:
            helped = c["help"]
            row["peak_help_over_mg"] = helped["peak_force_over_mg"]
            row["peak_help_50ms_over_mg"] = helped["peak_force_50ms_over_mg"]
            row["rms_help_over_mg"] = helped["rms_force_over_mg"]
        total = c["energy"]["total"]
        row["energy_simulated_J"] = total["simulated"]
        row["energy_predicted_J"] = total["predicted"]
        row["energy_change_pct"] = total["change_pct"]
        zmp = c["zmp"].get("all", {})
        row["zmp_rms_difference_m"] = zmp.get("rms_difference_m")
        row["worst_tracking_rms_deg"] = max(
            (r["rms_error_deg"] or 0.0) for r in c["tracking"].values()
        )
        row["sliding_samples"] = sum(c["slip"][s]["sliding_samples"] for s in "rl")
        out[name] = row
    return out


def toes_vs_rigid(
    toes: Mapping[str, Mapping[str, Any]], rigid: Mapping[str, Mapping[str, Any]]
) -> dict[str, dict[str, dict[str, Any]]]:
    """Run → metric → ``{"toes": …, "rigid": …}`` (the ``toes_vs_rigid`` block of summary.yaml).

    Args:
        toes: :func:`headline` of the walk with passive toes.
        rigid: :func:`headline` of the same gait with rigid feet.

    Returns:
        The side-by-side numbers.
    """
    a, b = toes, rigid
    return {run: {k: {"toes": v, "rigid": b[run][k]} for k, v in a[run].items()} for run in RUNS}


def _cell(key: str, value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if key.endswith("_m"):
        return f"{value * 1e3:.1f} mm"
    if key.endswith("_pct"):
        return f"{value:+.1f} %"
    if key.endswith("_mg"):
        return f"{value:.3f} m·g"
    if key.endswith("_deg"):
        return f"{value:.3f}°"
    if key.endswith("_J"):
        return f"{value:.1f} J"
    if key.endswith("_s"):
        return f"{value:.3f} s"
    return f"{value}"


_LABELS = {
    "walked_whole_plan": "walks the whole plan",
    "fall_time_s": "falls at",
    "peak_help_over_mg": "peak help",
    "peak_help_50ms_over_mg": "peak help over 50 ms",
    "rms_help_over_mg": "RMS help",
    "energy_simulated_J": "energy simulated",
    "energy_predicted_J": "energy predicted",
    "energy_change_pct": "energy simulated vs predicted",
    "zmp_rms_difference_m": "ZMP vs planned, RMS",
    "worst_tracking_rms_deg": "worst joint tracking, RMS",
    "sliding_samples": "steps a foot slides",
}


def side_by_side(table: dict[str, dict[str, dict[str, Any]]]) -> list[str]:
    """The :func:`toes_vs_rigid` table as aligned console lines."""
    rows = [("", "toes", "rigid")]
    for run, metrics in table.items():
        for key, pair in metrics.items():
            if key == "fall_time_s" and pair["toes"] is None and pair["rigid"] is None:
                continue
            rows.append(
                (f"{run}: {_LABELS[key]}", _cell(key, pair["toes"]), _cell(key, pair["rigid"]))
            )
    return aligned(rows, indent="  ")
