"""Joint-angle files: spline and Savitzky–Golay derivatives, format checks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from toeid.dynamics import Trajectory, predict, read_joint_trajectory, trajectory_frame
from toeid.errors import DataError
from toeid.robot import load_robot


@pytest.fixture(scope="module")
def planned():
    from toeid.gait import plan_walk, read_gait_file

    robot = load_robot()
    gait = dataclasses.replace(
        read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3, dt=0.005
    )
    return robot, Trajectory.from_gait(plan_walk(robot, gait))


def test_spline_derivatives_of_a_planned_walk_match_the_planner(planned, tmp_path):
    robot, traj = planned
    trajectory_frame(traj, robot).to_csv(tmp_path / "j.csv", index=False)
    back = read_joint_trajectory(tmp_path / "j.csv", robot)
    np.testing.assert_allclose(back.q, traj.q, atol=1e-12)
    knee = robot.v_index("r_knee")
    # Away from the contact switches (where the planner's q̈ jumps) the spline is exact.
    smooth = np.abs(np.gradient(traj.a[:, knee])) < 0.5
    assert np.abs(back.v[:, knee] - traj.v[:, knee]).max() < 2e-3
    assert np.median(np.abs(back.a[smooth, knee] - traj.a[smooth, knee])) < 1e-2


def test_smoothing_recovers_the_energy_of_a_noisy_log(planned, tmp_path):
    robot, traj = planned
    frame = trajectory_frame(traj, robot)
    frame.to_csv(tmp_path / "clean.csv", index=False)
    cols = [c for c in frame.columns if c.endswith(("_rad", "_m")) and c != "t_s"]
    noisy = frame.copy()
    noisy[cols] = noisy[cols] + np.random.default_rng(3).normal(0.0, 2e-4, size=noisy[cols].shape)
    noisy.to_csv(tmp_path / "noisy.csv", index=False)
    clean = predict(robot, read_joint_trajectory(tmp_path / "clean.csv", robot)).totals()["energy"]
    raw = predict(robot, read_joint_trajectory(tmp_path / "noisy.csv", robot)).totals()["energy"]
    smoothed = predict(
        robot, read_joint_trajectory(tmp_path / "noisy.csv", robot, smooth=0.1)
    ).totals()["energy"]
    assert raw > 3 * clean  # twice-differentiated noise
    assert smoothed == pytest.approx(clean, rel=0.05)


def test_bad_joint_files_are_rejected_with_the_reason(planned, tmp_path):
    robot, traj = planned
    frame = trajectory_frame(traj, robot)
    frame.drop(columns=["r_knee_rad"]).to_csv(tmp_path / "a.csv", index=False)
    with pytest.raises(DataError, match="missing column"):
        read_joint_trajectory(tmp_path / "a.csv", robot)
    uneven = frame.drop(index=[5, 9, 40]).reset_index(drop=True)
    uneven.to_csv(tmp_path / "b.csv", index=False)
    with pytest.raises(DataError, match="uniformly sampled"):
        read_joint_trajectory(tmp_path / "b.csv", robot, smooth=0.1)
    bad = frame.copy()
    bad.loc[3, "r_contact"] = "hover"
    bad.to_csv(tmp_path / "c.csv", index=False)
    with pytest.raises(DataError, match="unknown contact label"):
        read_joint_trajectory(tmp_path / "c.csv", robot)
    with pytest.raises(DataError, match="file not found"):
        read_joint_trajectory(tmp_path / "none.csv", robot)


@pytest.mark.parametrize("rigid_feet", [False, True])
def test_phase_labels_from_contacts_equal_the_planners_table_ii_labels(rigid_feet):
    # A trajectory read from a file has only the contacts; its phases must read as the
    # planner's (trailing foot first, DS_soles), so files from either source compare.
    from toeid.gait import plan_walk, read_gait_file
    from toeid.gait.support import phase_labels
    from toeid.robot import load_robot

    robot = load_robot(rigid_feet=rigid_feet)
    gait = dataclasses.replace(
        read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3, dt=0.01
    )
    res = plan_walk(robot, gait)
    labels = phase_labels(res.contact["r"], res.contact["l"])
    np.testing.assert_array_equal(labels, res.phase)
    assert {"DS_soles", "DS_toe_sole", "DS_sole_heel", "SS_sole"} <= set(labels)
