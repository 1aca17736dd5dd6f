"""The shipped sample clip matches its ground truth."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from conftest import DATA

from toeid.io import sha256_file
from toeid.vibration import identify_track
from toeid.video import MarkerTrack, track_video

CLIP = DATA / "video" / "toe_vibration_240fps.mp4"


@pytest.fixture(scope="module")
def sample_track() -> MarkerTrack:
    return track_video(CLIP)


def test_sample_clip_is_small_and_hashed():
    truth = yaml.safe_load((DATA / "video" / "toe_vibration_truth.yaml").read_text())
    assert CLIP.stat().st_size <= 2_000_000
    assert truth["sha256"] == sha256_file(CLIP)
    assert truth["truth"]["natural_frequency"] == 60.3324
    assert truth["truth"]["damping_ratio"] == 0.0181
    assert truth["truth"]["rest_angle_rad"] != 0


@pytest.mark.slow  # tracks the whole 1,200-frame clip
def test_sample_clip_tracks_to_its_truth(sample_track):
    per_frame = np.loadtxt(DATA / "video" / "toe_vibration_truth.csv", delimiter=",", skiprows=1)
    track = sample_track
    assert track.timebase.n_frames == per_frame.shape[0] == 1200
    assert abs(track.timebase.frame_rate - 240.0) < 1e-6
    err = track.signal - per_frame[track.frame_index, 2]
    assert float(np.sqrt(np.mean(err**2))) < np.radians(0.03)
    pos = track.positions.reshape(-1, 4) - per_frame[track.frame_index, 3:]
    assert float(np.sqrt(np.mean(pos**2))) < 0.08


@pytest.mark.slow  # tracks the whole 1,200-frame clip
def test_reported_uncertainty_covers_the_coding_bias_the_fit_cannot_see(sample_track):
    # H.264 coding biases the sample's ζ by about −0.2 %, while the white-noise standard
    # error is 0.04 %: the fit alone would claim the truth is ~5 sd away.
    ident = identify_track(sample_track, inertia=1.906e-4)
    u = ident.uncertainty
    zeta_err = abs(ident.zeta - 0.0181)
    assert zeta_err > 3 * u["zeta_sd_fit"] * u["correlation_inflation"]
    assert zeta_err < 2 * ident.zeta_sd
    assert abs(ident.omega_n - 60.3324) < 2 * ident.omega_n_sd
    assert ident.zeta_sd == pytest.approx(
        np.hypot(u["zeta_sd_fit"] * u["correlation_inflation"], 0.004 * ident.zeta)
    )
    assert "tracking floor 0.4 % on ζ" in ident.summary()
    k_rel = ident.stiffness_sd / ident.stiffness
    assert k_rel == pytest.approx(2 * ident.omega_n_sd / ident.omega_n)
