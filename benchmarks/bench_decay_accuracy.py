"""Accuracy of ωn and ζ against frame rate: NLS fit, the paper's log decrement, Cramér–Rao.

Monte Carlo over noise seeds on synthetic hold-and-release decays at the paper's values
(ωn = 60.3324 rad/s, ζ = 0.0181, 10° release, 2° rest angle, 3 s of decay). Prints bias
and standard deviation of the relative errors in percent for

- NLS: the full ``identify_toe`` pipeline (release and end detection included);
- Eq. 1 (parabolic): the log decrement as ``toeid video`` reports it (sub-sample peaks);
- Eq. 1 (raw, 5 cycles): the paper's recipe on raw sample peaks over five cycles;
- CRB: the Cramér–Rao bound, exact for the fitted samples and the long-decay formula.

Usage: python benchmarks/bench_decay_accuracy.py [--seeds 100] [--noise-deg 0.5]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.signal import find_peaks

from toeid.errors import IdentificationError
from toeid.vibration import cramer_rao_long_decay, free_decay_signal, identify_toe
from toeid.vibration.decay import _jacobian

WN, ZETA, J = 60.3324, 0.0181, 1.906e-4
REST, RELEASE = math.radians(2.0), math.radians(10.0)


def raw_decrement(t, x, period, n=5):
    """Eq. 1 on raw sample maxima (no interpolation) over n cycles."""
    idx, _ = find_peaks(x, distance=max(1, int(0.7 * period / np.median(np.diff(t)))))
    idx = idx[x[idx] > 0]
    if idx.size < n + 1:
        return math.nan, math.nan
    i0, i1 = idx[0], idx[n]
    big_t = (t[i1] - t[i0]) / n
    delta = math.log(x[i0] / x[i1]) / n if x[i1] > 0 else math.nan
    root = math.sqrt(4 * math.pi**2 + delta**2)
    return root / big_t, delta / root


def run(fs, seeds, noise):
    rows = {"NLS": [], "Eq. 1 (parabolic)": [], "Eq. 1 (raw, 5 cycles)": []}
    failures = 0
    n_fit = []
    for seed in range(seeds):
        t, x = free_decay_signal(
            fs,
            rest_angle=REST,
            release=RELEASE,
            noise=noise,
            hold=0.5,
            duration=3.0,
            phase_offset=(seed * 0.618) % 1.0,
            rng=seed,
        )
        try:
            ident = identify_toe(t, x, inertia=J)
        except IdentificationError:
            failures += 1
            continue
        rows["NLS"].append((ident.fit.omega_n, ident.fit.zeta))
        d = ident.decrement
        rows["Eq. 1 (parabolic)"].append((d.omega_n, d.zeta) if d else (math.nan, math.nan))
        seg = slice(ident.start_index, ident.end_index)
        rows["Eq. 1 (raw, 5 cycles)"].append(
            raw_decrement(t[seg], x[seg] - ident.fit.theta_eq, 2 * math.pi / WN)
        )
        n_fit.append(ident.end_index - ident.start_index)
    # Exact bound at the truth for a typical fitted segment (release to its median end).
    tau = np.arange(int(np.median(n_fit))) / fs
    p = np.array([REST, RELEASE, ZETA, WN, 0.0])
    jac = _jacobian(tau, p)
    cov = noise**2 * np.linalg.inv(jac.T @ jac)
    exact = (math.sqrt(cov[3, 3]) / WN, math.sqrt(cov[2, 2]) / ZETA)
    rel_z, rel_w = cramer_rao_long_decay(
        noise_sd=noise, amplitude=RELEASE, zeta=ZETA, omega_n=WN, sampling_rate=fs
    )
    out = []
    for name, vals in rows.items():
        arr = np.array(vals, dtype=float)
        ok = np.all(np.isfinite(arr), axis=1)
        arr = arr[ok]
        ew = (arr[:, 0] / WN - 1) * 100
        ez = (arr[:, 1] / ZETA - 1) * 100
        out.append((name, ew.mean(), ew.std(ddof=1), ez.mean(), ez.std(ddof=1), int(ok.sum())))
    out.append(("CRB exact (fitted samples)", 0.0, exact[0] * 100, 0.0, exact[1] * 100, seeds))
    out.append(("CRB long-decay formula", 0.0, rel_w * 100, 0.0, rel_z * 100, seeds))
    return out, failures


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument("--noise-deg", type=float, default=0.5)
    parser.add_argument("--fps", type=float, nargs="+", default=[30, 60, 120, 240])
    args = parser.parse_args()
    noise = math.radians(args.noise_deg)
    print(
        f"ωn = {WN} rad/s, ζ = {ZETA}, release 10°, rest 2°, noise {args.noise_deg}° white, "
        f"{args.seeds} seeds; relative errors in %"
    )
    header = (
        f"{'fps':>5} {'method':<28} {'ωn bias':>9} {'ωn sd':>8} {'ζ bias':>8} {'ζ sd':>8} {'n':>5}"
    )
    print(header)
    print("-" * len(header))
    start = time.perf_counter()
    for fs in args.fps:
        rows, failures = run(fs, args.seeds, noise)
        for name, bw, sw, bz, sz, n in rows:
            bias_w = f"{bw:+9.4f}" if not name.startswith("CRB") else f"{'':>9}"
            bias_z = f"{bz:+8.2f}" if not name.startswith("CRB") else f"{'':>8}"
            print(f"{fs:>5.0f} {name:<28} {bias_w} {sw:8.4f} {bias_z} {sz:8.2f} {n:>5}")
        if failures:
            print(f"{'':>5} ({failures} runs rejected as no oscillation)")
    print(f"({time.perf_counter() - start:.1f} s)")


if __name__ == "__main__":
    main()
