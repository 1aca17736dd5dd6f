"""Generate the synthetic bench trials in data/bench/ (run from the repository root).

    python data/bench/make_bench_data.py

Two joints of a SURENA-III-class leg, each with five trials that obey Eq. 12,
I = J·θ̈ + C·θ̇ + B·sgn(θ̇), with Table III-like parameters, plus what real benches
add: sampling jitter (knee) or a logger mixing 10 and 12 ms steps (ankle_pitch),
14-bit joint encoder quantisation, white and slowly varying current noise, and
current quantisation. The logs use different column names and units on purpose
(``Time (sec)``/``Angle (rad)``/``Current (A)`` with a pandas index column for the
knee, ``t_ms``/``joint_deg``/``current_mA`` for the ankle) so auto-detection is
exercised. The script is deterministic (fixed seeds) and writes truth.yaml.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from toeid.bench import make_bench_trial, sample_times
from toeid.io import sha256_file, write_yaml

HERE = Path(__file__).resolve().parent
COUNTS_PER_REV = 2**14  # 14-bit absolute joint encoder
KT = 0.0369  # motor torque constant [N·m/A], a 150-250 W brushless servo motor


@dataclass(frozen=True)
class JointSpec:
    """Ground truth and logging conditions of one joint's trials."""

    inertia: float  # J [A·s²/rad]
    viscous: float  # C [A·s/rad]
    coulomb: float  # B [A]
    gear_ratio: float
    dt: float | tuple[float, ...]  # sample step(s) [s]
    jitter: float  # sampling-instant jitter sd [s]
    duration: float  # [s]
    speed: float  # peak joint speed [rad/s]
    noise: float  # white current noise sd [A]
    drift: float  # slow current disturbance sd [A]
    lsb: float  # current quantisation [A]
    seed: int


JOINTS = {
    # Table III means.
    "knee": JointSpec(0.787, 5.375, 2.852, 160, 0.002, 1e-4, 10.0, 2.0, 0.15, 0.10, 0.01, 301),
    "ankle_pitch": JointSpec(
        0.52, 3.9, 2.1, 120, (0.010, 0.012), 0.0, 40.0, 1.5, 0.10, 0.08, 0.001, 302
    ),
}
TRIALS = 5


def _write_knee(path: Path, t: np.ndarray, angle: np.ndarray, current: np.ndarray) -> None:
    frame = pd.DataFrame({"Time (sec)": t, "Angle (rad)": angle, "Current (A)": current})
    frame.to_csv(path, float_format="%.7g")  # keeps the pandas index column, unnamed


def _write_ankle(path: Path, t: np.ndarray, angle: np.ndarray, current: np.ndarray) -> None:
    frame = pd.DataFrame(
        {
            "t_ms": np.round(t * 1e3, 3),
            "joint_deg": np.round(np.degrees(angle), 5),
            "current_mA": np.round(current * 1e3, 1),
        }
    )
    frame.to_csv(path, index=False)


def main() -> None:
    truth: dict[str, object] = {
        "description": "ground truth of the synthetic bench trials (Eq. 12, I in A)",
        "generator": "data/bench/make_bench_data.py",
        "encoder_counts_per_rev": COUNTS_PER_REV,
        "motor_torque_constant_n_m_per_a": KT,
    }
    joints: dict[str, object] = {}
    for joint, spec in JOINTS.items():
        rng = np.random.default_rng(spec.seed)
        files = []
        for k in range(1, TRIALS + 1):
            t = sample_times(spec.duration, dt=spec.dt, jitter=spec.jitter, rng=rng)
            trial = make_bench_trial(
                t,
                inertia=spec.inertia,
                viscous=spec.viscous,
                coulomb=spec.coulomb,
                speed=spec.speed,
                noise=spec.noise,
                drift=spec.drift,
                current_lsb=spec.lsb,
                counts_per_rev=COUNTS_PER_REV,
                rng=rng,
            )
            path = HERE / f"{joint}_trial{k}.csv"
            writer = _write_knee if joint == "knee" else _write_ankle
            writer(path, trial.t, trial.angle, trial.current)
            files.append({"file": path.name, "sha256": sha256_file(path), "samples": t.size})
        joints[joint] = {
            "inertia": spec.inertia,
            "viscous": spec.viscous,
            "coulomb": spec.coulomb,
            "torque_constant": round(KT * spec.gear_ratio, 6),
            "gear_ratio": spec.gear_ratio,
            "sampling": {
                "dt_s": list(spec.dt) if isinstance(spec.dt, tuple) else spec.dt,
                "jitter_s": spec.jitter,
            },
            "duration_s": spec.duration,
            "peak_speed_rad_s": spec.speed,
            "current_noise_sd_a": spec.noise,
            "current_drift_sd_a": spec.drift,
            "current_lsb_a": spec.lsb,
            "angle_lsb_rad": 2 * math.pi / COUNTS_PER_REV,
            "seed": spec.seed,
            "files": files,
        }
    truth["joints"] = joints
    write_yaml(HERE / "truth.yaml", truth)


if __name__ == "__main__":
    main()
