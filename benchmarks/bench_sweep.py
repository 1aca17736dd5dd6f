"""Sweep engine: a K × C grid serially, as two independent processes, and on a LocalCluster.

Prints, for each way of running the same points, the wall time, the CPU time (user + sys
of every process involved) and the CPU per point; the parallel efficiency (serial time /
(workers × parallel time)); the same efficiency for two plain processes run at once with
no Dask (the ceiling this machine allows two workers: its cores slow each other down);
the scheduler's overhead per task (empty tasks through the same client); and the
projected time of a 3,000-point grid on N workers from the measured per-point cost.

    python benchmarks/bench_sweep.py                  # shipped robot and walk, dt 5 ms
    python benchmarks/bench_sweep.py --nk 6 --nc 5    # a 30-point grid
    python benchmarks/bench_sweep.py --dt 0.001       # the gait file's 1 kHz
    python benchmarks/bench_sweep.py --dask-defaults  # the cluster as Dask configures it
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

import toeid.parallel.engine as engine_module
from toeid.parallel import EngineOptions
from toeid.parallel.engine import Engine, batch_size
from toeid.sweep import prepare_inputs, read_design
from toeid.sweep.evaluate import copy_inputs, evaluate_batch

REPO = Path(__file__).resolve().parents[1]


def _cpu():
    import psutil

    t = psutil.Process().cpu_times()
    return t.user + t.system


def _own_cpu() -> float:
    t = os.times()
    return t.user + t.system


def _noop(shared, batch):
    return [(i, 0) for i, _ in batch]


def _stiffest(dt: float) -> float:
    """The stiffest toe whose period the step ``dt`` samples ten times [N·m/rad]."""
    from toeid.gait.toe_step import SAMPLES_PER_PERIOD
    from toeid.robot import load_robot

    inertia = load_robot().toe_link.inertia_about_joint
    return inertia * (2 * math.pi / (SAMPLES_PER_PERIOD * dt)) ** 2


def _design(folder: Path, dt: float, n_k: int, n_c: int) -> Path:
    # K from 0.2 up to the stiffest toe the step shows (3 N·m/rad at 5 ms): a stiffer
    # point would be an error row, timed as nothing
    stiffness = f"log:0.2:{0.999 * _stiffest(dt):.4g}:{n_k}"
    path = folder / "bench_design.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "schema": "toeid/sweep/1",
                "options": {"dt": dt},
                "axes": {"stiffness": stiffness, "damping": f"log:0.0001:0.01:{n_c}"},
            }
        ),
        encoding="utf-8",
    )
    return path


def _child(design: str, indices: str) -> None:
    """One independent process: load, say ready, wait for go, run its points, report."""
    spec = read_design(design)
    inputs = copy_inputs(prepare_inputs(spec))
    points = spec.points()
    items = [(i, points[i]) for i in json.loads(indices)]
    print("ready", flush=True)
    sys.stdin.readline()
    c0, t0 = _own_cpu(), time.perf_counter()
    evaluate_batch(inputs, items)
    print(json.dumps({"wall": time.perf_counter() - t0, "cpu": _own_cpu() - c0}), flush=True)


def _independent(design: Path, items: list, k: int) -> tuple[float, float]:
    """Wall and CPU time of ``k`` plain processes (no Dask) sharing the points, run at once."""
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                __file__,
                "--child",
                str(design),
                json.dumps([i for i, _ in items[j::k]]),
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        for j in range(k)
    ]
    for p in procs:  # all loaded before any starts
        assert p.stdout.readline().strip() == "ready"
    t0 = time.perf_counter()
    for p in procs:
        p.stdin.write("go\n")
        p.stdin.flush()
    reports = [json.loads(p.stdout.readline()) for p in procs]
    wall = time.perf_counter() - t0
    for p in procs:
        p.wait()
    return wall, sum(r["cpu"] for r in reports)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=0.005, help="planner step [s]")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--nk", type=int, default=10)
    ap.add_argument("--nc", type=int, default=10)
    ap.add_argument(
        "--dask-defaults",
        action="store_true",
        help="run the cluster with Dask's own settings (profiler on, 20 ms ticks), "
        "not toeid.parallel.engine.QUIET_CONFIG",
    )
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(*args.child)
        return
    if args.dask_defaults:
        engine_module.QUIET_CONFIG = {}

    with tempfile.TemporaryDirectory() as tmp:
        path = _design(Path(tmp), args.dt, args.nk, args.nc)
        design = read_design(path)
        inputs = prepare_inputs(design)
        items = list(enumerate(design.points()))
        n = len(items)
        load0 = os.getloadavg()[0]

        def fail(item, err):
            raise err

        t0 = time.perf_counter()
        c0 = _own_cpu()
        with Engine(EngineOptions(workers=1)) as eng:
            serial = eng.run(
                evaluate_batch,
                eng.share(inputs),
                items,
                point_seconds=inputs.point_seconds(),
                on_failure=fail,
            )
        t_serial = time.perf_counter() - t0
        cpu_serial = _own_cpu() - c0

        t_pair, cpu_pair = _independent(path, items, args.workers)

        t0 = time.perf_counter()
        with Engine(EngineOptions(workers=args.workers)) as eng:
            t_start = time.perf_counter() - t0
            t1 = time.perf_counter()
            shared = eng.share(inputs)
            t_scatter = time.perf_counter() - t1
            size = batch_size(n, eng.n_workers, t_serial / n, eng.options.task_seconds)
            t1 = time.perf_counter()
            w0 = sum(eng.client.run(_cpu).values())
            c0 = _own_cpu()
            parallel = eng.run(
                evaluate_batch, shared, items, point_seconds=t_serial / n, on_failure=fail
            )
            t_parallel = time.perf_counter() - t1
            cpu_workers = sum(eng.client.run(_cpu).values()) - w0
            cpu_parent = _own_cpu() - c0
            # Scheduler overhead: empty tasks, one item each, through the same client.
            n_noop = 400
            t1 = time.perf_counter()
            eng.run(
                _noop,
                shared,
                [(i, None) for i in range(n_noop)],
                point_seconds=1.0,
                on_failure=fail,
            )
            t_noop = time.perf_counter() - t1
    same = all(serial[i] == parallel[i] or _nan_equal(serial[i], parallel[i]) for i in serial)
    cpu_parallel = cpu_workers + cpu_parent
    per_point = t_serial / n
    w = args.workers
    eff = t_serial / (w * t_parallel)
    ceiling = t_serial / (w * t_pair)
    overhead = t_noop / n_noop
    tasks = -(-n // size)
    task_s = per_point * size
    load = os.getloadavg()[0]
    print(f"grid {args.nk} × {args.nc} = {n} points, dt {args.dt * 1e3:g} ms, shipped robot")
    print(
        f"load average {load0:.1f} at the start, {load:.1f} at the end, on {os.cpu_count()} cores"
    )
    head = ("wall [s]", 9), ("CPU [s]", 9), ("CPU/point", 11), ("points/s", 10), ("efficiency", 12)
    print(f"{'run':<42}" + "".join(f"{h:>{wd}}" for h, wd in head))
    dask_note = " (Dask defaults)" if args.dask_defaults else ""
    rows = [
        ("serial (in-process)", t_serial, cpu_serial, 1.0),
        (f"{w} independent processes, no Dask", t_pair, cpu_pair, ceiling),
        (f"LocalCluster, {w} workers{dask_note}", t_parallel, cpu_parallel, eff),
    ]
    for label, wall, cpu, e in rows:
        per = f"{cpu / n * 1e3:.0f} ms"
        print(f"{label:<42}{wall:>9.1f}{cpu:>9.1f}{per:>11}{n / wall:>10.2f}{e * 100:>11.0f}%")
    print(
        f"parallel efficiency {eff * 100:.0f} % (target >= 85 %); the ceiling of {w} plain "
        f"processes on this machine is {ceiling * 100:.0f} %, i.e. the cluster reaches "
        f"{100 * eff / ceiling:.0f} % of it; tables equal: {same}"
    )
    print(
        f"CPU per point: serial {cpu_serial / n * 1e3:.0f} ms, {w} processes "
        f"{cpu_pair / n * 1e3:.0f} ms (x{cpu_pair / cpu_serial:.2f} with no Dask at all), "
        f"cluster {cpu_parallel / n * 1e3:.0f} ms (x{cpu_parallel / cpu_pair:.2f} of the "
        f"processes; workers {cpu_workers:.1f} s, this process {cpu_parent:.1f} s)"
    )
    print(
        f"cluster start {t_start:.1f} s, scatter of the inputs {t_scatter * 1e3:.0f} ms; tasks: "
        f"{tasks} of {size} points (~{task_s:.1f} s); scheduler overhead "
        f"{overhead * 1e3:.1f} ms per task = {100 * overhead / task_s:.2f} % of a task"
    )
    print("projected 3,000-point grid (measured per-point cost, this efficiency):")
    print(f"{'workers':>8}{'time':>12}")
    for k in (1, 2, 4, 8, 16, 32, 64):
        e = 1.0 if k == 1 else eff
        t = 3000 * per_point / (k * e) + (0 if k == 1 else t_start)
        print(f"{k:>8}{_hms(t):>12}")


def _nan_equal(a: dict, b: dict) -> bool:
    if a.keys() != b.keys():
        return False
    return all(x == y or (x != x and y != y) for x, y in zip(a.values(), b.values(), strict=True))


def _hms(s: float) -> str:
    s = round(s)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


if __name__ == "__main__":
    main()
