"""The look rests on a clean marker without moving it (the glittery ball: test_video_appearance)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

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


@given(
    arrays(
        np.float64,
        st.tuples(st.integers(1, 60), st.just(2)),
        elements=st.floats(-1e6, 1e6, allow_nan=False),
    )
)
def test_the_median_offset_is_numpys_median_to_the_bit(rows):
    m = np.median(rows, axis=0)
    assert placing._column_medians(rows) == (float(m[0]), float(m[1]))
