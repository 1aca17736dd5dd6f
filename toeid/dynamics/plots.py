"""Plots of a prediction, after the paper's Figs. 11, 13, 14 and 15–18.

Each of the three main plots is a frame (axes, labels, titles, grid and tick artists,
which take most of matplotlib's time and do not depend on the numbers) and the data
drawn into it. :func:`prepare_frames` builds the frames ahead, for instance in the
plotting child while the prediction is computed; :func:`draw_plots` draws into them,
or into new ones when none were prepared, and returns the PNGs (:func:`write_plots`
writes them to a folder). A frame is used once.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from toeid.dynamics.energy import PHASES
from toeid.dynamics.prediction import Prediction
from toeid.dynamics.sweep import SweepResult
from toeid.figure import Figure
from toeid.robot.model import LEG_JOINTS, SIDES

__all__ = ["Frames", "PlotData", "draw_plots", "prepare_frames", "write_plots"]

#: The actuated joints of every toeid robot (right leg first), which fix the layout.
JOINTS = tuple(f"{side}_{j}" for side in SIDES for j in LEG_JOINTS)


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


#: Frames by (file name, joints they are laid out for).
Frames = dict[tuple[str, tuple[str, ...]], Figure]

#: Fixed subplot margins (a tight layout pass costs as much as drawing the ticks).
_MARGINS = {"left": 0.08, "right": 0.98, "bottom": 0.08, "top": 0.93, "hspace": 0.3}
#: Tick artists made ahead per axis: MaxNLocator's bins, their ends and one beyond each.
_TICKS_AHEAD = 8


def prepare_frames(joints: Sequence[str] = JOINTS) -> Frames:
    """The frames of ``zmp.png``, ``torque_power.png`` and ``energy.png``, with ticks.

    Args:
        joints: Actuated joint names the frames are laid out for.

    Returns:
        The frames, for :func:`draw_plots`.
    """
    key = tuple(joints)
    frames = {
        ("zmp.png", key): _zmp_frame(),
        ("torque_power.png", key): _torque_power_frame(key),
        ("energy.png", key): _energy_frame(),
    }
    for fig in frames.values():
        fig.make_ticks(_TICKS_AHEAD)
    return frames


def _zmp_frame() -> Figure:
    fig = Figure(10, 6, rows=2, sharex=True, margins=_MARGINS)
    axes = fig.axes[:, 0]
    for ax, axis in zip(axes, "xy", strict=True):
        ax.set_ylabel(f"ZMP {axis} [m]")
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("time [s]")
    return fig


def _zmp(report: PlotData, fig: Figure) -> bytes:
    pred = report.prediction
    axes = fig.axes[:, 0]
    bad = pred.multibody.infeasible
    for k, ax in enumerate(axes):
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
    axes[0].legend(loc="upper left", fontsize=8)
    title = f"ZMP two ways ({pred.robot}, ds_split={pred.ds_split}) — cf. Fig. 11"
    axes[0].set_title(title, y=1.0)  # a fixed y: no search for tick labels above the axes
    return fig.png()


def _torque_power_frame(all_joints: Sequence[str]) -> Figure:
    joints = [j for j in all_joints if j.startswith("r_")]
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
        ax_t, ax_p = axes[row]
        ax_t.set_ylabel(f"{joint}\nτ [N·m]")
        ax_p.set_ylabel("P [W]")
        for ax in (ax_t, ax_p):
            ax.grid(alpha=0.3)
    axes[0, 0].set_title("right leg joint torque — cf. Fig. 13", y=1.0)
    axes[0, 1].set_title("right leg joint power", y=1.0)
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    return fig


def _torque_power(report: PlotData, fig: Figure) -> bytes:
    pred = report.prediction
    joints = [j for j in pred.joints if j.startswith("r_")]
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
    axes[0, 0].legend(fontsize=7, ncol=4, loc="upper left")
    return fig.png()


def _energy_frame() -> Figure:
    fig = Figure(11, 5, margins=_MARGINS)
    ax = fig.ax()
    ax.set_ylabel("energy ∫|P| dt, both legs [J]")
    ax.set_title("energy by joint and phase — cf. Fig. 14 (faded: rigid feet)", y=1.0)
    ax.grid(axis="y", alpha=0.3)
    return fig


def _energy(report: PlotData, fig: Figure) -> bytes:
    preds = [("passive toes", report.prediction)]
    if report.rigid is not None:
        preds.append(("rigid feet", report.rigid))
    groups: list[str] = []
    for j in report.prediction.joints:
        g = j.split("_", 1)[1]
        if g not in groups:
            groups.append(g)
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
    ax.legend(fontsize=8, ncol=2)
    return fig.png()


def _sweep(report: PlotData, vary: str) -> bytes:
    sweep = report.sweep
    assert sweep is not None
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
    return fig.png()


def draw_plots(report: PlotData, frames: Frames | None = None) -> list[tuple[str, bytes]]:
    """Draw the plots of a prediction.

    Args:
        report: The report.
        frames: Frames from :func:`prepare_frames`; those laid out for the prediction's
            joints are drawn into and removed, the others are left (``None``: new frames).

    Returns:
        (file name, PNG bytes) of each plot.
    """
    key = tuple(report.prediction.joints)
    ready = frames if frames is not None else {}
    plots = (
        ("zmp.png", _zmp, _zmp_frame),
        ("torque_power.png", _torque_power, lambda: _torque_power_frame(key)),
        ("energy.png", _energy, _energy_frame),
    )
    out = []
    for name, draw, frame in plots:
        fig = ready.pop((name, key), None)
        out.append((name, draw(report, frame() if fig is None else fig)))
    if report.sweep is not None:
        for vary in ("stiffness", "damping"):
            if len(getattr(report.sweep, vary)) > 1:
                out.append((f"sweep_{vary}.png", _sweep(report, vary)))
    return out


def write_plots(folder: Path, report: PlotData, frames: Frames | None = None) -> list[str]:
    """Write the plots of a prediction (:func:`draw_plots`) into a folder.

    Args:
        folder: Destination folder.
        report: The report.
        frames: As for :func:`draw_plots`.

    Returns:
        The file names written.
    """
    names = []
    for name, png in draw_plots(report, frames):
        (folder / name).write_bytes(png)
        names.append(name)
    return names
