"""Sweep engine: a 100-point K × C grid serially and on a 2-worker LocalCluster.

Prints points/s, the parallel efficiency (serial time / (workers × parallel time)), the
scheduler's overhead per task (empty tasks through the same client), and the projected
time of a 3,000-point grid on N workers from the measured per-point cost.

    python benchmarks/bench_sweep.py                  # shipped robot and walk, dt 5 ms
    python benchmarks/bench_sweep.py --dt 0.001       # the gait file's 1 kHz
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import yaml

from toeid.sweep import EngineOptions, prepare_inputs, read_design
from toeid.sweep.engine import Engine, batch_size
from toeid.sweep.evaluate import evaluate_batch

REPO = Path(__file__).resolve().parents[1]


def _cpu():
    import psutil

    t = psutil.Process().cpu_times()
    return t.user + t.system


def _noop(shared, batch):
    return [(i, 0) for i, _ in batch]


def _design(folder: Path, dt: float, n_k: int, n_c: int) -> Path:
    path = folder / "bench_design.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "schema": "toeid/sweep/1",
                "options": {"dt": dt},
                "axes": {"stiffness": f"log:0.2:200:{n_k}", "damping": f"log:0.0001:0.01:{n_c}"},
            }
        ),
        encoding="utf-8",
    )
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=0.005, help="planner step [s]")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--nk", type=int, default=10)
    ap.add_argument("--nc", type=int, default=10)
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        design = read_design(_design(Path(tmp), args.dt, args.nk, args.nc))
        inputs = prepare_inputs(design)
        items = list(enumerate(design.points()))
        n = len(items)

        def fail(item, err):
            raise err

        t0 = time.perf_counter()
        c0 = time.process_time()
        with Engine(EngineOptions(workers=1)) as eng:
            serial = eng.run(
                evaluate_batch,
                eng.share(inputs),
                items,
                point_seconds=inputs.point_seconds(),
                on_failure=fail,
            )
        t_serial = time.perf_counter() - t0
        cpu_serial = time.process_time() - c0

        t0 = time.perf_counter()
        with Engine(EngineOptions(workers=args.workers)) as eng:
            t_start = time.perf_counter() - t0
            t1 = time.perf_counter()
            shared = eng.share(inputs)
            t_scatter = time.perf_counter() - t1
            size = batch_size(n, eng.n_workers, t_serial / n, eng.options.task_seconds)
            t1 = time.perf_counter()
            w0 = sum(eng.client.run(_cpu).values())
            c0 = time.process_time()
            parallel = eng.run(
                evaluate_batch, shared, items, point_seconds=t_serial / n, on_failure=fail
            )
            t_parallel = time.perf_counter() - t1
            cpu_parallel = sum(eng.client.run(_cpu).values()) - w0 + time.process_time() - c0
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
    per_point = t_serial / n
    eff = t_serial / (args.workers * t_parallel)
    overhead = t_noop / n_noop
    tasks = -(-n // size)
    task_s = per_point * size
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"grid {args.nk} × {args.nc} = {n} points, dt {args.dt * 1e3:g} ms, shipped robot")
    print(f"load average at the end: {load:.1f} on {os.cpu_count()} cores")
    print(f"{'run':<28}{'wall [s]':>10}{'points/s':>10}")
    print(f"{'serial (in-process)':<28}{t_serial:>10.1f}{n / t_serial:>10.2f}")
    label = f"LocalCluster {args.workers} workers"
    print(f"{label:<28}{t_parallel:>10.1f}{n / t_parallel:>10.2f}")
    print(f"cluster start {t_start:.1f} s, scatter of the inputs {t_scatter * 1e3:.0f} ms")
    print(f"parallel efficiency {eff * 100:.0f} % (target >= 85 %); tables equal: {same}")
    print(
        f"CPU: serial {cpu_serial:.1f} s, cluster {cpu_parallel:.1f} s (workers + parent): "
        f"CPU efficiency {100 * cpu_serial / cpu_parallel:.0f} % (independent of other load)"
    )
    print(
        f"tasks: {tasks} of {size} points (~{task_s:.1f} s); scheduler overhead "
        f"{overhead * 1e3:.1f} ms per task = {100 * overhead / task_s:.2f} % of a task"
    )
    print("projected 3,000-point grid (measured per-point cost, this efficiency):")
    print(f"{'workers':>8}{'time':>12}")
    for w in (1, 2, 4, 8, 16, 32, 64):
        e = 1.0 if w == 1 else eff
        t = 3000 * per_point / (w * e) + (0 if w == 1 else t_start)
        print(f"{w:>8}{_hms(t):>12}")


def _nan_equal(a: dict, b: dict) -> bool:
    if a.keys() != b.keys():
        return False
    return all(x == y or (x != x and y != y) for x, y in zip(a.values(), b.values(), strict=True))


def _hms(s: float) -> str:
    s = round(s)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


if __name__ == "__main__":
    main()
