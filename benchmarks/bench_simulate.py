"""Speed of ``toeid simulate`` on the shipped walk: stage by stage, and the whole command.

Run: python benchmarks/bench_simulate.py [--repeat N] [--video]

1. Stage by stage in this process, pinned to one core (``os.sched_setaffinity``): the
   export plan and the simulation model, the prediction (the feedforward, with all three
   double-support splits), the reference and the gains, each run (assisted, free) with
   its simulated time over its wall time (target ≥ 5× real time at the 1 kHz step), the
   comparisons, the plot, the folder's writing. A bare ``mj_step`` loop over the same
   number of steps shows what MuJoCo itself costs of a run.
2. The whole ``toeid simulate`` process (both runs, the plot; target < 30 s), and with
   ``--compare-rigid`` (four runs, two plots), wall and CPU time and the load average
   around it, best and median of ``--repeat`` runs; with ``--video`` also the command
   with ``--video`` (its film is extra, not in the target).

The inputs are the README pipeline's: ``toe.yaml`` from the shipped toe clip and the
knee and ankle-pitch bench fits in ``transmission.yaml``, made first by the same
commands. On a shared machine the wall time follows the load; the CPU time is the work.
"""

from __future__ import annotations

import argparse
import logging
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
PIPELINE = [
    ["video", "data/video/toe_vibration_240fps.mp4", "--inertia", "1.906e-4", "-o", "{d}/toe.yaml"],
    *(
        [
            "bench-fit",
            *sorted(str(p) for p in (REPO / "data/bench").glob(f"{joint}_trial*.csv")),
            *("--ki", ki, "--joint", joint, "-o", "{d}/transmission.yaml"),
        ]
        for joint, ki in (("knee", "5.904"), ("ankle_pitch", "4.428"))
    ),
]


_MAIN = "from toeid_cli.main import main; main()"


