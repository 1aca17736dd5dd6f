"""Speed of toeid predict: the whole command by stage, per-sample solves, a K–C sweep.

Run: python benchmarks/bench_predict.py [--quick] [--process-only]

1. The whole ``toeid predict`` process on the shipped 4-step walk (plain and with
   ``--compare-rigid``), wall and CPU time, best of a few runs (targets: ≤ 2 s and ≤ 3 s
   wall on 2 cores), then the same work broken down by stage in this process.
2. µs per double-support sample (one sample = the N = 1 case of the solver; the whole
   trajectory), per split; target ≤ 100 µs per sample with pinv over a trajectory.
3. A 5 × 5 K–C sweep on 2 cores (target < 30 s).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from toeid.dynamics.prediction import predict
from toeid.dynamics.robot_contacts import robot_dynamics
from toeid.dynamics.solver import solve, solve_sample
from toeid.dynamics.sweep import sweep_toe
from toeid.dynamics.trajectory import Trajectory
from toeid.gait import plan_walk, read_gait_file
from toeid.robot import load_robot

#: The paper's toe (§2) and the README's bench fit of knees and ankle pitches (Table III).
TOE = {
    "schema": "toeid/toe/1",
    "toe_joint": {
        "stiffness": 0.6938,
        "damping": 0.0004,
        "inertia": 1.906e-4,
        "natural_frequency": 60.3324,
        "damping_ratio": 0.0181,
    },
}
ENTRY = {"inertia": 0.787, "viscous": 5.375, "coulomb": 2.852}
TRANSMISSION = {
    "schema": "toeid/transmission/1",
    "joints": {
        "knee": {"torque_constant": 5.904, **ENTRY},
        "ankle_pitch": {"torque_constant": 4.428, **ENTRY},
    },
}


def whole_process(folder: Path, extra: list[str], repeat: int) -> tuple[float, float]:
    """Best wall time and its CPU time (user + sys, children included) of toeid predict."""
    toeid = shutil.which("toeid", path=str(Path(sys.executable).parent)) or "toeid"
    args = [toeid, "predict", "--toe", str(folder / "toe.yaml")]
    args += ["--transmission", str(folder / "transmission.yaml"), *extra]
    best = (float("inf"), 0.0)
    for k in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([*args, "-o", str(folder / f"out{k}")], check=True, capture_output=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best = min(best, (wall, cpu))
    return best


def stages(folder: Path, compare_rigid: bool) -> list[tuple[str, float]]:
    """The command's work stage by stage in this process (serial: no child processes)."""
    from toeid.dynamics.balance import energy_balance
    from toeid.dynamics.plots import write_plots
    from toeid.dynamics.report import PredictionReport
    from toeid.dynamics.trajectory import trajectory_frame
    from toeid.dynamics.transmission import map_transmission
    from toeid.dynamics.writer import write_csv
    from toeid.io import write_yaml
    from toeid.params import read_toe_file, read_transmission_file

    out: list[tuple[str, float]] = []

    def timed(label, fn):
        t0 = time.perf_counter()
        value = fn()
        out.append((label, time.perf_counter() - t0))
        return value

    toe = timed("read toe.yaml, transmission.yaml", lambda: read_toe_file(folder / "toe.yaml"))
    tfile = read_transmission_file(folder / "transmission.yaml")
    robot = timed("load robot (URDF)", lambda: load_robot(toe=toe.toe_joint))
    mapping = map_transmission(tfile, robot.actuated_joints, passive=robot.toe_joints)
    gait = read_gait_file(None)
    result = timed("plan walk (IK, toe Eq. 9, Eq. 8 ZMP)", lambda: plan_walk(robot, gait))
    traj = Trajectory.from_gait(result)
    pred = timed(
        "predict (Eq. 11 + Eq. 12)", lambda: predict(robot, traj, transmission_map=mapping)
    )
    balance = timed("energy balance", lambda: energy_balance(robot, traj, pred))
    rigid = None
    if compare_rigid:
        rrobot = timed("rigid: load robot", lambda: load_robot(rigid_feet=True))
        rres = timed("rigid: plan walk", lambda: plan_walk(rrobot, gait))
        rtraj = Trajectory.from_gait(rres)
        rigid = timed("rigid: predict", lambda: predict(rrobot, rtraj, transmission_map=mapping))
    report = PredictionReport(pred, robot, traj, rigid=rigid, balance=balance)
    tmp = folder / "stages"
    tmp.mkdir(exist_ok=True)
    timed("summary.yaml", lambda: write_yaml(tmp / "summary.yaml", report.to_dict()))
    timed("timeseries.csv", lambda: write_csv(pred.to_frame(), tmp / "timeseries.csv"))
    timed("joints.csv", lambda: write_csv(trajectory_frame(traj, robot), tmp / "joints.csv"))
    if rigid is not None:
        timed("timeseries_rigid.csv", lambda: write_csv(rigid.to_frame(), tmp / "r.csv"))
    timed("plots (3 PNG, first imports matplotlib)", lambda: write_plots(tmp, report))
    return out


