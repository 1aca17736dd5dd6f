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
from pathlib import Path

import numpy as np
import pandas as pd

from toeid.bench import make_bench_trial, sample_times
from toeid.io import sha256_file, write_yaml

HERE = Path(__file__).resolve().parent
COUNTS_PER_REV = 2**14  # 14-bit absolute joint encoder
KT = 0.0369  # motor torque constant [N·m/A], a 150-250 W brushless servo motor

JOINTS = {
    "knee": {
        # Table III means.
        "inertia": 0.787,
        "viscous": 5.375,
        "coulomb": 2.852,
        "gear_ratio": 160,
        "sampling": {"dt_s": 0.002, "jitter_s": 1e-4},
        "duration_s": 10.0,
        "speed_rad_s": 2.0,
        "noise_a": 0.15,
        "drift_a": 0.10,
        "lsb_a": 0.01,
        "seed": 301,
    },
    "ankle_pitch": {
        "inertia": 0.52,
        "viscous": 3.9,
        "coulomb": 2.1,
        "gear_ratio": 120,
        "sampling": {"dt_s": [0.010, 0.012], "jitter_s": 0.0},
        "duration_s": 40.0,
        "speed_rad_s": 1.5,
        "noise_a": 0.10,
        "drift_a": 0.08,
        "lsb_a": 0.001,
        "seed": 302,
    },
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
        "joints": {},
    }
    for joint, spec in JOINTS.items():
        rng = np.random.default_rng(int(spec["seed"]))  # type: ignore[call-overload]
        sampling = spec["sampling"]
        assert isinstance(sampling, dict)
        dt = sampling["dt_s"]
        files = []
        for k in range(1, TRIALS + 1):
            t = sample_times(
                float(spec["duration_s"]),  # type: ignore[arg-type]
                dt=tuple(dt) if isinstance(dt, list) else float(dt),
                jitter=float(sampling["jitter_s"]),
                rng=rng,
            )
            trial = make_bench_trial(
                t,
                inertia=float(spec["inertia"]),  # type: ignore[arg-type]
                viscous=float(spec["viscous"]),  # type: ignore[arg-type]
                coulomb=float(spec["coulomb"]),  # type: ignore[arg-type]
                speed=float(spec["speed_rad_s"]),  # type: ignore[arg-type]
                noise=float(spec["noise_a"]),  # type: ignore[arg-type]
                drift=float(spec["drift_a"]),  # type: ignore[arg-type]
                current_lsb=float(spec["lsb_a"]),  # type: ignore[arg-type]
                counts_per_rev=COUNTS_PER_REV,
                rng=rng,
            )
            path = HERE / f"{joint}_trial{k}.csv"
            writer = _write_knee if joint == "knee" else _write_ankle
            writer(path, trial.t, trial.angle, trial.current)
            files.append({"file": path.name, "sha256": sha256_file(path), "samples": t.size})
        ki = KT * float(spec["gear_ratio"])  # type: ignore[arg-type]
        truth["joints"][joint] = {  # type: ignore[index]
            "inertia": spec["inertia"],
            "viscous": spec["viscous"],
            "coulomb": spec["coulomb"],
            "torque_constant": round(ki, 6),
            "gear_ratio": spec["gear_ratio"],
            "sampling": sampling,
            "duration_s": spec["duration_s"],
            "peak_speed_rad_s": spec["speed_rad_s"],
            "current_noise_sd_a": spec["noise_a"],
            "current_drift_sd_a": spec["drift_a"],
            "current_lsb_a": spec["lsb_a"],
            "angle_lsb_rad": 2 * math.pi / COUNTS_PER_REV,
            "seed": spec["seed"],
            "files": files,
        }
    write_yaml(HERE / "truth.yaml", truth)


if __name__ == "__main__":
    main()
