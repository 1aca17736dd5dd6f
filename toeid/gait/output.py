"""Writers and figures of ``toeid gait``: the GaitResult tables as CSV, Fig. 10/11/19 plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from toeid.figure import Figure
from toeid.gait.result import GaitResult
from toeid.gait.walk import toe_angle_sweep
from toeid.io.paramfile import write_yaml
from toeid.robot import SIDES, Robot

__all__ = [
    "TOE_SWEEP_C",
    "TOE_SWEEP_K",
    "plot_sticks",
    "plot_toe_sweep",
    "plot_zmp",
    "write_gait_outputs",
]

F64 = NDArray[np.float64]

TOE_SWEEP_K = (0.2, 0.6938, 2.0, 10.0)
"""Stiffness values [N·m/rad] of the Fig. 10-like sweep (C = 0.0004 N·m·s/rad)."""
TOE_SWEEP_C = (0.0001, 0.0004, 0.002, 0.01)
"""Damping values [N·m·s/rad] of the Fig. 10-like sweep (K = 0.6938 N·m/rad)."""


def write_gait_outputs(
    result: GaitResult, robot: Robot, out: Path, *, plots: bool = True
) -> list[Path]:
    """Write every ``toeid gait`` output into a folder.

    Files: ``joints.csv`` (q, q̇, q̈ with joint names), ``phases.csv``, ``zmp.csv``,
    ``support_polygons.csv``, ``summary.yaml``, and with ``plots``: ``toe_swing.png``
    (Fig. 10-like), ``zmp.png`` (Fig. 11-like), ``sticks.png`` (Fig. 19-like).

    Args:
        result: The planned walk.
        robot: The robot it was planned for.
        out: Existing folder (use :func:`toeid.io.atomic_output_dir`).
        plots: Also draw the figures.

    Returns:
        The files written.
    """
    import pandas as pd

    files = []
    for name, frame in (
        ("joints.csv", result.joint_frame()),
        ("phases.csv", pd.DataFrame(result.phase_table())),
        ("zmp.csv", result.zmp_frame()),
        ("support_polygons.csv", result.polygon_frame()),
    ):
        path = out / name
        floats = frame.select_dtypes("float").columns
        frame[floats] = frame[floats] + 0.0  # −0.0 → 0.0 (prints as "0", not "-0")
        frame.to_csv(path, index=False, float_format="%.10g")
        files.append(path)
    summary = {"schema": "toeid/gait-result/1", **result.to_dict(), "robot_source": robot.source}
    files.append(write_yaml(out / "summary.yaml", summary))
    if plots:
        if robot.toe_joints:
            files.append(plot_toe_sweep(result, robot, out / "toe_swing.png"))
        files.append(plot_zmp(result, out / "zmp.png"))
        files.append(plot_sticks(result, robot, out / "sticks.png"))
    return files


def plot_toe_sweep(result: GaitResult, robot: Robot, path: Path) -> Path:
    """Fig. 10-like: the right toe through one steady step for several K and C."""
    gait = result.gait
    cases = [(k, 0.0004) for k in TOE_SWEEP_K] + [(0.6938, c) for c in TOE_SWEEP_C]
    t, angles = toe_angle_sweep(robot, gait, cases, side="r", dt=float(result.t[1] - result.t[0]))
    # the right foot's second swing is a steady one (the first is a start step)
    k = 2 if gait.steps > 2 else 0
    t0 = result.gait.start_time + k * gait.cycle_time + gait.toe_rotation_start - 0.05
    t1 = t0 + gait.cycle_time + 0.25
    m = (t >= t0) & (t <= t1)
    fig = Figure(8.0, 7.0, rows=2)
    ax = fig.axes
    for kk in TOE_SWEEP_K:
        fig.line(ax[0, 0], t[m], np.degrees(angles[(kk, 0.0004)][m]), label=f"K = {kk:g} N·m/rad")
    for c in TOE_SWEEP_C:
        fig.line(ax[1, 0], t[m], np.degrees(angles[(0.6938, c)][m]), label=f"C = {c:g} N·m·s/rad")
    ax[0, 0].set_title("Right toe through a steady step, C = 0.0004 N·m·s/rad")
    ax[1, 0].set_title("Right toe through a steady step, K = 0.6938 N·m/rad")
    t_lift = gait.start_time + k * gait.cycle_time + gait.double_support_time
    for a in ax[:, 0]:
        a.axvspan(t_lift, t_lift + gait.single_support_time, color="0.92", label="swing (SS)")
        a.set_xlabel("t [s]")
        a.set_ylabel("toe angle q_toe [deg] (about +y)")
        a.grid(alpha=0.4)
        a.legend(fontsize=8)
    return fig.save(path)


def plot_zmp(result: GaitResult, path: Path) -> Path:
    """Fig. 11-like: ZMP and COM over the footprints, and ZMP x, y against the polygon."""
    from matplotlib.patches import Polygon

    st = result.stability
    fig = Figure(10.0, 10.0, rows=3)
    ax = fig.axes
    top = ax[0, 0]
    seen: set[int] = set()
    for i in range(0, result.t.size, max(1, result.t.size // 400)):
        k = int(st.polygon_index[i])
        if k in seen:
            continue
        seen.add(k)
        top.add_patch(Polygon(st.polygons[k], closed=True, fill=False, lw=0.6, color="0.6"))
        for rect in st.passive_toes[k]:
            top.add_patch(Polygon(rect, closed=True, fill=True, alpha=0.08, color="tab:orange"))
    top.plot(result.zmp[:, 0], result.zmp[:, 1], color="tab:blue", lw=1.2, label="ZMP (Eq. 8)")
    top.plot(result.com[:, 0], result.com[:, 1], color="tab:green", lw=1.0, ls="--", label="COM")
    bad = st.unstable
    if bad.any():
        top.plot(result.zmp[bad, 0], result.zmp[bad, 1], "r.", ms=2, label="unstable")
    top.set_aspect("equal")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_title("ZMP in the support polygons (grey), passive toe links (orange)")
    top.legend(fontsize=8, loc="upper left")
    lo = np.array([st.polygons[k].min(axis=0) for k in st.polygon_index])
    hi = np.array([st.polygons[k].max(axis=0) for k in st.polygon_index])
    for j, (a, name) in enumerate(((ax[1, 0], "x"), (ax[2, 0], "y"))):
        a.fill_between(result.t, lo[:, j], hi[:, j], color="0.9", label="support polygon extent")
        fig.line(a, result.t, result.zmp[:, j], label=f"ZMP {name}")
        fig.line(a, result.t, result.com[:, j], ls="--", label=f"COM {name}")
        a.set_xlabel("t [s]")
        a.set_ylabel(f"{name} [m]")
        a.grid(alpha=0.4)
        a.legend(fontsize=8)
    i = int(np.argmin(st.margin))
    ax[1, 0].set_title(
        f"{'stable' if result.stable else 'UNSTABLE'}: minimum margin "
        f"{st.margin[i] * 1000:.1f} mm at t = {result.t[i]:.3f} s ({result.phase[i]})"
    )
    return fig.save(path)


def plot_sticks(result: GaitResult, robot: Robot, path: Path, *, snapshots: int = 10) -> Path:
    """Fig. 19-like: sagittal stick figures through one steady cycle (two steps)."""
    import pinocchio as pin

    gait = result.gait
    k = 1 if gait.steps > 2 else 0
    t0 = gait.start_time + k * gait.cycle_time
    times = np.linspace(t0, t0 + 2 * gait.cycle_time, snapshots)
    idx = np.clip(np.searchsorted(result.t, times), 0, result.t.size - 1)
    model = robot.model
    data = model.createData()
    chain = ["hip_pitch", "knee", "ankle_roll"]
    fig = Figure(14.0, 4.2)
    a = fig.ax()
    colors = {"r": "tab:red", "l": "tab:blue"}
    spacing = 0.75
    for n, i in enumerate(idx):
        pin.framesForwardKinematics(model, data, result.q[i])
        pelvis = result.q[i, 0:3]
        # a film strip: each snapshot centred on its own pelvis
        shift = np.array([n * spacing - pelvis[0], 0.0, 0.0])
        p0 = pelvis + shift
        a.plot([p0[0], p0[0]], [p0[2], p0[2] + 0.5], color="0.3", lw=3)
        for s in SIDES:
            pts = [pelvis]
            pts += [np.asarray(data.oMi[model.getJointId(f"{s}_{j}")].translation) for j in chain]
            f = robot.frames[s]
            foot = [f["heel"], f["toe_joint"], f["tip"]]
            fp = [np.asarray(data.oMf[model.getFrameId(x)].translation) for x in foot]
            leg = np.array(pts) + shift
            sole = np.array([pts[-1], fp[0], fp[1], pts[-1]]) + shift
            toe = np.array([fp[1], fp[2]]) + shift
            a.plot(leg[:, 0], leg[:, 2], "-o", ms=2, color=colors[s], lw=1.5)
            a.plot(sole[:, 0], sole[:, 2], "-", color=colors[s], lw=1.0)
            a.plot(toe[:, 0], toe[:, 2], "-", color="tab:orange", lw=2.0)
        a.plot(result.zmp[i, 0] + shift[0], 0.0, "k^", ms=5)
        a.text(
            p0[0], p0[2] + 0.55, f"{result.t[i]:.2f} s\n{result.phase[i]}", ha="center", fontsize=7
        )
    a.axhline(0.0, color="k", lw=0.8)
    a.set_aspect("equal")
    a.set_ylim(-0.05, 1.75)
    a.set_xticks([])
    a.set_xlabel(f"snapshots {spacing:g} m apart (x relative to each pelvis)")
    a.set_ylabel("z [m]")
    a.set_title(
        "One cycle, sagittal view, each snapshot centred on its pelvis (red right leg, "
        f"blue left, orange toe links, ▲ ZMP); D_c = {gait.stride_length:g} m"
    )
    return fig.save(path)
