"""Frame times come from the container's timestamps: VFR, duplicates, drops, slow motion."""

from __future__ import annotations

import numpy as np
import pytest

from toeid.video import make_vibration_clip, track_video
from toeid.video.decode import probe_video
from toeid.video.timebase import build_timebase

FAST = dict(fps=120.0, duration=0.8, hold_s=0.15, rng=2, noise=2.0)


def _clip(tmp_path, name, **kw):
    path = tmp_path / f"{name}.mp4"
    return path, make_vibration_clip(path, **{**FAST, **kw})


def test_constant_rate_clip_uses_pts(tmp_path):
    path, truth = _clip(tmp_path, "cfr")
    track = track_video(path)
    tb = track.timebase
    assert tb.source == "pts" and not tb.variable_frame_rate
    assert tb.frame_rate == pytest.approx(120.0, rel=1e-6)
    assert tb.dropped_frames == 0 and tb.duplicated_frames == ()
    assert tb.n_frames == truth.n_frames == tb.container_frames == tb.decoded_frames
    assert np.allclose(track.t, truth.t, atol=2e-5)
    assert track.warnings == ()


def test_variable_frame_rate_uses_each_frames_timestamp(tmp_path):
    path, truth = _clip(tmp_path, "vfr", vfr=0.25)
    track = track_video(path)
    assert track.timebase.variable_frame_rate
    assert any("variable frame rate" in w for w in track.warnings)
    # Nominal spacing would be off by up to several ms; the timestamps are exact.
    assert np.max(np.abs(track.t - truth.t)) < 2e-5
    nominal = np.arange(truth.n_frames) / 120.0
    assert np.max(np.abs(nominal - truth.t)) > 5e-3
    err = track.signal - truth.angle_rad
    assert float(np.sqrt(np.mean(err**2))) < np.radians(0.06)


def test_duplicated_frames_are_found_and_dropped(tmp_path):
    path, truth = _clip(tmp_path, "dup", duplicates=(40, 41, 70))
    track = track_video(path)
    assert track.timebase.duplicated_frames == (40, 41, 70)
    assert 40 not in track.frame_index and track.timebase.n_frames == truth.n_frames - 3
    assert track.timebase.dropped_frames == 0
    assert any("duplicated" in w for w in track.warnings)
    # What is left sits at its true capture time.
    assert np.allclose(track.t, truth.t_true[track.frame_index], atol=2e-5)


def test_held_still_frames_are_not_called_duplicates(tmp_path):
    # Noise-free hold: consecutive frames are identical, but nothing moves.
    path, _ = _clip(tmp_path, "still", noise=0.0, hold_s=0.4)
    assert track_video(path).timebase.duplicated_frames == ()


def test_dropped_frames_are_counted(tmp_path):
    path, truth = _clip(tmp_path, "drop", dropped=(50, 51, 80))
    track = track_video(path)
    assert track.timebase.dropped_frames == 3
    assert np.allclose(track.t, truth.t, atol=2e-5)
    assert track.t[50] - track.t[49] == pytest.approx(3 / 120, abs=1e-4)


def test_fps_override_rescales_slow_motion_timestamps(tmp_path):
    path, truth = _clip(tmp_path, "slowmo", stored_fps=30.0)
    assert probe_video(path).nominal_fps == pytest.approx(30.0)
    plain = track_video(path)
    assert plain.timebase.frame_rate == pytest.approx(30.0, rel=1e-4)
    track = track_video(path, fps=120.0)
    assert track.timebase.source == "fps-override"
    assert track.timebase.frame_rate == pytest.approx(120.0, rel=1e-4)
    assert np.allclose(track.t, truth.t, atol=1e-4)


def test_timebase_without_timestamps_falls_back_to_the_rate():
    tb, t, warns = build_timebase(
        None,
        indices=np.arange(10),
        nominal_fps=50.0,
        fps=None,
        duplicated=(),
        container_frames=12,
        decoded_frames=10,
    )
    assert tb.source == "nominal-fps" and np.allclose(t, np.arange(10) / 50.0)
    assert any("container declares 12 frames but 10 decoded" in w for w in warns)


