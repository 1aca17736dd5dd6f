"""ZMP two ways, energy bookkeeping, rigid limit of a stiff toe, transmission mapping."""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import pinocchio as pin
import pytest
from walks import short_walk

from toeid.dynamics.energy import PHASES
from toeid.dynamics.prediction import predict
from toeid.dynamics.trajectory import Trajectory
from toeid.errors import ParameterError
from toeid.params import read_transmission_file
from toeid.robot import load_robot


@pytest.mark.parametrize("split", ["pinv", "zmp", "qp"])
def test_zmp_of_the_solved_reactions_equals_eq_8_on_every_sample(robot, walk, split):
    from toeid.gait.zmp import link_motion, zmp_eq8

    ref = zmp_eq8(link_motion(robot, walk.q, walk.v, walk.a), 9.81)
    pred = predict(robot, dataclasses.replace(walk, zmp=ref), ds_split=split)
    diff = np.abs(pred.multibody.zmp - ref).max()
    assert diff < 1e-6
    assert pred.feasibility()["zmp_max_difference_m"] == pytest.approx(diff, abs=1e-12)


def _write_transmission(path, joints, *, units=None):
    lines = ["schema: toeid/transmission/1", "joints:"]
    for name, (ki, j, c, b) in joints.items():
        lines += [
            f"  {name}:",
            f"    torque_constant: {ki}",
            f"    inertia: {j}",
            f"    viscous: {c}",
            f"    coulomb: {b}",
        ]
        if units:
            lines += ["    units:"] + [f"      {k}: '{v}'" for k, v in units.items()]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return read_transmission_file(path)


def _energy_deviation(robot, walk, pred):
    """Largest gap between the joints' cumulative work and ΔKE + ΔPE [J]."""
    model, data = robot.model, robot.model.createData()
    energy = np.array(
        [
            pin.computeKineticEnergy(model, data, q, v) + pin.computePotentialEnergy(model, data, q)
            for q, v in zip(walk.q, walk.v, strict=True)
        ]
    )
    power = pred.power.sum(axis=1)
    if robot.toe_joints:
        rate = np.column_stack([walk.v[:, robot.v_index(j)] for j in robot.toe_joints])
        power = power + (pred.toe_torque * rate).sum(axis=1)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(walk.t))])
    return np.abs(work - (energy - energy[0])).max(), np.ptp(energy)


def test_joint_work_equals_the_change_of_kinetic_plus_potential_energy():
    # Contacts do no work (the pivots do not slip), so at every instant the joints'
    # cumulative work is ΔKE + ΔPE, up to the trapezoidal rule's O(dt²).
    rigid = load_robot(rigid_feet=True)
    gaps = []
    for dt in (0.004, 0.002):
        walk = short_walk(rigid, dt=dt)
        gap, swing = _energy_deviation(rigid, walk, predict(rigid, walk))
        gaps.append(gap)
        assert swing > 10.0  # the balance is tested over a real exchange of energy
    assert gaps[1] < 0.01
    assert gaps[1] < 0.35 * gaps[0]  # converges like dt²


