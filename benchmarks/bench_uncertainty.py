"""Speed of ``toeid predict --uncertainty N``: serial against a 2-worker LocalCluster.

Run: python benchmarks/bench_uncertainty.py TOE TRANSMISSION [-n 200] [--dt S]

TOE and TRANSMISSION are the README pipeline's ``toe.yaml`` and ``transmission.yaml``.
The same N draws (one seed) run in this process and on a local cluster of 2 single-threaded
workers; the table gives wall time, this process's CPU time, the parallel efficiency
(serial wall / (2 × cluster wall)), whether both runs agree bit for bit, and for the
total energy and the paired toed − rigid difference the sd with its Monte Carlo error,
sd/√(2(N − 1)).
"""

from __future__ import annotations

import argparse
import os
import time

from toeid.dynamics import PredictOptions, run_prediction
from toeid.dynamics.uncertainty_result import UncertaintyResult
from toeid.params import read_toe_file, read_transmission_file


def _run(
    toe: str, tr: str, n: int, workers: int, dt: float | None
) -> tuple[float, float, UncertaintyResult]:
    cpu0, wall0 = os.times(), time.perf_counter()
    report = run_prediction(
        toe=read_toe_file(toe),
        toe_path=toe,
        transmission=read_transmission_file(tr),
        transmission_path=tr,
        options=PredictOptions(
            plots=False, compare_rigid=True, uncertainty=n, seed=200, workers=workers, dt=dt
        ),
    )
    cpu1 = os.times()
    cpu = cpu1.user - cpu0.user + cpu1.system - cpu0.system
    if report.uncertainty is None:
        raise SystemExit("no uncertainty in the report")
    return time.perf_counter() - wall0, cpu, report.uncertainty


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("toe")
    parser.add_argument("transmission")
    parser.add_argument("-n", type=int, default=200, help="draws (default 200)")
    parser.add_argument("--dt", type=float, default=None, help="planner step [s]")
    args = parser.parse_args()
    rows = []
    results = []
    for workers in (1, 2):
        wall, cpu, u = _run(args.toe, args.transmission, args.n, workers, args.dt)
        rows.append((u.where, wall, cpu))
        results.append(u)
    serial, cluster = results
    if serial.difference is None:
        raise SystemExit("no paired difference in the report")
    same = serial.toes_draws == cluster.toes_draws
    eff = rows[0][1] / (2 * rows[1][1])
    print(f"{'run':<28}{'wall [s]':>10}{'CPU here [s]':>14}")
    for where, wall, cpu in rows:
        print(f"{where:<28}{wall:>10.1f}{cpu:>14.1f}")
    print(f"parallel efficiency {100 * eff:.0f} %; serial and cluster draws identical: {same}")
    for label, spread in (
        ("total energy [J]", serial.toes["energy"]),
        ("toed − rigid [J]", serial.difference["energy"]),
    ):
        print(
            f"{label:<20} mean {spread.mean:.3f}, sd {spread.sd:.4g} ± {spread.sd_mc_error:.2g} "
            f"(Monte Carlo), 95 % [{spread.interval_95[0]:.3f}, {spread.interval_95[1]:.3f}]"
        )


if __name__ == "__main__":
    main()
