"""Fuzz the YAML parameter-file readers (toe, transmission, robot, gait).

Every mutated file gives a clean ToeidError or a valid result, never another exception,
within a time bound (see tests/fuzzing.py).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import DATA
from fuzzing import clean_or_valid, mutated_yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from toeid.gait import read_gait_file
from toeid.params import read_toe_file, read_transmission_file
from toeid.robot.params import read_robot_file

TOE = """schema: toeid/toe/1
toe_joint:
  stiffness: 0.6938
  damping: 0.000416
  inertia: 1.906e-4
  natural_frequency: 60.3324
  damping_ratio: 0.0181
"""
TRANSMISSION = """schema: toeid/transmission/1
joints:
  knee:
    torque_constant: 5.9
    inertia: 0.787
    viscous: 5.375
    coulomb: 2.852
    units: {current: A}
  ankle_pitch:
    torque_constant: 4.4
    inertia: 0.5
    viscous: 3.0
    coulomb: 1.0
    coulomb_positive: 1.1
    coulomb_negative: 0.9
provenance: {generator: toeid bench-fit}
"""
ROBOT = (DATA / "robots" / "surena3_like.yaml").read_text(encoding="utf-8")
GAIT = (DATA / "gaits" / "paper_experiment.yaml").read_text(encoding="utf-8")

READERS = {
    "toe": (TOE, read_toe_file),
    "transmission": (TRANSMISSION, read_transmission_file),
    "robot": (ROBOT, read_robot_file),
    "gait": (GAIT, lambda p: read_gait_file(p).sampled(None)),
}
FUZZ = settings(suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.mark.parametrize("kind", sorted(READERS))
def test_the_unmutated_file_reads(tmp_path: Path, kind: str) -> None:
    text, read = READERS[kind]
    path = tmp_path / f"{kind}.yaml"
    path.write_text(text, encoding="utf-8")
    assert read(path) is not None


@pytest.mark.parametrize("kind", sorted(READERS))
@FUZZ
@given(data=st.data())
def test_a_mutated_parameter_file_is_read_or_refused_cleanly(
    tmp_path: Path, kind: str, data: st.DataObject
) -> None:
    text, read = READERS[kind]
    path = tmp_path / f"{kind}.yaml"
    path.write_text(data.draw(mutated_yaml(text)), encoding="utf-8")
    clean_or_valid(lambda: read(path))


@pytest.mark.parametrize("kind", sorted(READERS))
@FUZZ
@given(raw=st.binary(max_size=300))
def test_arbitrary_bytes_are_read_or_refused_cleanly(tmp_path: Path, kind: str, raw: bytes) -> None:
    _, read = READERS[kind]
    path = tmp_path / f"{kind}.yaml"
    path.write_bytes(raw)
    clean_or_valid(lambda: read(path))
