"""How the damping model is reported: summary lines and the ``damping_model`` YAML block."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from toeid.vibration.damping import DampingDiagnosis
from toeid.vibration.dampmodel import MECHANISM, STRONG_EVIDENCE, DampingModel

__all__ = ["damping_model_block", "damping_model_lines", "zeta_trend"]

Fmt = Callable[[float], str]


def zeta_trend(model: DampingModel, fmt: Fmt) -> str | None:
    """One line when ζ changes with amplitude beyond its uncertainty, else None.

    Args:
        model: The chosen damping model.
        fmt: Formats an amplitude with its unit.

    Returns:
        E.g. "damping falls with amplitude: ζ 0.13 at 0.15 m → 0.05 at 0.01 m; quadratic
        drag dominates".
    """
    if not model.varies():
        return None
    lo, hi = model.amplitude_range
    z_hi, _ = model.chosen.zeta_at(hi)
    z_lo, _ = model.chosen.zeta_at(lo)
    how = "falls with amplitude" if z_hi > z_lo else "rises as the amplitude falls"
    return (
        f"damping {how}: ζ {z_hi:.2g} at {fmt(hi)} → {z_lo:.2g} at {fmt(lo)}; "
        f"{MECHANISM[model.dominant()]} dominates"
    )


def _coefficient_text(model: DampingModel, unit: str) -> str:
    c = model.chosen
    parts = []
    if "viscous" in c.terms:
        parts.append(f"ζ_v = {c.coefficients['viscous']:.3g} ± {c.sd('viscous'):.2g}")
    if "coulomb" in c.terms:
        parts.append(f"F/K = {c.coefficients['coulomb']:.3g} ± {c.sd('coulomb'):.2g} {unit}")
    if "quadratic" in c.terms:
        parts.append(f"β = {c.coefficients['quadratic']:.3g} ± {c.sd('quadratic'):.2g} 1/{unit}")
    return ", ".join(parts)


def damping_model_lines(diag: DampingDiagnosis, *, unit: str, fmt: Fmt, zeta: float) -> list[str]:
    """Summary lines: the chosen model, its coefficients, ζ(A), and the trend.

    Args:
        diag: The damping diagnosis.
        unit: Signal unit of the coefficients (``rad`` or the displacement's).
        fmt: Formats an amplitude with its unit.
        zeta: The headline ζ, to say which amplitude range it describes.

    Returns:
        Lines for the summary (empty when no model was fitted).
    """
    model = diag.model
    if model is None:
        return []
    if model.chosen.terms == ("viscous",):
        return []
    lines = [f"    {_coefficient_text(model, unit)}"]
    rows = model.zeta_table()
    lines.append(
        "    equivalent ζ(A): "
        + ", ".join(
            f"{r['damping_ratio']:.3g} ± {r['damping_ratio_sd']:.1g} at {fmt(r['amplitude'])}"
            for r in rows
        )
    )
    trend = zeta_trend(model, fmt)
    if trend is not None:
        lo, hi = model.amplitude_range
        lines.append(f"  {trend}")
        lines.append(
            f"  the headline ζ = {zeta:.4g} describes only the swings of {fmt(hi)} to {fmt(lo)} "
            "it was fitted on; toe.yaml's damping_model holds the amplitude-dependent model"
        )
    return lines


def damping_model_block(
    diag: DampingDiagnosis, *, unit: str, inertia: float | None, fmt: Fmt
) -> dict[str, Any]:
    """The model selection for ``toe.yaml``'s ``damping_model`` (SI, the signal's unit).

    Args:
        diag: The damping diagnosis.
        unit: Signal unit.
        inertia: J in [kg·m²] for an angle signal (drag torque coefficient), else None.
        fmt: Formats an amplitude with its unit (for the trend statement).

    Returns:
        A plain mapping (empty when no model was fitted).
    """
    model = diag.model
    if model is None:
        return {}
    lo, hi = model.amplitude_range
    units = {
        "damping_ratio": "1",
        "friction_over_stiffness": unit,
        "drag": f"1/{unit}",
        "drag_torque_coefficient": "N·m·s²/rad²",
    }
    return {
        "model": model.chosen.name,
        "equation": "x'' + 2 zeta_v omega_n x' + omega_n^2 (x + c sgn x') + beta x' |x'| = 0",
        "coefficients": model.chosen.physical_coefficients(inertia=inertia),
        "units": units,
        "selection": {
            "criterion": (
                "BIC (weights: approximate posterior probabilities); the viscous model "
                f"unless another beats it by {STRONG_EVIDENCE:g} or more"
            ),
            "candidates": [
                {
                    "model": c.name,
                    "bic": c.bic,
                    "aicc": c.aicc,
                    "weight": c.weight,
                    "coefficients": dict(c.coefficients),
                }
                for c in model.candidates
            ],
        },
        "amplitude_range": [lo, hi],
        "amplitude_unit": unit,
        "equivalent_damping_ratio": model.zeta_table(),
        "varies_with_amplitude": model.varies(),
        "dominant": model.dominant(),
        "statement": zeta_trend(model, fmt),
    }
