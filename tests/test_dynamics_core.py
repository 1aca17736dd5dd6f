"""The shared pieces of the Eq. 11 core: wrench formulas, the prepared model, the rigid pivot."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from toeid.dynamics.contacts import ContactPatch, wrench_basis
from toeid.dynamics.robot_contacts import robot_dynamics
from toeid.dynamics.wrench import ground_axes, patch_violations, resultant, zmp_of
from toeid.errors import ParameterError
from toeid.robot.params import ToeSpring

finite = st.floats(-1.0, 1.0, allow_nan=False)


@given(
    px=finite,
    py=finite,
    fx=st.floats(-50.0, 50.0),
    fy=st.floats(-50.0, 50.0),
    fz=st.floats(10.0, 900.0),
    ox=finite,
    oy=finite,
)
def test_zmp_of_a_force_through_a_ground_point_is_that_point_from_any_frame(
    px, py, fx, fy, fz, ox, oy
):
    # The same force expressed at another origin carries the transport moment (o − p)×F;
    # the ZMP of the resultant must not depend on where the wrench was written down.
    force = np.array([[fx, fy, fz]])
    p = np.array([[px, py, 0.0]])
    o = np.array([[ox, oy, 0.3]])
    moment_at_o = np.cross(p - o, force)
    total_f, total_m = resultant([o], [np.hstack((force, moment_at_o))], 1)
    np.testing.assert_allclose(total_m, np.cross(p, force), atol=1e-9)
    np.testing.assert_allclose(zmp_of(total_f, total_m, 0.0, 1e-6), p[:, :2], atol=1e-12)


def test_zmp_of_an_unloaded_resultant_is_nan_and_a_raised_ground_shifts_it():
    force = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 100.0]])
    moment = np.zeros((2, 3))
    z = zmp_of(force, moment, 0.05, 1e-6)
    assert np.isnan(z[0]).all()
    # a horizontal force through the origin meets a plane 5 cm up 5 mm ahead: h·Fx/Fz
    assert z[1, 0] == pytest.approx(0.05 * 10.0 / 100.0)


@given(yaw=st.floats(-np.pi, np.pi), pitch=st.floats(-1.2, 1.2))
def test_ground_axes_are_a_right_handed_frame_with_x_along_the_patch(yaw, pitch):
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    rot = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array(
        [[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]
    )
    axes = ground_axes(rot[None])[0]
    np.testing.assert_allclose(axes.T @ axes, np.eye(3), atol=1e-12)
    assert np.linalg.det(axes) == pytest.approx(1.0)
    np.testing.assert_allclose(axes[:, 2], [0, 0, 1])
    np.testing.assert_allclose(axes[:2, 0], [cy, sy], atol=1e-12)


def test_patch_checks_flag_exactly_the_pull_the_slip_and_the_cop_beyond_the_edge():
    sole = ContactPatch("s", "f", "surface", (-0.1, 0.08), (-0.08, 0.08))
    rot = np.broadcast_to(np.eye(3), (5, 3, 3))
    fz = 500.0
    wrench = np.array(
        [
            [0, 0, fz, 0, 0, 0],  # centred
            [0, 0, -1.0, 0, 0, 0],  # pulls
            [0.61 * fz, 0, fz, 0, 0, 0],  # outside μ = 0.6
            [0, 0, fz, 0, -0.081 * fz, 0],  # CoP 81 mm ahead: beyond the 80 mm edge
            [0, 0, fz, 0, -0.079 * fz, 0],  # 79 mm: inside
        ],
        dtype=float,
    )
    pull, cop, slip = patch_violations(
        sole, rot, wrench, friction=0.6, force_tol=1e-3, cop_tol=1e-6
    )
    assert pull.tolist() == [False, True, False, False, False]
    assert slip.tolist() == [False, False, True, False, False]
    assert cop.tolist() == [False, False, False, True, False]


def test_line_basis_carries_no_moment_about_its_line():
    rot = np.eye(3)[None]
    basis = wrench_basis("line", rot)[0]
    assert basis.shape == (6, 5)
    # no combination of the unknowns gives a moment about the line (local y)
    np.testing.assert_allclose(rot[0][:, 1] @ basis[3:], 0.0)
    assert wrench_basis("point", rot)[0][:, 0].tolist() == [0, 0, 1, 0, 0, 0]


def test_the_prepared_model_is_frozen_and_with_passive_changes_only_the_springs(robot):
    model = robot_dynamics(robot)
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.ds_split = "qp"  # type: ignore[misc]
    stiff = model.with_passive({j: ToeSpring(10.0, 0.0, 0.0) for j in robot.toe_joints})
    q = np.tile(robot.standing(), (2, 1))
    q[:, stiff.passive_q] = 0.1
    v = np.zeros((2, robot.model.nv))
    np.testing.assert_allclose(stiff.passive_torque(q, v), -1.0)
    assert stiff.frame_ids == model.frame_ids and stiff.act_v.tolist() == model.act_v.tolist()
    with pytest.raises(ParameterError, match="ds_split 'x' is not one of"):
        dataclasses.replace(model, ds_split="x")


def test_a_rigid_foot_pivoting_elsewhere_puts_its_heel_off_cop_on_the_new_pivot(rigid):
    # The rigid foot's sole-tip line carries no moment about itself, so in heel-off its
    # centre of pressure must sit on the line wherever that line is put.
    from toeid.dynamics.prediction import predict
    from toeid.dynamics.rigid import with_heel_off_pivot
    from toeid.dynamics.trajectory import Trajectory
    from toeid.gait import plan_walk, read_gait_file
    from toeid.robot import frame_poses

    moved = with_heel_off_pivot(rigid, 0.11)
    assert moved.foot.ankle_to_tip == pytest.approx(0.11)
    assert rigid.foot.ankle_to_tip == pytest.approx(0.15)
    assert not rigid.model.existFrame("r_heel_off_pivot")  # the original is untouched
    gait = dataclasses.replace(
        read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3, dt=0.01
    )
    walk = Trajectory.from_gait(plan_walk(moved, gait))
    pred = predict(moved, walk)
    on = (walk.contact["r"] == "tip") & (walk.phase == "DS_toe_sole")
    assert on.sum() > 5
    frame = moved.frames["r"]["tip"]
    pivot_x = frame_poses(moved, walk.q[on], [frame])[frame][0][:, 0]
    cop_x = pred.multibody.foot_wrench["r"][on, 3]
    np.testing.assert_allclose(cop_x, pivot_x, atol=1e-9)
    # the new pivot lies 0.11 m ahead of the ankle and L_an below it, in the foot frame
    import pinocchio as pin

    data = moved.model.createData()
    pin.framesForwardKinematics(moved.model, data, moved.standing())
    ankle = data.oMf[moved.model.getFrameId(moved.frames["r"]["ankle"])]
    tip = data.oMf[moved.model.getFrameId(frame)]
    np.testing.assert_allclose(
        ankle.actInv(tip).translation, [0.11, 0.0, -moved.foot.ankle_height], atol=1e-9
    )


def test_energy_balance_closes_on_a_planned_walk_and_not_on_inconsistent_rates(robot):
    from toeid.dynamics.balance import energy_balance
    from toeid.dynamics.prediction import predict
    from toeid.dynamics.trajectory import Trajectory
    from toeid.gait import plan_walk, read_gait_file

    gait = dataclasses.replace(
        read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3, dt=0.005
    )
    walk = Trajectory.from_gait(plan_walk(robot, gait))
    good = energy_balance(robot, walk, predict(robot, walk))
    assert good.closes and good.to_dict()["residual_max"] < good.tolerance / 5
    # accelerations 10 % too large no longer belong to the angles: work ≠ ΔKE + ΔPE
    bad_walk = dataclasses.replace(walk, a=1.1 * walk.a)
    bad = energy_balance(robot, bad_walk, predict(robot, bad_walk))
    assert not bad.closes


def test_csv_writer_reads_back_every_float_exactly(tmp_path):
    import pandas as pd

    from toeid.dynamics.writer import write_csv

    rng = np.random.default_rng(7)
    values = rng.normal(size=500) * 10.0 ** rng.integers(-12, 12, size=500)
    values[[3, 9]] = np.nan
    frame = pd.DataFrame(
        {
            "t_s": np.arange(500) * 1e-3,
            "x": values,
            "flag": values > 0,
            "label": np.where(values > 0, "sole", "swing"),
        }
    )
    write_csv(frame, tmp_path / "a.csv")
    back = pd.read_csv(tmp_path / "a.csv")
    assert list(back.columns) == ["t_s", "x", "flag", "label"]
    np.testing.assert_array_equal(back["x"].to_numpy(), values)  # NaN == NaN here
    np.testing.assert_array_equal(back["t_s"].to_numpy(), frame["t_s"].to_numpy())
    assert back["flag"].tolist() == frame["flag"].tolist()
    assert (tmp_path / "a.csv").read_text().splitlines()[0] == "t_s,x,flag,label"
