"""toeid simulate: the export walked forward in MuJoCo, with predict's torques as feedforward."""

from __future__ import annotations

import dataclasses
import logging

import mujoco
import numpy as np
import pytest
import yaml
from export_files import write_robot
from test_sweep_design import TOE, write_design
from typer.testing import CliRunner

from toeid.dynamics import DS_SPLITS, Trajectory, map_transmission, predict
from toeid.export import plan_export
from toeid.export.mjcf import mujoco_qpos
from toeid.export.replay import mujoco_state, mujoco_states
from toeid.robot import load_robot
from toeid.simulate import (
    SIMULATION_SCHEMA,
    SimulateOptions,
    build_reference,
    build_sim_model,
    compare_run,
    drive_gains,
    simulate_run,
    simulate_walk,
)
from toeid_cli.main import app

#: Every leg joint with a drive: its Coulomb friction holds a joint whose feedforward is
#: right to within the friction (without it an open-loop stand is an inverted pendulum
#: that any rounding tips over).
ALL_DRIVES = "schema: toeid/transmission/1\njoints:\n" + "".join(
    f"  {j}: {{torque_constant: 2.5, inertia: 0.787, viscous: 5.375, coulomb: 2.852}}\n"
    for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
)


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """A 2-step walk (dt 10 ms), its design files, and the CLI run on it."""
    folder = tmp_path_factory.mktemp("simulate")
    write_design(folder, {"stiffness": "0.7"})
    out = folder / "out"
    args = [
        "simulate",
        "--toe",
        str(folder / "toe.yaml"),
        "--transmission",
        str(folder / "transmission.yaml"),
        "--gait",
        str(folder / "gait.yaml"),
        "-o",
        str(out),
    ]
    result = CliRunner().invoke(app, args, catch_exceptions=False)
    return folder, out, result


def test_a_standing_robot_on_feedforward_alone_stays_within_1_mm_for_2_s(tmp_path):
    (tmp_path / "toe.yaml").write_text(TOE, encoding="utf-8")
    (tmp_path / "transmission.yaml").write_text(ALL_DRIVES, encoding="utf-8")
    plan = plan_export(transmission=tmp_path / "transmission.yaml", toe=tmp_path / "toe.yaml")
    robot = plan.robot
    sim = build_sim_model(plan)
    n = 2001
    q = np.tile(robot.standing(), (n, 1))
    zeros = np.zeros((n, robot.model.nv))
    flat = {s: np.full(n, "sole") for s in "rl"}
    traj = Trajectory(
        np.arange(n) * 1e-3,
        q,
        zeros,
        zeros,
        flat,
        np.full(n, "DS_soles"),
        toe_state={s: np.full(n, "ground") for s in "rl"},
    )
    mapping = map_transmission(
        plan.transmission_file, robot.actuated_joints, passive=robot.toe_joints, path="t"
    )
    splits = {s: predict(robot, traj, transmission_map=mapping, ds_split=s) for s in DS_SPLITS}
    pred = splits["pinv"]
    ref = build_reference(sim, traj, pred)
    gains = drive_gains(sim, ref.qpos[0], bandwidth=4.0, kp_scale=0.0)
    assert np.all(gains.kp_stance == 0) and np.all(gains.kd_swing == 0)
    run = simulate_run(sim, ref, gains, assisted=False, settle=0.0)
    assert run.fall is None and len(run) == n
    m, d = sim.model, mujoco.MjData(sim.model)
    d.qpos[:] = ref.qpos[0]
    mujoco.mj_kinematics(m, d)
    start = d.xpos[1:].copy()
    worst = 0.0
    for i in range(0, n, 50):
        d.qpos[:] = run.qpos[i]
        mujoco.mj_kinematics(m, d)
        worst = max(worst, float(np.linalg.norm(d.xpos[1:] - start, axis=1).max()))
    assert worst < 1e-3, f"a body moved {worst * 1e3:.3f} mm"
    feet = run.feet[-1, :, 2].sum()
    assert feet == pytest.approx(sim.mass * 9.81, rel=0.01)  # the floor carries m·g
    # a symmetric stand: every split puts m·g/2 on each foot under its ankle, as the floor does
    contact = compare_run(run, sim, ref, traj, splits, feedforward_split="pinv", friction=0.6)[
        "contact"
    ]
    assert contact["feedforward_split"] == "pinv"
    for split in DS_SPLITS:
        for side in "rl":
            ds = contact[split][side]["DS"]
            assert ds["normal_force_rms_difference_mg"] < 0.01, (split, side, ds)
            assert ds["cop_rms_difference_m"] < 0.005, (split, side, ds)


