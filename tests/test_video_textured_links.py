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
from toeid.video.candidates import _partners, detect_candidates
from toeid.video.centroid import Centroid
from toeid.video.decode import iter_frames
from toeid.video.follow import Follower
from toeid.video.markers import Blob, parse_marker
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


def _on_link(distance: float, th: np.ndarray) -> np.ndarray:
    return np.array([384.0, 396.0]) + distance * np.stack([np.cos(th), -np.sin(th)], 1)


def _followed(track: np.ndarray) -> Follower:
    x0, y0 = (float(v) for v in track[0])
    f = Follower(blob=Blob(x0, y0, 5.0, 5.0, 60.0, 0.9, "dark"), x=x0, y=y0, radius=5.0)
    f.xs, f.ys = [float(v) for v in track[:, 0]], [float(v) for v in track[:, 1]]
    f.x_lo, f.x_hi = float(track[:, 0].min()), float(track[:, 0].max())
    f.y_lo, f.y_hi = float(track[:, 1].min()), float(track[:, 1].max())
    return f


def test_the_link_that_held_since_a_jump_onto_grain_makes_a_recent_partner_nearer_the_hinge():
    # Four frames a cycle; the tip marker's follower sat on still grain in frames
    # 10-13 and is back on its marker in 14-16; frame 17 is the one searched.
    th = 0.2 * np.cos(2 * np.pi * np.arange(18) / 4.2)
    hinge_side, tip = _on_link(256.0, th), _on_link(665.6, th)
    tip[10:14] = (971.4, 246.3)
    inner, outer = _followed(hinge_side[:17]), _followed(tip[:17])
    here = [Centroid(*hinge_side[17], 1.0, 0.0, 1.0, (1.0, 1.0, 0.0)), None]
    assert _partners(outer, [inner, outer], here) == ()  # the 8 frames' record is broken
    (mate,) = _partners(outer, [inner, outer], here, recent=True)
    assert mate.distance == pytest.approx(409.6, abs=0.05)
    assert (mate.x, mate.y) == tuple(hinge_side[17])
    # The hinge-side marker is not pulled to fit the tip marker, which moves more.
    there = [None, Centroid(*tip[17], 1.0, 0.0, 1.0, (1.0, 1.0, 0.0))]
    assert _partners(inner, [inner, outer], there, recent=True) == ()
