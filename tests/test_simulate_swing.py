"""The swinging toe on kinematically driven legs: MuJoCo's multibody dynamics against Eq. 9.

The pelvis and every leg joint follow the plan exactly (their qpos, qvel and qacc are
prescribed at each 1 ms sample); only the toe moves on its own. Its acceleration is
MuJoCo's: the toe's row of ``mj_inverse`` is linear in the toe's acceleration and must
vanish (the toe has no actuator), and the toe is integrated with RK4 from the planned
state at the moment it leaves the ground. Constraints are off: a swinging foot touches
nothing. This is the full 3-D multibody equation of the toe; Eq. 9 is its sagittal form.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from test_sweep_design import write_design

from toeid.dynamics import PredictOptions, run_prediction
from toeid.export import plan_export
from toeid.export.replay import mujoco_state
from toeid.simulate import build_sim_model


class Swing:
    """The prescribed walk at its 1 ms samples, and the toe integrated on it."""

    def __init__(self, folder):
        write_design(folder, {"stiffness": "0.7"})
        plan = plan_export(transmission=folder / "transmission.yaml", toe=folder / "toe.yaml")
        self.sim = build_sim_model(plan)
        report = run_prediction(
            gait_file=folder / "gait.yaml",
            toe=plan.toe_file,
            transmission=plan.transmission_file,
            options=PredictOptions(dt=0.001),
        )
        self.traj, robot = report.trajectory, report.robot
        self.m = self.sim.model
        self.m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
        self.d = mujoco.MjData(self.m)
        states = [
            mujoco_state(self.m, robot, q, v, a)
            for q, v, a in zip(self.traj.q, self.traj.v, self.traj.a, strict=True)
        ]
        self.qpos, self.qvel, self.qacc = (np.array(x) for x in zip(*states, strict=True))
        self.dt = float(self.traj.t[1] - self.traj.t[0])

    def prescribe(self, i, frac=0.0):
        """The planned state between samples i and i + 1 (linear), into ``self.d``."""
        j = min(i + 1, len(self.qpos) - 1)
        d = self.d
        d.qpos[:] = self.qpos[i] * (1 - frac) + self.qpos[j] * frac
        d.qpos[3:7] /= np.linalg.norm(d.qpos[3:7])
        d.qvel[:] = self.qvel[i] * (1 - frac) + self.qvel[j] * frac
        d.qacc[:] = self.qacc[i] * (1 - frac) + self.qacc[j] * frac

    def toe_acceleration(self, k, angle, rate, i, frac=0.0):
        """The toe's acceleration that zeroes its own row of the inverse dynamics."""
        qa, va = self.sim.toe_qadr[k], self.sim.toe_vadr[k]
        self.prescribe(i, frac)
        self.d.qpos[qa], self.d.qvel[va] = angle, rate
        rows = []
        for acc in (0.0, 1.0):
            self.d.qacc[va] = acc
            mujoco.mj_inverse(self.m, self.d)
            rows.append(self.d.qfrc_inverse[va])
        return -rows[0] / (rows[1] - rows[0])

    def swing(self, k):
        """First free swing of toe k: sample range and the toe's (angle, rate, acc) (S, 3)."""
        side = self.sim.plan.robot.toe_joints[k][0]
        free = (np.asarray(self.traj.contact[side]) == "swing") & (
            np.asarray(self.traj.toe_state[side]) == "free"
        )
        edges = np.flatnonzero(np.diff(np.r_[0, free.astype(int), 0]))
        a, b = int(edges[0]), int(edges[1])
        x = np.array([self.qpos[a, self.sim.toe_qadr[k]], self.qvel[a, self.sim.toe_vadr[k]]])
        out = np.zeros((b - a, 3))
        h = self.dt

        def f(i, frac, s):
            return np.array([s[1], self.toe_acceleration(k, s[0], s[1], i, frac)])

        for n, i in enumerate(range(a, b)):
            k1 = f(i, 0.0, x)
            out[n] = x[0], x[1], k1[1]
            k2 = f(i, 0.5, x + h / 2 * k1)
            k3 = f(i, 0.5, x + h / 2 * k2)
            k4 = f(i, 1.0, x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return a, b, out


@pytest.fixture(scope="module")
def swing(tmp_path_factory):
    return Swing(tmp_path_factory.mktemp("swing"))


def test_the_toe_of_kinematically_driven_legs_follows_eq9_to_a_thousandth_of_a_degree(swing):
    for k in range(2):
        a, b, toe = swing.swing(k)
        planned = swing.qpos[a:b, swing.sim.toe_qadr[k]]
        assert np.degrees(np.ptp(planned)) > 2.0  # the toe does swing
        diff = np.degrees(np.abs(toe[:, 0] - planned))
        assert diff.max() < 1e-3, f"toe {k}: {diff.max():.2e} deg from Eq. 9"


def _leg_torques_and_toe_wrench(swing, k, a, b, toe):
    """Per sample: MuJoCo's inverse-dynamics torque of the swing leg's joints, and the
    torque each of them needs to carry the toe link by Newton–Euler on its kinematics."""
    sim, m, d = swing.sim, swing.m, swing.d
    joint = sim.plan.robot.toe_joints[k]
    legs = [j for j in sim.actuated if j[0] == joint[0]]
    dofs = [m.joint(j).dofadr[0] for j in legs]
    jids = [m.joint(j).id for j in legs]
    body = m.joint(joint).bodyid[0]
    qa, va = sim.toe_qadr[k], sim.toe_vadr[k]
    s = b - a
    tau, com, rot = np.zeros((s, len(legs))), np.zeros((s, 3)), np.zeros((s, 3, 3))
    axis, anchor = np.zeros((s, len(legs), 3)), np.zeros((s, len(legs), 3))
    for n, i in enumerate(range(a, b)):
        swing.prescribe(i)
        d.qpos[qa], d.qvel[va], d.qacc[va] = toe[n]
        mujoco.mj_inverse(m, d)
        tau[n] = d.qfrc_inverse[dofs]
        com[n], rot[n] = d.xipos[body], d.ximat[body].reshape(3, 3)
        axis[n], anchor[n] = d.xaxis[jids], d.xanchor[jids]
    # Newton–Euler of the toe link from its positions and orientations alone
    h = swing.dt
    acc = np.gradient(np.gradient(com, h, axis=0), h, axis=0)
    rdot = np.gradient(rot, h, axis=0)
    skew = np.einsum("nij,nkj->nik", rdot, rot)  # Ṙ·Rᵀ = [ω]×
    omega = np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=1)
    alpha = np.gradient(omega, h, axis=0)
    inertia = np.einsum("nij,j,nkj->nik", rot, m.body_inertia[body], rot)
    force = m.body_mass[body] * (acc - m.opt.gravity)
    moment = np.einsum("nij,nj->ni", inertia, alpha) + np.cross(
        omega, np.einsum("nij,nj->ni", inertia, omega)
    )
    lever = com[:, None, :] - anchor
    carried = np.einsum(
        "nji,nji->nj", axis, np.cross(lever, force[:, None, :]) + moment[:, None, :]
    )
    return tau, carried


def test_the_toes_reaction_changes_the_swing_legs_torques_by_the_toe_links_newton_euler(swing):
    """Moving toe − toe held at its rest angle: MuJoCo's Δτ against Newton–Euler's."""
    robot = swing.sim.plan.robot
    k = 0
    a, b, toe = swing.swing(k)
    held = np.zeros_like(toe)
    held[:, 0] = robot.toe_rest_angle
    tau_free, carry_free = _leg_torques_and_toe_wrench(swing, k, a, b, toe)
    tau_held, carry_held = _leg_torques_and_toe_wrench(swing, k, a, b, held)
    inner = slice(2, -2)  # the finite differences are one-sided at the ends
    change = (tau_free - tau_held)[inner]
    expected = (carry_free - carry_held)[inner]
    scale = np.abs(expected).max(axis=0)
    assert scale.max() > 0.05  # N·m: the reaction is there to be measured
    # Two central differences over 1 ms of a toe ringing at ωn ≈ 60 rad/s are off by
    # about (2·ωn·h)²/6 ≈ 0.24 % of the amplitude; 1 % leaves room for the landing's bend
    # and still fails a missing or mis-signed term, which is off by its whole size.
    np.testing.assert_allclose(change, expected, atol=0.01 * scale.max())
