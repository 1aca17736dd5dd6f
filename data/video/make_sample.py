"""Regenerate the shipped sample clip and its ground truth.

Usage (from the repository root):
    python data/video/make_sample.py [--out data/video]

Writes ``toe_vibration_240fps.mp4`` (H.264, phone-like), ``toe_vibration_truth.yaml``
(parameters) and ``toe_vibration_truth.csv`` (per-frame true angle and marker centroids).
The clip is synthetic (see README.md beside this script); the same seed gives the same
ground truth, and the same video bytes with the same PyAV/libx264 build.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from toeid.io import atomic_write_text, sha256_file, write_yaml
from toeid.video import make_vibration_clip

SETTINGS = dict(
    omega_n=60.3324,  # paper, Section 2 [rad/s]
    zeta=0.0181,  # paper, Section 2
    fps=240.0,
    duration=5.0,
    rest_angle_deg=3.0,
    release_deg=10.0,
    hold_s=0.5,
    noise=4.0,
    blur=0.25,
    polarity="dark",
    codec="h264",
    distractors=True,
    size=(640, 480),
    crf=18,
)
SEED = 20260213


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    args = ap.parse_args()
    video = args.out / "toe_vibration_240fps.mp4"
    truth = make_vibration_clip(video, rng=SEED, **SETTINGS)
    doc = {
        "schema": "toeid/video-truth/1",
        "video": video.name,
        "sha256": sha256_file(video),
        "generator": "toeid.video.make_vibration_clip",
        "seed": SEED,
        "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in SETTINGS.items()},
        "truth": {
            "natural_frequency": truth.omega_n,
            "damping_ratio": truth.zeta,
            "damped_frequency": truth.omega_d,
            "rest_angle_rad": truth.rest_angle_rad,
            "release_angle_rad": truth.release_angle_rad,
            "release_time_s": truth.release_time,
            "n_frames": truth.n_frames,
            "marker_radius_px": truth.marker_radius_px,
            "pivot_px": list(truth.pivot_px),
            "marker_distance_px": list(truth.marker_distance_px),
            "blur_px": truth.blur_px,
            "angle_convention": (
                "marker 1 (hinge side) -> marker 2, counter-clockwise as seen, image y down"
            ),
            "per_frame": "toe_vibration_truth.csv",
        },
    }
    write_yaml(args.out / "toe_vibration_truth.yaml", doc)
    p = truth.positions_px
    table = np.column_stack([np.arange(truth.n_frames), truth.t, truth.angle_rad, p.reshape(-1, 4)])
    header = "frame,t_s,angle_rad,x1_px,y1_px,x2_px,y2_px"
    lines = [header] + [
        f"{int(r[0])},{r[1]:.6f},{r[2]:.7f},{r[3]:.4f},{r[4]:.4f},{r[5]:.4f},{r[6]:.4f}"
        for r in table
    ]
    atomic_write_text(args.out / "toe_vibration_truth.csv", "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
