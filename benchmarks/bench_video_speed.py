"""Tracking speed against a bare decode loop, on synthetic 240 fps clips.

Usage:
    python benchmarks/bench_video_speed.py [--duration 20] [--cache DIR] [--repeat 2]

Clips (free vibration at the paper's ωn and ζ, H.264 as phones write it, 2 grey
levels of noise) are generated once into the cache folder. For each clip the table
gives the decode-only rate (PyAV, luma plane, the same decoder settings
``track_video`` uses), the full ``track_video`` rate (decode, find, follow, time base,
signal, file hash), and their time ratio, wall clock and process CPU. The last column
is the ratio against a bare OpenCV ``VideoCapture`` loop over the same file (what a
user's own script would run; it converts every frame to BGR), the baseline the speed
target names. Best of ``--repeat`` interleaved runs, since the machine is shared.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from toeid.video import make_vibration_clip, track_video
from toeid.video.decode import iter_frames

CLIPS = {"640x480": (640, 480), "1280x720": (1280, 720)}


def _decode(path: Path) -> tuple[int, float, float]:
    t0, c0 = time.perf_counter(), time.process_time()
    n = 0
    for _info, frame in iter_frames(path):
        frame.gray[0, 0]  # touch the frame as the tracker does
        n += 1
    return n, time.perf_counter() - t0, time.process_time() - c0


def _decode_cv2(path: Path) -> tuple[int, float, float]:
    import cv2

    t0, c0 = time.perf_counter(), time.process_time()
    cap = cv2.VideoCapture(str(path))
    n = 0
    while True:
        ok, _frame = cap.read()
        if not ok:
            break
        n += 1
    cap.release()
    return n, time.perf_counter() - t0, time.process_time() - c0


def _track(path: Path) -> tuple[int, float, float]:
    t0, c0 = time.perf_counter(), time.process_time()
    track = track_video(path)
    return track.timebase.n_frames, time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0, help="clip length [s]")
    ap.add_argument("--fps", type=float, default=240.0, help="capture rate [1/s]")
    ap.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "toeid-bench")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)

    rows = []
    for name, size in CLIPS.items():
        path = args.cache / f"vib_{name}_{args.fps:g}fps_{args.duration:g}s.mp4"
        if not path.exists():
            t0 = time.perf_counter()
            make_vibration_clip(
                path,
                fps=args.fps,
                duration=args.duration,
                size=size,
                noise=2.0,
                hold_s=0.5,
                rng=0,
            )
            print(f"generated {path.name} in {time.perf_counter() - t0:.0f} s")
        # Interleaved, so a burst of load from elsewhere hits both alike.
        decs, cvs, trks = [], [], []
        for _ in range(args.repeat):
            decs.append(_decode(path))
            cvs.append(_decode_cv2(path))
            trks.append(_track(path))
        dec = min(decs, key=lambda r: r[1])
        cv = min(cvs, key=lambda r: r[1])
        trk = min(trks, key=lambda r: r[1])
        dec_cpu = min(r[2] for r in decs)
        trk_cpu = min(r[2] for r in trks)
        rows.append(
            (
                name,
                dec[0],
                dec[0] / dec[1],
                trk[0] / trk[1],
                trk[1] / dec[1],
                trk_cpu / dec_cpu,
                trk[1] / cv[1],
            )
        )

    print()
    print(
        f"{'clip':>10} {'frames':>7} {'decode fps':>11} {'track fps':>10} "
        f"{'track/decode':>13} {'cpu ratio':>10} {'track/OpenCV':>13}"
    )
    for name, n, fd, ft, ratio, cpu, vs_cv in rows:
        print(f"{name:>10} {n:7d} {fd:11.0f} {ft:10.0f} {ratio:13.2f} {cpu:10.2f} {vs_cv:13.2f}")
    print(
        "\nwall-clock rates, best of --repeat; cpu ratio = process CPU time track / decode;"
        " track/OpenCV = wall time against a bare cv2.VideoCapture loop"
    )
    print("targets: track >= 200 frames/s at 1280x720; track <= 1.5 x a bare decode loop")


if __name__ == "__main__":
    main()
