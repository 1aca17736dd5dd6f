"""Accuracy of ωn and ζ against frame rate: NLS fit, the paper's log decrement, Cramér–Rao.

Monte Carlo over noise seeds on synthetic hold-and-release decays at the paper's values
(ωn = 60.3324 rad/s, ζ = 0.0181, 10° release, 2° rest angle, 3 s of decay). Prints bias
and standard deviation of the relative errors in percent for

- NLS: the full ``identify_toe`` pipeline (release and end detection included);
- Eq. 1 (parabolic): the log decrement as ``toeid video`` reports it (sub-sample peaks);
- Eq. 1 (raw, 5 cycles): the paper's recipe on raw sample peaks over five cycles;
- CRB: the Cramér–Rao bound, exact for the fitted samples and the long-decay formula.

With ``--video N`` it also renders N H.264 clips (30–240 fps, 320×240 and 640×480, sensor
noise 0–6 grey levels, some motion blur), runs ``track_video`` + ``identify_track`` and prints
the errors of ζ and ωn against the fit's own standard error and the reported (total)
uncertainty, which adds ``TRACKING_FLOOR``: the evidence for that floor.

With ``--damping`` it fits decays of known viscous, Coulomb and quadratic damping
(integrated by an ODE solver) and prints the model chosen by BIC, its weight and the
coefficients against the truth. With ``--million`` it times ``--from-track`` on
million-row track files (200 kHz and 240 fps): reading, and the whole identification.

Usage: python benchmarks/bench_decay_accuracy.py [--seeds 100] [--noise-deg 0.5] [--video 12]
       [--damping] [--million]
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


def video_coverage(n_clips):
    """Errors of clips tracked from H.264 video against the fit's and the total uncertainty."""
    import logging
    import tempfile
    from pathlib import Path

    from toeid.vibration import identify_track
    from toeid.video import make_vibration_clip, track_video

    logging.disable(logging.WARNING)
    rng = np.random.default_rng(2026)
    header = (
        f"{'fps':>4} {'size':>8} {'noise':>5} {'blur':>4} {'ζ err %':>8} {'fit sd %':>8} "
        f"{'total %':>8} {'ωn err':>9} {'fit sd':>8} {'total':>8}"
    )
    print(header)
    print("-" * len(header))
    pulls_fit, pulls_total = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(n_clips):
            fps = (30, 60, 120, 240)[k % 4]
            size = ((320, 240), (640, 480))[(k // 4) % 2]
            noise = float(rng.choice([0.0, 2.0, 4.0, 6.0]))
            blur = float(rng.choice([0.0, 0.25, 0.5]))
            wn = WN if fps >= 60 else 20.0
            path = Path(tmp) / f"c{k}.mp4"
            make_vibration_clip(
                path,
                fps=fps,
                omega_n=wn,
                duration=2.5,
                hold_s=0.3,
                noise=noise,
                blur=blur,
                size=size,
                rng=k,
            )
            ident = identify_track(track_video(path), inertia=J)
            u = ident.uncertainty
            fit_z = u["zeta_sd_fit"] * u["correlation_inflation"]
            fit_w = u["omega_n_sd_fit"] * u["correlation_inflation"]
            ez, ew = ident.zeta / ZETA - 1, ident.omega_n / wn - 1
            pulls_fit.append((ez * ZETA / fit_z, ew * wn / fit_w))
            pulls_total.append((ez * ZETA / ident.zeta_sd, ew * wn / ident.omega_n_sd))
            print(
                f"{fps:>4} {size[0]:>4}x{size[1]:<3} {noise:>5.0f} {blur:>4.2f} {100 * ez:+8.2f} "
                f"{100 * fit_z / ZETA:8.2f} {100 * ident.zeta_sd / ZETA:8.2f} {ew:+9.1e} "
                f"{fit_w / wn:8.1e} {ident.omega_n_sd / wn:8.1e}"
            )
    pf, pt = np.array(pulls_fit), np.array(pulls_total)
    print(
        f"rms error/sd — fit alone: ζ {np.sqrt(np.mean(pf[:, 0] ** 2)):.2f}, "
        f"ωn {np.sqrt(np.mean(pf[:, 1] ** 2)):.2f}; "
        f"reported: ζ {np.sqrt(np.mean(pt[:, 0] ** 2)):.2f}, "
        f"ωn {np.sqrt(np.mean(pt[:, 1] ** 2)):.2f} (≈ 1 when the uncertainty is honest)"
    )


DAMPING_CASES = [
    ("viscous", dict(zeta=0.02)),
    ("coulomb", dict(friction=math.radians(0.3))),
    ("quadratic", dict(drag=2.0)),
    ("viscous+coulomb", dict(zeta=0.01, friction=math.radians(0.1))),
    ("viscous+quadratic", dict(zeta=0.01, drag=1.5)),
    ("viscous+coulomb+quadratic", dict(zeta=0.01, friction=math.radians(0.05), drag=1.5)),
]


def damping_table(seeds):
    """Model selection on decays of known damping: chosen model, weight, coefficients."""
    from toeid.vibration.synth import nonlinear_decay_signal

    term = {"zeta": "viscous", "friction": "coulomb", "drag": "quadratic"}
    print(f"{'truth':<27} {'right':>6} {'weight':>7}  coefficients (mean ± sd over seeds; truth)")
    for name, kw in DAMPING_CASES:
        right, weights, coefs = 0, [], {k: [] for k in kw}
        for seed in range(seeds):
            t, x = nonlinear_decay_signal(
                240,
                omega_n=WN,
                x0=RELEASE,
                hold=0.3,
                duration=3.0,
                noise=math.radians(0.02),
                rng=seed,
                **kw,
            )
            ident = identify_toe(t, x + REST, inertia=J)
            model = ident.diagnosis.model
            if model is None:
                continue
            right += model.chosen.name == name
            weights.append(model.chosen.weight)
            for k in kw:
                coefs[k].append(model.chosen.coefficients.get(term[k], 0.0))
        text = ", ".join(
            f"{term[k]} {np.mean(v):.4g} ± {np.std(v):.2g} ({kw[k]:.4g})" for k, v in coefs.items()
        )
        print(f"{name:<27} {right:>3}/{seeds:<2} {np.mean(weights):7.2f}  {text}")


def million_rows():
    """Time --from-track on a million rows at 200 kHz and at 240 fps."""
    import resource
    import tempfile
    from pathlib import Path

    from toeid.vibration import identify_track, read_track_csv

    print(f"{'track':<22} {'read s':>7} {'identify s':>11} {'CPU s':>6} {'ωn':>10} {'ζ':>8}")
    with tempfile.TemporaryDirectory() as folder:
        for fs, wn in ((200_000.0, 600.0), (240.0, WN)):
            n = 1_000_000
            hold = 0.05 if fs > 1000 else 0.5
            t, x = free_decay_signal(
                fs, omega_n=wn, hold=hold, duration=n / fs - hold, noise=math.radians(0.05), rng=1
            )
            path = Path(folder) / "track.csv"
            np.savetxt(
                path,
                np.column_stack([t[:n], np.degrees(x[:n])]),
                delimiter=",",
                header="t,θ (deg)",
                comments="",
                fmt="%.9g",
            )
            cpu0 = resource.getrusage(resource.RUSAGE_SELF)
            t0 = time.perf_counter()
            track = read_track_csv(path)
            t1 = time.perf_counter()
            ident = identify_track(track, inertia=J)
            t2 = time.perf_counter()
            cpu1 = resource.getrusage(resource.RUSAGE_SELF)
            cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
            label = f"1e6 rows at {fs:g} Hz"
            print(
                f"{label:<22} {t1 - t0:7.2f} {t2 - t1:11.2f} {cpu:6.2f} "
                f"{ident.omega_n:10.4f} {ident.zeta:8.5f}"
            )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument("--noise-deg", type=float, default=0.5)
    parser.add_argument("--fps", type=float, nargs="+", default=[30, 60, 120, 240])
    parser.add_argument("--video", type=int, default=0, help="H.264 clips for the coverage table")
    parser.add_argument("--damping", action="store_true", help="damping-model selection table")
    parser.add_argument("--million", action="store_true", help="time million-row track files")
    args = parser.parse_args()
    if args.damping:
        damping_table(min(args.seeds, 10))
        return
    if args.million:
        million_rows()
        return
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
    if args.video:
        print()
        print(f"H.264 clips tracked from video (ζ = {ZETA}; ωn = {WN}, 20 rad/s at 30 fps)")
        start = time.perf_counter()
        video_coverage(args.video)
        print(f"({time.perf_counter() - start:.1f} s)")


if __name__ == "__main__":
    main()
