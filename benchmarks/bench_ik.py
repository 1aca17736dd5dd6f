"""Leg IK speed: per sample (single calls) and vectorised over a 4-step walk at 1 kHz.

Run: python benchmarks/bench_ik.py [--repeat 5]

The walk-like trajectory is synthetic (pelvis sway and bob, ankles stepping 0.4 m with
10° heel-off/heel-strike pitch), 4 steps of 1.0 s plus 1 s start and stop, sampled at
1 kHz. The last column checks the solution against Pinocchio forward kinematics.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from toeid.robot import configuration, frame_poses, load_robot, solve_leg_ik


def walk_like(n: int) -> dict[str, np.ndarray]:
    t = np.arange(n) * 1e-3
    phase = 2 * np.pi * t / 2.0  # one cycle = two steps
    pelvis = np.stack([0.2 * t, 0.05 * np.sin(phase), 0.90 + 0.01 * np.cos(2 * phase)], axis=1)
    out = {"t": t, "pelvis": pelvis}
    for side, sign, shift in (("r", -1.0, 0.0), ("l", 1.0, np.pi)):
        swing = np.clip(np.sin(phase + shift), 0.0, None)
        ankle = np.stack(
            [0.2 * t + 0.1 * np.sin(phase + shift), np.full(n, sign * 0.115), 0.112 + 0.06 * swing],
            axis=1,
        )
        pitch = np.radians(10.0) * np.sin(2 * (phase + shift)) * swing
        c, s = np.cos(pitch), np.sin(pitch)
        rot = np.zeros((n, 3, 3))
        rot[:, 0, 0], rot[:, 0, 2], rot[:, 1, 1], rot[:, 2, 0], rot[:, 2, 2] = c, s, 1, -s, c
        out[side] = ankle
        out[side + "_rot"] = rot
    return out


def best_of(repeat: int, fn) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    robot = load_robot()
    eye = np.eye(3)
    n_walk = 6000  # 4 steps × 1.0 s + 1 s start + 1 s stop at 1 kHz
    walk = walk_like(n_walk)

    def single() -> None:
        for i in range(200):
            solve_leg_ik(robot, "r", walk["pelvis"][i], eye, walk["r"][i], walk["r_rot"][i])

    def both_legs(n: int):
        def run() -> dict[str, np.ndarray]:
            return {
                s: solve_leg_ik(
                    robot,
                    s,
                    walk["pelvis"][:n],
                    eye,
                    walk[s][:n],
                    walk[s + "_rot"][:n],
                    t=walk["t"][:n],
                )
                for s in "rl"
            }

        return run

    rows = [("single call, 1 leg", 200, best_of(args.repeat, single) / 200)]
    for n in (1000, n_walk):
        rows.append((f"vectorised, 2 legs, {n} samples", n, best_of(args.repeat, both_legs(n)) / n))
    legs = both_legs(n_walk)()
    q = configuration(robot, walk["pelvis"], eye, legs)
    t0 = time.perf_counter()
    poses = frame_poses(robot, q, ["r_ankle_roll", "l_ankle_roll"])
    fk = (time.perf_counter() - t0) / n_walk
    err = max(np.max(np.abs(poses[f"{s}_ankle_roll"][0] - walk[s])) for s in "rl")
    print(f"robot {robot.name}, {n_walk} samples = 4-step walk at 1 kHz, best of {args.repeat}")
    print(f"{'case':<36}{'samples':>8}{'µs/sample':>12}{'total ms':>10}")
    for name, n, per in rows:
        print(f"{name:<36}{n:>8}{per * 1e6:>12.2f}{per * n * 1e3:>10.2f}")
    rows.append(("Pinocchio FK check, 2 frames", n_walk, fk))
    for name, n, per in rows[-1:]:
        print(f"{name:<36}{n:>8}{per * 1e6:>12.2f}{per * n * 1e3:>10.2f}")
    print(f"max ankle position error of IK → FK: {err:.2e} m")


if __name__ == "__main__":
    main()
