"""Plots of a sweep: energy against each axis, the K–C heat map, the Pareto front."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from toeid.figure import Figure
from toeid.sweep.pareto import pareto_front
from toeid.sweep.row import PointStatus
from toeid.sweep.run import SweepRun

__all__ = ["write_sweep_plots"]

_COLORS = {"ok": "tab:blue", "unstable": "tab:orange", "unreachable": "tab:red", "error": "k"}
_LOG_AXES = ("stiffness", "damping")


def _energy_vs_axis(path: Path, run: SweepRun, name: str) -> None:
    rows = run.rows
    fig = Figure(7, 4.5)
    ax = fig.ax()
    x = np.array([r.values[name] for r in rows], dtype=float)
    e = np.array([r.energy for r in rows], dtype=float)
    status = np.array([r.status.value for r in rows])
    for st, color in _COLORS.items():
        sel = (status == st) & np.isfinite(e)
        if sel.any():
            ax.scatter(x[sel], e[sel], s=14, color=color, alpha=0.6, label=st)
    # The lowest energy of the ok points at each value: the envelope a designer reads.
    values = sorted({float(v) for v in x})
    low = [
        np.nanmin(np.where((x == v) & (status == "ok"), e, np.nan))
        if ((x == v) & (status == "ok")).any()
        else np.nan
        for v in values
    ]
    ax.plot(values, low, "-", color="tab:green", lw=1.5, label="lowest ok energy")
    failed = ~np.isfinite(e)
    if failed.any():
        ax.plot([], [], " ", label=f"{int(failed.sum())} points without energy")
    axis = next(a for a in run.design.axes if a.name == name)
    if name in _LOG_AXES or axis.log:
        ax.set_xscale("log")
    ax.set_xlabel(f"{name} [{axis.unit}]")
    ax.set_ylabel("energy ∫|P| dt [J]")
    ax.set_title(f"energy against {name} ({len(rows)} points)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.save(path)


def _heat_map(path: Path, run: SweepRun) -> bool:
    base = run.inputs.base_values
    others = [a for a in run.design.names if a not in _LOG_AXES]
    # The gait axes at the grid value nearest the base gait.
    at: dict[str, float] = {}
    for name in others:
        axis = next(a for a in run.design.axes if a.name == name)
        at[name] = min(axis.values, key=lambda v: abs(v - base[name]))
    ks = sorted(next(a for a in run.design.axes if a.name == "stiffness").values)
    cs = sorted(next(a for a in run.design.axes if a.name == "damping").values)
    grid = np.full((len(cs), len(ks)), np.nan)
    for r in run.rows:
        if all(r.values[n] == v for n, v in at.items()) and r.status is PointStatus.OK:
            grid[cs.index(r.values["damping"]), ks.index(r.values["stiffness"])] = r.energy
    fig = Figure(7, 5.5)
    ax = fig.ax()
    mesh = ax.pcolormesh(_edges(ks), _edges(cs), grid, shading="flat", cmap="viridis")
    fig.figure.colorbar(mesh, ax=ax, label="energy ∫|P| dt [J] (blank: not ok)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.plot([base["stiffness"]], [base["damping"]], "r*", ms=12, label="identified toe")
    ax.set_xlabel("toe stiffness K [N·m/rad]")
    ax.set_ylabel("toe damping C [N·m·s/rad]")
    where = ", ".join(f"{n} {v:g}" for n, v in at.items())
    ax.set_title("energy over K and C" + (f" ({where})" if where else " (base gait)"))
    ax.legend(fontsize=8, loc="upper left")
    fig.save(path)
    return True


def _edges(values: list[float]) -> NDArray[np.float64]:
    """Cell edges of a log-spaced axis (geometric midpoints)."""
    v = np.asarray(values, dtype=float)
    if len(v) == 1:
        return np.array([v[0] / 1.5, v[0] * 1.5])
    lv = np.log(v)
    mid = 0.5 * (lv[1:] + lv[:-1])
    edges: NDArray[np.float64] = np.exp(
        np.concatenate([[2 * lv[0] - mid[0]], mid, [2 * lv[-1] - mid[-1]]])
    )
    return edges


def _pareto(path: Path, run: SweepRun) -> None:
    rows = list(run.rows)
    e = np.array([r.energy for r in rows], dtype=float)
    m = np.array([r.min_zmp_margin_m for r in rows], dtype=float) * 1e3
    status = np.array([r.status.value for r in rows])
    fig = Figure(7, 4.5)
    ax = fig.ax()
    for st, color in _COLORS.items():
        sel = (status == st) & np.isfinite(e) & np.isfinite(m)
        if sel.any():
            ax.scatter(m[sel], e[sel], s=14, color=color, alpha=0.5, label=st)
    front = pareto_front(rows)
    if front:
        ax.plot(m[front], e[front], "-o", color="tab:green", ms=4, lw=1.5, label="Pareto front")
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("minimum ZMP margin [mm]")
    ax.set_ylabel("energy ∫|P| dt [J]")
    ax.set_title("energy against ZMP margin (lower energy, larger margin is better)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.save(path)


def write_sweep_plots(folder: Path, run: SweepRun) -> list[str]:
    """Write the sweep's plots into ``folder``; returns the file names."""
    names = []
    for axis in run.design.axes:
        if len(axis.values) > 1:
            name = f"energy_vs_{axis.name}.png"
            _energy_vs_axis(folder / name, run, axis.name)
            names.append(name)
    kc = {"stiffness", "damping"} <= set(run.design.names)
    if kc and _heat_map(folder / "energy_kc.png", run):
        names.append("energy_kc.png")
    if any(math.isfinite(r.energy) for r in run.rows):
        _pareto(folder / "pareto.png", run)
        names.append("pareto.png")
    return names
