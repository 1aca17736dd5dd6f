"""Clip writing: the same frames give the same bytes on any machine; a failed write leaves nothing."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from toeid.io.h264 import ClipWriter

# Renders the named clip of the small scene matrix and prints the file's digest.
_RENDER = """
import hashlib, sys
from toeid.video import make_vibration_clip
from toeid.video.scenes import scene_matrix
clip = {c.name: c for c in scene_matrix(20, seed=11, small=True)}[sys.argv[1]]
make_vibration_clip(sys.argv[2], **clip.kwargs)
print(hashlib.sha256(open(sys.argv[2], "rb").read()).hexdigest())
"""


def _digest(name: str, path: str, *, cpus: set[int] | None, perturb: str | None) -> str:
    env = {k: v for k, v in os.environ.items() if k != "MALLOC_PERTURB_"}
    if perturb is not None:
        env["MALLOC_PERTURB_"] = perturb  # glibc fills fresh heap memory with ~perturb

    def pin() -> None:
        if cpus is not None:
            os.sched_setaffinity(0, cpus)

    out = subprocess.run(
        [sys.executable, "-c", _RENDER, name, path],
        env=env,
        preexec_fn=pin,
        capture_output=True,
        text=True,
        check=True,
    )
    return out.stdout.strip()


@pytest.mark.skipif(
    not hasattr(os, "sched_setaffinity") or len(os.sched_getaffinity(0)) < 2,
    reason="needs a machine with two cores to compare one with two",
)
@pytest.mark.parametrize(
    "name",
    [
        "m000",  # MPEG-4 Part 2: one slice per core unless held to one thread
        "m006",  # H.264 at crf 28: the macroblock tree read uninitialised look-ahead memory
    ],
)
def test_a_generated_clip_has_the_same_bytes_on_one_core_and_on_two(tmp_path, name):
    both = set(sorted(os.sched_getaffinity(0))[:2])
    first = _digest(name, str(tmp_path / "a.mp4"), cpus=both, perturb=None)
    other = _digest(name, str(tmp_path / "b.mp4"), cpus={min(both)}, perturb="1")
    assert first == other


def test_a_failed_write_leaves_no_file(tmp_path):
    path = tmp_path / "clip.mp4"
    frame = np.zeros((48, 64, 3), np.uint8)
    with pytest.raises(RuntimeError, match="stop"), ClipWriter(path, rate=30, size=(64, 48)) as out:
        out.write(frame)
        raise RuntimeError("stop")
    assert not path.exists()


def test_grey_and_colour_frames_come_back_at_their_times(tmp_path):
    import av

    path = tmp_path / "clip.mp4"
    rng = np.random.default_rng(0)
    grey = rng.integers(0, 255, (48, 64)).astype(np.uint8)
    with ClipWriter(path, rate=30, size=(64, 48), options={"qp": "0"}, pix_fmt="yuv444p") as out:
        out.write(grey)
        out.write(np.dstack([grey] * 3))
        out.write(grey, pts=3)  # one frame interval skipped
    with av.open(str(path)) as container:
        frames = list(container.decode(video=0))
    times = [float(f.pts * f.time_base) for f in frames]
    assert times == pytest.approx([0.0, 1 / 30, 3 / 30])
    back = frames[0].to_ndarray(format="gray")
    assert np.abs(back.astype(int) - grey).max() <= 1  # lossless luma, full-range rounding
