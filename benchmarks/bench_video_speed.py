"""Tracking speed against a bare decode loop, on synthetic 240 fps clips.

Usage:
    python benchmarks/bench_video_speed.py [--duration 20] [--cache DIR] [--repeat 2]

Clips (free vibration at the paper's ωn and ζ, H.264 as phones write it, 2 grey
levels of noise) are generated once into the cache folder. For each clip the table
gives the decode-only rate (PyAV, luma plane, the same decoder settings
``track_video`` uses), the full ``track_video`` rate, and their time ratio. Best of
``--repeat`` runs, since the machine is shared.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from toeid.video import make_vibration_clip, track_video
from toeid.video.decode import iter_frames

CLIPS = {"640x480": (640, 480), "1280x720": (1280, 720)}


def _decode(path: Path) -> tuple[int, float]:
    t0 = time.perf_counter()
    n = 0
    for _info, frame in iter_frames(path):
        frame.gray[0, 0]  # touch the frame as the tracker does
        n += 1
    return n, time.perf_counter() - t0


def _track(path: Path) -> tuple[int, float]:
    t0 = time.perf_counter()
    track = track_video(path)
    return track.timebase.n_frames, time.perf_counter() - t0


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
        dec = min((_decode(path) for _ in range(args.repeat)), key=lambda r: r[1])
        trk = min((_track(path) for _ in range(args.repeat)), key=lambda r: r[1])
        rows.append((name, dec[0], dec[0] / dec[1], trk[0] / trk[1], trk[1] / dec[1]))

    print()
    print(f"{'clip':>10} {'frames':>7} {'decode fps':>11} {'track fps':>10} {'track/decode':>13}")
    for name, n, fd, ft, ratio in rows:
        print(f"{name:>10} {n:7d} {fd:11.0f} {ft:10.0f} {ratio:13.2f}")
    print("\ntargets: track >= 200 frames/s at 1280x720; track/decode <= 1.5")


if __name__ == "__main__":
    main()
