"""Time plan + IK + toe ODE + ZMP of the shipped 4-step walk at 1 kHz, stage by stage.

Run: python benchmarks/bench_gait.py [--repeat N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from toeid.gait import plan_walk, read_gait_file
from toeid.gait.plan import plan_task_space
from toeid.gait.support import assess_stability
from toeid.gait.walk import _joint_rates, _rot_y, foot_points, solve_walk
from toeid.gait.zmp import link_motion, zmp_eq8
from toeid.robot import SIDES, load_robot
from toeid.robot.kinematics import solve_leg_ik


def _best(fn, repeat: int) -> tuple[float, float]:
    """Best wall-clock and best CPU time of the calling process [s]."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    robot = load_robot()
    gait = read_gait_file()
    dt = 1e-3
    plan = plan_task_space(gait, foot_points(robot))
    t = np.arange(round(plan.duration / dt) + 1) * dt
    n = t.size
    pelvis = plan.pelvis(t)
    feet = {s: plan.foot_motion(s, t) for s in SIDES}
    eye = np.broadcast_to(np.eye(3), (n, 3, 3))
    walk = solve_walk(robot, gait, dt=dt)
    toe_v = {s: walk.v[:, robot.v_index(f"{s}_toe")] for s in SIDES}
    toe_a = {s: walk.a[:, robot.v_index(f"{s}_toe")] for s in SIDES}
    links = link_motion(robot, walk.q, walk.v, walk.a)
    zmp = zmp_eq8(links, 9.81)

    rows = [
        (
            "task-space plan (splines, all samples)",
            lambda: (plan_task_space(gait, foot_points(robot)).foot_motion("r", t), plan.pelvis(t)),
        ),
        (
            "leg IK, both legs (analytic, vectorised)",
            lambda: [
                solve_leg_ik(robot, s, pelvis.pos, eye, feet[s].pos, _rot_y(feet[s].pitch), t=t)
                for s in SIDES
            ],
        ),
        (
            "q̇, q̈ through leg Jacobians",
            lambda: _joint_rates(robot, walk.q, pelvis.vel, pelvis.acc, feet, toe_v, toe_a, t),
        ),
        ("solve_walk (plan + IK + toe ODE + rates)", lambda: solve_walk(robot, gait, dt=dt)),
        (
            "link motion + Eq. 8 ZMP",
            lambda: zmp_eq8(link_motion(robot, walk.q, walk.v, walk.a), 9.81),
        ),
        ("support polygons + margin", lambda: assess_stability(t, foot_points(robot), feet, zmp)),
        ("plan_walk total", lambda: plan_walk(robot, gait, dt=dt)),
    ]
    print(
        f"shipped gait: {gait.steps} steps, {n} samples at {1 / dt:.0f} Hz "
        f"({plan.duration:.2f} s of walking); best of {args.repeat}"
    )
    print("(CPU time is less sensitive than wall time to other jobs on the machine)")
    print(f"{'stage':48s} {'wall [s]':>9s} {'CPU [s]':>9s} {'µs/sample':>10s}")
    for name, fn in rows:
        wall, cpu = _best(fn, args.repeat)
        print(f"{name:48s} {wall:9.3f} {cpu:9.3f} {wall / n * 1e6:10.1f}")
    del links


if __name__ == "__main__":
    main()
