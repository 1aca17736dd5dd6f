"""Measured current logs: energy against the prediction, and clear refusals."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from toeid.dynamics import Trajectory, predict
from toeid.dynamics.measured import compare_measured
from toeid.errors import DataError
from toeid.robot import load_robot


@pytest.fixture(scope="module")
def prediction():
    from toeid.gait import plan_walk, read_gait_file

    robot = load_robot()
    gait = dataclasses.replace(
        read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3, dt=0.01
    )
    return predict(robot, Trajectory.from_gait(plan_walk(robot, gait)))


def _log(pred, path, **columns):
    frame = pd.DataFrame({"t_s": pred.t, **columns})
    frame.to_csv(path, index=False)
    return path


def test_measured_torque_equal_to_the_prediction_gives_zero_error(prediction, tmp_path):
    k = prediction.joints.index("r_knee")
    tau = prediction.power[:, k] / np.where(prediction.qd[:, k] == 0, 1, prediction.qd[:, k])
    log = _log(prediction, tmp_path / "m.csv", r_knee_Nm=tau)
    got = compare_measured(prediction, log, {})
    assert abs(got.joints["r_knee"]["error_pct"]) < 1e-6


def test_a_current_column_without_ki_names_the_real_joint(prediction, tmp_path):
    log = _log(prediction, tmp_path / "m.csv", r_hip_yaw_A=np.zeros(len(prediction.t)))
    with pytest.raises(DataError) as info:
        compare_measured(prediction, log, {})
    text = str(info.value)
    assert "log torque as r_hip_yaw_Nm" in text and "{joint}" not in text


def test_text_in_a_measured_column_names_column_and_line(prediction, tmp_path):
    values = np.zeros(len(prediction.t)).astype(object)
    values[4] = "twelve"
    log = _log(prediction, tmp_path / "m.csv", r_knee_Nm=values)
    with pytest.raises(DataError, match=r"column 'r_knee_Nm', line 6 \(data row 5\): 'twelve'"):
        compare_measured(prediction, log, {})
    times = np.array(prediction.t).astype(object)
    times[2] = "later"
    bad = pd.DataFrame({"t_s": times, "r_knee_Nm": np.zeros(len(times))})
    bad.to_csv(tmp_path / "t.csv", index=False)
    with pytest.raises(DataError, match=r"column 't_s', line 4"):
        compare_measured(prediction, tmp_path / "t.csv", {})


def test_units_in_the_names_are_converted_and_a_semicolon_log_reads(prediction, tmp_path):
    k = prediction.joints.index("r_knee")
    tau = prediction.power[:, k] / np.where(prediction.qd[:, k] == 0, 1, prediction.qd[:, k])
    plain = compare_measured(
        prediction, _log(prediction, tmp_path / "a.csv", r_knee_A=tau), {"r_knee": 2.0}
    )
    frame = pd.DataFrame({"t/ms": prediction.t * 1e3, "R_Knee [mA]": tau * 1e3})
    frame.to_csv(tmp_path / "b.csv", index=False, sep=";", decimal=",", float_format="%.15g")
    scaled = compare_measured(prediction, tmp_path / "b.csv", {"r_knee": 2.0})
    assert scaled.joints["r_knee"]["measured"] == pytest.approx(
        plain.joints["r_knee"]["measured"], rel=1e-12
    )
    assert plain.joints["r_knee"]["measured"] > 0


def test_a_time_column_in_degrees_is_not_a_time(prediction, tmp_path):
    frame = pd.DataFrame({"t [deg]": prediction.t, "r_knee_Nm": np.zeros(len(prediction.t))})
    frame.to_csv(tmp_path / "m.csv", index=False)
    with pytest.raises(DataError, match=r"m.csv: needs a t_s column .*'t \[deg\]'"):
        compare_measured(prediction, tmp_path / "m.csv", {})


def test_a_torque_logged_with_the_other_sign_is_said_though_its_energy_matches(
    prediction, tmp_path
):
    k = prediction.joints.index("r_knee")
    tau = prediction.tau[:, k]
    same = compare_measured(prediction, _log(prediction, tmp_path / "a.csv", r_knee_Nm=tau), {})
    flipped = compare_measured(prediction, _log(prediction, tmp_path / "b.csv", r_knee_Nm=-tau), {})
    assert same.joints["r_knee"]["torque_correlation"] == pytest.approx(1.0)
    assert flipped.joints["r_knee"]["torque_correlation"] == pytest.approx(-1.0)
    assert flipped.joints["r_knee"]["error_pct"] == pytest.approx(0.0, abs=1e-6)
    assert "r_knee's measured torque runs against the predicted one" in flipped.summary()
    assert "runs against" not in same.summary()


def test_a_log_whose_clock_runs_slow_is_said_to_not_follow_the_prediction(prediction, tmp_path):
    """Its total energy can still come out close (a few %) while no torque matches."""
    k = prediction.joints.index("r_knee")
    tau = prediction.tau[:, k]
    frame = pd.DataFrame({"t_s": 1.3 * prediction.t, "r_knee_Nm": tau})  # a clock 30 % slow
    frame.to_csv(tmp_path / "slow.csv", index=False)
    slow = compare_measured(prediction, tmp_path / "slow.csv", {})
    assert abs(slow.joints["r_knee"]["torque_correlation"]) < 0.5
    assert "the measured torque does not follow the predicted one (correlation r_knee" in (
        slow.summary()
    )
    same = compare_measured(prediction, _log(prediction, tmp_path / "a.csv", r_knee_Nm=tau), {})
    assert "does not follow" not in same.summary()
