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
    with pytest.raises(DataError, match="mostly noise once differentiated"):
        read_joint_trajectory(tmp_path / "noisy.csv", robot)  # twice-differentiated noise
    smoothed = predict(
        robot, read_joint_trajectory(tmp_path / "noisy.csv", robot, smooth=0.1)
    ).totals()["energy"]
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


def test_text_in_a_column_names_file_column_and_line(planned, tmp_path):
    robot, traj = planned
    frame = trajectory_frame(traj, robot).astype({"r_knee_rad": object})
    frame.loc[7, "r_knee_rad"] = "oops"
    frame.to_csv(tmp_path / "t.csv", index=False)
    with pytest.raises(DataError) as info:
        read_joint_trajectory(tmp_path / "t.csv", robot)
    assert "t.csv: column 'r_knee_rad', line 9 (data row 8): 'oops' is not a number" in str(
        info.value
    )


def test_a_knee_at_50_rad_is_outside_its_range(planned, tmp_path):
    robot, traj = planned
    frame = trajectory_frame(traj, robot)
    frame.loc[12, "r_knee_rad"] = 50.0
    frame.to_csv(tmp_path / "k.csv", index=False)
    lim = robot.limits["r_knee"]
    with pytest.raises(DataError) as info:
        read_joint_trajectory(tmp_path / "k.csv", robot)
    text = str(info.value)
    assert "k.csv: r_knee = 50 rad at sample 12" in text
    assert f"[{lim.lower:.4f}, {lim.upper:.4f}] rad" in text


def test_time_going_backwards_in_a_gait_joints_file_is_blamed_on_that_file(tmp_path):
    from toeid.gait import plan_walk, read_gait_file

    robot = load_robot()
    gait = dataclasses.replace(read_gait_file(None), steps=2, start_time=0.2, stop_time=0.2)
    result = plan_walk(robot, dataclasses.replace(gait, dt=0.01))
    joints, zmp = result.joint_frame(), result.zmp_frame()
    zmp.to_csv(tmp_path / "zmp.csv", index=False)
    joints.to_csv(tmp_path / "joints.csv", index=False)
    assert len(read_joint_trajectory(tmp_path / "joints.csv", robot)) == len(joints)
    joints.loc[20, "t_s"] = joints.loc[18, "t_s"]
    joints.to_csv(tmp_path / "joints.csv", index=False)
    with pytest.raises(DataError) as info:
        read_joint_trajectory(tmp_path / "joints.csv", robot)
    assert str(info.value).startswith(f"{tmp_path / 'joints.csv'}: t_s must increase strictly")
    assert "line 22" in str(info.value)


def test_a_yaml_file_as_trajectory_is_one_clear_line(planned, tmp_path):
    robot, _ = planned
    toe = tmp_path / "toe.yaml"
    toe.write_text("schema: toeid/toe/1\ntoe_joint:\n  stiffness: 0.69\n  damping: 0.0004\n")
    with pytest.raises(DataError) as info:
        read_joint_trajectory(toe, robot)
    assert "toe.yaml: not a CSV table" in str(info.value) and "\n" not in str(info.value)


def test_pelvis_poses_no_walk_reaches_are_refused_before_differentiating(planned, tmp_path):
    robot, traj = planned
    frame = trajectory_frame(traj, robot)
    frame.loc[3, "base_x_m"] = 1e308
    frame.to_csv(tmp_path / "p.csv", index=False)
    with pytest.raises(DataError, match=r"p.csv: base_x_m = 1e\+308 m at line 5"):
        read_joint_trajectory(tmp_path / "p.csv", robot)


def test_a_joints_file_in_other_units_and_layout_reads_as_the_si_one(planned, tmp_path):
    # Degrees, milliseconds and millimetres named in the header, ';' and decimal commas,
    # a title line: the same motion as the plain SI file.
    robot, traj = planned
    frame = trajectory_frame(traj, robot)
    frame.to_csv(tmp_path / "si.csv", index=False)
    other = frame.copy()
    other["t_s"] *= 1e3
    other["r_knee_rad"] = np.degrees(other["r_knee_rad"])
    other["base_z_m"] *= 1e3
    other = other.rename(
        columns={"t_s": "t/ms", "r_knee_rad": "R_Knee [deg]", "base_z_m": "base_z (mm)"}
    )
    text = other.to_csv(index=False, sep=";", decimal=",", float_format="%.17g")
    (tmp_path / "eu.csv").write_text("walk 3, exported\n" + text, encoding="utf-8")
    a = read_joint_trajectory(tmp_path / "si.csv", robot)
    b = read_joint_trajectory(tmp_path / "eu.csv", robot)
    np.testing.assert_allclose(b.t, a.t, rtol=1e-13)
    np.testing.assert_allclose(b.q, a.q, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(b.a, a.a, rtol=1e-7, atol=1e-7)
    np.testing.assert_array_equal(b.contact["r"], a.contact["r"])


def test_a_joints_file_row_is_named_by_its_file_line_after_a_preamble(planned, tmp_path):
    robot, traj = planned
    frame = trajectory_frame(traj, robot)
    frame.loc[12, "r_knee_rad"] = 50.0
    (tmp_path / "k.csv").write_text("# from the lab\nrun 4\n" + frame.to_csv(index=False))
    with pytest.raises(DataError, match=r"k.csv: r_knee = 50 rad at sample 12 .*line 16\)"):
        read_joint_trajectory(tmp_path / "k.csv", robot)
