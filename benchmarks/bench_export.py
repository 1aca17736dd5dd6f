"""Round-trip errors of ``toeid export``: the exported MJCF simulated in MuJoCo, identified again.

    MUJOCO_GL=egl python benchmarks/bench_export.py

Exports the shipped robot with the paper's toe (ωn = 60.3324 rad/s, ζ = 0.0181,
J = 1.906e-4 kg·m²) and the Table III knee transmission (J 0.787 A·s²/rad, C 5.375 A·s/rad,
B 2.852 A, Ki 5.904 N·m/A), then prints one table of relative errors:

- toe: held at 10°, released with gravity off (RK4 and implicit integrators), sampled
  at 240 Hz, fitted with toeid's decay fit; and the same release filmed with MuJoCo's
  offscreen renderer and run through ``toeid video`` (skipped without OpenGL);
- transmission: the knee driven by a chirp + sine torque on a fixed base, logged at
  500 Hz as current = torque / Ki, fitted with ``toeid bench-fit``; with the export's
  settings and with MuJoCo's default friction time constant, RK4 and noslip variants;
  and the friction-loss force against −Ki·B·sgn(θ̇) above 0.05 rad/s;
- whole robot: ``mj_inverse`` along a planned two-step walk with toeid's contact
  wrenches against ``toeid predict`` (transmission included), and the toes' MuJoCo
  spring–damper against −K(q − q0) − C·q̇.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pandas as pd
import yaml
from typer.testing import CliRunner

from toeid.export import build_mjcf, plan_export
from toeid.export.film import render_toe_clip
from toeid.export.replay import replay_inverse
from toeid.export.roundtrip import chirp_sine_torque, drive_joint, release_toe
from toeid.params import read_toe_file, read_transmission_file
from toeid.vibration import identify_toe
from toeid_cli.main import app

OMEGA_N, ZETA, TOE_J = 60.3324, 0.0181, 1.906e-4
KNEE = {"torque_constant": 5.904, "inertia": 0.787, "viscous": 5.375, "coulomb": 2.852}


def _inputs(folder: Path) -> tuple[Path, Path]:
    k = TOE_J * OMEGA_N**2
    toe = {
        "stiffness": k,
        "damping": 2 * ZETA * math.sqrt(k * TOE_J),
        "inertia": TOE_J,
        "natural_frequency": OMEGA_N,
        "damping_ratio": ZETA,
    }
    toe_path = folder / "toe.yaml"
    toe_path.write_text(yaml.safe_dump({"schema": "toeid/toe/1", "toe_joint": toe}))
    tr_path = folder / "transmission.yaml"
    tr_path.write_text(yaml.safe_dump({"schema": "toeid/transmission/1", "joints": {"knee": KNEE}}))
    return toe_path, tr_path


def _pct(got: float, want: float) -> str:
    return f"{100 * (got / want - 1):+.4f} %"


def _bench_fit(rec, folder: Path, name: str):
    ki = KNEE["torque_constant"]
    log = folder / f"{name}.csv"
    pd.DataFrame({"t_s": rec.t, "angle_rad": rec.angle, "current_A": rec.torque / ki}).to_csv(
        log, index=False
    )
    out = folder / f"{name}.yaml"
    args = ["bench-fit", str(log), "--ki", str(ki), "--joint", "knee", "-o", str(out)]
    result = CliRunner().invoke(app, [*args, "--no-sensitivity"])
    if result.exit_code:
        sys.exit(result.output)
    return read_transmission_file(out).joints["knee"]


def main() -> None:
    """Print the round-trip error table."""
    folder = Path(tempfile.mkdtemp(prefix="bench_export_"))
    toe_path, tr_path = _inputs(folder)
    plan = plan_export(transmission=tr_path, toe=toe_path)
    xml = build_mjcf(plan)
    toe = read_toe_file(toe_path).toe_joint
    rows: list[tuple[str, str, str, str]] = []

    for integrator in ("RK4", "implicit"):
        rec = release_toe(xml, integrator=integrator)
        fit = identify_toe(rec.t, rec.angle, inertia=TOE_J)
        rows.append(
            (
                f"toe release, {integrator}",
                f"ωn {_pct(fit.omega_n, toe.natural_frequency)}",
                f"ζ {_pct(fit.zeta, toe.damping_ratio)}",
                "limits 0.05 %, 0.5 %",
            )
        )
    rec = release_toe(xml, duration=3.0)
    try:
        render_toe_clip(xml, rec, folder / "release.mp4")
    except Exception as err:  # no OpenGL backend: report and go on
        rows.append(("toe release, filmed", f"skipped ({type(err).__name__})", "", ""))
    else:
        out = folder / "toe_again.yaml"
        args = ["video", str(folder / "release.mp4"), "--inertia", str(TOE_J)]
        result = CliRunner().invoke(app, [*args, "--marker", "light", "-o", str(out)])
        if result.exit_code:
            sys.exit(result.output)
        again = read_toe_file(out).toe_joint
        rows.append(
            (
                "toe release, filmed → toeid video",
                f"ωn {_pct(again.natural_frequency, toe.natural_frequency)}",
                f"ζ {_pct(again.damping_ratio, toe.damping_ratio)}",
                "320×240, 240 fps, H.264 qp 0",
            )
        )

    ki_b = KNEE["torque_constant"] * KNEE["coulomb"]
    variants = {
        "export settings": {},
        "MuJoCo default solreffriction 0.02": {"solref_friction": (0.02, 1.0)},
        "export + noslip_iterations 20": {"noslip_iterations": 20},
        "export, RK4 at 0.1 ms": {"timestep": 1e-4, "integrator": mujoco.mjtIntegrator.mjINT_RK4},
    }
    for label, solver in variants.items():
        drive = drive_joint(xml, "r_knee", chirp_sine_torque(120.0), solver=solver)
        fit = _bench_fit(drive, folder, "knee")
        sliding = np.abs(drive.velocity) > 0.05
        friction_err = np.abs(drive.friction + ki_b * np.sign(drive.velocity))[sliding].max()
        # Fastest sample whose friction force is still below 99.9 % of Ki·B: where the
        # soft constraint stops acting as a regulariser and becomes B·sgn(θ̇).
        soft = np.abs(drive.friction) < 0.999 * ki_b
        v_soft = float(np.abs(drive.velocity)[soft].max()) if soft.any() else 0.0
        rows.append(
            (
                f"knee drive, {label}",
                f"J {_pct(fit.inertia, KNEE['inertia'])}  C {_pct(fit.viscous, KNEE['viscous'])}",
                f"B {_pct(fit.coulomb, KNEE['coulomb'])}",
                f"friction: max |Δ| {friction_err / ki_b:.1e}·Ki·B above 0.05 rad/s, "
                f"unsaturated up to {v_soft:.3f} rad/s",
            )
        )

    from toeid.dynamics import Trajectory, predict, robot_dynamics
    from toeid.gait import plan_walk, read_gait_file

    robot = plan.robot
    gait = dataclasses.replace(
        read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3, dt=0.01
    )
    traj = Trajectory.from_gait(plan_walk(robot, gait))
    pred = predict(robot, traj, transmission=plan.transmission_file, ds_split="qp")
    frames = {
        p.name: p.frame
        for foot in robot_dynamics(robot).feet.values()
        for patches in foot.states.values()
        for p in patches
    }
    rep = replay_inverse(xml, robot, traj, pred.multibody.patch_wrench, frames)
    scale = float(np.abs(pred.tau).max())
    rows.append(
        (
            f"walk, mj_inverse vs predict ({len(traj.t)} samples)",
            f"τ max |Δ|/max|τ| {np.abs(rep.tau - pred.tau).max() / scale:.1e}",
            f"toe spring-damper max |Δ| {np.abs(rep.toe_passive - pred.toe_torque).max():.1e} N·m",
            f"base {np.abs(rep.base).max() / scale:.1e}; limit 1e-6",
        )
    )

    width = [max(len(r[i]) for r in rows) for i in range(4)]
    for r in rows:
        print("  ".join(c.ljust(width[i]) for i, c in enumerate(r)).rstrip())


if __name__ == "__main__":
    main()
