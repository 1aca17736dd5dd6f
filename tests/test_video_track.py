"""Marker tracking on generated clips with known centroids and angles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toeid.errors import TrackingError
from toeid.vibration.pipeline import identify_track
from toeid.video import make_vibration_clip, track_video
from toeid.video.centroid import locate
from toeid.video.scene import disk_coverage

FAST = dict(fps=120.0, duration=0.8, hold_s=0.15, rng=1)


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    root = tmp_path_factory.mktemp("clips")
    made = {}

    def make(name, **kw):
        if name not in made:
            path = root / f"{name}.mp4"
            made[name] = (path, make_vibration_clip(path, **{**FAST, **kw}))
        return made[name]

    return make


def _err_px(track, truth):
    return track.positions - truth.positions_px[track.frame_index]


@pytest.mark.parametrize("sign,level,marker", [(-1, 25.0, 215.0), (1, 245.0, 45.0)])
def test_moment_centroid_is_sub_pixel_on_clean_renders(sign, level, marker):
    # Supersampled disks at random sub-pixel centres on a flat link, no codec.
    rng = np.random.default_rng(3)
    errs = []
    for _ in range(40):
        cx, cy = 20 + rng.uniform(-0.5, 0.5), 20 + rng.uniform(-0.5, 0.5)
        cov = disk_coverage(np.array([cx]), np.array([cy]), 4.5, 0, 0, 41, 41, 8)
        img = np.rint(marker * (1 - cov) + level * cov).astype(np.uint8)
        c = locate(img, 20.0 + rng.uniform(-1, 1), 20.0 + rng.uniform(-1, 1), 4.5, sign=sign)
        errs.append(math.hypot(c.x - cx, c.y - cy))
    assert max(errs) <= 0.05
    assert float(np.mean(errs)) <= 0.02


def test_tracked_centroids_within_005_px_on_lossless_clip(clips):
    path, truth = clips("lossless", codec="h264-lossless")
    track = track_video(path)
    err = _err_px(track, truth)
    assert track.positions.shape == (truth.n_frames, 2, 2)
    assert float(np.sqrt(np.mean(err**2))) <= 0.05


def test_angle_signal_follows_ground_truth_on_phone_h264(clips):
    path, truth = clips("dark", noise=2.0)
    track = track_video(path)
    assert track.quantity == "angle"
    err = track.signal - truth.angle_rad[track.frame_index]
    assert float(np.sqrt(np.mean(err**2))) < math.radians(0.06)
    assert float(np.sqrt(np.mean(_err_px(track, truth) ** 2))) < 0.1
    # The absolute angle is kept: while held it reads rest + release.
    held = track.t < truth.hold_s - 0.01
    expected = math.radians(truth.rest_angle_deg + truth.release_deg)
    assert abs(float(np.median(track.signal[held])) - expected) < math.radians(0.05)
    # Marker 1 is the one near the hinge.
    hinge = np.asarray(truth.pivot_px)
    d = np.linalg.norm(track.positions[0] - hinge, axis=1)
    assert d[0] < d[1]


def test_light_markers_on_dark_link_found_automatically(clips):
    path, truth = clips("light", polarity="light", noise=2.0)
    track = track_video(path)
    assert track.source["marker_polarity"] == "light"
    assert float(np.sqrt(np.mean(_err_px(track, truth) ** 2))) < 0.1


@pytest.mark.parametrize("polarity,marker", [("dark", "auto"), ("color", "color:red")])
def test_static_look_alikes_are_rejected(clips, polarity, marker):
    path, truth = clips(f"distract_{polarity}", polarity=polarity, distractors=True, noise=2.0)
    track = track_video(path, marker=marker)
    assert track.source["candidates"] >= 2
    assert float(np.max(np.abs(_err_px(track, truth)))) < 0.8
    for x, y, _kind in truth.distractors:
        assert np.min(np.hypot(track.positions[..., 0] - x, track.positions[..., 1] - y)) > 5


def test_colour_given_as_hsv_range(clips):
    path, truth = clips("green", polarity="color", color="green", distractors=True, noise=2.0)
    track = track_video(path, marker="color:40-85,70-255,40-255")
    # Colour is coded at half resolution (4:2:0): coarser than luma markers.
    err = _err_px(track, truth)
    assert float(np.sqrt(np.mean(err**2))) < 0.2
    assert float(np.max(np.abs(err))) < 0.8


def test_short_dropout_is_bridged(clips):
    path, truth = clips("occluded", occlusions=((1, 50, 52),), noise=2.0)
    track = track_video(path)
    assert set(np.flatnonzero(track.bridged)) == {50, 51, 52}
    err = track.signal - truth.angle_rad[track.frame_index]
    assert float(np.max(np.abs(err[track.bridged]))) < math.radians(1.0)
    assert any("interpolated" in w for w in track.warnings)


@pytest.mark.parametrize("distractors", [False, True])
def test_marker_hidden_in_the_first_frames_is_found_when_it_appears(clips, distractors):
    # A finger covers marker 2 for the first 12 frames; with look-alikes on the foot the
    # first frames already hold two round blobs, so the search must go on while tracking.
    path, truth = clips(
        f"late{int(distractors)}", occlusions=((1, 0, 11),), noise=2.0, distractors=distractors
    )
    track = track_video(path)
    # Searched ~4 times a second while the toe is held, ~20 once it moves (release: 18).
    assert 12 <= track.frame_index[0] <= 18 + 6
    err = track.signal - truth.angle_rad[track.frame_index]
    assert float(np.sqrt(np.mean(err**2))) < math.radians(0.05)
    assert any("frame" in w and "left out" in w for w in track.warnings)


def test_one_marker_only_is_reported_after_looking_beyond_the_first_frames(clips):
    path, _ = clips("never", occlusions=((1, 0, 10_000),), noise=2.0)
    with pytest.raises(TrackingError, match=r"only one (moving )?marker") as info:
        track_video(path)
    assert info.value.frame_range[1] > 5


def test_long_loss_at_the_release_cuts_only_the_start(clips):
    # A finger leaves marker 2 hidden for 9 frames around the release (frame 18).
    path, truth = clips("finger", occlusions=((1, 14, 22),), noise=2.0)
    track = track_video(path)
    assert track.frame_index[0] == 23
    err = track.signal - truth.angle_rad[track.frame_index]
    assert float(np.sqrt(np.mean(err**2))) < math.radians(0.05)
    assert any("lost from frame 14 to 22 near the start" in w for w in track.warnings)


def test_long_loss_raises_with_frame_range(clips):
    path, _ = clips("lost", occlusions=((1, 40, 60),), noise=2.0)
    with pytest.raises(TrackingError, match="marker 2 lost from frame 40 to 60") as info:
        track_video(path)
    assert info.value.frame_range == (40, 60)
    assert "roi=" in str(info.value)
    # Concrete times to cut at: the last frame before the loss, the first after it.
    t = 1 / 120.0
    assert f"end={39 * t:.3f}" in str(info.value) and f"start={61 * t:.3f}" in str(info.value)


def test_one_marker_angle_about_pivot_and_displacement(clips):
    path, truth = clips("one", occlusions=((0, 0, 95),), noise=2.0)
    track = track_video(path, markers=1, pivot=truth.pivot_px)
    assert track.positions.shape[1] == 1 and track.quantity == "angle"
    err = track.signal - truth.angle_rad[track.frame_index]
    assert float(np.sqrt(np.mean(err**2))) < math.radians(0.1)
    disp = track_video(path, markers=1)
    assert disp.quantity == "displacement"
    # Displacement along the arc's chord direction: amplitude ≈ radius × angle swing.
    swing = np.ptp(truth.angle_rad) * truth.marker_distance_px[1]
    assert abs(np.ptp(disp.signal) / swing - 1) < 0.05
    assert "disp_px" in disp.to_frame().columns


def test_motion_blur_is_estimated(clips):
    path, truth = clips("blur", blur=0.8, noise=2.0)
    track = track_video(path)
    assert track.exposure_fraction == pytest.approx(0.8, abs=0.15)
    assert track.exposure_blur_px == pytest.approx(0.82 * truth.blur_px, rel=0.25)
    sharp = track_video(clips("dark", noise=2.0)[0])
    assert sharp.exposure_fraction is not None and sharp.exposure_fraction < 0.25


def test_start_end_roi_and_progress(clips):
    path, truth = clips("dark", noise=2.0)
    calls = []
    w, h = truth.size
    track = track_video(
        path,
        start=0.2,
        end=0.6,
        roi=(w // 4, 0, 3 * w // 4, h),
        progress=lambda d, n: calls.append((d, n)),
    )
    assert track.t[0] >= 0.2 - 1e-9 and track.t[-1] <= 0.6 + 1e-9
    assert track.t.size == pytest.approx(0.4 * 120, abs=2)
    assert calls and calls[-1][0] == calls[-1][1]
    frame = track.to_frame()
    assert list(frame.columns) == [
        "frame",
        "t_s",
        "x1_px",
        "y1_px",
        "x2_px",
        "y2_px",
        "angle_rad",
        "bridged",
    ]
    assert "tracked" in track.summary()


@pytest.mark.parametrize("fps", [30.0, 60.0, 240.0])
def test_tracking_holds_from_30_to_240_fps_with_look_alikes(tmp_path, fps):
    # At 30 fps the tip marker jumps tens of pixels between frames.
    path = tmp_path / "f.mp4"
    truth = make_vibration_clip(
        path, fps=fps, duration=1.0, hold_s=0.2, noise=2.0, distractors=True, blur=0.1, rng=7
    )
    track = track_video(path)
    assert track.timebase.n_frames == truth.n_frames
    err = track.signal - truth.angle_rad[track.frame_index]
    assert float(np.sqrt(np.mean(err**2))) < math.radians(0.06)


def test_colour_windows_match_ffmpegs_conversion(clips):
    import av

    from toeid.video.decode import iter_frames

    path, _ = clips("distract_color", polarity="color", distractors=True, noise=2.0)
    with av.open(str(path)) as container:
        ref = next(container.decode(video=0)).to_ndarray(format="bgr24")
    frames = iter_frames(path, color=True)
    _info, frame = next(frames)
    window = frame.bgr[37:101, 51:190]
    frames.close()
    diff = np.abs(window.astype(int) - ref[37:101, 51:190].astype(int))
    assert window.shape == (64, 139, 3)
    assert diff.max() <= 4 and diff.mean() < 1.5


def test_long_exposure_streaks_at_30_fps_keep_their_centroid(tmp_path):
    # 1/100 s shutter at 30 fps: the tip marker smears over ~17 px, more than its size.
    path = tmp_path / "streak.mp4"
    truth = make_vibration_clip(path, fps=30.0, duration=2.0, noise=2.0, blur=0.3, rng=30)
    track = track_video(path)
    err = track.signal - truth.angle_rad[track.frame_index]
    assert float(np.sqrt(np.mean(err**2))) < math.radians(0.1)
    assert any("motion blur" in w for w in track.warnings)


def test_marker_cut_by_the_frame_edge_is_bridged_but_left_out_of_the_fit(clips):
    # The tip marker leaves the top edge at every upper turning point: those frames are
    # bridged for the track, but a cubic across a turning point misses it by degrees,
    # so the fit must only use frames where the marker was seen (ζ was 9 % low).
    from toeid.vibration import identify_track

    path, truth = clips("edge", rest_angle_deg=42.0, duration=1.5, noise=2.0)
    assert truth.positions_px[:, 1, 1].min() < truth.marker_radius_px
    track = track_video(path)
    assert track.bridged.sum() >= 5
    ident = identify_track(track, inertia=1.906e-4)
    fitted = ident.t[ident.start_index : ident.end_index]
    assert not np.isin(fitted, track.t[track.bridged]).any()
    assert abs(ident.zeta / truth.zeta - 1) < 0.02
    assert abs(ident.zeta - truth.zeta) < 3 * ident.zeta_sd


def test_blur_estimate_of_a_sharp_clip_is_reported_as_below_the_floor(clips):
    track = track_video(clips("dark", noise=2.0)[0])
    assert track.exposure_blur_px is not None and track.exposure_blur_px < 2.0
    assert "no blur measurable" in track.summary()
    blurred = track_video(clips("blur", blur=0.8, noise=2.0)[0])
    assert "no blur measurable" not in blurred.summary()


def test_a_dropout_short_against_a_slow_swing_is_bridged_and_the_fit_holds(tmp_path):
    # The real two-tone ball: a 0.62 Hz pendulum at 60 fps lost for 5 frames in a
    # highlight 19 s in; 5 frames is 5 % of its period. Bridged (and left out of
    # the fit), not an error.
    path = tmp_path / "slow.mp4"
    truth = make_vibration_clip(
        path,
        omega_n=3.9238,
        zeta=0.002,
        fps=60.0,
        duration=10.0,
        hold_s=0.5,
        release_deg=20.0,
        noise=2.0,
        occlusions=((1, 400, 405),),
        rng=4,
    )
    track = track_video(path)
    assert track.bridged[np.searchsorted(track.frame_index, 402)]
    assert any("interpolated" in w for w in track.warnings)
    joint = identify_track(track, inertia=1e-3)
    assert joint.omega_n == pytest.approx(truth.omega_n, rel=1e-3)
