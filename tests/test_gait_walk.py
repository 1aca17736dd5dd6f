import dataclasses
import logging
import math

import numpy as np
import pinocchio as pin
import pytest
from zmp_references import zmp_centroidal, zmp_rnea

from toeid.errors import KinematicsError, ParameterError
from toeid.gait import GaitResult, plan_walk, read_gait_file
from toeid.gait.zmp import link_motion, zmp_eq8
from toeid.params import ToeJointParams
from toeid.robot import load_robot


@pytest.fixture(scope="module")
def walk(robot) -> GaitResult:
    return plan_walk(robot, read_gait_file())


def _toe_params(stiffness: float, damping: float, inertia: float) -> ToeJointParams:
    wn = math.sqrt(stiffness / inertia)
    return ToeJointParams(
        stiffness=stiffness,
        damping=damping,
        inertia=inertia,
        natural_frequency=wn,
        damping_ratio=damping / (2 * math.sqrt(stiffness * inertia)),
    )


def test_default_gait_is_feasible_and_zmp_stable(robot, walk):
    assert walk.stable, walk.summary()
    assert walk.margin.min() > 0
    # every leg joint inside its range and below its speed limit
    for name in robot.actuated_joints:
        q = walk.q[:, robot.q_index(name)]
        lim = robot.limits[name]
        assert lim.lower <= q.min() and q.max() <= lim.upper, name
        assert np.abs(walk.v[:, robot.v_index(name)]).max() < lim.max_speed, name
    # heel-off bends the toe by the planned 10 degrees
    assert walk.q[:, robot.q_index("r_toe")].min() == pytest.approx(-math.radians(10), abs=1e-9)
    labels = set(walk.phase)
    assert {"SS_sole", "DS_soles", "DS_sole_heel", "DS_toe_sole"} <= labels


def test_planned_feet_reach_their_poses_through_pinocchio_fk(robot, walk):
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(robot.frames["r"]["ankle"])
    for i in range(0, walk.t.size, 97):
        pin.framesForwardKinematics(model, data, walk.q[i])
        assert np.allclose(data.oMf[fid].translation, walk.ankle["r"][i], atol=1e-10)


def test_velocities_and_accelerations_are_consistent_with_q(robot, walk):
    # central differences of the analytic rates agree to O(dt²) away from toe impacts
    dt = walk.t[1] - walk.t[0]
    legs = [robot.v_index(n) for n in robot.actuated_joints] + [0, 1, 2]
    dq = np.array(
        [pin.difference(robot.model, walk.q[i], walk.q[i + 1]) for i in range(0, walk.t.size - 1)]
    )
    v_mid = 0.5 * (walk.v[1:] + walk.v[:-1])
    a_mid = 0.5 * (walk.a[1:] + walk.a[:-1])
    assert np.abs(dq[:, legs] / dt - v_mid[:, legs]).max() < 5e-3
    dv = (walk.v[1:] - walk.v[:-1]) / dt
    assert np.abs(dv[:, legs] - a_mid[:, legs]).max() < 0.5


def test_eq8_zmp_equals_centroidal_and_rnea_zmp(robot, walk):
    zc = zmp_centroidal(robot, walk.q, walk.v, walk.a)
    zr = zmp_rnea(robot, walk.q, walk.v, walk.a)
    assert np.abs(walk.zmp - zc).max() < 1e-9
    assert np.abs(walk.zmp - zr).max() < 1e-9


def test_static_zmp_is_the_com_ground_projection(robot):
    q = robot.standing()
    rng = np.random.default_rng(1)
    for k in range(5):
        qk = q.copy()
        for name in robot.actuated_joints:
            qk[robot.q_index(name)] = rng.uniform(-0.2, 0.2)
        z = zmp_eq8(
            link_motion(
                robot, qk[None], np.zeros((1, robot.model.nv)), np.zeros((1, robot.model.nv))
            ),
            9.81,
        )
        com = pin.centerOfMass(robot.model, robot.model.createData(), qk)
        assert z[0] == pytest.approx(com[:2], abs=1e-12), k


