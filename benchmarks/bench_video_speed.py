"""The whole ``toeid video`` process against a bare OpenCV read loop, on synthetic clips.

Usage:
    python benchmarks/bench_video_speed.py [--durations 5,20] [--pairs 5] [--cache DIR]

Clips (free vibration at the paper's ωn and ζ, H.264 as phones write it, 2 grey levels
of noise, 240 fps) at 640×480 and 1280×720 are generated once into the cache folder.
For each clip, ``--pairs`` interleaved pairs of processes are timed:

- ``bare``: ``python -c`` importing cv2 and reading every frame with
  ``cv2.VideoCapture`` (what a user's own script would run);
- ``toeid``: ``toeid video CLIP --inertia … -o …``, the whole command.

The first table gives the median wall time of each and the median of the pairs' ratios
(the speed target: ≤ 1.3), the same ratio in process CPU time (steadier on a shared
machine), and decoding alone (``iter_frames`` in this process, the floor under tracking).

The second table is where the whole toeid process's time goes, stage by stage, from
``--pairs`` more runs of the command in a child process that times its own imports
(numpy; typer and ``toeid_cli``; the ``toeid`` modules the command uses; PyAV; OpenCV)
and wraps the library calls the command makes (tracking, fitting, provenance, writing);
``options`` is the rest of the command (typer's parsing, the option and output checks,
the summary) and ``python`` the interpreter's own start and exit (the process's wall
time less all of the above).
The columns add up to the ``whole`` process; the bare loop's split is below it.

Every process runs with Python's bytecode cache on (in the cache folder), as an
installed toeid does: under ``PYTHONDONTWRITEBYTECODE`` an editable install compiles
each of its modules on every run (~0.07 s), which no user's process does. One untimed
run fills the cache first.
"""

from __future__ import annotations

import argparse
import json
import os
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
TOEID = "from toeid_cli.main import main; main()"

#: The bare loop's split: interpreter start-up, ``import cv2`` (numpy with it), the reads.
BARE_STAGES = """\
import json, sys, time
t0 = time.perf_counter()
import cv2
t1 = time.perf_counter()
cap = cv2.VideoCapture(sys.argv[1])
while cap.read()[0]:
    pass
t2 = time.perf_counter()
json.dump({"import cv2": t1 - t0, "read loop": t2 - t1}, open(sys.argv[2], "w"))
"""

#: ``toeid video`` in a process that times its imports and wraps the library calls.
TOEID_STAGES = """\
import json, os, sys, time
# the thread counts toeid video chooses before its libraries load (numpy loads first here)
if not {"OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS"} & set(os.environ):
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
os.environ.setdefault("OPENCV_FOR_THREADS_NUM", "1")
spans = {}
t = time.perf_counter()
def lap(name):
    global t
    now = time.perf_counter()
    spans[name] = now - t
    t = now
import numpy
lap("numpy")
import toeid_cli.main
lap("typer+cli")
import toeid.video.run, toeid.video.track, toeid.vibration.pipeline
lap("toeid")
import av
lap("av")
import cv2
lap("cv2")

def timed(module, name, label):
    inner = getattr(module, name)
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            spans[label] = spans.get(label, 0.0) + time.perf_counter() - t0
    setattr(module, name, wrapper)

timed(toeid.video.track, "track_video", "tracking")
timed(toeid.video.run, "identify_track", "fitting")
timed(toeid.video.run, "track_provenance", "provenance")
timed(toeid.video.run, "write_identification", "writing")
out, sys.argv = sys.argv[1], ["toeid", *sys.argv[2:]]

def report():  # an exit handler: a finished run ends the process from inside main()
    lap("main")
    spans["options"] = spans.pop("main") - sum(
        spans[k] for k in ("tracking", "fitting", "provenance", "writing")
    )
    json.dump(spans, open(out, "w"))

import atexit
atexit.register(report)
try:
    toeid_cli.main.main()
except SystemExit as done:
    if done.code:
        atexit.unregister(report)
        raise
"""

TOEID_COLUMNS = (
    "python",
    "numpy",
    "typer+cli",
    "toeid",
    "av",
    "cv2",
    "options",
    "tracking",
    "fitting",
    "provenance",
    "writing",
    "whole",
)


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _env(cache: Path) -> dict[str, str]:
    """The timed processes' environment: Python's bytecode cache on, in the cache folder."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    return {**env, "PYTHONPYCACHEPREFIX": str(cache / "pycache")}


def _timed(cmd: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU time [s] of one process."""
    c0, t0 = _children_cpu(), time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    return time.perf_counter() - t0, _children_cpu() - c0