def test_fps_override_on_jittered_timestamps_scales_by_their_mean_step(tmp_path):
    """The median step of jittered times misstates the rate (ωn 1 % low at ±0.002 %)."""
    from toeid.vibration.pipeline import identify_track

    path = tmp_path / "vfr.mp4"
    truth = make_vibration_clip(path, fps=240.0, duration=3.0, vfr=0.3, rng=1, noise=2.0)
    track = track_video(path, fps=240.0)
    assert track.timebase.source == "fps-override" and track.timebase.variable_frame_rate
    ident = identify_track(track, inertia=1.906e-4)
    err = ident.omega_n - truth.omega_n
    # chance intervals average to the given rate within ~0.7 % here: that is in the ±
    assert 0.003 < ident.omega_n_sd / ident.omega_n < 0.01
    assert abs(err) < 2.5 * ident.omega_n_sd


def test_timestamps_rounded_to_a_millisecond_are_no_variable_frame_rate(tmp_path):
    """Matroska stores 1 ms ticks: 240 fps comes as steps of 4 and 5 ms (median: 250 fps)."""
    path = tmp_path / "clip.mkv"
    truth = make_vibration_clip(path, **{**FAST, "fps": 240.0})
    track = track_video(path)
    tb = track.timebase
    assert tb.frame_rate == pytest.approx(240.0, rel=1e-3)
    assert not tb.variable_frame_rate and tb.scale_sd == 0.0
    assert not any("variable frame rate" in w or "claims" in w for w in track.warnings)
    assert np.max(np.abs(track.t - truth.t)) <= 1e-3  # within the file's tick
    assert track_video(path, fps=240.0).timebase.frame_rate == pytest.approx(240.0, rel=1e-9)


def test_a_fit_cut_short_by_a_burst_of_repeated_frames_says_why(tmp_path):
    """Every other frame repeated over 60 frames: those at turning points pass unseen."""
    from toeid.vibration.pipeline import identify_track

    path = tmp_path / "burst.mp4"
    make_vibration_clip(path, fps=240.0, duration=3.0, rng=1, duplicates=tuple(range(200, 260, 2)))
    ident = identify_track(track_video(path), inertia=1.906e-4)
    end = float(ident.t[ident.end_index - 1])
    said = [w for w in ident.warnings if "repeated or missing unseen" in w]
    assert end > 2.9 or said, (end, ident.warnings)
    assert end > 2.9 or f"the fit ends at {end:.3f} s" in said[0]


def test_two_tick_steps_of_a_fast_clip_in_coarse_ticks_are_rounding_not_gaps():
    """960 fps in 1 ms ticks steps by 1 and 2 ms: no frame is missing."""
    n = 2000
    pts = np.round(np.arange(n) / 960.0 * 1000) / 1000
    args = dict(indices=np.arange(n), nominal_fps=960.0, fps=None, duplicated=())
    tb, _, warnings = build_timebase(pts, **args, container_frames=n, decoded_frames=n, tick=0.001)
    assert tb.frame_rate == pytest.approx(960.0, rel=2e-4)
    assert tb.dropped_frames == 0 and not tb.variable_frame_rate and warnings == []


def test_the_fit_of_a_fast_clip_in_coarse_ticks_samples_at_its_frame_rate(tmp_path):
    """The fit's sampling rate (its Nyquist and alias checks, its summary) reads the tick too."""
    from toeid.vibration.pipeline import identify_track

    path = tmp_path / "clip.mkv"
    make_vibration_clip(path, **{**FAST, "fps": 960.0, "duration": 1.5})
    track = track_video(path)
    assert track.timebase.tick == pytest.approx(1e-3)
    ident = identify_track(track, inertia=1.906e-4)
    assert ident.fit.sampling_rate == pytest.approx(960.0, rel=1e-3)
    assert " samples at 959.9 fps" in ident.summary()  # the mean step, to a tick's end rounding
