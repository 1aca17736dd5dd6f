"""Eq. 11 solver: statics, symmetry, independent engines (MuJoCo, fixed-base RNEA), splits."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pinocchio as pin
import pytest
from walks import short_walk

from toeid.dynamics import ContactModel, solve, solve_sample
from toeid.dynamics.prediction import solve_trajectory
from toeid.dynamics.robot_contacts import robot_dynamics
from toeid.errors import ModelError, ParameterError


def _crouch(robot, drop=0.06, shift=(0.0, 0.0)):
    """Both feet flat at their standing place, pelvis lowered (and shifted), level."""
    from toeid.robot.kinematics import configuration, sole_to_ankle, solve_leg_ik

    q0 = robot.standing()
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q0)
    pelvis = q0[:3] + np.array([shift[0], shift[1], -drop])
    legs = {}
    for s in "rl":
        m = data.oMf[robot.model.getFrameId(robot.frames[s]["sole"])]
        ankle = sole_to_ankle(robot, s, np.array(m.translation), np.array(m.rotation))
        legs[s] = solve_leg_ik(robot, s, pelvis, np.eye(3), ankle, np.array(m.rotation))
    return configuration(robot, pelvis, np.eye(3), legs)[0]


def test_static_double_support_normal_forces_sum_to_weight(robot):
    q = _crouch(robot)
    zero = np.zeros(robot.model.nv)
    for split in ("pinv", "zmp", "qp"):
        sol = solve_sample(
            robot_dynamics(robot, ds_split=split), q, zero, zero, {"r": "sole", "l": "sole"}
        )
        fz = sum(w[2] for w in sol.wrenches.values())
        assert fz == pytest.approx(robot.mass * 9.81, rel=1e-12)
        assert sol.feasible and sol.method == split


def test_symmetric_pose_gives_mirrored_torques(robot):
    q = _crouch(robot, drop=0.08)
    zero = np.zeros(robot.model.nv)
    for split in ("pinv", "zmp", "qp"):
        sol = solve_sample(
            robot_dynamics(robot, ds_split=split), q, zero, zero, {"r": "sole", "l": "sole"}
        )
        tau = dict(zip(robot.actuated_joints, sol.tau, strict=True))
        for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"):
            sign = -1.0 if j in ("hip_yaw", "hip_roll", "ankle_roll") else 1.0
            assert tau[f"l_{j}"] == pytest.approx(sign * tau[f"r_{j}"], abs=1e-9), (split, j)
        assert abs(tau["r_knee"]) > 1.0  # a crouch loads the knees


def test_pinv_is_the_minimum_norm_solution_of_eq_11(robot):
    q = _crouch(robot, shift=(0.02, 0.03))
    zero = np.zeros(robot.model.nv)
    dyn = robot_dynamics(robot)
    sol = solve_sample(dyn, q, zero, zero, {"r": "sole", "l": "sole"})
    # Rebuild A = [B J^T] independently and compare with numpy's pseudo-inverse.
    model, data = robot.model, robot.model.createData()
    b = pin.rnea(model, data, q, zero, zero)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    cols = []
    for s in "rl":
        for key, dim in (("sole", 6), ("toe", 1)):
            jac = pin.getFrameJacobian(
                model, data, model.getFrameId(robot.frames[s][key]), pin.LOCAL_WORLD_ALIGNED
            )
            cols.append(jac.T if dim == 6 else jac[2:3].T)
    sel = np.zeros((model.nv, 12))
    for k, j in enumerate(robot.actuated_joints):
        sel[robot.v_index(j), k] = 1.0
    tau_p = np.array(
        [
            -robot.toe_stiffness * (q[robot.q_index(j)] - robot.toe_rest_angle)
            for j in robot.toe_joints
        ]
    )
    rhs = b.copy()
    rhs[[robot.v_index(j) for j in robot.toe_joints]] -= tau_p
    a_mat = np.hstack([sel, *cols])
    x = np.linalg.pinv(a_mat) @ rhs
    assert a_mat.shape == (20, 26)  # Table II case 3: 20 equations, 26 unknowns
    np.testing.assert_allclose(sol.tau, x[:12], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(sol.wrenches["r_sole"], x[12:18], rtol=1e-9, atol=1e-9)


def _mujoco_model(robot):
    import mujoco  # a declared dependency: missing is a failure, not a skip

    spec = mujoco.MjSpec.from_file(robot.source["urdf"])
    spec.worldbody.first_body().add_freejoint()
    return mujoco, spec.compile()


def _mujoco_torques(mujoco, m, robot, dyn, q, v, a, wrenches):
    """Joint forces MuJoCo needs for (q, v, a) with the solved contact wrenches applied."""
    d = mujoco.MjData(m)
    rot = pin.Quaternion(q[3:7]).toRotationMatrix()
    d.qpos[:3] = q[:3]
    d.qpos[3:7] = [q[6], q[3], q[4], q[5]]
    omega, v_lin = v[3:6], v[:3]
    d.qvel[:3] = rot @ v_lin
    d.qvel[3:6] = omega
    d.qacc[:3] = rot @ (a[:3] + np.cross(omega, v_lin))
    d.qacc[3:6] = a[3:6]
    for j in robot.joint_names:
        jm = m.joint(j)
        d.qpos[jm.qposadr[0]] = q[robot.q_index(j)]
        d.qvel[jm.dofadr[0]] = v[robot.v_index(j)]
        d.qacc[jm.dofadr[0]] = a[robot.v_index(j)]
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    mujoco.mj_inverse(m, d)
    contact = np.zeros(m.nv)
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    for name, w in wrenches.items():
        fid = model.getFrameId(next(p.frame for p in dyn.patches() if p.name == name))
        frame = model.frames[fid]
        body = next(
            f.name
            for f in model.frames
            if f.type == pin.FrameType.BODY
            and f.parentJoint == frame.parentJoint
            and f.name != frame.name
        )
        point = data.oMf[fid].translation
        mujoco.mj_applyFT(m, d, w[:3].copy(), w[3:].copy(), point.copy(), m.body(body).id, contact)
    net = d.qfrc_inverse - contact
    return {j: net[m.joint(j).dofadr[0]] for j in robot.joint_names}, net[:6]


@pytest.mark.parametrize("split", ["pinv", "qp"])
def test_torques_agree_with_mujoco_inverse_dynamics_in_every_phase(robot, walk, split):
    mujoco, m = _mujoco_model(robot)
    dyn = robot_dynamics(robot, ds_split=split)
    seen = Counter()
    for i in range(0, len(walk), 7):
        phase = walk.phase[i]
        if seen[phase] >= 3:
            continue
        seen[phase] += 1
        contact = {s: str(walk.contact[s][i]) for s in "rl"}
        q, v, a = walk.q[i], walk.v[i], walk.a[i]
        sol = solve_sample(dyn, q, v, a, contact)
        mj, base = _mujoco_torques(mujoco, m, robot, dyn, q, v, a, sol.wrenches)
        scale = np.abs(sol.tau).max()
        for k, j in enumerate(robot.actuated_joints):
            assert mj[j] == pytest.approx(sol.tau[k], abs=1e-6 * scale), (phase, j)
        assert np.abs(base).max() < 1e-6 * scale, phase
        for k, j in enumerate(robot.toe_joints):
            # A loaded toe balances its spring; a swinging one up to the Eq. 9 residual.
            assert mj[j] == pytest.approx(
                sol.tau_passive[k], abs=max(1e-6 * scale, 1.01 * sol.residual)
            )
    assert {"SS_sole", "DS_soles", "DS_toe_sole", "DS_sole_heel"} <= set(seen)


def _reroot_at(robot, q, side):
    """Fixed-base Pinocchio model rooted at the stance foot (reversed leg chain)."""
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    new = pin.Model()
    new.gravity = model.gravity
    axis_of = {
        "JointModelRX": np.array([1.0, 0, 0]),
        "JointModelRY": np.array([0, 1.0, 0]),
        "JointModelRZ": np.array([0, 0, 1.0]),
    }
    jid = {n: model.getJointId(n) for n in robot.joint_names}
    chain = [
        f"{side}_{j}"
        for j in ("ankle_roll", "ankle_pitch", "knee", "hip_pitch", "hip_roll", "hip_yaw")
    ]
    foot = jid[chain[0]]
    new.appendBodyToJoint(0, model.inertias[foot], data.oMi[foot])
    ids = {}
    parent, where = 0, data.oMi[foot]
    order = []
    for name in chain:
        j = jid[name]
        axis = -axis_of[model.joints[j].shortname()]
        nid = new.addJoint(parent, pin.JointModelRevoluteUnaligned(axis), where, name)
        ids[name] = nid
        order.append(name)
        up = model.parents[j]
        new.appendBodyToJoint(nid, model.inertias[up], model.jointPlacements[j].inverse())
        parent, where = nid, model.jointPlacements[j].inverse()
    pelvis_in_last = where  # pelvis frame in the last reversed joint's frame

    def attach(j, parent_id, placement):
        name = model.names[j]
        axis = axis_of.get(model.joints[j].shortname())
        nid = new.addJoint(parent_id, pin.JointModelRevoluteUnaligned(axis), placement, name)
        new.appendBodyToJoint(nid, model.inertias[j], pin.SE3.Identity())
        order.append(name)
        for child in range(1, model.njoints):
            if model.parents[child] == j:
                attach(child, nid, model.jointPlacements[child])

    other = "l" if side == "r" else "r"
    attach(
        jid[f"{other}_hip_yaw"],
        parent,
        pelvis_in_last * model.jointPlacements[jid[f"{other}_hip_yaw"]],
    )
    toe = jid[f"{side}_toe"]
    nid = new.addJoint(
        0,
        pin.JointModelRevoluteUnaligned(np.array([0, 1.0, 0])),
        data.oMi[foot] * model.jointPlacements[toe],
        f"{side}_toe",
    )
    new.appendBodyToJoint(nid, model.inertias[toe], pin.SE3.Identity())
    order.append(f"{side}_toe")
    return new


def test_single_support_matches_fixed_base_rnea_rooted_at_the_stance_sole(robot, walk):
    dyn = robot_dynamics(robot)
    checked = 0
    for i in range(0, len(walk), 5):
        if walk.phase[i] != "SS_sole":
            continue
        side = "r" if walk.contact["r"][i] == "sole" else "l"
        q, v, a = walk.q[i], walk.v[i], walk.a[i]
        sol = solve_sample(dyn, q, v, a, {s: str(walk.contact[s][i]) for s in "rl"})
        fixed = _reroot_at(robot, q, side)
        fdata = fixed.createData()
        qf, vf, af = (np.zeros(fixed.nq) for _ in range(3))
        for n in robot.joint_names:
            k = fixed.joints[fixed.getJointId(n)].idx_q
            qf[k], vf[k], af[k] = q[robot.q_index(n)], v[robot.v_index(n)], a[robot.v_index(n)]
        tau_f = pin.rnea(fixed, fdata, qf, vf, af)
        # The re-rooted model puts the pelvis where the free-flyer model has it.
        pin.framesForwardKinematics(fixed, fdata, qf)
        scale = np.abs(sol.tau).max()
        for k, j in enumerate(robot.actuated_joints):
            got = tau_f[fixed.joints[fixed.getJointId(j)].idx_v]
            assert got == pytest.approx(sol.tau[k], abs=1e-6 * scale), (walk.t[i], j)
        checked += 1
    assert checked >= 10


def test_qp_split_equals_pinv_when_pinv_is_feasible_and_keeps_the_total_wrench(robot, walk):
    pinv, qp, zmp = (robot_dynamics(robot, ds_split=s) for s in ("pinv", "qp", "zmp"))
    equal = 0
    for i in range(len(walk)):
        if not walk.phase[i].startswith("DS"):
            continue
        contact = {s: str(walk.contact[s][i]) for s in "rl"}
        args = (walk.q[i], walk.v[i], walk.a[i], contact)
        a, b, c = solve_sample(pinv, *args), solve_sample(qp, *args), solve_sample(zmp, *args)
        np.testing.assert_allclose(b.zmp, a.zmp, atol=1e-9)
        np.testing.assert_allclose(c.zmp, a.zmp, atol=1e-9)
        if a.feasible:
            np.testing.assert_allclose(b.tau, a.tau, atol=1e-6 * np.abs(a.tau).max())
            equal += 1
        if b.method == "qp":
            assert b.feasible
    assert equal > 0


def test_qp_and_zmp_splits_remove_the_cop_violations_of_the_paper_split(robot, walk):
    flagged = {}
    for split in ("pinv", "zmp", "qp"):
        mb = solve_trajectory(robot_dynamics(robot, ds_split=split), walk)
        ds = np.char.startswith(walk.phase.astype(str), "DS")
        flagged[split] = int((mb.infeasible & ds & (mb.method != "pinv (qp failed)")).sum())
        if split == "qp":
            assert (mb.method[ds] != "pinv").all()
    assert flagged["qp"] == 0
    assert flagged["zmp"] == 0  # on a stable walk the ZMP split keeps every CoP inside
    # min-norm puts a CoP outside near the DS ends (the pinv split is not unilateral)
    assert flagged["pinv"] > 0


def test_pull_and_cop_are_flagged_when_the_motion_needs_them(robot):
    q = _crouch(robot)
    zero = np.zeros(robot.model.nv)
    dyn = robot_dynamics(robot)
    a = zero.copy()
    a[2] = -2 * 9.81  # pelvis falling faster than gravity: the feet would have to pull
    sol = solve_sample(dyn, q, zero, a, {"r": "sole", "l": "swing"})
    assert sol.pull and not sol.feasible
    a = zero.copy()
    a[0] = 8.0  # hard forward push in single support: CoP far behind the heel, sliding
    sol = solve_sample(dyn, q, zero, a, {"r": "sole", "l": "swing"})
    assert sol.cop_outside and sol.friction


def test_rigid_feet_have_no_toe_state_and_options_are_checked(rigid, robot):
    dyn = robot_dynamics(rigid)
    q = rigid.standing()
    zero = np.zeros(rigid.model.nv)
    with pytest.raises(ModelError, match="no contact model for 'toe'"):
        solve_sample(dyn, q, zero, zero, {"r": "toe", "l": "sole"})
    with pytest.raises(ParameterError, match="ds_split"):
        robot_dynamics(robot, ds_split="equal")
    with pytest.raises(ModelError, match="trajectory has nq"):
        solve_trajectory(dyn, short_walk(robot))
    assert isinstance(dyn, ContactModel)


@pytest.mark.parametrize("split", ["pinv", "zmp", "qp"])
def test_batch_solve_equals_the_per_sample_solve(robot, walk, split):
    dyn = robot_dynamics(robot, ds_split=split)
    batch = solve(dyn, walk.q, walk.v, walk.a, walk.contact)
    for i in range(0, len(walk), 3):
        one = solve_sample(
            dyn, walk.q[i], walk.v[i], walk.a[i], {s: str(walk.contact[s][i]) for s in "rl"}
        )
        np.testing.assert_allclose(batch.tau[i], one.tau, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(batch.zmp[i], one.zmp, rtol=1e-9, atol=1e-12)
        for name, w in one.wrenches.items():
            np.testing.assert_allclose(batch.wrenches[name][i], w, rtol=1e-9, atol=1e-8)
        assert (batch.pull[i], batch.cop_outside[i], batch.friction[i]) == (
            one.pull,
            one.cop_outside,
            one.friction,
        )
        assert batch.method[i] == one.method
        assert batch.residual[i] == pytest.approx(one.residual, rel=1e-6, abs=1e-9)
        # the toes carry −K(q − q0) − C·q̇ in both paths
        expect = [
            -robot.toe_stiffness * (walk.q[i, robot.q_index(j)] - robot.toe_rest_angle)
            - robot.toe_damping * walk.v[i, robot.v_index(j)]
            for j in robot.toe_joints
        ]
        np.testing.assert_allclose(one.tau_passive, expect, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(batch.tau_passive[i], expect, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("split", ["pinv", "qp"])
def test_heel_off_centre_of_pressure_sits_on_the_pivot_whatever_the_split(robot, rigid, split):
    # In heel-off the trailing foot can pass no moment about its pivot beyond what the
    # pivot carries: the passive toe's spring–damper torque (plus the light toe link's own
    # weight and inertia) with toes, nothing on a rigid foot's sole-tip line. So its centre
    # of pressure lies on the toe joint axis (0.08 m ahead of the ankle) with toes and on
    # the sole tip (0.15 m) without; this shift is what moves heel-off torque from the
    # trailing ankle to the knee and hip in the rigid-foot comparison.
    from toeid.dynamics.prediction import predict
    from toeid.robot import frame_poses

    for model, pivot in ((robot, "toe_joint"), (rigid, "tip")):
        walk = short_walk(model)
        pred = predict(model, walk, ds_split=split)
        for side in "rl":
            on = (walk.contact[side] == ("toe" if pivot == "toe_joint" else "tip")) & (
                walk.phase == "DS_toe_sole"
            )
            assert on.sum() > 5
            wrench = pred.multibody.foot_wrench[side][on]
            axis_x = frame_poses(model, walk.q[on], [model.frames[side][pivot]])[
                model.frames[side][pivot]
            ][0][:, 0]
            if pivot == "toe_joint":
                k = pred.toe_joints.index(f"{side}_toe")
                link = model.toe_link
                bound = (np.abs(pred.toe_torque[on, k]) + link.mass * 9.81 * 0.05 + 0.01) / (
                    wrench[:, 2]
                )
            else:
                bound = np.full(on.sum(), 1e-9)
            assert np.all(np.abs(wrench[:, 3] - axis_x) < bound)
            assert bound.max() < 2e-3  # i.e. within 2 mm of the pivot under body weight