def test_energy_balance_with_passive_toes_closes_to_integration_tolerance(robot):
    # W_act = ΔKE + ΔPE + ΔPE_spring + D_damper + L_impact, every term computed on its
    # own (the impact loss from the toe's velocity jump at each plastic touch-down), so
    # what is left is the quadrature error and shrinks like dt².
    from toeid.dynamics.balance import energy_balance
    from toeid.gait.params import read_gait_file
    from toeid.gait.walk import solve_walk

    residuals = []
    for dt in (0.004, 0.002):
        walk = short_walk(robot, dt=dt)
        pred = predict(robot, walk)
        bal = energy_balance(robot, walk, pred)
        residuals.append(np.abs(bal.residual).max())
        # the old one-line balance (joints' and toes' work vs ΔKE + ΔPE) is now only
        # the impact loss away from closing
        gap, swing = _energy_deviation(robot, walk, pred)
        assert swing > 10.0
        assert gap < 1e-3 * pred.totals()["energy"]
        assert gap == pytest.approx(bal.impact[-1], abs=2 * residuals[-1])
        # the touch-downs found are the planner's Eq. 9 events, each losing energy
        gait = dataclasses.replace(
            read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3, dt=dt
        )
        events = [
            tt
            for s in "rl"
            for tt, what in solve_walk(robot, gait).toes[s].events
            if what == "toe touches down"
        ]
        found = sorted(i.time for i in bal.impacts)
        np.testing.assert_allclose(found, sorted(events), atol=2e-5)
        assert all(i.loss > 0 and i.rate_before > i.rate_after for i in bal.impacts)
        assert bal.damper[-1] > 0 and np.all(np.diff(bal.damper) >= 0)
        assert abs(bal.spring[-1]) < 1e-9  # toes flat at both ends
    assert residuals[1] < 1.5e-3
    assert residuals[1] < 0.35 * residuals[0]  # converges like dt²


def test_energy_balance_terms_on_a_rigid_robot_reduce_to_kinetic_and_potential():
    from toeid.dynamics.balance import energy_balance

    rigid = load_robot(rigid_feet=True)
    walk = short_walk(rigid, dt=0.004)
    pred = predict(rigid, walk)
    bal = energy_balance(rigid, walk, pred)
    assert bal.impacts == () and not bal.spring.any() and not bal.damper.any()
    assert "toe" not in bal.summary() and "residual" in bal.summary()
    gap, _ = _energy_deviation(rigid, walk, pred)
    assert np.abs(bal.residual).max() == pytest.approx(gap, rel=1e-9)


def test_phase_split_and_energy_measures_are_consistent(robot, walk):
    pred = predict(robot, walk)
    table = pred.joint_table()
    phases = pred.phase_energy()
    for joint, row in table.items():
        assert sum(phases[joint][p] for p in PHASES) == pytest.approx(row["energy"], rel=1e-12)
        assert row["energy"] >= row["positive_work"] >= max(row["net_work"], 0.0) - 1e-12
    tot = pred.totals()
    assert tot["bus_energy_regenerative"] <= tot["positive_work"] + 1e-9
    assert sum(tot[f"energy_{p}"] for p in PHASES) == pytest.approx(tot["energy"], rel=1e-12)
    # In single support the swing leg's joints move, in double support both legs do.
    assert all(tot[f"energy_{p}"] > 0 for p in PHASES)


def test_zero_transmission_gives_pure_multibody_torques(robot, walk, tmp_path):
    tfile = _write_transmission(
        tmp_path / "t.yaml",
        {
            j: (0.1, 0.0, 0.0, 0.0)
            for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
        },
    )
    with_tr = predict(robot, walk, transmission=tfile)
    without = predict(robot, walk)
    np.testing.assert_array_equal(with_tr.tau_transmission, 0.0)
    np.testing.assert_array_equal(with_tr.tau, without.tau_multibody)
    for row in with_tr.joint_table().values():
        assert row["energy_transmission"] == 0.0
        assert row["energy_multibody"] == pytest.approx(row["energy"], rel=1e-12)


def test_energy_by_part_bounds_the_total_by_the_triangle_inequality(robot, walk, tmp_path):
    tfile = _write_transmission(tmp_path / "t.yaml", {"knee": (2.0, 0.8, 5.4, 2.9)})
    pred = predict(robot, walk, transmission=tfile)
    for joint, row in pred.joint_table().items():
        # |τ_mb θ̇ + τ_tr θ̇| ≤ |τ_mb θ̇| + |τ_tr θ̇| sample by sample
        assert row["energy"] <= row["energy_multibody"] + row["energy_transmission"] + 1e-9
        assert (row["energy_transmission"] > 0) == joint.endswith("knee")


