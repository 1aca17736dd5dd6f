"""One figure of a simulated walk: pelvis height, swing toe against Eq. 9, help, ZMP."""

from __future__ import annotations

import numpy as np

from toeid.simulate.report import SimulationReport

__all__ = ["draw_simulation"]

_MARGINS = {"left": 0.09, "right": 0.98, "bottom": 0.07, "top": 0.96, "hspace": 0.3}


def draw_simulation(report: SimulationReport) -> bytes:
    """The PNG of ``simulate.png``: four panels over time.

    Args:
        report: The simulation report.

    Returns:
        PNG bytes.
    """
    from toeid.figure import Figure

    sim, ref = report.sim, report.reference
    fig = Figure(10, 10, rows=4, sharex=True, margins=_MARGINS)
    ax = fig.axes[:, 0]
    ax[0].set_ylabel("pelvis z [m]")
    fig.line(ax[0], ref.t, ref.qpos[:, 2], "k--", lw=1, label="plan")
    for name, run, style in (("assisted", report.assisted, "C0"), ("free", report.free, "C1")):
        fig.line(ax[0], run.t, run.qpos[:, 2], style, lw=1, label=name)
    if report.free.fall is not None:
        for a in ax:
            a.axvline(report.free.fall.time, color="C3", lw=0.8)
    ax[0].legend(loc="lower left", fontsize=8)
    ax[1].set_ylabel("toe angle [°]")
    for k, joint in enumerate(sim.plan.robot.toe_joints):
        fig.line(ax[1], ref.t, np.degrees(ref.qpos[:, sim.toe_qadr[k]]), "k--", lw=0.8)
        fig.line(
            ax[1],
            report.assisted.t,
            np.degrees(report.assisted.qpos[:, sim.toe_qadr[k]]),
            f"C{k}",
            lw=1,
            label=f"{joint} (assisted; dashed: plan, Eq. 9 in swing)",
        )
    if sim.plan.robot.toe_joints:
        ax[1].legend(loc="upper left", fontsize=8)
    mg = sim.mass * 9.81
    ax[2].set_ylabel("weld force / m·g")
    fig.line(ax[2], report.assisted.t, np.linalg.norm(report.assisted.help[:, :3], axis=1) / mg)
    ax[3].set_ylabel("ZMP x [m]")
    zmp = report.prediction.trajectory.zmp
    if zmp is not None:
        fig.line(ax[3], report.prediction.trajectory.t, zmp[:, 0], "k--", lw=1, label="Eq. 8")
    for name, run, style in (("assisted", report.assisted, "C0"), ("free", report.free, "C1")):
        fig.line(ax[3], run.t, run.zmp[:, 0], style, lw=0.8, label=name)
    ax[3].legend(loc="upper left", fontsize=8)
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
    return fig.png()