def test_eq9_toe_makes_the_swinging_toe_row_the_spring_damper_torque(robot, walk):
    data = robot.model.createData()
    worst = 0.0
    checked = 0
    for side in ("r", "l"):
        qi, vi = robot.q_index(f"{side}_toe"), robot.v_index(f"{side}_toe")
        free = np.flatnonzero(walk.toe_state[side] == "free")
        assert free.size > 100
        for i in free[::7]:
            tau = pin.rnea(robot.model, data, walk.q[i], walk.v[i], walk.a[i])
            spring = -robot.toe_stiffness * (walk.q[i, qi] - robot.toe_rest_angle)
            spring -= robot.toe_damping * walk.v[i, vi]
            worst = max(worst, abs(tau[vi] - spring))
            checked += 1
    assert checked > 50
    assert worst < 1e-9


def test_a_very_stiff_toe_follows_the_sole():
    # K 1000 (1441 times the paper's) rings at 2290 rad/s: a tenth of its period is 0.27 ms
    stiff = load_robot(toe=_toe_params(1000.0, 0.5, 1.906e-4))
    g = dataclasses.replace(read_gait_file(), steps=2, dt=2.5e-4)
    res = plan_walk(stiff, g)
    q = res.q[:, stiff.q_index("r_toe")]
    free = res.toe_state["r"] == "free"
    assert free.any()
    assert np.abs(q[free]).max() < 2e-3  # rad: gravity sag M·g·L/K and a tiny vibration


def test_soft_toe_swings_more_than_the_paper_toe(robot):
    g = dataclasses.replace(read_gait_file(), steps=2, dt=2e-3)
    soft = plan_walk(load_robot(toe=_toe_params(0.2, 0.0004, 1.906e-4)), g)
    paper = plan_walk(robot, g)
    i = robot.q_index("r_toe")
    free = paper.toe_state["r"] == "free"
    assert np.ptp(soft.q[soft.toe_state["r"] == "free", i]) > np.ptp(paper.q[free, i])


def test_rigid_feet_walk_rotates_about_the_sole_tip():
    rigid = load_robot(rigid_feet=True)
    g = dataclasses.replace(read_gait_file(), steps=2, dt=2e-3)
    res = plan_walk(rigid, g)
    assert "tip" in set(res.contact["r"]) and "toe" not in set(res.contact["r"])
    assert res.toe_state == {}
    assert np.abs(res.zmp - zmp_rnea(rigid, res.q, res.v, res.a)).max() < 1e-9


def test_unreachable_stride_raises_with_time_and_leg(robot):
    g = dataclasses.replace(read_gait_file(), stride_length=1.3, dt=5e-3)
    with pytest.raises(KinematicsError, match="out of reach") as info:
        plan_walk(robot, g)
    assert info.value.time is not None and info.value.leg in ("r", "l")


def test_heel_off_beyond_the_toe_range_is_refused(robot):
    g = dataclasses.replace(read_gait_file(), heel_off_deg=50.0)
    with pytest.raises(KinematicsError, match="toe") as info:
        plan_walk(robot, g)
    assert info.value.joint == "r_toe"
    assert info.value.limit == pytest.approx(robot.limits["r_toe"].lower)


def test_unknown_gait_key_names_the_file_and_key(tmp_path):
    bad = tmp_path / "g.yaml"
    text = (read_gait_file.__globals__["DEFAULT_GAIT"]).read_text()
    bad.write_text(text + "step_height: 0.1\n")
    with pytest.raises(ParameterError, match=r"g.yaml:step_height: unknown key"):
        read_gait_file(bad)


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("double_support_time", 2.0, "shorter than cycle_time"),
        ("steps", 1, r"must lie in \[2, 1000\]"),
        ("heel_rotation_end", 0.0, "must lie in"),
    ],
)
def test_inconsistent_timing_is_rejected(key, value, match):
    with pytest.raises(ParameterError, match=match) as info:
        dataclasses.replace(read_gait_file(), **{key: value})
    assert info.value.key == key


