"""The look rests on a clean marker without moving it (the glittery ball: test_video_appearance)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import toeid.video.placing as placing
from toeid.video import make_vibration_clip
from toeid.video.appearance import LOOK, Look
from toeid.video.track import track_video


def _counted(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Count the look's matches while tracking."""
    calls = [0]
    match = Look.match

    def counting(self: Look, *args: object, **kw: object) -> object:
        calls[0] += 1
        return match(self, *args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(Look, "match", counting)
    return calls


def test_a_clean_markers_look_rests_and_the_track_is_the_same(tmp_path, monkeypatch):
    path = tmp_path / "clean.mp4"
    make_vibration_clip(path, duration=2.0, noise=2.0, hold_s=0.25, rng=3)
    calls = _counted(monkeypatch)
    rested = track_video(path)
    with_rest = calls[0]
    monkeypatch.setattr(placing, "LOOK", dataclasses.replace(LOOK, rest=0))
    calls[0] = 0
    always = track_video(path)
    assert np.array_equal(rested.positions, always.positions, equal_nan=True)
    # Two markers, every frame, without the rest; well under half with it.
    assert calls[0] >= 2 * (len(always.t) - 1)  # the first frame takes the looks
    assert with_rest < 0.5 * calls[0]


def test_a_stretch_the_look_carried_alone_does_not_decide_against_it():
    # Glittery ball: the look carried the ball for 94 frames the threshold lost; when
    # the centroid came back, both tracks had jumped alike across the gap, their
    # roughnesses looked equal, and the look was dropped: the ball was lost 3 frames
    # later. Only three frames in a row count.
    rng = np.random.default_rng(0)
    placer = placing.LookPlacer()
    t = np.arange(60)
    x = 100.0 + 20.0 * np.sin(0.3 * t)
    for k in range(57):  # the centroid jumps with the flakes, the look is smooth
        cx, cy = x[k] + rng.normal(0, 1.0), 50.0 + rng.normal(0, 1.0)
        placer.recent.append(k, (cx, cy, x[k], 50.0, cx - x[k], cy - 50.0))
    placer._choose_by_look(True, 57)
    assert placer.by_look
    for k in range(151, 154):  # back after the gap, 30 px on
        lx = 130.0 + 2.0 * (k - 151)
        cx, cy = lx + rng.normal(0, 1.0), 50.0 + rng.normal(0, 1.0)
        placer.recent.append(k, (cx, cy, lx, 50.0, cx - lx, cy - 50.0))
    placer._choose_by_look(True, 154)
    assert placer.by_look
