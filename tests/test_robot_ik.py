"""Analytic leg IK against Pinocchio forward kinematics; reach, singularity and range errors."""

from __future__ import annotations

import logging

import numpy as np
import pinocchio as pin
import pytest

from toeid.errors import KinematicsError
from toeid.robot import (
    LEG_JOINTS,
    check_joint_ranges,
    configuration,
    foot_poses,
    frame_motion,
    frame_poses,
    leg_angles,
    sole_to_ankle,
    solve_leg_ik,
)


def _random_quaternions(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _random_configurations(robot, rng, n):
    """Random base poses and leg angles inside the ranges, knee bent at least 0.02 rad."""
    q = np.tile(robot.neutral(), (n, 1))
    q[:, :3] = rng.uniform(-1.0, 1.0, (n, 3))
    q[:, 3:7] = _random_quaternions(rng, n)
    for name in robot.actuated_joints:
        lim = robot.limits[name]
        lo = max(lim.lower, 0.02) if name.endswith("knee") else lim.lower
        q[:, robot.q_index(name)] = rng.uniform(lo, lim.upper, n)
    return q


def _fk_poses(robot, q):
    model, data = robot.model, robot.model.createData()
    out = {k: np.empty((q.shape[0], 3)) for k in ("pp", "rp", "pr", "lr", "pl", "ll")}
    rots = {k: np.empty((q.shape[0], 3, 3)) for k in ("base", "r", "l")}
    for i, qi in enumerate(q):
        pin.forwardKinematics(model, data, qi)
        out["pp"][i] = data.oMi[1].translation
        rots["base"][i] = data.oMi[1].rotation
        for s in "rl":
            m = data.oMi[model.getJointId(f"{s}_ankle_roll")]
            out["p" + s][i] = m.translation
            rots[s][i] = m.rotation
    return out, rots


def test_ik_round_trip_matches_pinocchio_fk_to_1e_10_rad(robot):
    rng = np.random.default_rng(42)
    q = _random_configurations(robot, rng, 1500)
    pos, rot = _fk_poses(robot, q)
    for side in "rl":
        angles = solve_leg_ik(robot, side, pos["pp"], rot["base"], pos["p" + side], rot[side])
        assert angles.shape == (1500, 6)
        assert np.max(np.abs(angles - leg_angles(robot, q, side))) <= 1e-10


def test_ik_of_one_pose_returns_six_angles_that_fk_reproduces(robot):
    pelvis = np.array([0.05, 0.02, 0.90])
    pelvis_rot = pin.utils.rotate("z", 0.1) @ pin.utils.rotate("x", 0.05)
    ankle = np.array([0.15, -0.10, 0.15])
    foot_rot = pin.utils.rotate("y", 0.2) @ pin.utils.rotate("x", -0.05)
    angles = solve_leg_ik(robot, "r", pelvis, pelvis_rot, ankle, foot_rot)
    assert angles.shape == (6,)
    q = configuration(robot, pelvis, pelvis_rot, {"r": angles})
    (p, r) = frame_poses(robot, q, [robot.frames["r"]["ankle"]])["r_ankle_roll"]
    np.testing.assert_allclose(p[0], ankle, atol=1e-12)
    np.testing.assert_allclose(r[0], foot_rot, atol=1e-12)


def test_sole_to_ankle_inverts_the_sole_frame_offset(robot):
    rng = np.random.default_rng(1)
    q = _random_configurations(robot, rng, 20)
    poses = frame_poses(robot, q, ["l_sole", "l_ankle_roll"])
    ankle = sole_to_ankle(robot, "l", *poses["l_sole"])
    np.testing.assert_allclose(ankle, poses["l_ankle_roll"][0], atol=1e-12)


def test_an_ankle_beyond_the_leg_length_raises_with_time_leg_and_distance(robot):
    t = np.arange(5) * 1e-3
    ankle = np.tile([0.0, -0.115, 0.112], (5, 1))
    pelvis = np.tile([0.0, 0.0, 0.95], (5, 1))
    pelvis[3:, 2] = 0.975  # hip–ankle 0.9957 - 0.1327 > 0.73 m
    with pytest.raises(KinematicsError) as err:
        solve_leg_ik(robot, "r", pelvis, np.eye(3), ankle, np.eye(3), t=t)
    e = err.value
    assert e.time == pytest.approx(0.003) and e.leg == "r" and e.joint == "r_knee"
    assert e.value == pytest.approx(0.975 - 0.1327 - 0.112) and e.limit == pytest.approx(0.73)
    assert "t = 0.0030 s" in str(e) and "out of reach" in str(e)


def test_an_ankle_too_close_to_the_hip_raises(robot):
    with pytest.raises(KinematicsError, match="closer than the leg can fold"):
        # ankle 5 mm below the hip centre; |thigh - shank| = 10 mm
        solve_leg_ik(
            robot,
            "l",
            [0, 0, 0.3],
            np.eye(3),
            [0.0, 0.115, 0.3 - 0.1327 - 0.005],
            np.eye(3),
            check_limits=False,
        )


def test_a_stretched_knee_is_singular_and_raises_or_warns(robot, caplog):
    leg = robot.legs["r"]
    pelvis = np.array([0.0, 0.0, leg.thigh + leg.shank - leg.hip_offset[2]])  # leg exactly straight
    ankle = np.array([0.0, -0.115, 0.0])
    with pytest.raises(KinematicsError, match="singular") as err:
        solve_leg_ik(robot, "r", pelvis, np.eye(3), ankle, np.eye(3))
    assert err.value.joint == "r_knee" and err.value.value < 1e-3
    with caplog.at_level(logging.WARNING):
        angles = solve_leg_ik(robot, "r", pelvis, np.eye(3), ankle, np.eye(3), singular="warn")
    assert "singular" in caplog.text
    np.testing.assert_allclose(angles, 0.0, atol=1e-6)


def test_a_pose_outside_a_joint_range_raises_with_joint_value_and_limit(robot):
    # foot yawed 60° relative to the pelvis: hip yaw beyond its ±45° range
    ankle = np.array([0.0, -0.115, 0.15])
    rot = pin.utils.rotate("z", np.radians(60.0))
    t = np.array([0.5])
    with pytest.raises(KinematicsError) as err:
        solve_leg_ik(robot, "r", [[0, 0, 0.9]], np.eye(3)[None], ankle[None], rot[None], t=t)
    e = err.value
    assert e.joint == "r_hip_yaw" and e.leg == "r" and e.time == 0.5
    assert e.value == pytest.approx(np.radians(60.0)) and e.limit == robot.limits["r_hip_yaw"].upper
    assert "above its upper limit" in str(e)
    angles = solve_leg_ik(robot, "r", [0, 0, 0.9], np.eye(3), ankle, rot, check_limits=False)
    assert angles[0] == pytest.approx(np.radians(60.0))


def test_range_check_reports_the_earliest_offending_sample(robot):
    names = ["l_knee", "l_toe"]
    values = np.tile([0.5, 0.0], (6, 1))
    values[4, 0] = -0.1
    values[2, 1] = -1.0
    with pytest.raises(KinematicsError) as err:
        check_joint_ranges(robot, names, values, t=np.arange(6) * 0.1)
    assert err.value.joint == "l_toe" and err.value.time == pytest.approx(0.2)
    assert err.value.limit == robot.limits["l_toe"].lower
    check_joint_ranges(robot, names, values[:2])


def test_frame_motion_accelerations_match_finite_differences(robot):
    dt = 1e-4
    t = np.arange(0.0, 0.2, dt)
    q = np.tile(robot.standing(), (t.size, 1))
    v = np.zeros((t.size, robot.model.nv))
    a = np.zeros_like(v)
    for k, name in enumerate(robot.actuated_joints[:6]):
        w = 3.0 + k
        iq, iv = robot.q_index(name), robot.v_index(name)
        q[:, iq] = 0.3 + 0.2 * np.sin(w * t)
        v[:, iv] = 0.2 * w * np.cos(w * t)
        a[:, iv] = -0.2 * w * w * np.sin(w * t)
    motion = frame_motion(robot, q, v, a, ["r_toe_joint_axis"])["r_toe_joint_axis"]
    p = motion.position
    fd_v = np.gradient(p, dt, axis=0)
    fd_a = np.gradient(fd_v, dt, axis=0)
    np.testing.assert_allclose(motion.velocity[5:-5], fd_v[5:-5], atol=1e-6)
    np.testing.assert_allclose(motion.acceleration[5:-5], fd_a[5:-5], atol=1e-4)


def test_bad_ik_arguments_raise_value_errors(robot):
    with pytest.raises(ValueError, match="side"):
        solve_leg_ik(robot, "x", np.zeros(3), np.eye(3), np.zeros(3), np.eye(3))
    with pytest.raises(ValueError, match="shape"):
        solve_leg_ik(robot, "r", np.zeros(2), np.eye(3), np.zeros(3), np.eye(3))


def test_leg_joint_order_is_hip_to_ankle(robot):
    assert LEG_JOINTS == ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")


def test_ik_inverts_mujoco_forward_kinematics_of_the_same_urdf(robot):
    # An independent engine: MuJoCo compiles the URDF with the pelvis fixed to the world.
    import mujoco  # a declared dependency: missing is a failure, not a skip

    model = mujoco.MjModel.from_xml_path(robot.source["urdf"])
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    for _ in range(50):
        truth = {}
        for name in robot.actuated_joints:
            lim = robot.limits[name]
            lo = max(lim.lower, 0.02) if name.endswith("knee") else lim.lower
            truth[name] = rng.uniform(lo, lim.upper)
            data.qpos[model.jnt_qposadr[model.joint(name).id]] = truth[name]
        mujoco.mj_kinematics(model, data)
        for side in "rl":
            foot = model.body(f"{side}_foot").id
            angles = solve_leg_ik(
                robot, side, np.zeros(3), np.eye(3), data.xpos[foot], data.xmat[foot].reshape(3, 3)
            )
            expected = [truth[f"{side}_{j}"] for j in LEG_JOINTS]
            np.testing.assert_allclose(angles, expected, atol=1e-10)


def test_foot_poses_gives_every_contact_frame_of_one_foot(robot):
    q = robot.standing()
    poses = foot_poses(robot, q, "l")
    assert set(poses) == set(robot.frames["l"])
    np.testing.assert_allclose(poses["tip"][0][0], [0.15, 0.115, 0.0], atol=1e-12)
    np.testing.assert_allclose(poses["heel"][1][0], np.eye(3), atol=1e-12)


def test_mirrored_poses_give_mirrored_angles(robot):
    rng = np.random.default_rng(3)
    q = _random_configurations(robot, rng, 200)
    pos, rot = _fk_poses(robot, q)
    mirror = np.diag([1.0, -1.0, 1.0])
    right = solve_leg_ik(
        robot, "r", pos["pp"], rot["base"], pos["pr"], rot["r"], check_limits=False
    )
    left = solve_leg_ik(
        robot,
        "l",
        pos["pp"] @ mirror,
        mirror @ rot["base"] @ mirror,
        pos["pr"] @ mirror,
        mirror @ rot["r"] @ mirror,
        check_limits=False,
    )
    # yaw and roll change sign in the mirror, pitch angles do not
    np.testing.assert_allclose(left, right * [-1, -1, 1, 1, 1, -1], atol=1e-10)