def test_grounded_toe_lies_flat_and_a_touching_tip_sits_on_the_ground(robot, walk):
    model, data = robot.model, robot.model.createData()
    for side in ("r", "l"):
        toe_f = model.getFrameId(robot.frames[side]["toe"])
        tip_f = model.getFrameId(robot.frames[side]["tip"])
        state = walk.toe_state[side]
        heel_off = np.flatnonzero(walk.contact[side] == "toe")
        tip = np.flatnonzero(state == "tip")
        assert heel_off.size and tip.size
        for i in heel_off[::20]:
            pin.framesForwardKinematics(model, data, walk.q[i])
            assert np.allclose(data.oMf[toe_f].rotation, np.eye(3), atol=1e-10)
            assert abs(data.oMf[toe_f].translation[2]) < 1e-10
        for i in tip[::10]:
            pin.framesForwardKinematics(model, data, walk.q[i])
            assert abs(data.oMf[tip_f].translation[2]) < 1e-10


def test_overlapping_heel_and_toe_rotations_give_ds_toe_heel(robot):
    g = dataclasses.replace(
        read_gait_file(), steps=2, dt=4e-3, heel_rotation_end=0.4, toe_rotation_start=0.2
    )
    res = plan_walk(robot, g)
    assert "DS_toe_heel" in set(res.phase)
    i = int(np.flatnonzero(res.phase == "DS_toe_heel")[0])
    trailing = "r" if res.contact["r"][i] == "toe" else "l"
    assert res.contact[trailing][i] == "toe"
    assert res.contact["l" if trailing == "r" else "r"][i] == "heel"


def test_zmp_under_a_passive_toe_is_flagged_while_rigid_feet_stay_stable(robot):
    # pelvis far ahead of the stance ankle: the ZMP goes past the toe joint line
    g = dataclasses.replace(
        read_gait_file(),
        steps=2,
        dt=4e-3,
        pelvis_ahead_at_ss_end=0.08,
        pelvis_behind_at_ss_start=0.0,
    )
    toes = plan_walk(robot, g)
    assert not toes.stable
    assert toes.stability.under_passive_toe.any()
    t0, t1, why = toes.stability.intervals[0]
    assert t0 < t1 and "passive toe" in why
    worst = int(np.argmin(toes.margin))
    assert any(a <= toes.t[worst] <= b for a, b, _ in toes.stability.intervals)
    rigid = plan_walk(load_robot(rigid_feet=True), g)
    assert rigid.stable and rigid.margin.min() > 0


def test_joint_range_error_carries_time_leg_joint_value_and_limit(robot):
    g = dataclasses.replace(read_gait_file(), steps=2, dt=4e-3, heel_strike_deg=45.0)
    with pytest.raises(KinematicsError, match="ankle_pitch") as info:
        plan_walk(robot, g)
    err = info.value
    assert err.joint is not None and err.joint.endswith("ankle_pitch")
    assert err.leg == err.joint[0] and err.time is not None and 0 < err.time < g.duration
    assert err.value is not None and err.limit == pytest.approx(robot.limits[err.joint].lower)
    assert err.value < err.limit


def test_joint_speed_above_the_actuator_limit_is_warned(robot, caplog, monkeypatch):
    # the CLI's logging setup (other tests) stops propagation to the root logger
    monkeypatch.setattr(logging.getLogger("toeid"), "propagate", True)
    slow = dataclasses.replace(robot.limits["r_knee"], max_speed=1.0)
    limited = dataclasses.replace(robot, limits={**robot.limits, "r_knee": slow})
    g = dataclasses.replace(read_gait_file(), steps=2, dt=4e-3)
    with caplog.at_level("WARNING", logger="toeid.gait.result"):
        plan_walk(limited, g)
    assert any("r_knee reaches" in r.getMessage() for r in caplog.records)


def test_ankles_closer_than_the_soles_are_wide_are_refused_before_planning(robot):
    width = robot.foot.sole_width
    narrow = dataclasses.replace(read_gait_file(None), ankle_spacing=0.3 * width)
    with pytest.raises(ParameterError, match=r"the feet would overlap") as err:
        plan_walk(robot, narrow)
    assert err.value.key == "ankle_spacing"
    assert f"give ankle_spacing >= {width:g} m" in str(err.value)
