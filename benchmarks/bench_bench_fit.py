"""Speed, memory and accuracy of the transmission fit (toeid bench-fit).

    python benchmarks/bench_bench_fit.py            # full: 10 trials x 60 s at 1 kHz
    python benchmarks/bench_bench_fit.py --quick    # smaller, for a smoke run

Prints two tables: (1) wall time and peak traced memory of `fit_transmission` on
10 trials of 60 s at 1 kHz (target < 2 s), with and without the sensitivity table;
(2) accuracy of J, C, B against the current noise level (5 trials of 20 s at 1 kHz,
14-bit encoder, 0.1 ms timestamp jitter, Table III parameters), as the error of the
pooled fit and the trial-to-trial consistency; (3) a logger mixing 10 and 12 ms steps,
fitted with its real timestamps and, for comparison, as if it sampled at a fixed rate;
(4) when the real DC-motor logs are present (../shared/data/real/dc_motor or
$TOEID_REAL_DATA/dc_motor), pooled J, C, B and their consistency over cut-offs, with
least squares and with instrumental variables.
"""

from __future__ import annotations

import argparse
import os
import resource
import time
import tracemalloc
from pathlib import Path

import numpy as np

from toeid.bench import (
    FitOptions,
    bench_trial,
    fit_transmission,
    make_bench_trial,
    read_bench_log,
    sample_times,
)

TRUTH = {"J": 0.787, "C": 5.375, "B": 2.852}


def _trials(n: int, duration: float, *, noise: float, drift: float, seed: int) -> list:
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        t = sample_times(duration, dt=1e-3, jitter=1e-4, rng=rng)
        s = make_bench_trial(
            t,
            inertia=TRUTH["J"],
            viscous=TRUTH["C"],
            coulomb=TRUTH["B"],
            noise=noise,
            drift=drift,
            current_lsb=0.01,
            counts_per_rev=2**14,
            rng=rng,
        )
        out.append(bench_trial(f"trial{k + 1}", s.t, s.current, angle=s.angle))
    return out


def _timed(trials: list, options: FitOptions, repeats: int) -> tuple[float, float, float]:
    fit_transmission(trials[:1], ki=1.0, options=FitOptions(sensitivity=False))  # warm imports
    best, best_cpu = np.inf, np.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fit_transmission(trials, ki=1.0, options=options)
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    tracemalloc.start()
    fit_transmission(trials, ki=1.0, options=options)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return best, best_cpu, peak / 2**20


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    n, duration = (3, 20.0) if args.quick else (10, 60.0)

    trials = _trials(n, duration, noise=0.15, drift=0.1, seed=1)
    samples = sum(t.t.size for t in trials)
    input_mb = sum(t.t.nbytes + t.current.nbytes + t.angle.nbytes for t in trials) / 2**20
    print(f"fit of {n} trials x {duration:g} s at 1 kHz ({samples} samples, {input_mb:.1f} MiB in)")
    print(
        f"{'options':<34}{'wall, best of ' + str(args.repeats) + ' [s]':>22}{'CPU [s]':>9}"
        f"{'peak traced [MiB]':>19}"
    )
    for label, options in (
        ("pooled + per trial + LOTO", FitOptions(sensitivity=False)),
        ("... + sensitivity table (default)", FitOptions()),
        ("... savgol filter", FitOptions(filter="savgol")),
        ("... least squares (--estimator ols)", FitOptions(estimator="ols")),
    ):
        seconds, cpu, peak = _timed(trials, options, args.repeats)
        print(f"{label:<34}{seconds:>22.3f}{cpu:>9.3f}{peak:>19.1f}")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"process peak RSS so far (inputs, imports, all runs): {rss:.0f} MiB")

    print()
    print("accuracy vs current noise (5 trials x 20 s at 1 kHz; error of the pooled fit,")
    print("consistency = sd/mean over trials with n - 1)")
    print(
        f"{'white sd [A]':>12}{'drift sd [A]':>13}"
        + "".join(f"{'err ' + k:>9}" for k in TRUTH)
        + "".join(f"{'cons ' + k:>9}" for k in TRUTH)
        + f"{'cov sd J':>10}"
    )
    for noise, drift in ((0.0, 0.0), (0.05, 0.0), (0.15, 0.1), (0.5, 0.2), (1.0, 0.5)):
        fit = fit_transmission(
            _trials(5, 20.0, noise=noise, drift=drift, seed=2),
            ki=1.0,
            options=FitOptions(sensitivity=False),
        )
        errors = [100 * (fit.pooled[k] / v - 1) for k, v in TRUTH.items()]
        cons = [fit.spread[k].consistency for k in TRUTH]
        cov_j = 100 * fit.pooled_sd["J"] / fit.pooled["J"]
        print(
            f"{noise:>12.2f}{drift:>13.2f}"
            + "".join(f"{e:>+8.2f}%" for e in errors)
            + "".join(f"{c:>8.2f}%" for c in cons)
            + f"{cov_j:>9.3f}%"
        )
    _fixed_rate_table()
    _real_table()