def test_transmission_torque_is_eq_12_mapped_exact_name_first(robot, walk, tmp_path, caplog):
    tfile = _write_transmission(
        tmp_path / "t.yaml", {"knee": (0.2, 0.8, 5.4, 2.9), "r_knee": (0.1, 1.0, 2.0, 3.0)}
    )
    with caplog.at_level(logging.WARNING, logger="toeid"):
        pred = predict(robot, walk, transmission=tfile)
    assert "no entry for r_hip_yaw" in caplog.text
    k_r, k_l = pred.joints.index("r_knee"), pred.joints.index("l_knee")
    qd, qdd = pred.qd, pred.qdd
    np.testing.assert_allclose(
        pred.tau_transmission[:, k_r],
        0.1 * (1.0 * qdd[:, k_r] + 2.0 * qd[:, k_r] + 3.0 * np.sign(qd[:, k_r])),
    )
    np.testing.assert_allclose(
        pred.tau_transmission[:, k_l],
        0.2 * (0.8 * qdd[:, k_l] + 5.4 * qd[:, k_l] + 2.9 * np.sign(qd[:, k_l])),
    )
    others = [k for k in range(12) if k not in (k_r, k_l)]
    np.testing.assert_array_equal(pred.tau_transmission[:, others], 0.0)
    np.testing.assert_allclose(pred.tau, pred.tau_multibody + pred.tau_transmission)
    assert pred.transmission_joints["r_knee"] and not pred.transmission_joints["r_hip_yaw"]


def test_per_degree_units_are_converted(robot, walk, tmp_path):
    rad = _write_transmission(tmp_path / "a.yaml", {"knee": (0.2, 0.5, 3.0, 1.0)})
    deg = _write_transmission(
        tmp_path / "b.yaml",
        {"knee": (0.2, 0.5 * np.pi / 180, 3.0 * np.pi / 180, 1.0)},
        units={"inertia": "A·s²/deg", "viscous": "A·s/deg"},
    )
    np.testing.assert_allclose(
        predict(robot, walk, transmission=deg).tau,
        predict(robot, walk, transmission=rad).tau,
        rtol=1e-12,
    )


@pytest.mark.parametrize(
    ("joints", "units", "match"),
    [
        (
            {"elbow": (0.1, 1, 1, 1)},
            None,
            r"no such joint; its joints are r_hip_yaw, .*l_ankle_roll",
        ),
        ({"toe": (0.1, 1, 1, 1)}, None, "is a passive joint"),
        ({"knee": (0.1, 1, 1, 1)}, {"inertia": "A·s²"}, r"units.inertia: 'A·s²' does not match"),
        ({"knee": (0.1, 1, 1, 1)}, {"torque_constant": "N·m/mA"}, "units.torque_constant"),
    ],
)
def test_bad_transmission_entries_raise_clear_errors(robot, walk, tmp_path, joints, units, match):
    tfile = _write_transmission(tmp_path / "t.yaml", joints, units=units)
    with pytest.raises(ParameterError, match=match):
        predict(robot, walk, transmission=tfile)


def test_limit_violations_are_reported(robot, walk):
    low = {
        j: dataclasses.replace(lim, peak_torque=5.0, max_speed=0.1)
        for j, lim in robot.limits.items()
    }
    pred = predict(dataclasses.replace(robot, limits=low), walk)
    kinds = {(v["joint"], v["kind"]) for v in pred.violations()}
    assert ("r_knee", "torque") in kinds and ("r_knee", "speed") in kinds
    assert "LIMIT r_knee torque" in pred.summary()
    assert not any(
        v["joint"] == "r_knee" for v in predict(robot, walk).violations() if v["kind"] == "speed"
    )


