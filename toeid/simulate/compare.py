"""A simulated walk against its plan and prediction, per phase.

Phases of a sample (from the plan's contact labels): ``DS`` (both feet flat or on the
heel), ``heel_off`` (a foot on its toe: the trailing foot's heel-off), ``SS`` (one foot in
the air). A joint's ``SS`` splits into ``SS_stance`` and ``SS_swing`` by its leg. All
measures are taken on the simulation's own 1 ms grid, with the plan and the prediction
interpolated onto it, over the time the run lasted (a free run that fell is compared up
to its fall).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.energy import sample_weights
from toeid.simulate.model import SimModel
from toeid.simulate.reference import Reference, interpolate_columns
from toeid.simulate.rollout import LOADED_SHARE, Run

if TYPE_CHECKING:
    from toeid.dynamics.prediction import Prediction
    from toeid.dynamics.trajectory import Trajectory

__all__ = ["JOINT_PHASES", "SAMPLE_PHASES", "compare_run"]

F64 = NDArray[np.float64]
Mask = NDArray[np.bool_]

SAMPLE_PHASES = ("DS", "heel_off", "SS")
JOINT_PHASES = ("DS", "heel_off", "SS_stance", "SS_swing")
#: The weld's force is also reported averaged over this window [s]: a heel strike against
#: a welded pelvis is an impulse of a few milliseconds, whose peak says little about the
#: help the walk needs.
HELP_WINDOW = 0.05


def _rms(x: F64) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x**2))) if len(x) else None


def _peak(x: F64) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.abs(x).max()) if len(x) else None


def _scaled(value: float | None, factor: float) -> float | None:
    return None if value is None else value * factor


def _sample_masks(contact: Mapping[str, NDArray[np.str_]]) -> dict[str, Mask]:
    down = {s: np.asarray(contact[s]) != "swing" for s in "rl"}
    on_toe = (np.asarray(contact["r"]) == "toe") | (np.asarray(contact["l"]) == "toe")
    both = down["r"] & down["l"]
    return {"DS": both & ~on_toe, "heel_off": both & on_toe, "SS": ~both}


def _joint_masks(sample: dict[str, Mask], own_down: Mask) -> dict[str, Mask]:
    """Per phase, an (S, n) mask: ``own_down`` (S, n) tells stance from swing in SS."""
    ss = sample["SS"][:, None]
    return {
        "DS": np.repeat(sample["DS"][:, None], own_down.shape[1], axis=1),
        "heel_off": np.repeat(sample["heel_off"][:, None], own_down.shape[1], axis=1),
        "SS_stance": ss & own_down,
        "SS_swing": ss & ~own_down,
    }


def _groups(joints: tuple[str, ...]) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for k, j in enumerate(joints):
        out.setdefault(j.split("_", 1)[1], []).append(k)
    return out


def _pct(sim: float, pred: float) -> float | None:
    return 100.0 * (sim - pred) / pred if pred > 0 else None


def compare_run(
    run: Run,
    sim: SimModel,
    ref: Reference,
    traj: Trajectory,
    splits: Mapping[str, Prediction],
    *,
    feedforward_split: str,
    friction: float,
) -> dict[str, Any]:
    """Every comparison of one run (see the module docstring), as plain content.

    Args:
        run: The simulation record.
        sim: The simulation model.
        ref: The reference it followed.
        traj: The planned motion.
        splits: Double-support split (``pinv``, ``zmp``, ``qp``) → the prediction with
            it; the run's foot forces are compared with each.
        feedforward_split: The split whose prediction gave the feedforward.
        friction: Friction coefficient μ of the slip ratio.

    Returns:
        ``toe``, ``tracking``, ``energy``, ``contact``, ``zmp``, ``slip`` and, for the
        assisted run, ``help``.
    """
    s = len(run)
    at = np.minimum(np.arange(s) + 1, len(ref) - 1)  # the reference index of each record
    t = ref.t[at]
    k = ref.sample[at]
    contact = {side: np.asarray(traj.contact[side])[k] for side in "rl"}
    sample = _sample_masks(contact)
    own_down = ref.stance[at]
    joint = _joint_masks(sample, own_down)
    w = sample_weights(t) if s > 1 else np.zeros(s)
    mg = sim.mass * float(np.linalg.norm(sim.model.opt.gravity))
    out: dict[str, Any] = {"duration_s": float(t[-1] - ref.t[0]) if s else 0.0}

    # -- toes: the simulated toe against the plan's (Eq. 9 in swing) ------------------------
    robot = sim.plan.robot
    if robot.toe_joints:
        sim_toe = run.qpos[:, sim.toe_qadr]
        plan_toe = ref.qpos[at][:, sim.toe_qadr]
        toe_down = np.column_stack([contact[j[0]] != "swing" for j in robot.toe_joints])
        diff = np.degrees(sim_toe - plan_toe)
        swing = sample["SS"][:, None] & ~toe_down
        toe: dict[str, Any] = {
            "swing_vs_eq9": {"rms_deg": _rms(diff[swing]), "peak_deg": _peak(diff[swing])},
            "swing_reaction_torque_peak_Nm": _peak(run.toe_passive[swing]),
        }
        for ph in SAMPLE_PHASES:
            sel = sample[ph][:, None] & toe_down
            toe[f"stance_{ph}"] = {"rms_deg": _rms(diff[sel]), "peak_deg": _peak(diff[sel])}
        out["toe"] = toe

    # -- tracking and the PD's share ---------------------------------------------------------
    err = np.degrees(run.qpos[:, sim.qadr] - ref.q[at])
    pd = run.tau - run.tau_ff
    tracking: dict[str, Any] = {}
    for c, name in enumerate(sim.actuated):
        row: dict[str, Any] = {
            "rms_error_deg": _rms(err[:, c]),
            "peak_error_deg": _peak(err[:, c]),
            "pd_share": _share(pd[:, c], run.tau[:, c]),
        }
        for ph in JOINT_PHASES:
            sel = joint[ph][:, c]
            row[ph] = {
                "rms_error_deg": _rms(err[sel, c]),
                "pd_share": _share(pd[sel, c], run.tau[sel, c]),
            }
        tracking[name] = row
    out["tracking"] = tracking

    # -- energy per joint group, simulated against predicted --------------------------------
    p_sim = np.abs(run.tau * run.qvel[:, sim.vadr])
    p_pred = np.abs(ref.tau_ff[at] * ref.qd[at])
    energy: dict[str, Any] = {}
    for group, cols in _groups(sim.actuated).items():
        e_sim = float(w @ p_sim[:, cols].sum(axis=1))
        e_pred = float(w @ p_pred[:, cols].sum(axis=1))
        row = {"simulated": e_sim, "predicted": e_pred, "change_pct": _pct(e_sim, e_pred)}
        for ph in JOINT_PHASES:
            m = joint[ph][:, cols]
            a = float(w @ (p_sim[:, cols] * m).sum(axis=1))
            b = float(w @ (p_pred[:, cols] * m).sum(axis=1))
            row[ph] = {"simulated": a, "predicted": b, "change_pct": _pct(a, b)}
        energy[group] = row
    e_sim, e_pred = float(w @ p_sim.sum(axis=1)), float(w @ p_pred.sum(axis=1))
    energy["total"] = {"simulated": e_sim, "predicted": e_pred, "change_pct": _pct(e_sim, e_pred)}
    out["energy"] = energy

    # -- contact forces and CoP against the prediction's split; ZMP against Eq. 8 ------------
    loaded = LOADED_SHARE * mg
    contacts: dict[str, Any] = {"feedforward_split": feedforward_split}
    for split, pred in splits.items():
        contacts[split] = {
            side: _contact_block(
                run.feet[:, row_i],
                pred.multibody.foot_wrench[side],
                traj.t,
                t,
                sample,
                loaded=loaded,
                mg=mg,
            )
            for row_i, side in enumerate("rl")
        }
    out["contact"] = contacts
    zmp: dict[str, Any] = {}
    if traj.zmp is not None:
        planned = interpolate_columns(traj.t, traj.zmp, t)
        dz = np.linalg.norm(run.zmp - planned, axis=1)
        for ph in SAMPLE_PHASES:
            zmp[ph] = {
                "rms_difference_m": _rms(dz[sample[ph]]),
                "peak_difference_m": _peak(dz[sample[ph]]),
            }
        zmp["all"] = {"rms_difference_m": _rms(dz), "peak_difference_m": _peak(dz)}
    out["zmp"] = zmp

    # -- slip: tangential over normal force against μ ----------------------------------------
    slip: dict[str, Any] = {"friction": friction}
    for row_i, side in enumerate("rl"):
        fz = run.feet[:, row_i, 2]
        ft = np.hypot(run.feet[:, row_i, 0], run.feet[:, row_i, 1])
        on = fz > loaded
        ratio = np.where(on, ft / np.where(on, fz, 1.0), np.nan)
        slip[side] = {
            "peak_ratio": _peak(ratio),
            "peak_ratio_over_mu": _scaled(_peak(ratio), 1 / friction),
            "sliding_samples": int(np.sum(ratio >= 0.99 * friction)),
        }
    out["slip"] = slip

    if run.assisted:
        force = np.linalg.norm(run.help[:, :3], axis=1)
        moment = np.linalg.norm(run.help[:, 3:], axis=1)
        i_peak = int(np.argmax(force)) if s else 0
        width = max(1, round(HELP_WINDOW / ref.timestep))
        mean_force = (
            np.convolve(force, np.ones(width) / width, mode="valid") if s >= width else force
        )
        block = {
            "peak_force_over_mg": float(force.max() / mg) if s else 0.0,
            "peak_force_50ms_over_mg": float(mean_force.max() / mg) if s else 0.0,
            "p95_force_over_mg": float(np.percentile(force, 95) / mg) if s else 0.0,
            "rms_force_over_mg": float(np.sqrt(np.mean(force**2)) / mg) if s else 0.0,
            "peak_force_time_s": float(t[i_peak]) if s else None,
            "peak_moment_Nm": float(moment.max()) if s else 0.0,
            "mean_force_N": run.help[:, :3].mean(axis=0).tolist() if s else [0.0] * 3,
        }
        for ph in SAMPLE_PHASES:
            sel = sample[ph]
            block[ph] = {
                "peak_force_over_mg": _scaled(_peak(force[sel]), 1 / mg),
                "rms_force_over_mg": _scaled(_rms(force[sel]), 1 / mg),
            }
        out["help"] = block
    return out


def _contact_block(
    foot: F64,
    wrench_plan: F64,
    t_plan: F64,
    t: F64,
    sample: dict[str, Mask],
    *,
    loaded: float,
    mg: float,
) -> dict[str, Any]:
    """One foot's simulated normal force and CoP (S, 5) against a split's wrench, per phase."""
    wrench = interpolate_columns(t_plan, wrench_plan, t)
    dfz = foot[:, 2] - wrench[:, 2]
    both = (foot[:, 2] > loaded) & (wrench[:, 2] > loaded)
    cop = np.linalg.norm(foot[:, 3:5] - wrench[:, 3:5], axis=1)
    return {
        ph: {
            "normal_force_rms_difference_mg": _scaled(_rms(dfz[sel]), 1 / mg),
            "normal_force_peak_difference_mg": _scaled(_peak(dfz[sel]), 1 / mg),
            "cop_rms_difference_m": _rms(cop[sel & both]),
        }
        for ph, sel in sample.items()
    }


def _share(pd: F64, total: F64) -> float | None:
    """RMS of the PD's torque over RMS of the whole torque (0: feedforward did it all)."""
    whole = _rms(total)
    part = _rms(pd)
    if whole is None or part is None or whole == 0.0:
        return None
    return part / whole if math.isfinite(part / whole) else None