def _real_table() -> None:
    root = Path(os.environ.get("TOEID_REAL_DATA", Path(__file__).parents[2] / "shared/data/real"))
    logs = sorted((root / "dc_motor").glob("Identification_traj_*.csv"))
    if not logs:
        print(f"\nreal DC-motor logs not found under {root}; table (4) skipped")
        return
    trials = [t for p in logs for t in read_bench_log(p)]
    auto = fit_transmission(trials, ki=1.0, options=FitOptions(sensitivity=False)).cutoff
    print()
    print(f"real DC-motor logs ({len(trials)} trials, raw units): pooled fit and consistency")
    print(f"over cut-offs (auto cut-off {auto:.3g} Hz; iv instruments at half the cut-off)")
    head = "".join(f"{k:>11}" for k in TRUTH) + "".join(f"{'cons ' + k:>9}" for k in TRUTH)
    print(f"{'estimator':<10}{'cut-off':>9}" + head)
    for estimator in ("ols", "iv"):
        for factor in (0.5, 0.7, 1.0, 1.4, 2.0):
            options = FitOptions(sensitivity=False, cutoff=auto * factor, estimator=estimator)
            fit = fit_transmission(trials, ki=1.0, options=options)
            print(
                f"{estimator:<10}{fit.cutoff:>9.3g}"
                + "".join(f"{fit.pooled[k]:>11.5g}" for k in TRUTH)
                + "".join(f"{fit.spread[k].consistency:>8.2f}%" for k in TRUTH)
            )


def _fixed_rate_table() -> None:
    print()
    print("mixed 10/12 ms steps (3 trials x 40 s): real timestamps vs an assumed fixed rate")
    rng = np.random.default_rng(3)
    real, assumed = [], {0.010: [], 0.011: [], 0.012: []}
    for k in range(3):
        t = sample_times(40.0, dt=(0.010, 0.012), rng=rng)
        s = make_bench_trial(
            t, inertia=TRUTH["J"], viscous=TRUTH["C"], coulomb=TRUTH["B"], noise=0.05, rng=rng
        )
        real.append(bench_trial(f"r{k}", s.t, s.current, angle=s.angle))
        for dt, group in assumed.items():
            group.append(bench_trial(f"f{k}", dt * np.arange(t.size), s.current, angle=s.angle))
    options = FitOptions(sensitivity=False, cutoff=8.0)
    print(f"{'time base':<28}" + "".join(f"{k:>10}" for k in TRUTH))
    for label, trials in [("real timestamps", real)] + [
        (f"fixed {1e3 * dt:g} ms steps", group) for dt, group in assumed.items()
    ]:
        fit = fit_transmission(trials, ki=1.0, options=options)
        print(
            f"{label:<28}"
            + "".join(f"{100 * (fit.pooled[k] / v - 1):>+9.1f}%" for k, v in TRUTH.items())
        )


if __name__ == "__main__":
    main()