def best_of(fn, repeat=3):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="3 × 3 sweep, fewer repeats")
    parser.add_argument("--process-only", action="store_true", help="only the whole command")
    args = parser.parse_args()
    repeat = 1 if args.quick else 3

    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        (folder / "toe.yaml").write_text(yaml.safe_dump(TOE), encoding="utf-8")
        (folder / "transmission.yaml").write_text(yaml.safe_dump(TRANSMISSION), encoding="utf-8")
        print("\nwhole process: toeid predict on the shipped 4-step walk (9,041 samples)")
        print(f"{'command':<34}{'wall [s]':>10}{'CPU [s]':>10}{'target':>9}")
        for label, extra, target in (
            ("predict", [], 2.0),
            ("predict --compare-rigid", ["--compare-rigid"], 3.0),
        ):
            wall, cpu = whole_process(folder, extra, repeat)
            print(f"{label:<34}{wall:>10.2f}{cpu:>10.2f}{target:>9.1f}")
        if args.process_only:
            return
        for compare in (False, True):
            title = "with --compare-rigid" if compare else "plain"
            print(f"\nstages in one process, {title} (serial; the command overlaps some)")
            rows = stages(folder, compare)
            for label, sec in rows:
                print(f"  {label:<44}{sec:>8.3f} s")
            print(f"  {'sum':<44}{sum(s for _, s in rows):>8.3f} s")

    robot = load_robot()
    rigid = load_robot(rigid_feet=True)
    gait = read_gait_file(None)
    print(f"gait: {gait.steps} steps at dt = {gait.dt * 1e3:g} ms; {os.cpu_count()} cores")

    t_plan, result = best_of(lambda: plan_walk(robot, gait), repeat)
    traj = Trajectory.from_gait(result)
    t_plan_rigid, rresult = best_of(lambda: plan_walk(rigid, gait), repeat)
    rtraj = Trajectory.from_gait(rresult)
    n = len(traj)
    ds = np.flatnonzero((traj.contact["r"] != "swing") & (traj.contact["l"] != "swing"))

    rows = []
    for split in ("pinv", "zmp", "qp"):
        dyn = robot_dynamics(robot, ds_split=split)
        pick = ds[:: max(1, len(ds) // 400)]

        def one(dyn=dyn, pick=pick):
            for i in pick:
                solve_sample(
                    dyn,
                    traj.q[i],
                    traj.v[i],
                    traj.a[i],
                    {s: str(traj.contact[s][i]) for s in "rl"},
                )

        t_one, _ = best_of(one, repeat)
        sub = traj.q[ds], traj.v[ds], traj.a[ds], {s: traj.contact[s][ds] for s in "rl"}
        t_batch, _ = best_of(lambda dyn=dyn, sub=sub: solve(dyn, *sub), repeat)
        rows.append((split, 1e6 * t_one / len(pick), 1e6 * t_batch / len(ds)))
    print("\nµs per double-support sample (target ≤ 100 with pinv over a trajectory)")
    print(f"{'split':<6}{'one sample (N = 1)':>20}{'trajectory':>12}")
    for split, a, b in rows:
        print(f"{split:<6}{a:>20.1f}{b:>12.1f}")

    t_pred, _ = best_of(lambda: predict(robot, traj), repeat)
    t_pred_r, _ = best_of(lambda: predict(rigid, rtraj), repeat)
    print(f"\n4-step walk at 1 kHz ({n} samples), pinv split (target < 1 s each)")
    print(f"{'predict, passive toes':<40}{t_pred:>8.3f} s")
    print(f"{'predict, toes + rigid comparison':<40}{t_pred + t_pred_r:>8.3f} s")
    print(f"{'planner (toeid gait), passive toes':<40}{t_plan:>8.3f} s")
    print(f"{'planner (toeid gait), rigid feet':<40}{t_plan_rigid:>8.3f} s")

    k = 3 if args.quick else 5
    ks = np.geomspace(0.7, 70.0, k).tolist()
    cs = np.geomspace(0.0004, 0.04, k).tolist()
    modes = [("one plan, checked (default)", None)]
    if not args.quick:
        modes.append(("re-plan every point", True))
    for label, replan in modes:
        t0 = time.perf_counter()
        sweep = sweep_toe(
            None,
            gait,
            ks,
            cs,
            base_stiffness=robot.toe_stiffness,
            base_damping=robot.toe_damping,
            workers=2,
            replan=replan,
        )
        dt = time.perf_counter() - t0
        print(f"\n{k} × {k} K–C sweep on 2 cores, {label}: {dt:.1f} s (target < 30 s)")
    print(sweep.summary())


if __name__ == "__main__":
    main()
