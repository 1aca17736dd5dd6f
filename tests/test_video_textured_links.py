"""Markers on a plain link over a textured backdrop: grain as strong as the markers.

The scenes are clips of the auto-mode scene matrix (seed 0) that failed, spelled
out here: at 30 fps the tip marker, 666 px from the hinge, moves up to ~130 px a
frame (about four frames a cycle) and its window lands on grain; on a light
backdrop that saturates, the grain outranks the markers when they are detected.
"""

from __future__ import annotations

import math
from contextlib import closing

import numpy as np
import pytest

from toeid.video import make_vibration_clip
from toeid.video.candidates import detect_candidates
from toeid.video.decode import iter_frames
from toeid.video.markers import parse_marker
from toeid.video.regions import Bounds
from toeid.video.scenes import right_markers
from toeid.video.style import SceneStyle
from toeid.video.track import track_video


def _scene(**kw: object) -> dict[str, object]:
    """A 1280x720 h264 clip of 1.5 s with a dark foot, as the matrix renders it."""
    return {
        "duration": 1.5,
        "codec": "h264",
        "size": (1280, 720),
        "supersample": 5,
        **kw,
    }


#: m118: light markers on a link of the backdrop's shade, 30 fps, released at once.
#: Before: the tip marker stuck on still grain after a jump, no pair found.
RELEASED_AT_ONCE = _scene(
    omega_n=44.37107075601257,
    zeta=0.026900250355237812,
    fps=30.0,
    rest_angle_deg=-1.0725481729814765,
    release_deg=11.037239329126269,
    hold_s=0.0,
    noise=2.7685573054639807,
    blur=0.09391454280235836,
    crf=18,
    marker_radius=7.073603077919452,
    style=SceneStyle(
        background=(58, 58, 58),
        link=(57, 57, 57),
        foot=(20, 20, 20),
        marker=(153, 153, 153),
        backdrop="textured",
        texture_seed=118,
    ),
    rng=1270382421,
)

#: m177: dark markers, 30 fps, held for 0.39 s. Before: the tip marker's two
#: followers ended on grain and were reported as two oscillators of 4.3 rad/s.
HELD_FIRST = _scene(
    omega_n=36.27749611517716,
    zeta=0.02924143756961546,
    fps=30.0,
    rest_angle_deg=5.057837534983655,
    release_deg=11.360891609606682,
    hold_s=0.3928608398953187,
    noise=2.5973088750622644,
    blur=0.042341140808251354,
    crf=20,
    marker_radius=5.273870880323183,
    style=SceneStyle(
        background=(173, 173, 173),
        link=(169, 169, 169),
        foot=(104, 104, 104),
        marker=(68, 68, 68),
        backdrop="textured",
        texture_seed=177,
    ),
    rng=91439852,
)

#: m186: dark markers on a grey link over a light backdrop whose grain saturates
#: (luma 235 in the limited-range stream), 240 fps. Before: the markers ranked
#: 58th and 61st of the frame's round blobs and were never followed.
SATURATED_BACKDROP = _scene(
    omega_n=39.19760134956156,
    zeta=0.04131279833140697,
    fps=240.0,
    rest_angle_deg=7.985244018873484,
    release_deg=8.139349970170437,
    hold_s=0.2548678588698227,
    noise=2.295865160995267,
    blur=0.02126058479465598,
    crf=21,
    marker_radius=4.188070556641665,
    style=SceneStyle(
        background=(240, 240, 240),
        link=(193, 193, 193),
        foot=(187, 187, 187),
        marker=(131, 131, 131),
        backdrop="textured",
        texture_seed=186,
    ),
    rng=1792024737,
)


@pytest.mark.parametrize(
    "scene", [RELEASED_AT_ONCE, HELD_FIRST], ids=["released-at-once", "held-first"]
)
def test_a_tip_marker_jumping_past_its_window_onto_grain_is_brought_back_by_its_link(
    tmp_path, scene
):
    path = tmp_path / "clip.mp4"
    truth = make_vibration_clip(path, **scene)
    track = track_video(path)
    err = right_markers(track.positions, truth.positions_px[track.frame_index])
    assert err <= max(2.0, 0.5 * truth.marker_radius_px)
    # Most of the clip is kept: the frames on grain are a few near the start.
    assert track.frame_index.size >= 0.8 * truth.n_frames


def test_markers_on_a_plain_link_outrank_grain_on_a_saturated_backdrop(tmp_path):
    # The first frame is all detection looks at: a short clip renders it alike.
    path = tmp_path / "clip.mp4"
    truth = make_vibration_clip(path, **{**SATURATED_BACKDROP, "duration": 0.05})
    with closing(iter_frames(path, color=False)) as frames:
        gray = np.array(next(frames)[1].gray)
    assert np.count_nonzero(gray == 235) > 0.05 * gray.size  # it saturates
    blobs = detect_candidates(gray, None, parse_marker("auto"), Bounds(0, 0, 1280, 720))
    for x, y in truth.positions_px[0]:
        assert any(math.hypot(b.x - x, b.y - y) < 1.0 for b in blobs)
