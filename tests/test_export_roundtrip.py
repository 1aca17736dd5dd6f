"""Exports proved by MuJoCo: simulate the exported model, identify it again with toeid.

Toe: release → decay fit (and a filmed release → ``toeid video``) gives back toe.yaml's
ωn and ζ. Transmission: a torque-driven joint logged as a bench log → ``toeid bench-fit``
gives back J, C, B. Whole robot: ``mj_inverse`` along a planned walk with toeid's contact
wrenches gives ``toeid predict``'s torques.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pandas as pd
import pytest
from export_files import KNEE, OMEGA_N, TOE_J, ZETA, write_toe, write_transmission
from typer.testing import CliRunner

from toeid.export import build_mjcf, plan_export
from toeid.export.film import render_toe_clip
from toeid.export.replay import replay_inverse
from toeid.export.roundtrip import (
    chirp_sine_torque,
    drive_joint,
    release_toe,
)
from toeid.params import read_toe_file, read_transmission_file
from toeid.vibration import identify_toe
from toeid_cli.main import app


@pytest.fixture(scope="module")
def export(tmp_path_factory):
    folder = tmp_path_factory.mktemp("export")
    toe = write_toe(folder)
    tr = write_transmission(folder, {"knee": KNEE, "hip_pitch": {**KNEE, "coulomb": 1.5}})
    plan = plan_export(transmission=tr, toe=toe)
    return {"dir": folder, "plan": plan, "xml": build_mjcf(plan), "toe": toe, "tr": tr}


@pytest.mark.parametrize("integrator", ["RK4", "implicit"])
def test_released_toe_decays_with_toe_yamls_omega_n_and_zeta(export, integrator):
    rec = release_toe(export["xml"], "r_toe", integrator=integrator)
    assert rec.inertia == pytest.approx(TOE_J, rel=1e-12)  # the model's link is the file's J
    fit = identify_toe(rec.t, rec.angle, inertia=TOE_J)
    toe = read_toe_file(export["toe"]).toe_joint
    assert toe.natural_frequency == OMEGA_N and toe.damping_ratio == ZETA
    assert fit.omega_n == pytest.approx(toe.natural_frequency, rel=5e-4)
    assert fit.zeta == pytest.approx(toe.damping_ratio, rel=5e-3)


def _gl_available():
    try:
        m = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
        mujoco.Renderer(m, 8, 8).close()
    except Exception:  # any backend failure means: no offscreen GL here
        return False
    return True


@pytest.mark.skipif(not _gl_available(), reason="no OpenGL backend (MUJOCO_GL=egl|osmesa)")
def test_filmed_release_gives_the_toe_back_through_toeid_video(export):
    # clip → toe.yaml → model → simulation → clip → toe.yaml
    rec = release_toe(export["xml"], "r_toe", duration=3.0)
    clip = export["dir"] / "release.mp4"
    info = render_toe_clip(export["xml"], rec, clip)
    assert info["frames"] == 720
    out = export["dir"] / "toe_again.yaml"
    result = CliRunner().invoke(
        app, ["video", str(clip), "--inertia", str(TOE_J), "--marker", "light", "-o", str(out)]
    )
    assert result.exit_code == 0, result.output
    again = read_toe_file(out).toe_joint
    assert again.natural_frequency == pytest.approx(OMEGA_N, rel=5e-4)
    assert again.damping_ratio == pytest.approx(ZETA, rel=5e-3)


def _bench_fit(record, ki, folder, name):
    log = folder / f"{name}.csv"
    pd.DataFrame(
        {"t_s": record.t, "angle_rad": record.angle, "current_A": record.torque / ki}
    ).to_csv(log, index=False)
    out = folder / f"{name}.yaml"
    result = CliRunner().invoke(
        app,
        [
            "bench-fit",
            str(log),
            "--ki",
            str(ki),
            "--joint",
            "knee",
            "-o",
            str(out),
            "--no-sensitivity",
        ],
    )
    assert result.exit_code == 0, result.output
    return read_transmission_file(out).joints["knee"]


def test_bench_fit_of_the_simulated_drive_gives_back_j_c_b_within_1_percent(export):
    ki = KNEE["torque_constant"]
    rec = drive_joint(export["xml"], "r_knee", chirp_sine_torque(120.0))
    assert rec.link_inertia < 1e-8 * rec.armature  # the links' own inertia is removed
    fit = _bench_fit(rec, ki, export["dir"], "knee")
    assert fit.inertia == pytest.approx(KNEE["inertia"], rel=0.01)
    assert fit.viscous == pytest.approx(KNEE["viscous"], rel=0.01)
    assert fit.coulomb == pytest.approx(KNEE["coulomb"], rel=0.01)
    # With the export's friction time constant, MuJoCo's friction loss is exactly
    # −Ki·B·sgn(θ̇) once the joint slides faster than 0.05 rad/s.
    sliding = np.abs(rec.velocity) > 0.05
    np.testing.assert_allclose(
        rec.friction[sliding], -ki * KNEE["coulomb"] * np.sign(rec.velocity[sliding]), atol=1e-9
    )


def test_mujocos_default_friction_time_constant_would_bias_the_bench_fit(export):
    # Why the export sets solreffriction: with MuJoCo's default (0.02 s) the soft Coulomb
    # constraint is not saturated at low speed and B comes back more than 1 % low.
    ki = KNEE["torque_constant"]
    rec = drive_joint(
        export["xml"], "r_knee", chirp_sine_torque(120.0), solver={"solref_friction": (0.02, 1.0)}
    )
    fit = _bench_fit(rec, ki, export["dir"], "knee_default")
    assert fit.coulomb < 0.99 * KNEE["coulomb"]


@pytest.fixture(scope="module")
def walk(export):
    from toeid.dynamics import Trajectory, predict
    from toeid.gait import plan_walk, read_gait_file

    robot = export["plan"].robot
    gait = dataclasses.replace(
        read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3, dt=0.01
    )
    traj = Trajectory.from_gait(plan_walk(robot, gait))
    tfile = read_transmission_file(export["tr"])
    return traj, predict(robot, traj, transmission=tfile, ds_split="qp")


def test_mj_inverse_of_the_exported_robot_replays_toeid_predict(export, walk):
    from toeid.dynamics import robot_dynamics

    robot = export["plan"].robot
    traj, pred = walk
    frames = {
        p.name: p.frame
        for foot in robot_dynamics(robot).feet.values()
        for patches in foot.states.values()
        for p in patches
    }
    rep = replay_inverse(export["xml"], robot, traj, pred.multibody.patch_wrench, frames)
    scale = np.abs(pred.tau).max()
    assert np.abs(pred.tau_transmission).max() > 50.0  # the transmission is in play
    np.testing.assert_allclose(rep.tau, pred.tau, rtol=0, atol=1e-6 * scale)
    assert np.abs(rep.base).max() < 1e-6 * scale
    # The toes: MuJoCo's own spring and damper give toeid's −K(q − q0) − C·q̇ ...
    np.testing.assert_allclose(rep.toe_passive, pred.toe_torque, rtol=1e-12, atol=1e-15)
    # ... and the toe rows balance up to the Eq. 9 residual of a swinging toe.
    assert np.all(np.abs(rep.toe_net).max(axis=1) <= pred.multibody.residual + 1e-6 * scale)
