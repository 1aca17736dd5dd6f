"""Bad input gives one clear error naming the value and the fix."""

from __future__ import annotations

import av
import pytest

from toeid.errors import ParameterError, TrackingError, VideoError
from toeid.video import make_vibration_clip, track_video
from toeid.video.markers import parse_marker
from toeid.video.pairing import MarkerSearchError


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    path = tmp_path_factory.mktemp("err") / "ok.mp4"
    return path, make_vibration_clip(path, fps=60.0, duration=0.5, hold_s=0.1, rng=0)


def test_missing_file(tmp_path):
    with pytest.raises(VideoError, match="does not exist"):
        track_video(tmp_path / "nope.mp4")


def test_not_a_video(tmp_path):
    p = tmp_path / "notes.dat"
    p.write_text("these are not frames\n" * 50)
    with pytest.raises(VideoError, match="not a readable video"):
        track_video(p)


def test_a_recording_cut_short_is_called_so(tmp_path, clip):
    """A phone's MP4 stopped before it was closed lacks its index (written last)."""
    whole = clip[0].read_bytes()
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(whole[: int(0.9 * len(whole))])
    with pytest.raises(VideoError, match=r"named as a MP4 video .* damaged or cut short"):
        track_video(cut)


def test_empty_file_and_folder(tmp_path):
    p = tmp_path / "empty.mp4"
    p.write_bytes(b"")
    with pytest.raises(VideoError, match="empty"):
        track_video(p)
    with pytest.raises(VideoError, match="folder"):
        track_video(tmp_path)


def test_video_with_zero_frames(tmp_path):
    p = tmp_path / "zero.mp4"
    c = av.open(str(p), "w")
    s = c.add_stream("libx264", rate=30)
    s.width, s.height, s.pix_fmt = 64, 48, "yuv420p"
    c.start_encoding()  # write the header although no frame follows
    for packet in s.encode():
        c.mux(packet)
    c.close()
    assert p.stat().st_size > 0
    with pytest.raises(VideoError, match=r"no video stream|no decodable frames"):
        track_video(p)


def test_only_one_marker_visible(tmp_path):
    p = tmp_path / "one.mp4"
    make_vibration_clip(p, fps=60.0, duration=0.5, hold_s=0.1, occlusions=((0, 0, 29),), rng=0)
    with pytest.raises(TrackingError, match=r"only one marker visible.*markers=1"):
        track_video(p)


def test_no_markers_at_all(tmp_path):
    p = tmp_path / "blank.mp4"
    make_vibration_clip(
        p, fps=60.0, duration=0.3, hold_s=0.1, occlusions=((0, 0, 17), (1, 0, 17)), rng=0
    )
    with pytest.raises(TrackingError, match="no round dark or light markers") as info:
        track_video(p, roi=(200, 0, 100, 40))
    assert "in frames 0–17" in str(info.value)  # looked at every frame of the short clip


@pytest.mark.parametrize(
    "kw,match",
    [
        (dict(roi=(0, 0, 1000, 10)), r"^roi=0,0,1000,10 is not inside the 320x240 frame"),
        (dict(marker="color:purple"), "unknown marker colour 'purple'"),
        (dict(marker="stripes"), "unknown marker mode 'stripes'"),
        (dict(marker="color:10-200,0-255,0-255"), "out of bounds"),
        (dict(start=0.4, end=0.2), r"^end=0.2 s must be after start=0.4 s"),
        (dict(fps=0.0), r"^fps must be a positive frame rate, got 0.0; e.g. fps=240"),
        (dict(markers=3), "markers must be 1 or 2, got 3"),
        (dict(pivot=(1.0, 2.0)), "only used in one-marker mode"),
    ],
)
def test_bad_options(clip, kw, match):
    with pytest.raises(ParameterError, match=match):
        track_video(clip[0], **kw)


def test_start_after_the_clip(clip):
    with pytest.raises(VideoError, match=r"no frames .* fall between start=5") as info:
        track_video(clip[0], start=5.0)
    last = clip[1].t[-1]
    assert f"the clip runs from 0 to {last:.3f} s" in str(info.value)


def test_marker_option_parses_names_and_ranges():
    assert parse_marker("auto").polarities == ("dark", "light")
    assert parse_marker("color:red").hsv == (170, 10, 90, 255, 50, 255)
    assert parse_marker("color:40-85,70-255,40-255").hsv == (40, 85, 70, 255, 40, 255)


def test_still_clip_is_an_error_naming_the_candidates(tmp_path):
    # Nothing moves: a fit would be at the noise level, so there is no result.
    p = tmp_path / "static.mp4"
    make_vibration_clip(p, fps=60.0, duration=0.5, release_deg=0.0, rng=0, distractors=True)
    with pytest.raises(MarkerSearchError, match=r"no marker moves in frames 0–29") as err:
        track_video(p)
    assert len(err.value.candidates) >= 6
    assert all(c.verdict == "static" and c.moved < 1.0 for c in err.value.candidates)
    assert "\n" not in str(err.value)


def test_one_moving_marker_among_look_alikes(tmp_path):
    p = tmp_path / "one_moving.mp4"
    make_vibration_clip(
        p, fps=60.0, duration=0.6, hold_s=0.1, distractors=True, occlusions=((0, 0, 35),), rng=0
    )
    with pytest.raises(TrackingError, match=r"only one moving marker found .*markers=1"):
        track_video(p)


def test_a_clip_or_window_too_short_for_a_decay_says_so(tmp_path, clip):
    short = tmp_path / "short.mp4"
    make_vibration_clip(short, fps=60.0, duration=2 / 60, hold_s=0.0, rng=0)
    with pytest.raises(VideoError, match=r"the clip holds 2 frames \(0\.0333 s at 60 fps\)"):
        track_video(short)
    with pytest.raises(ParameterError, match=r"start= and end= keep 4 frames") as err:
        track_video(clip[0], start=0.2, end=0.25)
    assert err.value.key == "start"
