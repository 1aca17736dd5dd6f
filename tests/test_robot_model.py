"""The shipped SURENA-III-class robot: DoF, masses, inertias, symmetry, toe, frames."""

from __future__ import annotations

import logging
import math

import numpy as np
import pinocchio as pin
import pytest

from toeid.params import ToeJointParams
from toeid.robot import LEG_JOINTS, load_robot, solve_leg_ik

MIRROR = np.diag([1.0, -1.0, 1.0])
PAPER_J = 0.6938 / 60.3324**2  # K / ωn², paper §2


def test_model_has_20_dof_with_the_agreed_joint_names(robot):
    assert robot.model.nv == 20 and robot.model.nq == 21
    names = {f"{s}_{j}" for s in "rl" for j in (*LEG_JOINTS, "toe")}
    assert set(robot.joint_names) == names
    assert robot.actuated_joints[:6] == tuple(f"r_{j}" for j in LEG_JOINTS)
    assert robot.toe_joints == ("r_toe", "l_toe")
    for name in names:
        assert robot.model.joints[robot.model.getJointId(name)].nq == 1
        assert robot.q_index(name) == robot.v_index(name) + 1


def test_total_mass_is_98_kg_summed_over_bodies(robot):
    total = sum(inertia.mass for inertia in robot.model.inertias)
    assert total == pytest.approx(98.0, abs=1e-9)
    assert robot.mass == pytest.approx(total, abs=1e-12)


def test_every_body_inertia_is_physical(robot, rigid):
    for model in (robot.model, rigid.model):
        for jid in range(1, model.njoints):
            inertia = model.inertias[jid]
            assert inertia.mass > 0
            eig = np.linalg.eigvalsh(np.asarray(inertia.inertia))
            assert eig[0] > 0
            assert eig[0] + eig[1] >= eig[2]


def test_left_and_right_legs_mirror_each_other(robot):
    model = robot.model
    for j in (*LEG_JOINTS, "toe"):
        r, l_ = model.getJointId(f"r_{j}"), model.getJointId(f"l_{j}")
        ir, il = model.inertias[r], model.inertias[l_]
        assert ir.mass == pytest.approx(il.mass, abs=1e-12)
        np.testing.assert_allclose(MIRROR @ ir.lever, il.lever, atol=1e-12)
        np.testing.assert_allclose(MIRROR @ ir.inertia @ MIRROR, il.inertia, atol=1e-12)
        pr, pl = model.jointPlacements[r].translation, model.jointPlacements[l_].translation
        np.testing.assert_allclose(MIRROR @ pr, pl, atol=1e-12)
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.neutral())
    com = pin.centerOfMass(model, data, robot.neutral())
    assert com[1] == pytest.approx(0.0, abs=1e-12)


def test_toe_inertia_about_its_joint_matches_the_paper(robot):
    inertia = robot.model.inertias[robot.model.getJointId("r_toe")]
    c = np.asarray(inertia.lever)
    about_joint = np.asarray(inertia.inertia) + inertia.mass * (c @ c * np.eye(3) - np.outer(c, c))
    assert about_joint[1, 1] == pytest.approx(PAPER_J, rel=1e-3)
    assert robot.toe_link.inertia_about_joint == pytest.approx(about_joint[1, 1], rel=1e-12)
    assert robot.toe_link.inertia_about_com == pytest.approx(inertia.inertia[1, 1], rel=1e-12)
    assert 0.05 <= robot.toe_link.mass <= 0.1


def test_toe_spring_comes_from_the_robot_file_and_toe_yaml_overrides_it(robot, caplog):
    assert (robot.toe_stiffness, robot.toe_damping) == (0.6938, 0.0004)
    stiff = ToeJointParams(
        stiffness=10.0,
        damping=0.01,
        inertia=PAPER_J,
        natural_frequency=math.sqrt(10.0 / PAPER_J),
        damping_ratio=0.1,
    )
    with caplog.at_level(logging.WARNING):
        tuned = load_robot(toe=stiff)
    assert (tuned.toe_stiffness, tuned.toe_damping) == (10.0, 0.01)
    assert not caplog.records
    other = ToeJointParams(
        stiffness=1.0,
        damping=0.0,
        inertia=1e-3,
        natural_frequency=math.sqrt(1.0 / 1e-3),
        damping_ratio=0.0,
    )
    with caplog.at_level(logging.WARNING):
        load_robot(toe=other)
    assert "inertia" in caplog.text


def test_rigid_variant_keeps_the_mass_and_drops_the_toe_joints(robot, rigid):
    assert rigid.mass == pytest.approx(robot.mass, abs=1e-12)
    assert rigid.toe_joints == () and rigid.model.nv == 18
    assert not rigid.model.existJointName("r_toe")
    assert "r_toe" not in rigid.limits
    data_t, data_r = robot.model.createData(), rigid.model.createData()
    c_t = pin.centerOfMass(robot.model, data_t, robot.standing())
    c_r = pin.centerOfMass(rigid.model, data_r, rigid.standing())
    np.testing.assert_allclose(c_t, c_r, atol=1e-12)
    assert rigid.frames == robot.frames