def _split(code: str, args: list[str], env: dict[str, str], spans: Path) -> dict[str, float]:
    """One process's stages [s] (from ``code``), its interpreter's share as ``python``."""
    wall, _ = _timed([sys.executable, "-c", code, *args], env)
    inside: dict[str, float] = json.loads(spans.read_text())
    return {"python": wall - sum(inside.values()), **inside, "whole": wall}


def _median_split(runs: list[dict[str, float]]) -> dict[str, float]:
    return {k: statistics.median(r[k] for r in runs) for k in runs[0]}


def _versions() -> str:
    """The libraries whose versions move the times: typer's option parsing, the decoders."""
    from importlib.metadata import version

    names = ("typer", "av", "opencv-python-headless", "numpy")
    return ", ".join(f"{n} {version(n)}" for n in names)


def _decode_alone(path: Path) -> float:
    """Wall time [s] of decoding every frame with ``iter_frames`` in this process."""
    from toeid.video.decode import iter_frames

    t0 = time.perf_counter()
    for _ in iter_frames(path):
        pass
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--durations", default="5,20", help="clip lengths [s], comma-separated")
    ap.add_argument("--fps", type=float, default=240.0, help="capture rate [1/s]")
    ap.add_argument("--pairs", type=int, default=5, help="interleaved bare/toeid pairs")
    ap.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "toeid-bench")
    args = ap.parse_args()
    load_before = os.getloadavg()[0]
    args.cache.mkdir(parents=True, exist_ok=True)
    env = _env(args.cache)
    spans = args.cache / "bench_spans.json"
    out = args.cache / "bench_toe.yaml"
    rows, splits = [], []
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
            command = ["video", str(path), "--inertia", INERTIA, "-o", str(out)]
            bare_cmd = [sys.executable, "-c", BARE, str(path)]
            toeid_cmd = [sys.executable, "-c", TOEID, *command]
            _timed(toeid_cmd, env)  # fills the bytecode cache
            bare, mine = [], []
            for _ in range(args.pairs):
                bare.append(_timed(bare_cmd, env))
                mine.append(_timed(toeid_cmd, env))
            label = f"{name} {seconds:g}s"
            rows.append(
                (
                    label,
                    statistics.median(b[0] for b in bare),
                    statistics.median(m[0] for m in mine),
                    statistics.median(m[0] / b[0] for m, b in zip(mine, bare, strict=True)),
                    statistics.median(m[1] / b[1] for m, b in zip(mine, bare, strict=True)),
                    _decode_alone(path),
                )
            )
            bare_split, toeid_split = [], []
            for _ in range(args.pairs):
                bare_split.append(_split(BARE_STAGES, [str(path), str(spans)], env, spans))
                toeid_split.append(_split(TOEID_STAGES, [str(spans), *command], env, spans))
            splits.append((label, _median_split(bare_split), _median_split(toeid_split)))

    load = f"load average {load_before:.2f} before, {os.getloadavg()[0]:.2f} after"
    print(f"\n{_versions()}; {os.cpu_count()} cores, {load}")
    print(
        f"{'clip':>14} {'bare s':>7} {'toeid s':>8} {'wall ratio':>11} {'cpu ratio':>10} "
        f"{'decode s':>9}"
    )
    for label, b, m, wall, cpu, decode_s in rows:
        print(f"{label:>14} {b:7.2f} {m:8.2f} {wall:11.2f} {cpu:10.2f} {decode_s:9.2f}")
    print(
        f"\nmedians of {args.pairs} interleaved pairs of processes; ratios are toeid / bare per "
        "pair.\ntarget: wall ratio <= 1.3 at 640x480 and 1280x720, on 5 s and 20 s clips"
    )

    print("\nwhere the toeid process's time goes [s] (medians of each stage)")
    print(f"{'clip':>14} " + " ".join(f"{c:>{max(len(c), 5)}}" for c in TOEID_COLUMNS))
    for label, _, t in splits:
        print(f"{label:>14} " + " ".join(f"{t[c]:>{max(len(c), 5)}.3f}" for c in TOEID_COLUMNS))
    print(f"\n{'the bare loop':>14} {'python':>6} {'import cv2':>10} {'read loop':>9} {'whole':>5}")
    for label, b, _ in splits:
        print(
            f"{label:>14} {b['python']:6.3f} {b['import cv2']:10.3f} {b['read loop']:9.3f} "
            f"{b['whole']:5.3f}"
        )


if __name__ == "__main__":
    main()