def test_the_assisted_short_walk_completes_with_help_well_below_mg(walk):
    _, out, result = walk
    assert result.exit_code == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == [
        ".toeid-output",
        "simulate.png",
        "simulation.xml",
        "summary.yaml",
        "timeseries_assisted.csv",
        "timeseries_free.csv",
    ]
    summary = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))
    assert summary["schema"] == SIMULATION_SCHEMA
    assert summary["steps"] == 4441  # 4.44 s at 1 ms, from a plan at 10 ms
    helped = summary["assisted"]["help"]
    assert helped["rms_force_over_mg"] < 0.4
    assert helped["peak_force_50ms_over_mg"] < 1.0
    # the swing toe follows Eq. 9 closely, and energies are of the predicted size
    assert summary["assisted"]["toe"]["swing_vs_eq9"]["rms_deg"] < 2.0
    total = summary["assisted"]["energy"]["total"]
    assert total["simulated"] == pytest.approx(total["predicted"], rel=0.3)
    assert "assisted run: peak help" in result.stdout
    mujoco.MjModel.from_xml_path(str(out / "simulation.xml"))  # the model file loads


def test_a_gait_the_zmp_check_flags_falls_in_the_free_run_and_says_when(walk, caplog):
    folder, _, _ = walk
    gait = yaml.safe_load((folder / "gait.yaml").read_text(encoding="utf-8"))
    gait.update(pelvis_sway_max=0.02, pelvis_sway_ds=0.02)  # ZMP outside the sole in SS
    (folder / "wrong.yaml").write_text(yaml.safe_dump(gait), encoding="utf-8")
    with caplog.at_level(logging.ERROR):
        report = simulate_walk(
            toe=folder / "toe.yaml",
            transmission=folder / "transmission.yaml",
            gait=folder / "wrong.yaml",
        )
    assert report.prediction.stability["stable"] is False
    fall = report.free.fall
    assert fall is not None and not report.walked()
    assert 0.3 < fall.time < report.reference.t[-1]
    assert f"fell at t = {fall.time:.3f} s" in report.summary()
    assert report.free.t[-1] == pytest.approx(fall.time)  # the free run stops there
    assert len(report.assisted) == len(report.reference)  # the assisted run completes
    assert report.to_dict()["free"]["fall"]["time_s"] == fall.time


def test_options_name_the_value_and_the_fix():
    with pytest.raises(ValueError, match="kp_scale=-2"):
        SimulateOptions(kp_scale=-2.0)
    with pytest.raises(ValueError, match="settle"):
        SimulateOptions(settle=-1.0)


@pytest.fixture(scope="module")
def report(walk):
    folder, _, _ = walk
    return simulate_walk(
        toe=folder / "toe.yaml",
        transmission=folder / "transmission.yaml",
        gait=folder / "gait.yaml",
    )


def test_the_assisted_runs_energy_is_the_predicted_within_the_pd_and_contact_bound(report):
    """|E_sim − E_pred| ≤ Σ_j ∫ |τ_j − τ_ff,j|·|θ̇_j| + |τ_ff,j|·|θ̇_j − θ̇_ref,j| dt.

    Per sample, ||τ·θ̇| − |τ_ff·θ̇_ref|| ≤ |τ − τ_ff|·|θ̇| + |τ_ff|·|θ̇ − θ̇_ref|: the PD's
    torque on the simulated rate, and the feedforward on the rate that the soft contacts
    and the soft weld let the joints gain or lose. The bound comes from the run's record;
    the energies it bounds are the report's.
    """
    sim, ref, run = report.sim, report.reference, report.assisted
    c = report.comparison["assisted"]
    assert c["help"]["rms_force_over_mg"] < 0.3  # the weld mostly idles
    at = np.minimum(np.arange(len(run)) + 1, len(ref) - 1)
    rate, tau_ff = run.qvel[:, sim.vadr], ref.tau_ff[at]
    slack = np.abs(run.tau - tau_ff) * np.abs(rate) + np.abs(tau_ff) * np.abs(rate - ref.qd[at])
    per_joint = slack.sum(axis=0) * ref.timestep
    energy = c["energy"]
    for group, e in energy.items():
        cols = [k for k, j in enumerate(sim.actuated) if group in ("total", j.split("_", 1)[1])]
        bound = per_joint[cols].sum()
        assert abs(e["simulated"] - e["predicted"]) <= bound, (group, e, bound)
    # the PD and the soft contacts together leave less than half the energy in doubt
    total = energy["total"]
    assert per_joint.sum() < 0.5 * total["predicted"]


