"""The shipped sample clip matches its ground truth."""

from __future__ import annotations

import numpy as np
import yaml
from conftest import DATA

from toeid.io import sha256_file
from toeid.video import track_video

CLIP = DATA / "video" / "toe_vibration_240fps.mp4"


def test_sample_clip_is_small_and_hashed():
    truth = yaml.safe_load((DATA / "video" / "toe_vibration_truth.yaml").read_text())
    assert CLIP.stat().st_size <= 2_000_000
    assert truth["sha256"] == sha256_file(CLIP)
    assert truth["truth"]["natural_frequency"] == 60.3324
    assert truth["truth"]["damping_ratio"] == 0.0181
    assert truth["truth"]["rest_angle_rad"] != 0


def test_sample_clip_tracks_to_its_truth():
    per_frame = np.loadtxt(DATA / "video" / "toe_vibration_truth.csv", delimiter=",", skiprows=1)
    track = track_video(CLIP)
    assert track.timebase.n_frames == per_frame.shape[0] == 1200
    assert abs(track.timebase.median_fps - 240.0) < 1e-6
    err = track.signal - per_frame[track.frame_index, 2]
    assert float(np.sqrt(np.mean(err**2))) < np.radians(0.03)
    pos = track.positions.reshape(-1, 4) - per_frame[track.frame_index, 3:]
    assert float(np.sqrt(np.mean(pos**2))) < 0.08
