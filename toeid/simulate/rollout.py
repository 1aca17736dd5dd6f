"""One forward simulation of the walk: feedforward + PD on every drive, the toes free.

Each step sets every actuator's gains for its leg's planned contact (stance or swing,
:class:`~toeid.simulate.gains.DriveGains`) and its control to
``τ_ff + Kp·q_ref + Kd·q̇_ref``, so the actuator force is
``τ_ff + Kp·(q_ref − q) + Kd·(q̇_ref − q̇)``, clipped by MuJoCo to the peak torque. The
toes get no actuator: spring, damper, contact and inertia move them. In the assisted
run the mocap target follows the planned pelvis pose and the weld's force on the pelvis
is recorded; the free run stops at the first step that meets a fall criterion.

Both runs start from the plan's first pose settled on the floor: ``settle`` seconds of the
first sample's control with the pelvis free, so the soft contacts reach their static
penetration (about half a millimetre on the shipped robot) before the walk starts. The
assisted run's target is the planned pelvis pose shifted by the settled height offset:
a plan that is realisable on this floor then needs no help.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from toeid.simulate.contacts import FOOT_COLUMNS, foot_forces
from toeid.simulate.diverge import DivergenceCheck, mujoco_warnings_logged
from toeid.simulate.fall import Fall, check_fall
from toeid.simulate.gains import DriveGains
from toeid.simulate.model import SimModel
from toeid.simulate.options import FallCriteria
from toeid.simulate.reference import Reference

if TYPE_CHECKING:
    import mujoco

__all__ = ["Run", "simulate_run"]

logger = logging.getLogger(__name__)

F64 = NDArray[np.float64]

#: A foot counts as loaded above this share of the robot's weight.
LOADED_SHARE = 0.02


@dataclass(frozen=True, eq=False)
class Run:
    """What one simulation recorded at every step it made (S ≤ len(reference)).

    Attributes:
        assisted: Whether the pelvis was welded to its plan.
        t: Times (S,) [s].
        qpos: ``qpos`` after each step (S, nq).
        qvel: ``qvel`` after each step (S, nv).
        tau: Actuator force (S, n) [N·m] (after the peak-torque clip).
        tau_ff: The feedforward at each step (S, n) [N·m].
        feet: Floor force and CoP per foot (S, 2, 5), columns :data:`FOOT_COLUMNS`.
        zmp: ZMP of the floor forces (S, 2) [m].
        toe_passive: Spring–damper torque of each toe joint (S, n_toe) [N·m].
        help: The weld's force [N] and moment [N·m] on the pelvis in world axes (S, 6);
            zero in the free run.
        fall: Where the free run fell, or ``None`` (it walked the whole plan).
        clipped: Steps at which some actuator hit its peak torque.
    """

    assisted: bool
    t: F64
    qpos: F64
    qvel: F64
    tau: F64
    tau_ff: F64
    feet: F64
    zmp: F64
    toe_passive: F64
    help: F64
    fall: Fall | None
    clipped: int

    def __len__(self) -> int:
        return len(self.t)

    def columns(self, sim: SimModel) -> dict[str, NDArray[Any]]:
        """The time series as named (S,) columns for ``timeseries_*.csv``."""
        cols: dict[str, Any] = {"t_s": self.t}
        names = ("base_x_m", "base_y_m", "base_z_m", "base_qw", "base_qx", "base_qy", "base_qz")
        for c, name in enumerate(names):
            cols[name] = self.qpos[:, c]
        for k, j in enumerate(sim.actuated):
            cols[f"{j}_q_rad"] = self.qpos[:, sim.qadr[k]]
            cols[f"{j}_qd_rad_s"] = self.qvel[:, sim.vadr[k]]
            cols[f"{j}_tau_Nm"] = self.tau[:, k]
            cols[f"{j}_tau_ff_Nm"] = self.tau_ff[:, k]
        for k, j in enumerate(sim.plan.robot.toe_joints):
            cols[f"{j}_angle_rad"] = self.qpos[:, sim.toe_qadr[k]]
            cols[f"{j}_tau_passive_Nm"] = self.toe_passive[:, k]
        for row, side in enumerate(("r", "l")):
            for c, name in enumerate(FOOT_COLUMNS):
                cols[f"{side}_foot_{name}"] = self.feet[:, row, c]
        cols["zmp_x_m"], cols["zmp_y_m"] = self.zmp[:, 0], self.zmp[:, 1]
        if self.assisted:
            for c, name in enumerate(("fx_N", "fy_N", "fz_N", "mx_Nm", "my_Nm", "mz_Nm")):
                cols[f"help_{name}"] = self.help[:, c]
        return cols


def _weld_wrench(sim: SimModel, d: mujoco.MjData, out: F64) -> F64:
    """The weld's generalized force on the free joint as a world force and moment.

    MuJoCo puts the equality rows first in ``efc_*``, and the weld is the model's only
    equality (checked by :func:`~toeid.simulate.model.build_sim_model`).
    """
    import mujoco

    rows = np.zeros(d.nefc)
    rows[: d.ne] = d.efc_force[: d.ne]
    mujoco.mj_mulJacTVec(sim.model, d, out, rows)
    # free joint: translation dofs in world axes, rotation dofs in the pelvis frame
    rot = np.asarray(d.xmat[sim.root_body]).reshape(3, 3)
    return np.concatenate([out[:3], rot @ out[3:6]])


def _settle(
    sim: SimModel,
    d: mujoco.MjData,
    ref: Reference,
    kp: F64,
    kd: F64,
    ctrl: F64,
    time: float,
    diverged: DivergenceCheck,
) -> F64:
    """Hold the first sample's control with the pelvis free; the settled offset (3,) [m]."""
    import mujoco

    m = sim.model
    d.qpos[:], d.qvel[:] = ref.qpos[0], ref.qvel[0]
    d.eq_active[sim.weld] = False
    mujoco.mj_forward(m, d)
    m.actuator_biasprm[:, 1] = -kp
    m.actuator_biasprm[:, 2] = -kd
    d.ctrl[:] = ctrl
    for k in range(round(time / ref.timestep)):
        mujoco.mj_step(m, d)
        diverged(time=(k + 1) * ref.timestep, run="settling of the first pose")
    d.time = ref.t[0]
    return np.array([0.0, 0.0, float(d.qpos[2] - ref.qpos[0, 2])])


