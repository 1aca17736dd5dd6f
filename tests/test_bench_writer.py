"""transmission.yaml written by bench-fit: schema, round trip, merge, asymmetric entries."""

import numpy as np
import pytest

from toeid.bench import (
    FitOptions,
    bench_trial,
    fit_transmission,
    make_bench_trial,
    merge_transmission,
    sample_times,
    write_transmission_file,
)
from toeid.errors import ParameterError
from toeid.io import write_yaml
from toeid.params import read_transmission_file


def _fit(joint, *, asymmetric=False, ki=5.9):
    t = sample_times(10.0, dt=2e-3)
    s = make_bench_trial(
        t, inertia=0.787, viscous=5.375, coulomb=2.852, coulomb_negative=2.0, noise=0.05
    )
    trials = [bench_trial("t1", s.t, s.current, angle=s.angle)]
    return fit_transmission(
        trials, ki=ki, joint=joint, options=FitOptions(asymmetric=asymmetric, sensitivity=False)
    )


def test_written_file_round_trips_through_the_predict_reader(tmp_path):
    fit = _fit("knee", asymmetric=True)
    path = write_transmission_file(tmp_path / "t.yaml", fit, provenance={"files": []})
    text = path.read_text()
    assert text.startswith("schema: toeid/transmission/1\n")
    entry = read_transmission_file(path).joints["knee"]
    assert entry.coulomb_positive == pytest.approx(2.852, rel=0.01)
    assert entry.coulomb_negative == pytest.approx(2.0, rel=0.01)
    qd, qdd = np.array([0.5, -0.5]), np.array([1.0, 1.0])
    expected = fit.torque_constant * np.array(
        [0.787 + 5.375 * 0.5 + 2.852, 0.787 - 5.375 * 0.5 - 2.0]
    )
    assert entry.torque(qd, qdd) == pytest.approx(expected, rel=0.01)


def test_merge_keeps_other_joints_and_their_provenance(tmp_path):
    path = tmp_path / "t.yaml"
    write_transmission_file(path, _fit("knee"), provenance={"note": "first"})
    write_transmission_file(path, _fit("ankle_pitch", ki=4.4), provenance={"note": "second"})
    content = read_transmission_file(path)
    assert set(content.joints) == {"knee", "ankle_pitch"}
    assert content.provenance["joints"]["knee"]["note"] == "first"
    assert content.provenance["joints"]["ankle_pitch"]["note"] == "second"
    assert content.joints["ankle_pitch"].torque_constant == 4.4


def test_merge_refuses_a_file_of_another_schema(tmp_path):
    path = write_yaml(tmp_path / "toe.yaml", {"schema": "toeid/toe/1", "toe_joint": {}})
    with pytest.raises(ParameterError, match="not merging"):
        merge_transmission(path, _fit("knee"))


def test_half_an_asymmetric_coulomb_pair_is_rejected(tmp_path):
    entry = {"torque_constant": 1.0, "inertia": 1, "viscous": 1, "coulomb": 1}
    entry["coulomb_positive"] = 1.2
    path = write_yaml(
        tmp_path / "t.yaml", {"schema": "toeid/transmission/1", "joints": {"knee": entry}}
    )
    with pytest.raises(ParameterError, match=r"joints.knee.coulomb_negative: asymmetric"):
        read_transmission_file(path)
