"""Plots of a prediction, after the paper's Figs. 11, 13, 14 and 15–18."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from toeid.dynamics.energy import PHASES
from toeid.dynamics.prediction import Prediction
from toeid.dynamics.sweep import SweepResult
from toeid.figure import Figure

__all__ = ["PlotData", "write_plots"]


class PlotData(NamedTuple):
    """What the plots show (a :class:`~toeid.dynamics.report.PredictionReport` qualifies).

    Attributes:
        prediction: The main prediction.
        rigid: The rigid-foot prediction, or ``None``.
        sweep: The K–C sweep, or ``None``.
    """

    prediction: Prediction
    rigid: Prediction | None
    sweep: SweepResult | None


#: Fixed subplot margins (a tight layout pass costs as much as drawing the ticks).
_MARGINS = {"left": 0.08, "right": 0.98, "bottom": 0.08, "top": 0.93, "hspace": 0.3}


def _zmp(path: Path, report: PlotData) -> None:
    pred = report.prediction
    fig = Figure(10, 6, rows=2, sharex=True, margins=_MARGINS)
    axes = fig.axes[:, 0]
    bad = pred.multibody.infeasible
    for k, (ax, axis) in enumerate(zip(axes, "xy", strict=True)):
        fig.line(ax, pred.t, pred.multibody.zmp[:, k], label="ground reactions (Eq. 11)", lw=2)
        if pred.zmp_kinematics is not None:
            fig.line(
                ax, pred.t, pred.zmp_kinematics[:, k], "--", label="kinematics (Eq. 8)", lw=1.2
            )
        if bad.any():
            ax.fill_between(
                pred.t,
                0,
                1,
                where=bad,
                transform=ax.get_xaxis_transform(),
                color="tab:red",
                alpha=0.12,
                label="physically infeasible split",
            )
        ax.set_ylabel(f"ZMP {axis} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8)
    axes[0].set_title(f"ZMP two ways ({pred.robot}, ds_split={pred.ds_split}) — cf. Fig. 11")
    axes[1].set_xlabel("time [s]")
    fig.save(path)


def _torque_power(path: Path, report: PlotData) -> None:
    pred = report.prediction
    joints = [j for j in pred.joints if j.startswith("r_")]
    fig = Figure(
        12,
        2.0 * len(joints),
        rows=len(joints),
        cols=2,
        sharex=True,
        margins={**_MARGINS, "top": 1 - 0.35 / (2.0 * len(joints)), "wspace": 0.18},
    )
    axes = fig.axes
    for row, joint in enumerate(joints):
        k = pred.joints.index(joint)
        ax_t, ax_p = axes[row]
        fig.line(ax_t, pred.t, pred.tau[:, k], label="total", lw=1.6)
        fig.line(ax_t, pred.t, pred.tau_multibody[:, k], label="multibody", lw=1.0)
        fig.line(ax_t, pred.t, pred.tau_transmission[:, k], label="transmission", lw=1.0)
        fig.line(ax_p, pred.t, pred.power[:, k], color="tab:purple", lw=1.2)
        if report.rigid is not None and joint in report.rigid.joints:
            kr = report.rigid.joints.index(joint)
            rt = report.rigid.t
            fig.line(ax_t, rt, report.rigid.tau[:, kr], ":", color="gray", label="rigid feet")
            fig.line(ax_p, rt, report.rigid.power[:, kr], ":", color="gray")
        ax_t.set_ylabel(f"{joint}\nτ [N·m]")
        ax_p.set_ylabel("P [W]")
        for ax in (ax_t, ax_p):
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=4, loc="upper left")
    axes[0, 0].set_title("right leg joint torque — cf. Fig. 13")
    axes[0, 1].set_title("right leg joint power")
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    fig.save(path)


def _energy(path: Path, report: PlotData) -> None:
    preds = [("passive toes", report.prediction)]
    if report.rigid is not None:
        preds.append(("rigid feet", report.rigid))
    groups: list[str] = []
    for j in report.prediction.joints:
        g = j.split("_", 1)[1]
        if g not in groups:
            groups.append(g)
    fig = Figure(11, 5, margins=_MARGINS)
    ax = fig.ax()
    width = 0.8 / len(preds)
    colors = {"DS": "tab:blue", "SS_stance": "tab:green", "SS_swing": "tab:orange"}
    x = np.arange(len(groups))
    for n, (label, pred) in enumerate(preds):
        phases = pred.phase_energy()
        bottom = np.zeros(len(groups))
        for ph in PHASES:
            vals = np.array(
                [sum(v[ph] for j, v in phases.items() if j.split("_", 1)[1] == g) for g in groups]
            )
            ax.bar(
                x + (n - (len(preds) - 1) / 2) * width,
                vals,
                width,
                bottom=bottom,
                color=colors[ph],
                alpha=1.0 if n == 0 else 0.45,
                edgecolor="black",
                label=f"{ph} ({label})",
            )
            bottom += vals
    ax.set_xticks(x, groups)
    ax.set_ylabel("energy ∫|P| dt, both legs [J]")
    ax.set_title("energy by joint and phase — cf. Fig. 14 (faded: rigid feet)")
    ax.legend(fontsize=8, ncol=2)
    ax.grid(axis="y", alpha=0.3)
    fig.save(path)


def _sweep(path: Path, report: PlotData, vary: str) -> None:
    sweep = report.sweep
    if sweep is None:
        return
    points = sweep.line(vary)
    joints = sweep.joint_names
    legs = [[j for j in joints if j.startswith(s)] for s in ("r_", "l_")]
    ncol = max(len(leg) for leg in legs)
    fig = Figure(3.0 * ncol, 9, rows=4, cols=ncol, sharex=True, margins={**_MARGINS, "top": 0.93})
    axes = fig.axes
    for p in points:
        label = f"K={p.stiffness:g}" if vary == "stiffness" else f"C={p.damping:g}"
        for leg_i, leg in enumerate(legs):
            for c, joint in enumerate(leg):
                k = joints.index(joint)
                fig.line(axes[leg_i, c], p.t, p.tau[:, k], label=label)
                fig.line(axes[2 + leg_i, c], p.t, p.power[:, k], label=label)
    for leg_i, leg in enumerate(legs):
        for c, joint in enumerate(leg):
            axes[leg_i, c].set_title(joint, fontsize=9)
            axes[leg_i, c].set_ylabel("τ [N·m]" if c == 0 else "")
            axes[2 + leg_i, c].set_title(joint, fontsize=9)
            axes[2 + leg_i, c].set_ylabel("P [W]" if c == 0 else "")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for c in range(ncol):
        axes[-1, c].set_xlabel("time in right heel-off [s]")
    axes[0, 0].legend(fontsize=7)
    what = "K" if vary == "stiffness" else "C"
    fig.figure.suptitle(
        f"effect of {what} on torque and power in the right heel-off — cf. Figs. 15–18"
    )
    fig.save(path)


def write_plots(folder: Path, report: PlotData) -> list[str]:
    """Write the plots of a prediction.

    Args:
        folder: Destination folder.
        report: The report.

    Returns:
        The file names written.
    """
    names = ["zmp.png", "torque_power.png", "energy.png"]
    _zmp(folder / names[0], report)
    _torque_power(folder / names[1], report)
    _energy(folder / names[2], report)
    if report.sweep is not None:
        for vary in ("stiffness", "damping"):
            if len(getattr(report.sweep, vary)) > 1:
                name = f"sweep_{vary}.png"
                _sweep(folder / name, report, vary)
                names.append(name)
    return names
