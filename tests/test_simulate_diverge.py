"""A simulation that diverges is refused at the step it diverged, and MuJoCo writes no log."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from refusal import assert_refused
from test_simulate import ALL_DRIVES
from test_sweep_design import TOE, write_design

from toeid.dynamics import Trajectory, map_transmission, predict
from toeid.errors import ParameterError, SimulationError
from toeid.export import plan_export
from toeid.simulate import (
    SimulateOptions,
    build_reference,
    build_sim_model,
    drive_gains,
    simulate_run,
    simulate_walk,
)
from toeid.simulate.diverge import DivergenceCheck, mujoco_warnings_logged
from toeid.simulate.options import MAX_BANDWIDTH

#: Samples of the standing reference (1 ms each).
SAMPLES = 201


@pytest.fixture(scope="module")
def standing(tmp_path_factory):
    """The shipped robot standing still for 0.2 s: model, reference and 4 Hz gains."""
    folder = tmp_path_factory.mktemp("diverge")
    (folder / "toe.yaml").write_text(TOE, encoding="utf-8")
    (folder / "transmission.yaml").write_text(ALL_DRIVES, encoding="utf-8")
    plan = plan_export(transmission=folder / "transmission.yaml", toe=folder / "toe.yaml")
    robot = plan.robot
    sim = build_sim_model(plan)
    q = np.tile(robot.standing(), (SAMPLES, 1))
    zeros = np.zeros((SAMPLES, robot.model.nv))
    traj = Trajectory(
        np.arange(SAMPLES) * 1e-3,
        q,
        zeros,
        zeros,
        {s: np.full(SAMPLES, "sole") for s in "rl"},
        np.full(SAMPLES, "DS_soles"),
        toe_state={s: np.full(SAMPLES, "ground") for s in "rl"},
    )
    mapping = map_transmission(
        plan.transmission_file, robot.actuated_joints, passive=robot.toe_joints, path="t"
    )
    ref = build_reference(sim, traj, predict(robot, traj, transmission_map=mapping))
    return sim, ref


def test_kp_scale_is_bounded_like_bandwidth_by_the_loop_it_makes():
    # Kp × s with Kd × √s is the loop of bandwidth × √s: at 4 Hz, s up to (100 / 4)² = 625
    assert (MAX_BANDWIDTH / 4.0) ** 2 == 625.0
    SimulateOptions(bandwidth=4.0, kp_scale=625.0)
    SimulateOptions(bandwidth=MAX_BANDWIDTH, kp_scale=1.0)
    with pytest.raises(ParameterError, match=r"kp_scale=626 .* at most 625$") as caught:
        SimulateOptions(bandwidth=4.0, kp_scale=626.0)
    assert caught.value.key == "kp_scale"
    with pytest.raises(ParameterError, match=r"at most 16$"):
        SimulateOptions(bandwidth=25.0, kp_scale=16.5)


PENDULUM = """<mujoco><worldbody><body><joint name="hinge"/><geom size="0.1" pos="0 0 -1"/>
</body></worldbody><actuator><motor name="drive" joint="hinge"/></actuator></mujoco>"""


def test_a_check_made_before_the_steps_sees_the_warnings_of_later_steps():
    m = mujoco.MjModel.from_xml_string(PENDULUM)
    d = mujoco.MjData(m)
    check = DivergenceCheck(m, d, fix="lower the gain")
    for _ in range(3):
        mujoco.mj_step(m, d)
        check(time=d.time, run="swing")
    # a warning that is not about a number (the contact buffer) does not end the run
    d.warning[mujoco.mjtWarning.mjWARN_CONTACTFULL].number = 1
    check(time=d.time, run="swing")
    d.qvel[0] = np.inf
    with mujoco_warnings_logged():
        mujoco.mj_step(m, d)  # MuJoCo warns, resets the data and carries on
    with pytest.raises(SimulationError) as caught:
        check(time=0.25, run="swing")
    assert str(caught.value) == (
        "the swing diverged at t = 0.250 s: MuJoCo found the velocity of hinge NaN, infinite "
        "or huge; lower the gain"
    )
    assert (caught.value.time, caught.value.joint) == (0.25, "hinge")


def test_a_control_that_is_not_a_number_ends_the_run_at_its_step(standing):
    sim, ref = standing
    gains = drive_gains(sim, ref.qpos[0], bandwidth=4.0)
    k, joint = 120, 3
    tau_ff = ref.tau_ff.copy()
    tau_ff[k, joint] = np.nan
    bad = dataclasses.replace(ref, tau_ff=tau_ff)
    with pytest.raises(SimulationError) as caught:
        simulate_run(sim, bad, gains, assisted=False, settle=0.0)
    err = caught.value
    assert err.time == pytest.approx(ref.t[k] + ref.timestep)
    assert err.joint == sim.model.actuator(joint).name
    assert str(err).startswith(f"the free run diverged at t = {ref.t[k] + ref.timestep:.3f} s")
    assert "lower kp_scale=1 or bandwidth=4" in str(err)
    # the same reference without the NaN walks every step
    assert len(simulate_run(sim, ref, gains, assisted=False, settle=0.0)) == SAMPLES


def test_huge_gains_diverge_at_the_first_step_without_mujocos_log_or_print(
    standing, tmp_path, monkeypatch, capfd
):
    sim, ref = standing
    # every target 0.1 rad off zero: Kp·q_ref is a control above MuJoCo's 1e10
    gains = drive_gains(sim, ref.qpos[0], bandwidth=4.0, kp_scale=1e9)
    bent = dataclasses.replace(ref, q=ref.q + 0.1)
    assert np.min(gains.kp_stance) * 0.1 > 1e10
    monkeypatch.chdir(tmp_path)
    previous = mujoco.get_mju_user_warning()
    with pytest.raises(SimulationError) as caught:
        simulate_run(sim, bent, gains, assisted=True, settle=0.1)
    assert str(caught.value).startswith("the settling of the first pose diverged at t = 0.001 s")
    assert caught.value.time == pytest.approx(ref.timestep)
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT
    out, err = capfd.readouterr()
    assert "WARNING" not in out + err
    assert mujoco.get_mju_user_warning() is previous


def test_the_command_refuses_a_kp_scale_above_its_bound_before_any_work(tmp_path):
    (tmp_path / "toe.yaml").write_text(TOE, encoding="utf-8")
    (tmp_path / "transmission.yaml").write_text(ALL_DRIVES, encoding="utf-8")
    out = tmp_path / "out"
    assert_refused(
        [
            "simulate",
            "--toe",
            str(tmp_path / "toe.yaml"),
            "--transmission",
            str(tmp_path / "transmission.yaml"),
            "-o",
            str(out),
            "--kp-scale",
            "1e9",
        ],
        watch=[tmp_path],
        names=["--kp-scale 1e+09", "--bandwidth 4 Hz", "at most 625"],
    )


def test_the_summary_says_in_how_many_steps_the_drives_saturate(tmp_path):
    write_design(tmp_path, {"stiffness": "0.7"})
    files = {"toe": tmp_path / "toe.yaml", "transmission": tmp_path / "transmission.yaml"}
    report = simulate_walk(
        **files, gait=tmp_path / "gait.yaml", options=SimulateOptions(kp_scale=30, plots=False)
    )
    peak = report.sim.model.actuator_forcerange[:, 1]
    lines = report.summary().splitlines()
    for run in (report.assisted, report.free):
        # counted from the recorded torques: a step with any drive at its peak
        clipped = int(np.any(np.abs(run.tau) >= peak - 1e-9, axis=1).sum())
        assert clipped > 0  # a 22 Hz loop on this walk saturates
        text = f"drives at their peak torque in {clipped} of {len(run)} steps"
        assert sum(text in line for line in lines) == 1