def simulate_run(
    sim: SimModel,
    ref: Reference,
    gains: DriveGains,
    *,
    assisted: bool,
    fall: FallCriteria | None = None,
    phase: NDArray[np.str_] | None = None,
    contact: dict[str, NDArray[np.str_]] | None = None,
    settle: float = 0.5,
) -> Run:
    """Simulate the walk forward from its first planned state.

    Args:
        sim: The simulation model.
        ref: The reference at each step.
        gains: The drives' PD gains.
        assisted: Weld the pelvis to its planned pose (the run always completes).
        fall: Criteria that end a free run (``None``: the defaults).
        phase: The plan's phase label per plan sample, for the fall report.
        contact: The plan's contact label per side and plan sample, for the fall report.
        settle: Time the first pose settles on the floor before the walk [s].

    Returns:
        The record.

    Raises:
        SimulationError: The run diverged (:class:`~toeid.simulate.diverge.DivergenceCheck`).
    """
    with mujoco_warnings_logged():
        return _simulate(sim, ref, gains, assisted, fall, phase, contact, settle)


def _simulate(
    sim: SimModel,
    ref: Reference,
    gains: DriveGains,
    assisted: bool,
    fall: FallCriteria | None,
    phase: NDArray[np.str_] | None,
    contact: dict[str, NDArray[np.str_]] | None,
    settle: float,
) -> Run:
    import mujoco

    criteria = fall or FallCriteria()
    m = sim.model
    d = mujoco.MjData(m)
    n, nu = len(ref), m.nu
    qpos, qvel = np.zeros((n, m.nq)), np.zeros((n, m.nv))
    tau = np.zeros((n, nu))
    feet = np.zeros((n, 2, 5))
    zmp = np.zeros((n, 2))
    toes = np.zeros((n, len(sim.toe_vadr)))
    help_ = np.zeros((n, 6))
    gen = np.zeros(m.nv)
    kp = np.where(ref.stance, gains.kp_stance, gains.kp_swing)
    kd = np.where(ref.stance, gains.kd_stance, gains.kd_swing)
    ctrl = ref.tau_ff + kp * ref.q + kd * ref.qd
    bias = np.stack([-kp, -kd], axis=-1)  # (S, n, 2): biasprm[1:3] of every actuator
    peak = np.where(m.actuator_forcelimited.astype(bool), m.actuator_forcerange[:, 1], np.inf)
    loaded = LOADED_SHARE * sim.mass * float(np.linalg.norm(m.opt.gravity))
    fix = (
        f"lower kp_scale={gains.kp_scale:g} or bandwidth={gains.bandwidth:g} (the PD's gains), "
        "or check the robot file's masses and torque limits"
    )
    diverged = DivergenceCheck(m, d, fix=fix)
    offset = _settle(sim, d, ref, kp[0], kd[0], ctrl[0], settle, diverged)
    shift = np.pad(offset, (0, m.nq - 3))
    d.eq_active[sim.weld] = assisted
    d.mocap_quat[0] = ref.qpos[0, 3:7]
    fell: Fall | None = None
    last = n
    which = "assisted run" if assisted else "free run"
    for i in range(n):
        m.actuator_biasprm[:, 1:3] = bias[i]
        d.ctrl[:] = ctrl[i]
        if assisted:
            d.mocap_pos[0], d.mocap_quat[0] = ref.qpos[i, :3] + offset, ref.qpos[i, 3:7]
        mujoco.mj_step(m, d)
        diverged(time=float(ref.t[i] + ref.timestep), run=which)
        qpos[i], qvel[i] = d.qpos, d.qvel
        tau[i] = d.actuator_force
        feet[i], zmp[i] = foot_forces(sim, d)
        toes[i] = d.qfrc_passive[sim.toe_vadr]
        if assisted:
            help_[i] = _weld_wrench(sim, d, gen)
            continue
        j = min(i + 1, n - 1)  # the state after the step belongs to the next time
        hit = check_fall(qpos[i] - shift, ref.qpos[j], criteria)
        if hit is not None:
            reason, err_deg, horizontal, lean = hit
            k = int(ref.sample[j])
            fell = Fall(
                time=float(ref.t[j]),
                reason=reason,
                base_height=float(qpos[i, 2]),
                planned_height=float(ref.qpos[j, 2]),
                tilt_deg=err_deg,
                horizontal=horizontal,
                lean=lean,
                planned_contact={} if contact is None else {s: str(contact[s][k]) for s in "rl"},
                loaded_feet=tuple(s for r, s in enumerate("rl") if feet[i, r, 2] > loaded),
                phase="" if phase is None else str(phase[k]),
            )
            last = i + 1
            break
    t = ref.t[:last] + ref.timestep
    clipped = int(np.any(np.abs(tau[:last]) >= peak - 1e-9, axis=1).sum())
    m.actuator_biasprm[:, 1:3] = 0.0
    if fell is not None:
        logger.info("%s", fell.summary())
    return Run(
        assisted=assisted,
        t=t,
        qpos=qpos[:last],
        qvel=qvel[:last],
        tau=tau[:last],
        tau_ff=ref.tau_ff[:last],
        feet=feet[:last],
        zmp=zmp[:last],
        toe_passive=toes[:last],
        help=help_[:last],
        fall=fell,
        clipped=clipped,
    )