@pytest.mark.parametrize("rest_deg", [0.0, 12.0])
def test_the_rigid_foot_model_fixes_each_toe_link_where_its_rest_angle_holds_it(tmp_path, rest_deg):
    """Every body of the rigid model sits where the toed model puts it with q_toe = q0."""
    (tmp_path / "toe.yaml").write_text(TOE, encoding="utf-8")
    (tmp_path / "transmission.yaml").write_text(ALL_DRIVES, encoding="utf-8")
    robot_file = write_robot(tmp_path, rest_angle=float(np.radians(rest_deg)))
    plan = plan_export(
        transmission=tmp_path / "transmission.yaml", toe=tmp_path / "toe.yaml", robot=robot_file
    )
    rigid_robot = load_robot(robot_file, rigid_feet=True)
    rigid = build_sim_model(dataclasses.replace(plan, robot=rigid_robot, toes=()))
    toed = build_sim_model(plan)
    assert rigid.model.nq == toed.model.nq - 2 and rigid.mass == pytest.approx(toed.mass)
    assert np.flatnonzero(rigid.foot_of_geom == 0).tolist() == [rigid.model.geom("r_sole_box").id]
    pose = rigid_robot.standing()
    d_rigid, d_toed = mujoco.MjData(rigid.model), mujoco.MjData(toed.model)
    d_rigid.qpos[:] = mujoco_qpos(rigid.model, rigid_robot, pose)
    d_toed.qpos[:] = mujoco_qpos(toed.model, plan.robot, plan.robot.standing())
    d_toed.qpos[toed.toe_qadr] = np.radians(rest_deg)
    for m, d in ((rigid.model, d_rigid), (toed.model, d_toed)):
        mujoco.mj_kinematics(m, d)
    for body in ("r_toe_link", "l_toe_link", "r_foot", "l_foot"):
        a, b = d_rigid.body(body), d_toed.body(body)
        np.testing.assert_allclose(a.xpos, b.xpos, atol=1e-12)
        np.testing.assert_allclose(a.xmat, b.xmat, atol=1e-12)


@pytest.fixture(scope="module")
def rigid_walk(walk):
    folder, _, _ = walk
    out = folder / "rigid"
    args = [
        "simulate",
        "--toe",
        str(folder / "toe.yaml"),
        "--transmission",
        str(folder / "transmission.yaml"),
        "--gait",
        str(folder / "gait.yaml"),
        "--compare-rigid",
        "--no-plots",
        "-o",
        str(out),
    ]
    return out, CliRunner().invoke(app, args, catch_exceptions=False)


def test_compare_rigid_simulates_the_same_gait_on_rigid_feet_side_by_side(rigid_walk):
    out, result = rigid_walk
    assert result.exit_code == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == [
        ".toeid-output",
        "simulation.xml",
        "simulation_rigid.xml",
        "summary.yaml",
        "timeseries_assisted.csv",
        "timeseries_free.csv",
        "timeseries_rigid_assisted.csv",
        "timeseries_rigid_free.csv",
    ]
    summary = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))
    rigid = summary["rigid"]
    assert summary["rigid_feet"] is False and rigid["rigid_feet"] is True
    assert "toe" not in rigid["assisted"]  # no toe to compare
    model = mujoco.MjModel.from_xml_path(str(out / "simulation_rigid.xml"))
    names = {model.joint(i).name for i in range(model.njnt)}
    assert not names & {"r_toe", "l_toe"}
    side = summary["toes_vs_rigid"]
    for run in ("assisted", "free"):
        energy = side[run]["energy_simulated_J"]
        assert energy["toes"] == summary[run]["energy"]["total"]["simulated"]
        assert energy["rigid"] == rigid[run]["energy"]["total"]["simulated"]
    assert side["free"]["walked_whole_plan"]["rigid"] == rigid["free"]["walked_whole_plan"]
    assert (
        side["assisted"]["peak_help_over_mg"]["rigid"]
        == (rigid["assisted"]["help"]["peak_force_over_mg"])
    )
    # the prediction's rigid walk is the same gait: same length, its own energy
    assert rigid["steps"] == summary["steps"]
    assert "passive toes against rigid feet:" in result.stdout


def test_the_reference_converts_every_sample_as_the_exports_replay_does(report):
    """mujoco_states (all samples at once) against mujoco_state, sample by sample."""
    traj, robot, m = report.prediction.trajectory, report.sim.plan.robot, report.sim.model
    qpos, qvel = mujoco_states(
        report.sim.model, report.sim.plan.robot, np.asarray(traj.q), np.asarray(traj.v)
    )
    for i in range(0, len(traj.t), 7):
        want_q, want_v, _ = mujoco_state(m, robot, traj.q[i], traj.v[i], traj.a[i])
        np.testing.assert_allclose(qpos[i], want_q, atol=1e-14)
        np.testing.assert_allclose(qvel[i], want_v, atol=1e-12)
    assert np.ptp(qvel[:, :3], axis=0).max() > 0.1  # the pelvis does move
