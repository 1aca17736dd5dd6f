"""Auto-mode marker acquisition and identification over a seeded random scene matrix.

Usage:
    python benchmarks/bench_video_scenes.py [--clips 200] [--seed 0] [--workers 2]
        [--first K | --only m043,m044] [--jsonl results.jsonl] [--report results.jsonl]
        [--clips-dir DIR]

``--jsonl`` appends one line per clip as it finishes; ``--report`` prints the tables
from such a file (also a partial one) without running anything. ``--first K`` runs
only the first K clips of the ``--clips`` matrix (a seeded subset whose clips are the
same as in the whole matrix), ``--only`` the named ones. ``--clips-dir`` keeps each
rendered clip and its truth there and uses them on later runs (rendering costs about
twice the tracking; a clip's bytes are the same on every machine), so two versions of
the tracker are compared on the same files in a third of the time.

Each clip of :func:`toeid.video.scenes.scene_matrix` is rendered with its ground
truth, tracked with ``track_video`` in auto mode (no options) and identified with
``identify_track``. A clip counts as detected when the chosen markers are the true
ones (median distance within max(2 px, r/2)); a clear ``ToeidError`` is an error, and
markers other than the true ones without an error are a wrong answer. Per factor
level the table gives the detection rate and the distribution of the relative ωn
and ζ errors (median and largest |error|), and how many clips with fps ≥ 60 meet
ωn within 0.05 % and ζ within 3 %.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import hashlib
import json
import math
import pickle
import tempfile
import time
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from toeid.io.atomic import atomic_write_bytes
from toeid.video import make_vibration_clip
from toeid.video.scenes import FACTORS, ClipOutcome, MatrixClip, run_clip, scene_matrix


def _one(clip: MatrixClip, keep: Path | None = None) -> tuple[ClipOutcome, float]:
    if keep is not None:
        # Named by the clip's settings too: another --seed or --clips, or another
        # generator, makes other clips under the same names.
        digest = hashlib.sha256(repr(sorted(clip.kwargs.items())).encode()).hexdigest()[:12]
        stem = f"{clip.name}-{digest}"
        path, kept = keep / f"{stem}.mp4", keep / f"{stem}.truth.pickle"
        t0 = time.perf_counter()
        if path.exists() and kept.exists():
            truth = pickle.loads(kept.read_bytes())
        else:
            truth = make_vibration_clip(path, **clip.kwargs)
            atomic_write_bytes(kept, pickle.dumps(truth))  # a killed run leaves no half
        render = time.perf_counter() - t0
        return run_clip(path, truth, clip.name), render
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{clip.name}.mp4"
        t0 = time.perf_counter()
        truth = make_vibration_clip(path, **clip.kwargs)
        render = time.perf_counter() - t0
        return run_clip(path, truth, clip.name), render


def _pct(v: Iterable[float]) -> str:
    a = np.abs(np.asarray(list(v), dtype=float))
    a = a[np.isfinite(a)]
    if a.size == 0:
        return f"{'-':>8} {'-':>8}"
    return f"{100 * np.median(a):8.3f} {100 * a.max():8.3f}"


def _row(label: str, rows: list[tuple[MatrixClip, ClipOutcome]]) -> str:
    n = len(rows)
    ok = [o for _, o in rows if o.status == "ok"]
    err = sum(o.status == "error" for _, o in rows)
    wrong = sum(o.status in ("wrong", "crash") for _, o in rows)
    fast = [(c, o) for c, o in rows if c.fps >= 60 and o.status == "ok"]
    within = sum(
        abs(o.omega_n_err) <= 5e-4 and abs(o.zeta_err) <= 0.03
        for _, o in fast
        if math.isfinite(o.omega_n_err)
    )
    return (
        f"{label:<22} {n:4d} {100 * len(ok) / max(n, 1):6.1f} {err:4d} {wrong:5d} "
        f"{_pct(o.omega_n_err for o in ok)} {_pct(o.zeta_err for o in ok)} "
        f"{within:4d}/{len(fast):<4d}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clips", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--first", type=int, help="run only the first K clips of the matrix")
    ap.add_argument("--only", help="run only these clips (comma-separated names)")
    ap.add_argument("--verbose", action="store_true", help="one line per clip")
    ap.add_argument("--jsonl", type=Path, help="append per-clip results here")
    ap.add_argument("--report", type=Path, help="only print the tables of a results file")
    ap.add_argument("--clips-dir", type=Path, help="keep the rendered clips here and reuse them")
    args = ap.parse_args()
    clips = scene_matrix(args.clips, args.seed)
    t0 = time.perf_counter()
    results: list[tuple[MatrixClip, ClipOutcome]] = []
    render_s = 0.0
    if args.report is not None:
        by_name = {c.name: c for c in clips}
        for line in args.report.read_text().splitlines():
            rec = json.loads(line)
            results.append((by_name[rec["name"]], ClipOutcome(**rec)))
        _tables(results, args.seed, time.perf_counter() - t0, 0.0)
        return
    if args.first is not None:
        clips = clips[: args.first]
    if args.only:
        names = set(args.only.split(","))
        clips = [c for c in clips if c.name in names]
    with ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool:
        if args.clips_dir is not None:
            args.clips_dir.mkdir(parents=True, exist_ok=True)
        one = functools.partial(_one, keep=args.clips_dir)
        for clip, (out, rs) in zip(clips, pool.map(one, clips), strict=True):
            results.append((clip, out))
            render_s += rs
            if args.jsonl is not None:
                with args.jsonl.open("a") as fh:
                    fh.write(json.dumps(dataclasses.asdict(out)) + "\n")
            if args.verbose or out.status != "ok" or out.message:
                f = clip.factors
                print(
                    f"{clip.name} {out.status:<5} {f['size']} {f['fps']}fps {f['marker']} "
                    f"r{f['radius_px']} link {f['link']} foot {f['foot']} {f['backdrop']} "
                    f"look-alikes {f['lookalikes']} hold {f['hold']} {f['codec']}: "
                    f"marker err {out.marker_err_px:.2f} px, ωn {100 * out.omega_n_err:+.4f} %, "
                    f"ζ {100 * out.zeta_err:+.2f} % {out.message[:200]}",
                    flush=True,
                )
    _tables(results, args.seed, time.perf_counter() - t0, render_s)


def _tables(
    results: list[tuple[MatrixClip, ClipOutcome]], seed: int, wall: float, render_s: float
) -> None:
    head = (
        f"{'level':<22} {'n':>4} {'det %':>6} {'err':>4} {'wrong':>5} "
        f"{'ωn med%':>8} {'ωn max%':>8} {'ζ med%':>8} {'ζ max%':>8} {'in target (fps≥60)'}"
    )
    print(f"\nscene matrix: {len(results)} clips, seed {seed}")
    print(head)
    print(_row("all", results))
    for factor, levels in FACTORS.items():
        print(f"-- {factor}")
        for level in levels:
            sub = [(c, o) for c, o in results if c.factors[factor] == level]
            print(_row(f"{factor}={level}", sub))
    fails = [dataclasses.asdict(o) for _, o in results if o.status != "ok"]
    print(
        f"\n{len(fails)} clip(s) not detected; wall {wall:.0f} s "
        f"(rendering {render_s:.0f} s of worker time); tracking "
        f"{sum(o.seconds for _, o in results):.0f} s of worker time"
    )
    print("errors are clear ToeidErrors; 'wrong' counts wrong markers or crashes without one")


if __name__ == "__main__":
    main()