def _toeid(args: list[str], folder: Path) -> tuple[float, float]:
    """Run ``toeid ARGS``; (wall, CPU of the child) [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", _MAIN, *[a.format(d=folder) for a in args]],
        cwd=REPO,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


class Stages:
    """Wall and CPU time of named stages, in order."""

    def __init__(self) -> None:
        self.rows: list[tuple[str, float, float, str]] = []

    def time(self, name: str, fn: Any, note: str = "") -> Any:
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        self.rows.append((name, time.perf_counter() - t0, time.process_time() - c0, note))
        return out

    def print(self) -> None:
        print(f"{'stage':<44} {'wall [s]':>9} {'CPU [s]':>9}  note")
        for name, wall, cpu, note in self.rows:
            print(f"{name:<44} {wall:9.3f} {cpu:9.3f}  {note}")
        wall = sum(r[1] for r in self.rows)
        cpu = sum(r[2] for r in self.rows)
        print(f"{'sum':<44} {wall:9.3f} {cpu:9.3f}")


def _stages(folder: Path) -> None:
    import mujoco

    from toeid.dynamics import PredictOptions, map_transmission, predict, run_prediction
    from toeid.export.plan import plan_export
    from toeid.simulate import (
        SimulateOptions,
        build_reference,
        build_sim_model,
        compare_run,
        drive_gains,
        simulate_run,
        simulate_walk,
        write_simulation,
    )
    from toeid.simulate.plots import draw_simulation

    st = Stages()
    toe, tr = folder / "toe.yaml", folder / "transmission.yaml"
    plan = st.time("export plan", lambda: plan_export(transmission=tr, toe=toe))
    sim = st.time("simulation model (MJCF, compile)", lambda: build_sim_model(plan))
    report = st.time(
        "prediction (feedforward, pinv)",
        lambda: run_prediction(
            toe=plan.toe_file,
            toe_path=toe,
            transmission=plan.transmission_file,
            transmission_path=tr,
            options=PredictOptions(),
        ),
    )
    traj, pred, robot = report.trajectory, report.prediction, report.robot
    mapping = map_transmission(
        plan.transmission_file, robot.actuated_joints, passive=robot.toe_joints, path=str(tr)
    )
    splits = {"pinv": pred}
    for split in ("zmp", "qp"):
        splits[split] = st.time(
            f"prediction, {split} split (contact comparison)",
            lambda s=split: predict(robot, traj, transmission_map=mapping, ds_split=s),
        )
    ref = st.time("reference (plan at 1 ms)", lambda: build_reference(sim, traj, pred))
    gains = st.time(
        "gains (reflected inertia)", lambda: drive_gains(sim, ref.qpos[0], bandwidth=4.0)
    )
    labels = {"phase": traj.phase, "contact": traj.contact}
    steps = len(ref) + round(SimulateOptions().settle / ref.timestep)
    simulated = steps * ref.timestep  # the walk and the settling before it [s]

    def speed() -> str:
        _, wall, cpu, _ = st.rows[-1]
        return f"{simulated / wall:.1f}x real time ({simulated / cpu:.1f}x of its CPU time)"

    runs = {}
    for name in ("assisted", "free"):
        runs[name] = st.time(
            f"{name} run ({steps} steps with the settling)",
            lambda n=name: simulate_run(sim, ref, gains, assisted=n == "assisted", **labels),
        )
        st.rows[-1] = (*st.rows[-1][:3], speed())
    m = sim.model
    d = mujoco.MjData(m)
    d.qpos[:] = ref.qpos[0]

    def bare() -> None:
        for _ in range(steps):
            mujoco.mj_step(m, d)

    st.time(f"bare mj_step x {steps} (no control, no record)", bare)
    st.rows[-1] = (*st.rows[-1][:3], speed())
    for name, run in runs.items():
        st.time(
            f"comparison, {name}",
            lambda r=run: compare_run(
                r, sim, ref, traj, splits, feedforward_split="pinv", friction=0.6
            ),
        )
    full = simulate_walk(toe=toe, transmission=tr)  # the report the last stages take
    st.time("plot (simulate.png)", lambda: draw_simulation(full))
    with tempfile.TemporaryDirectory() as tmp:
        st.time(
            "writing the folder (YAML, CSVs, XML; no plot)",
            lambda: write_simulation(Path(tmp) / "out", full, plots=False),
        )
    st.print()


def _whole(folder: Path, repeat: int, video: bool) -> None:
    variants = [("toeid simulate", []), ("toeid simulate --compare-rigid", ["--compare-rigid"])]
    if video:
        variants.append(("toeid simulate --video", ["--video", "{d}/walk.mp4"]))
    print(f"\n{'command':<32} {'best [s]':>9} {'median [s]':>11} {'CPU [s]':>9} {'load':>6}")
    for name, extra in variants:
        walls, cpus = [], []
        for _ in range(repeat):
            args = ["simulate", "--toe", "{d}/toe.yaml", "--transmission", "{d}/transmission.yaml"]
            wall, cpu = _toeid([*args, "-o", "{d}/out", *extra], folder)
            walls.append(wall)
            cpus.append(cpu)
        load = os.getloadavg()[0]
        print(
            f"{name:<32} {min(walls):9.2f} {statistics.median(walls):11.2f} "
            f"{statistics.median(cpus):9.2f} {load:6.2f}"
        )


def main() -> None:
    """Print both tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="Runs of the whole command.")
    parser.add_argument("--video", action="store_true", help="Also time --video.")
    args = parser.parse_args()
    logging.getLogger("toeid").setLevel(logging.ERROR)  # the README files' known warning
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for step in PIPELINE:
            _toeid(step, folder)
        allowed = os.sched_getaffinity(0)
        cpu = sorted(allowed)[-1]
        os.sched_setaffinity(0, {cpu})
        print(f"stages in one process on core {cpu} (load {os.getloadavg()[0]:.2f})\n")
        _stages(folder)
        os.sched_setaffinity(0, allowed)
        _whole(folder, args.repeat, args.video)


if __name__ == "__main__":
    main()
