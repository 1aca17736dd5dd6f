"""Diagnostic figure of an identification: signal and fit, residuals, ΔA-on-A regression."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from toeid.io.atomic import atomic_write_bytes
from toeid.vibration.relations import zeta_from_decrement
from toeid.vibration.result import ToeIdentification

__all__ = ["plot_identification"]


def plot_identification(ident: ToeIdentification, path: str | os.PathLike[str]) -> Path:
    """Write a PNG with four panels (matplotlib, Agg backend, imported here).

    Top: the signal relative to the rest value with the fitted decay (and the
    viscous + Coulomb fit when there is one), the used segment shaded. Second: residuals.
    Third: per-cycle amplitude loss against amplitude with the regression line. Bottom:
    the equivalent damping ratio ζ(A) of each half-cycle and of the model chosen by BIC.

    Args:
        ident: The identification to show.
        path: Destination PNG; written atomically.

    Returns:
        The destination path.
    """
    from toeid.figure import Figure

    angle = ident.quantity == "angle"
    scale = math.degrees(1.0) if angle else 1.0
    unit = "deg" if angle else ident.displacement_unit
    fit = ident.fit
    lo, hi = ident.start_index, ident.end_index
    t, x = ident.t, ident.theta
    ts = t[lo:hi]
    dense = np.linspace(ts[0], ts[-1], max(2000, 20 * (hi - lo)))

    fig = Figure(9, 12, rows=4)
    axes = fig.axes[:, 0]
    ax = axes[0]
    ax.plot(t, (x - fit.theta_eq) * scale, ".", ms=3, color="0.55", label="measured")
    ax.plot(
        dense,
        (fit.evaluate(dense) - fit.theta_eq) * scale,
        "-",
        lw=1,
        color="C0",
        label=f"viscous NLS: ωn = {fit.omega_n:.3f} rad/s, ζ = {fit.zeta:.4f}",
    )
    if ident.coulomb is not None:
        c = ident.coulomb
        ax.plot(
            dense,
            (c.evaluate(dense) - fit.theta_eq) * scale,
            "--",
            lw=1,
            color="C3",
            label=f"viscous + Coulomb: ζ = {c.zeta:.4f}, F/K = {c.friction * scale:.3g} {unit}",
        )
    env = fit.envelope(dense) * scale
    ax.plot(dense, env, ":", color="C0", lw=0.8)
    ax.plot(dense, -env, ":", color="C0", lw=0.8)
    ax.axvspan(ts[0], ts[-1], color="C0", alpha=0.06, label="free decay used")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{'angle' if angle else 'displacement'} − rest [{unit}]")
    ax.set_title(
        f"K = {ident.stiffness:.4g} N·m/rad, C = {ident.damping:.3g} N·m·s/rad, "
        f"R² = {fit.r_squared:.4f} ({ident.method})"
    )
    ax.legend(loc="upper right", fontsize=8)

    ax = axes[1]
    model = ident.coulomb.evaluate(ts) if ident.coulomb is not None else fit.evaluate(ts)
    resid = x[lo:hi] - model
    lag1 = float(resid[1:] @ resid[:-1] / (resid @ resid)) if resid.size > 2 else 0.0
    ax.plot(ts, resid * scale, ".", ms=3, color="C2")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"residual [{unit}]")
    which = "viscous + Coulomb" if ident.coulomb is not None else "viscous NLS"
    ax.set_title(
        f"{which} residuals: sd {float(np.std(resid)) * scale:.3g} {unit}, "
        f"lag-1 autocorrelation {lag1:.2f}"
    )

    ax = axes[2]
    d = ident.diagnosis
    if d.loss.size:
        a = d.amplitude[:-2] * scale
        ax.plot(a, d.loss * scale, "o", ms=4, color="C1", label="per cycle")
        if math.isfinite(d.slope):
            grid = np.linspace(0, float(a.max()) * 1.05, 50)
            ax.plot(
                grid,
                (d.intercept + d.slope * grid / scale) * scale,
                "-",
                color="C1",
                label=f"ΔA = {d.slope:.3f}·A {d.intercept * scale:+.3g} {unit}",
            )
        ax.legend(fontsize=8)
    ax.set_xlabel(f"amplitude A [{unit}]")
    ax.set_ylabel(f"loss per cycle ΔA [{unit}]")
    ax.set_title(f"damping model: {d.verdict} (viscous: ΔA ∝ A; Coulomb: ΔA = 4F/K)")
    ax.set_xlim(left=0)

    ax = axes[3]
    dmodel = d.model
    if dmodel is not None:
        mags = np.abs(dmodel.extrema - dmodel.chosen.offset)
        ratio = mags[1:] / mags[:-1]
        delta = -2 * np.log(np.clip(ratio, 1e-12, 1.0))
        ax.plot(
            mags[:-1] * scale,
            zeta_from_decrement(delta),
            "o",
            ms=4,
            color="C1",
            label="half-cycles",
        )
        a_lo, a_hi = dmodel.amplitude_range
        grid = np.geomspace(a_hi, a_lo, 40) if 0 < a_lo < a_hi else np.array([a_hi])
        zetas = np.array([dmodel.chosen.zeta_at(float(a)) for a in grid])
        ax.plot(grid * scale, zetas[:, 0], "-", color="C0", label=f"{dmodel.chosen.name} (chosen)")
        ax.fill_between(
            grid * scale,
            zetas[:, 0] - 2 * zetas[:, 1],
            zetas[:, 0] + 2 * zetas[:, 1],
            color="C0",
            alpha=0.15,
            label="±2 sd",
        )
        ax.axhline(ident.zeta, color="k", lw=0.6, ls=":", label=f"headline ζ = {ident.zeta:.4g}")
        ax.set_xscale("log")
        ax.legend(fontsize=8)
    ax.set_xlabel(f"amplitude A [{unit}]")
    ax.set_ylabel("equivalent ζ(A)")
    ax.set_title("damping ratio against amplitude (viscous: flat)")

    return atomic_write_bytes(path, fig.png())
