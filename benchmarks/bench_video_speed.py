"""The whole ``toeid video`` process against a bare OpenCV read loop, on synthetic clips.

Usage:
    python benchmarks/bench_video_speed.py [--durations 5,20] [--pairs 5] [--cache DIR]

Clips (free vibration at the paper's ωn and ζ, H.264 as phones write it, 2 grey levels
of noise, 240 fps) at 640×480 and 1280×720 are generated once into the cache folder.
For each clip, ``--pairs`` interleaved pairs of processes are timed:

- ``bare``: ``python -c`` importing cv2 and reading every frame with
  ``cv2.VideoCapture`` (what a user's own script would run);
- ``toeid``: ``toeid video CLIP --inertia … -o …``, the whole command.

The table gives the median wall time of each and the median of the pairs' ratios (the
speed target: ≤ 1.3), the same ratio in process CPU time (steadier on a shared machine),
and, from one run inside this process, where toeid's time goes: start-up (interpreter,
imports of the command), decoding alone (``iter_frames``, the floor under tracking),
tracking (``track_video``, which decodes in a thread beside it) and fitting
(``identify_track``).
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from toeid.video import make_vibration_clip

CLIPS = {"640x480": (640, 480), "1280x720": (1280, 720)}
INERTIA = "1.906e-4"
BARE = "import sys, cv2\ncap = cv2.VideoCapture(sys.argv[1])\nwhile cap.read()[0]:\n    pass\n"
STARTUP = "import toeid_cli.main, toeid.video, toeid.vibration, toeid.vibration.pipeline, cv2, av"


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _timed(cmd: list[str]) -> tuple[float, float]:
    """Wall and CPU time [s] of one process."""
    c0, t0 = _children_cpu(), time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0, _children_cpu() - c0


def _stages(path: Path) -> tuple[float, float, float]:
    """Decoding, tracking and fitting wall time [s] inside this process (imports done)."""
    from toeid.vibration.pipeline import identify_track
    from toeid.video import track_video
    from toeid.video.decode import iter_frames

    t0 = time.perf_counter()
    for _ in iter_frames(path):
        pass
    t1 = time.perf_counter()
    track = track_video(path)
    t2 = time.perf_counter()
    identify_track(track, inertia=float(INERTIA))
    return t1 - t0, t2 - t1, time.perf_counter() - t2


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--durations", default="5,20", help="clip lengths [s], comma-separated")
    ap.add_argument("--fps", type=float, default=240.0, help="capture rate [1/s]")
    ap.add_argument("--pairs", type=int, default=5, help="interleaved bare/toeid pairs")
    ap.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "toeid-bench")
    args = ap.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)
    toeid = [sys.executable, "-c", "from toeid_cli.main import main; main()"]

    startup = statistics.median(
        _timed([sys.executable, "-c", STARTUP])[0] for _ in range(args.pairs)
    )
    rows = []
    for seconds in (float(d) for d in args.durations.split(",")):
        for name, size in CLIPS.items():
            path = args.cache / f"vib_{name}_{args.fps:g}fps_{seconds:g}s.mp4"
            if not path.exists():
                make_vibration_clip(
                    path,
                    fps=args.fps,
                    duration=seconds,
                    size=size,
                    noise=2.0,
                    hold_s=0.5,
                    rng=0,
                )
            out = args.cache / "bench_toe.yaml"
            bare, mine = [], []
            for _ in range(args.pairs):
                bare.append(_timed([sys.executable, "-c", BARE, str(path)]))
                mine.append(
                    _timed([*toeid, "video", str(path), "--inertia", INERTIA, "-o", str(out)])
                )
            decode_s, track_s, fit_s = _stages(path)
            wall = statistics.median(m[0] / b[0] for m, b in zip(mine, bare, strict=True))
            cpu = statistics.median(m[1] / b[1] for m, b in zip(mine, bare, strict=True))
            rows.append(
                (
                    f"{name} {seconds:g}s",
                    statistics.median(b[0] for b in bare),
                    statistics.median(m[0] for m in mine),
                    wall,
                    cpu,
                    decode_s,
                    track_s,
                    fit_s,
                )
            )

    print(f"\nstart-up (interpreter and the command's imports): {startup:.2f} s")
    print(
        f"{'clip':>14} {'bare s':>7} {'toeid s':>8} {'wall ratio':>11} {'cpu ratio':>10} "
        f"{'decode s':>9} {'track s':>8} {'fit s':>6}"
    )
    for name, b, m, wall, cpu, decode_s, track_s, fit_s in rows:
        print(
            f"{name:>14} {b:7.2f} {m:8.2f} {wall:11.2f} {cpu:10.2f} {decode_s:9.2f} "
            f"{track_s:8.2f} {fit_s:6.2f}"
        )
    print(
        f"\nmedians of {args.pairs} interleaved pairs of processes; ratios are toeid / bare per "
        "pair.\ntarget: wall ratio <= 1.3 at 640x480 and 1280x720, on 5 s and 20 s clips"
    )


if __name__ == "__main__":
    main()