def test_a_locked_stiff_toe_reproduces_rigid_foot_torques():
    """The toe robot walking the rigid-foot gait with its toe held at rest (K → ∞)."""
    rigid = load_robot(rigid_feet=True)
    toed = dataclasses.replace(load_robot(), toe_stiffness=1e9, toe_damping=1e3)
    walk = short_walk(rigid)
    q = np.tile(toed.neutral(), (len(walk), 1))
    v = np.zeros((len(walk), toed.model.nv))
    a = np.zeros_like(v)
    q[:, :7] = walk.q[:, :7]
    v[:, :6], a[:, :6] = walk.v[:, :6], walk.a[:, :6]
    for j in rigid.joint_names:
        q[:, toed.q_index(j)] = walk.q[:, rigid.q_index(j)]
        v[:, toed.v_index(j)] = walk.v[:, rigid.v_index(j)]
        a[:, toed.v_index(j)] = walk.a[:, rigid.v_index(j)]
    locked = dataclasses.replace(walk, q=q, v=v, a=a)
    want = predict(rigid, walk, ds_split="zmp")
    got = predict(toed, locked, ds_split="zmp")
    ok = ~want.multibody.infeasible & ~got.multibody.infeasible
    assert ok.sum() > 0.5 * len(walk)
    scale = np.abs(want.tau[ok]).max()
    np.testing.assert_allclose(got.tau[ok], want.tau[ok], atol=1e-6 * scale)
    # Single support is square in both models: equal on every such sample.
    ss = np.char.startswith(walk.phase.astype(str), "SS")
    np.testing.assert_allclose(got.tau[ss], want.tau[ss], atol=1e-6 * scale)


def test_sweep_from_one_plan_equals_re_planning_every_point():
    from toeid.dynamics.sweep import sweep_toe
    from toeid.gait.params import read_gait_file

    gait = dataclasses.replace(
        read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3, dt=0.005
    )
    kw = dict(base_stiffness=0.6938, base_damping=0.0004, workers=1)
    # K 3 N·m/rad rings at 125 rad/s: a tenth of its period is 5.008 ms
    fast = sweep_toe(None, gait, [0.7, 3.0], [0.0004, 0.01], **kw)
    slow = sweep_toe(None, gait, [0.7, 3.0], [0.0004, 0.01], replan=True, **kw)
    for a, b in zip(fast.points, slow.points, strict=True):
        assert (a.stiffness, a.damping) == (b.stiffness, b.damping)
        for joint, row in a.joints.items():
            for key, value in row.items():
                assert value == pytest.approx(b.joints[joint][key], rel=1e-9, abs=1e-9)
    # K acts in heel-off through the bent toe's spring: the right ankle feels it.
    lo, hi = fast.point(0.7, 0.0004), fast.point(3.0, 0.0004)
    assert hi.joints["r_ankle_pitch"]["peak_torque"] != pytest.approx(
        lo.joints["r_ankle_pitch"]["peak_torque"],
        rel=1e-4,  # 38.266 against 38.256 N·m
    )


def test_with_the_planners_toe_states_every_equation_balances(robot):
    from toeid.gait import plan_walk
    from toeid.gait.params import read_gait_file

    gait = dataclasses.replace(
        read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3, dt=0.01
    )
    traj = Trajectory.from_gait(plan_walk(robot, gait))
    on_tip = np.isin(traj.solver_contact()["r"], ["swing+tip", "heel+tip"])
    assert on_tip.any()  # the plan rests a free toe on its tip after heel-off
    pred = predict(robot, traj)
    # The swinging toe obeys Eq. 9 and a resting tip carries its normal force: nothing is left.
    assert pred.multibody.residual.max() < 1e-9
    tip_force = pred.multibody.patch_wrench["r_tip_fz"][on_tip, 2]
    # The tip pushes wherever the planner rests the toe on it: the planar lift-off test
    # (Eq. 9's contact torque) and the 3-D model agree, and a toe that would need the
    # ground to pull right after touching down bounces off at once.
    assert tip_force.min() > 0.0
    assert not pred.multibody.pull.any()


def test_summary_points_to_the_qp_split_when_the_split_is_not_physical(robot, walk):
    pinv = predict(robot, walk)
    assert pinv.feasibility()["cop_outside_samples"] > 0  # the paper's split near DS ends
    assert "the qp split (ds_split=qp) keeps every contact unilateral" in pinv.summary()
    qp = predict(robot, walk, ds_split="qp")
    assert qp.feasibility()["infeasible_samples"] == 0
    assert "ds_split=qp)" not in qp.summary()
