"""Concurrent writers of one output file lose nothing."""

import subprocess
import sys

import numpy as np

from toeid.bench import make_bench_trial
from toeid.params import read_transmission_file


def _log(path):
    t = 2e-3 * np.arange(3000)
    s = make_bench_trial(t, inertia=0.787, viscous=5.375, coulomb=2.852, noise=0.05)
    rows = [f"{a:.6f},{b:.8f},{c:.6f}" for a, b, c in zip(s.t, s.angle, s.current, strict=True)]
    path.write_text("\n".join(["time,angle,current", *rows]))
    return path


def test_eight_concurrent_bench_fits_into_one_file_keep_eight_joints(tmp_path):
    log = _log(tmp_path / "log.csv")
    out = tmp_path / "transmission.yaml"
    script = "from toeid_cli.main import main; main()"
    args = [str(log), "-o", str(out), "--no-sensitivity"]
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-c",
                script,
                "bench-fit",
                *args,
                "--ki",
                str(1.0 + k),
                "--joint",
                f"j{k}",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for k in range(8)
    ]
    results = [p.communicate() for p in procs]
    assert [p.returncode for p in procs] == [0] * 8, results
    joints = read_transmission_file(out).joints
    assert sorted(joints) == [f"j{k}" for k in range(8)]
    assert [joints[f"j{k}"].torque_constant for k in range(8)] == [1.0 + k for k in range(8)]
    # Every joint's provenance survived too (it is merged under the same lock).
    prov = read_transmission_file(out).provenance["joints"]
    assert sorted(prov) == sorted(joints)
