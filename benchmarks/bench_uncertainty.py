"""Speed of ``toeid predict --uncertainty N``: serial against a 2-worker LocalCluster.

Run: python benchmarks/bench_uncertainty.py TOE TRANSMISSION [-n 200] [--seed 21] [--dt S]

TOE and TRANSMISSION are the README pipeline's ``toe.yaml`` and ``transmission.yaml``.
The same N draws (one seed; 21 is the README's) run in this process and on a local
cluster of 2 single-threaded workers, each with ``--compare-rigid``. The first table gives
each run's wall time (the whole prediction, and the draws alone), the CPU time of this
process and of the cluster's workers, and the load average before and after; then the
parallel efficiency, serial wall / (2 × cluster wall), of the draws and of the whole
command (whose deterministic toed and rigid predictions run serially in both), the
serial CPU time over the cluster's (the wall efficiency the cluster reaches when both
cores are free: the machine's other load lowers the wall efficiency, not this one), and
whether both runs agree bit for bit. The
second table gives every headline number of the draws (the toed walk, the rigid walk's
total, and toed − rigid on paired draws) with its mean, sd, the Monte Carlo error of
each, sd/√N and sd/√(2(N − 1)), the 95 % interval and the parameter that dominates its
variance.
"""

from __future__ import annotations

import argparse
import os
import time

from toeid.dynamics import PredictOptions, run_prediction
from toeid.dynamics.energy import PHASES
from toeid.dynamics.uncertainty_result import Spread, UncertaintyResult
from toeid.params import read_toe_file, read_transmission_file


def _run(
    args: argparse.Namespace, workers: int
) -> tuple[float, tuple[float, float], tuple[float, float], UncertaintyResult]:
    load0 = os.getloadavg()[0]
    cpu0, wall0 = os.times(), time.perf_counter()
    report = run_prediction(
        toe=read_toe_file(args.toe),
        toe_path=args.toe,
        transmission=read_transmission_file(args.transmission),
        transmission_path=args.transmission,
        options=PredictOptions(
            compare_rigid=True,
            uncertainty=args.n,
            seed=args.seed,
            workers=workers,
            dt=args.dt,
        ),
    )
    cpu1 = os.times()
    wall = time.perf_counter() - wall0
    if report.uncertainty is None:
        raise SystemExit("no uncertainty in the report")
    here = cpu1.user - cpu0.user + cpu1.system - cpu0.system
    # The cluster's worker processes are this process's children, reaped when it closes.
    children = cpu1.children_user - cpu0.children_user + cpu1.children_system
    children -= cpu0.children_system
    return wall, (here, children), (load0, os.getloadavg()[0]), report.uncertainty


def _shown(key: str) -> bool:
    """Every headline number but the per-group phase energies."""
    rest = key.removeprefix("energy_")
    return rest == key or rest in PHASES or not any(rest.endswith(f"_{p}") for p in PHASES)


def _row(label: str, s: Spread, u: UncertaintyResult) -> str:
    metres = label.endswith("_m")
    f = 1e3 if metres else 1.0
    n = len(u.draws)
    dom = s.dominant
    share = s.shares.get(dom) if dom is not None else None
    who = "–" if dom is None or share is None else f"{u.distribution.label(dom)} ({share:.2f})"
    lo, hi = s.interval_95
    name = label[:-2] + " [mm]" if metres else label
    return (
        f"{name:<34}{f * s.mean:>12.6g}{f * s.sd:>10.3g}{f * s.sd / n**0.5:>10.2g}"
        f"{f * s.sd_mc_error:>10.2g}  {f'[{f * lo:.6g}, {f * hi:.6g}]':<30}{who}"
    )


def main() -> None:
    """Print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("toe")
    parser.add_argument("transmission")
    parser.add_argument("-n", type=int, default=200, help="draws (default 200)")
    parser.add_argument("--seed", type=int, default=21, help="seed of the draws (default 21)")
    parser.add_argument("--dt", type=float, default=None, help="planner step [s]")
    args = parser.parse_args()
    runs = [_run(args, workers) for workers in (1, 2)]
    serial, cluster = (r[3] for r in runs)
    if serial.difference is None or serial.rigid is None:
        raise SystemExit("no paired difference in the report")
    print(f"{args.n} draws, seed {args.seed}, {os.cpu_count()} cores")
    print(
        f"{'run':<28}{'wall [s]':>10}{'draws [s]':>11}{'CPU here [s]':>14}"
        f"{'CPU workers [s]':>17}{'load before':>13}{'load after':>12}"
    )
    for wall, (here, children), (before, after), u in runs:
        print(
            f"{u.where:<28}{wall:>10.1f}{u.seconds:>11.1f}{here:>14.1f}{children:>17.1f}"
            f"{before:>13.2f}{after:>12.2f}"
        )
    eff_draws = serial.seconds / (2 * cluster.seconds)
    eff_all = runs[0][0] / (2 * runs[1][0])
    eff_cpu = sum(runs[0][1]) / sum(runs[1][1])
    same = serial.toes_draws == cluster.toes_draws and serial.rigid_draws == cluster.rigid_draws
    print(
        f"parallel efficiency: draws {100 * eff_draws:.0f} %, whole command {100 * eff_all:.0f} % "
        f"(target >= 85 %); CPU time serial / cluster (here + workers) {100 * eff_cpu:.0f} %; "
        f"serial and cluster draws identical: {same}"
    )
    print()
    print(
        f"{'quantity':<34}{'mean':>12}{'sd':>10}{'MC mean':>10}{'MC sd':>10}  "
        f"{'95 % interval':<30}dominant (share)"
    )
    rows = [(k, s) for k, s in serial.toes.items() if _shown(k)]
    rows.append(("rigid energy", serial.rigid["energy"]))
    rows += [
        (f"toed − rigid {k}", s)
        for k, s in serial.difference.items()
        if _shown(k) and not k.startswith("peak")  # peaks of either leg need not pair
    ]
    for key, spread in rows:
        print(_row(key, spread, serial))
    diff = serial.difference["energy"]
    print(
        f"toed − rigid energy: paired sd {diff.sd:.3g} J against {diff.unpaired_sd:.3g} J "
        "unpaired (the two walks drawn independently)"
    )


if __name__ == "__main__":
    main()
