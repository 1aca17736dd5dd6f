"""Plots of a transmission fit: measured vs model current, parameters per trial."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from toeid.bench.fit import FitOptions
from toeid.bench.logs import BenchTrial
from toeid.bench.results import TransmissionFit
from toeid.bench.signals import build_rows
from toeid.io import atomic_output_dir

__all__ = ["plot_transmission_fit"]


def plot_transmission_fit(
    folder: str | os.PathLike[str],
    fit: TransmissionFit,
    trials: Sequence[BenchTrial],
    options: FitOptions | None = None,
) -> list[Path]:
    """Write ``<joint>_current.png`` and ``<joint>_parameters.png`` into ``folder``.

    Args:
        folder: Output folder (created; files appear only if all plots succeed).
        fit: The fit to show.
        trials: The trials it was made from.
        options: The fit options (model columns, filter kind).

    Returns:
        The written files.
    """
    from toeid.figure import Figure

    opts = options or FitOptions()
    names = list(fit.pooled)
    n = len(trials)
    unit = "raw" if fit.current_unit == "raw" else "A"
    written: list[Path] = []
    with atomic_output_dir(folder) as tmp:
        fig = Figure(10, 2.2 * n + 0.6, rows=n)
        axes = fig.axes
        for ax, trial, tf in zip(axes[:, 0], trials, fit.trials, strict=True):
            rows = build_rows(trial, cutoff=fit.cutoff, kind=opts.filter)
            p = tf.params
            model = p.get("J", fit.params["J"]) * rows.qdd + p["C"] * rows.qd  # J may be fixed
            if "B+" in p:
                model = model + p["B+"] * rows.sign_pos - p["B-"] * rows.sign_neg
            else:
                model = model + p["B"] * rows.sign
            model = model + p.get("I0", 0.0)
            step = max(1, rows.t.size // 4000)
            dead = (np.abs(rows.qd) < fit.dead_zone) | rows.edge
            ax.plot(rows.t[::step], rows.current[::step], lw=0.8, label="measured (filtered)")
            model = np.where(rows.edge, np.nan, model)  # filter start-up is not fitted
            ax.plot(rows.t[::step], model[::step], lw=0.8, label="model, this trial")
            shown = np.where(dead, rows.current, np.nan)
            ax.plot(rows.t[::step], shown[::step], lw=1.2, color="0.6", label="not used")
            ax.set_ylabel(f"I [{unit}]")
            ax.set_title(f"{tf.name}: NRMSE {100 * tf.nrmse:.1f} %", fontsize=9, loc="left")
        axes[-1, 0].set_xlabel("t [s]")
        axes[0, 0].legend(loc="upper right", fontsize=8, ncol=3)
        fig.save(tmp / f"{fit.joint}_current.png")
        written.append(Path(folder) / f"{fit.joint}_current.png")

        fig = Figure(3.2 * len(names), 3.2, cols=len(names))
        axes = fig.axes
        x = np.arange(n)
        for ax, name in zip(axes[0], names, strict=True):
            vals = [tf.params[name] for tf in fit.trials]
            sds = [tf.sd[name] for tf in fit.trials]
            ax.errorbar(x, vals, yerr=sds, fmt="o", ms=4, capsize=3, label="trial (cov. sd)")
            ax.axhline(fit.pooled[name], color="C1", lw=1, label="pooled")
            if name in fit.spread:
                s = fit.spread[name]
                ax.axhspan(s.mean - s.sd, s.mean + s.sd, color="C2", alpha=0.2, label="mean ± sd")
                ax.set_title(f"{name}: consistency {s.consistency:.1f} %", fontsize=9)
            else:
                ax.set_title(name, fontsize=9)
            ax.set_xticks(x, [str(i + 1) for i in x])
            ax.set_xlabel("trial")
        axes[0, 0].legend(fontsize=7)
        fig.save(tmp / f"{fit.joint}_parameters.png")
        written.append(Path(folder) / f"{fit.joint}_parameters.png")
    return written
