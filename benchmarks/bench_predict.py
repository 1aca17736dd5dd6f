"""Speed of toeid predict: the whole command by stage, per-sample solves, a K–C sweep.

Run: python benchmarks/bench_predict.py [--quick] [--process-only] [--repeat N]

1. The whole ``toeid predict`` process on the shipped 4-step walk (plain and with
   ``--compare-rigid``): wall time, CPU time (user + sys of the process and its
   children) and the 1-minute load average around each run, best and median of a few runs
   (targets: ≤ 2 s and ≤ 3 s wall on 2 cores). On a shared machine the wall time
   follows the load; the CPU time is the work done.
2. The same work stage by stage, serially, in a fresh process (its imports are
   stages too), wall and CPU time of each.
3. µs per double-support sample (one sample = the N = 1 case of the solver; the whole
   trajectory), per split; target ≤ 100 µs per sample with pinv over a trajectory.
4. A 5 × 5 K–C sweep on 2 cores (target < 30 s).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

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


#: How the command runs its children: as the load decides (toeid.background.spare_core),
#: always beside the main walk, or never (everything inline).
MODES = {
    "as run": None,
    "overlap": "import toeid.background as b; b.spare_core = lambda: True",
    "serial": "import os; os.cpu_count = lambda: 1",
}


def whole_process(folder: Path, extra: list[str], repeat: int, mode: str) -> dict[str, float]:
    """Best wall time of toeid predict (its CPU time, children included, and load average
    in that run), the least CPU time, and the median wall and CPU time of the runs."""
    toeid = shutil.which("toeid", path=str(Path(sys.executable).parent)) or "toeid"
    head = [toeid]
    if MODES[mode] is not None:
        code = f"{MODES[mode]}; import sys; from toeid_cli.main import main; sys.exit(main())"
        head = [sys.executable, "-c", code]
    args = [*head, "predict", "--toe", str(folder / "toe.yaml")]
    args += ["--transmission", str(folder / "transmission.yaml"), *extra]
    if not (folder / "pycache").exists():  # fill the bytecode cache, untimed
        subprocess.run(
            [*args, "-o", str(folder / "warm")], check=True, capture_output=True, env=_env(folder)
        )
        shutil.rmtree(folder / "warm")
    runs = []
    for k in range(repeat):
        load0 = os.getloadavg()[0]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(
            [*args, "-o", str(folder / f"out{k}")],
            check=True,
            capture_output=True,
            env=_env(folder),
        )
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        runs.append({"wall": wall, "cpu": cpu, "load": max(load0, os.getloadavg()[0])})
        shutil.rmtree(folder / f"out{k}")
    best = min(runs, key=lambda r: r["wall"])
    return {
        **best,
        "cpu_min": min(r["cpu"] for r in runs),
        "wall_median": statistics.median(r["wall"] for r in runs),
        "cpu_median": statistics.median(r["cpu"] for r in runs),
    }


def _env(folder: Path) -> dict[str, str]:
    """The environment of a timed run: Python's bytecode cache on, in the run folder.

    An installed toeid imports compiled bytecode; an editable install under
    ``PYTHONDONTWRITEBYTECODE`` compiles every module on every run (~0.2 s more).
    :func:`whole_process` fills the cache with one untimed run first.
    """
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    return {**env, "PYTHONPYCACHEPREFIX": str(folder / "pycache")}


def stages(folder: Path, compare_rigid: bool) -> list[tuple[str, float, float]]:
    """The command's work stage by stage in this process: (label, wall [s], CPU [s]).

    Serial (no child processes); meant to run in a fresh process so that the first
    imports of numpy, Pinocchio, pyarrow and matplotlib are stages of their own (the
    command imports neither SciPy nor pandas; the last row says whether that held).
    """
    out: list[tuple[str, float, float]] = []

    def timed(label: str, fn: Any) -> Any:
        t0, c0 = time.perf_counter(), time.process_time()
        value = fn()
        out.append((label, time.perf_counter() - t0, time.process_time() - c0))
        return value

    def imports() -> None:
        import numpy  # noqa: F401
        import pinocchio  # noqa: F401

        import toeid.dynamics.run  # noqa: F401

    timed("import numpy, pinocchio, toeid", imports)
    from toeid.dynamics.balance import energy_balance
    from toeid.dynamics.prediction import predict
    from toeid.dynamics.report import PredictionReport
    from toeid.dynamics.trajectory import Trajectory, trajectory_columns
    from toeid.dynamics.transmission import map_transmission
    from toeid.dynamics.writer import write_csv
    from toeid.gait import plan_walk, read_gait_file
    from toeid.io import write_yaml
    from toeid.params import read_toe_file, read_transmission_file
    from toeid.robot import load_robot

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
    timed("import pyarrow", lambda: __import__("pyarrow.csv"))
    timed("timeseries.csv", lambda: write_csv(pred.to_columns(), tmp / "timeseries.csv"))
    timed("joints.csv", lambda: write_csv(trajectory_columns(traj, robot), tmp / "joints.csv"))
    if rigid is not None:
        timed("timeseries_rigid.csv", lambda: write_csv(rigid.to_columns(), tmp / "r.csv"))

    def mpl() -> None:
        import matplotlib.backends.backend_agg
        import matplotlib.figure  # noqa: F401

        import toeid.dynamics.plots  # noqa: F401

    timed("import matplotlib", mpl)
    from toeid.dynamics.plots import write_plots

    timed("plots (3 PNG; the first pays for fonts)", lambda: write_plots(tmp, report))
    heavy = [m for m in ("scipy", "pandas") if m in sys.modules]
    out.append((f"imported: {', '.join(heavy) or 'no scipy, no pandas'}", 0.0, 0.0))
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
    parser.add_argument("--repeat", type=int, help="runs of each whole command (best wall)")
    parser.add_argument("--stages", metavar="FOLDER", help=argparse.SUPPRESS)
    parser.add_argument("--compare-rigid", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    repeat = args.repeat or (1 if args.quick else 3)

    if args.stages is not None:
        rows = stages(Path(args.stages), args.compare_rigid)
        print(json.dumps(rows))
        return
    print(f"{os.cpu_count()} cores, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        (folder / "toe.yaml").write_text(yaml.safe_dump(TOE), encoding="utf-8")
        (folder / "transmission.yaml").write_text(yaml.safe_dump(TRANSMISSION), encoding="utf-8")
        print(f"\nwhole process: toeid predict on the shipped 4-step walk, best of {repeat}")
        print("(children: 'as run' forks when a core is idle; 'overlap' always, 'serial' never)")
        print(
            f"{'command':<26}{'children':>9}{'wall [s]':>9}{'CPU [s]':>9}{'min CPU':>9}"
            f"{'med wall':>9}{'med CPU':>9}{'load':>7}{'target':>8}"
        )
        for label, extra, target in (
            ("predict", [], 2.0),
            ("predict --compare-rigid", ["--compare-rigid"], 3.0),
        ):
            for mode in MODES:
                r = whole_process(folder, extra, repeat, mode)
                print(
                    f"{label:<26}{mode:>9}{r['wall']:>9.2f}{r['cpu']:>9.2f}{r['cpu_min']:>9.2f}"
                    f"{r['wall_median']:>9.2f}{r['cpu_median']:>9.2f}{r['load']:>7.2f}"
                    f"{target:>8.1f}"
                )
        if args.process_only:
            return
        for compare in (False, True):
            title = "with --compare-rigid" if compare else "plain"
            cmd = [sys.executable, __file__, "--stages", str(folder)]
            done = subprocess.run(
                [*cmd, *(["--compare-rigid"] if compare else [])],
                check=True,
                capture_output=True,
                text=True,
                env=_env(folder),
            )
            rows = json.loads(done.stdout.strip().splitlines()[-1])
            print(f"\nstages, {title}: serial, in a fresh process (the command overlaps some)")
            print(f"  {'stage':<44}{'wall [s]':>9}{'CPU [s]':>9}")
            for label, wall, cpu in rows:
                print(f"  {label:<44}{wall:>9.3f}{cpu:>9.3f}")
            total_w, total_c = sum(r[1] for r in rows), sum(r[2] for r in rows)
            print(f"  {'sum':<44}{total_w:>9.3f}{total_c:>9.3f}")

    import numpy as np

    from toeid.dynamics.prediction import predict
    from toeid.dynamics.robot_contacts import robot_dynamics
    from toeid.dynamics.solver import solve, solve_sample
    from toeid.dynamics.sweep import sweep_toe
    from toeid.dynamics.trajectory import Trajectory
    from toeid.gait import plan_walk, read_gait_file
    from toeid.robot import load_robot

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