def test_contact_frames_lie_on_the_ground_at_the_documented_places(robot, rigid):
    for rb in (robot, rigid):
        model = rb.model
        data = model.createData()
        pin.framesForwardKinematics(model, data, rb.standing())
        f = rb.foot
        for side, y in (("r", -0.115), ("l", 0.115)):
            expect = {
                "sole": (0.0, 0.0),
                "heel": (-f.ankle_to_heel, 0.0),
                "toe": (f.ankle_to_toe_joint + f.toe_length / 2, 0.0),
                "tip": (f.ankle_to_tip, 0.0),
                "toe_joint": (f.ankle_to_toe_joint, 0.0),
                "ankle": (0.0, f.ankle_height),
            }
            for key, (x, z) in expect.items():
                m = data.oMf[model.getFrameId(rb.frames[side][key])]
                np.testing.assert_allclose(m.translation, [x, y, z], atol=1e-12)
                np.testing.assert_allclose(m.rotation, np.eye(3), atol=1e-12)
    assert robot.foot.ankle_to_tip == pytest.approx(0.15)


def test_toe_frames_ride_on_the_toe_link(robot):
    model = robot.model
    data = model.createData()
    q = robot.standing()
    q[robot.q_index("r_toe")] = -0.3
    pin.framesForwardKinematics(model, data, q)
    pivot = data.oMf[model.getFrameId("r_toe_joint_axis")].translation
    tip = data.oMf[model.getFrameId("r_tip")].translation
    tl = robot.foot.toe_length
    # toe bent up (negative about +y): the tip rises
    np.testing.assert_allclose(
        tip - pivot, [tl * math.cos(0.3), 0.0, tl * math.sin(0.3)], atol=1e-12
    )
    assert data.oMf[model.getFrameId("r_heel")].translation[2] == pytest.approx(0.0, abs=1e-12)


def test_heel_off_pose_of_eqs_3_4_keeps_the_toe_link_flat_on_the_ground(robot):
    # Paper Eqs. 3–4 at t = T_d: the foot has turned by Q_fb about the toe joint.
    q_fb = math.radians(10.0)
    f = robot.foot
    x_a = f.ankle_to_toe_joint * (1 - math.cos(q_fb)) + f.ankle_height * math.sin(q_fb)
    z_a = f.ankle_to_toe_joint * math.sin(q_fb) + f.ankle_height * math.cos(q_fb)
    foot_rot = pin.utils.rotate("y", q_fb)  # heel up = toes-down pitch about +y
    pelvis = np.array([0.1, 0.0, 0.93])
    ankle = np.array([x_a, -0.115, z_a])
    legs = solve_leg_ik(robot, "r", pelvis, np.eye(3), ankle, foot_rot)
    q = robot.neutral()
    q[:3] = pelvis
    for k, j in enumerate(LEG_JOINTS):
        q[robot.q_index(f"r_{j}")] = legs[k]
    q[robot.q_index("r_toe")] = -q_fb  # toe link flat: opposite of the sole pitch
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    pivot = data.oMf[robot.model.getFrameId("r_toe_joint_axis")]
    toe = data.oMf[robot.model.getFrameId("r_toe_contact")]
    np.testing.assert_allclose(pivot.translation, [f.ankle_to_toe_joint, -0.115, 0.0], atol=1e-12)
    np.testing.assert_allclose(toe.rotation, np.eye(3), atol=1e-12)
    assert toe.translation[2] == pytest.approx(0.0, abs=1e-12)
    heel = data.oMf[robot.model.getFrameId("r_heel")].translation
    assert heel[2] == pytest.approx((f.ankle_to_toe_joint + f.ankle_to_heel) * math.sin(q_fb))


def test_limits_match_the_urdf_and_exceed_the_papers_peak_torque(robot):
    model = robot.model
    for name, lim in robot.limits.items():
        jm = model.joints[model.getJointId(name)]
        assert model.lowerPositionLimit[jm.idx_q] == lim.lower
        assert model.upperPositionLimit[jm.idx_q] == lim.upper
        assert lim.lower < 0.0 <= lim.upper or name.endswith("knee")
    for side in "rl":
        for j in ("knee", "ankle_pitch"):
            assert robot.limits[f"{side}_{j}"].peak_torque > 219.0  # paper §6.3 measured peak
        assert math.isinf(robot.limits[f"{side}_toe"].peak_torque)
        # heel-off of the paper's experiment (10°) is within the toe range
        assert robot.limits[f"{side}_toe"].lower < -math.radians(10.0)


def test_summary_and_to_dict_describe_the_robot(robot, rigid):
    assert "98.00 kg" in robot.summary() and "passive toes" in robot.summary()
    assert "rigid feet" in rigid.summary()
    d = robot.to_dict()
    assert d["toe_joints"] == ["r_toe", "l_toe"] and len(d["source"]["urdf_sha256"]) == 64


def test_shipped_urdf_is_what_the_documented_generator_writes():
    import importlib.util

    from conftest import DATA

    spec = importlib.util.spec_from_file_location(
        "make_urdf", DATA / "robots" / "make_surena3_like.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.urdf() == (DATA / "robots" / "surena3_like.urdf").read_text(encoding="utf-8")
    assert module.TOE_J == pytest.approx(PAPER_J, rel=1e-3)


def test_a_toe_yaml_file_overrides_the_spring_through_read_toe_file(tmp_path):
    from toeid.io import write_yaml
    from toeid.params import read_toe_file

    k = 1.2
    path = tmp_path / "toe.yaml"
    write_yaml(
        path,
        {
            "schema": "toeid/toe/1",
            "toe_joint": {
                "stiffness": k,
                "damping": 0.001,
                "inertia": PAPER_J,
                "natural_frequency": math.sqrt(k / PAPER_J),
                "damping_ratio": 0.001 / (2 * math.sqrt(k * PAPER_J)),  # C = 2ζ·√(K·J)
            },
        },
    )
    robot = load_robot(toe=read_toe_file(path).toe_joint)
    assert robot.toe_stiffness == k and robot.toe_damping == 0.001
    assert robot.toe_rest_angle == 0.0
