"""Speed of toeid predict: µs per double-support sample, a 4-step walk, a 5 × 5 K–C sweep.

Run: python benchmarks/bench_predict.py [--quick]

Targets (issue): ≤ 100 µs per double-support sample with the paper's pinv split; < 1 s
for a 4-step walk at 1 kHz with and without the rigid-foot comparison; < 30 s for a
5 × 5 K–C sweep on 2 cores. The planner (toeid gait) is timed separately.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from toeid.dynamics.prediction import predict
from toeid.dynamics.robot_contacts import robot_dynamics
from toeid.dynamics.sweep import sweep_toe
from toeid.dynamics.trajectory import Trajectory
from toeid.gait import plan_walk, read_gait_file
from toeid.robot import load_robot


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
    args = parser.parse_args()
    repeat = 1 if args.quick else 3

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
                dyn.solve(
                    traj.q[i], traj.v[i], traj.a[i], {s: str(traj.contact[s][i]) for s in "rl"}
                )

        t_one, _ = best_of(one, repeat)
        sub = traj.q[ds], traj.v[ds], traj.a[ds], {s: traj.contact[s][ds] for s in "rl"}
        t_batch, _ = best_of(lambda dyn=dyn, sub=sub: dyn.solve_batch(*sub), repeat)
        rows.append((split, 1e6 * t_one / len(pick), 1e6 * t_batch / len(ds)))
    print("\nµs per double-support sample (target ≤ 100 with pinv)")
    print(f"{'split':<6}{'one sample':>12}{'trajectory':>12}")
    for split, a, b in rows:
        print(f"{split:<6}{a:>12.1f}{b:>12.1f}")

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
