"""Joint torque, power and energy of a trajectory: multibody + transmission (§5, Eq. 10–12)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.energy import PHASES, phase_masks, sample_weights
from toeid.dynamics.model import ContactModel
from toeid.dynamics.multibody import MultibodySolution, solve_trajectory
from toeid.dynamics.robot_contacts import robot_dynamics
from toeid.dynamics.trajectory import Trajectory
from toeid.dynamics.transmission import map_transmission, transmission_torques
from toeid.params.transmission import JointTransmission, TransmissionFile

if TYPE_CHECKING:
    import pandas as pd

    from toeid.robot import Robot

__all__ = ["MultibodySolution", "Prediction", "predict", "solve_trajectory"]

F64 = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Prediction:
    """Torque, power and energy of a gait, per joint and phase (paper Figs. 13–14).

    Attributes:
        robot: Robot name.
        rigid_feet: Whether the feet were rigid.
        toe: Passive toe K [N·m/rad], C [N·m·s/rad], q0 [rad] (empty for rigid feet).
        ds_split: Double-support split used.
        joints: Actuated joint names (columns).
        t: Time (N,) [s].
        contact: ``r``/``l`` → (N,) contact labels.
        phase: (N,) phase labels.
        qd: Joint rates (N, n) [rad/s].
        qdd: Joint accelerations (N, n) [rad/s²].
        tau_multibody: Multibody torques (N, n) [N·m].
        tau_transmission: Transmission torques (N, n) [N·m].
        toe_angle: Toe angles (N, n_p) [rad]; toe_torque the spring–damper torque [N·m].
        multibody: The full Eq. 11 solution (wrenches, ZMP, flags).
        zmp_kinematics: Eq. 8 ZMP from the planner (N, 2) [m], if known.
        stability_margin: ZMP margin inside the support polygon (N,) [m], if known.
        limits: Joint → (peak torque [N·m], max speed [rad/s]).
        transmission_joints: Joint → whether a transmission entry applied.
        source: Provenance of the motion and the parameter files.
    """

    robot: str
    rigid_feet: bool
    toe: dict[str, float]
    ds_split: str
    joints: tuple[str, ...]
    t: F64
    contact: dict[str, NDArray[np.str_]]
    phase: NDArray[np.str_]
    qd: F64
    qdd: F64
    tau_multibody: F64
    tau_transmission: F64
    toe_joints: tuple[str, ...]
    toe_angle: F64
    toe_torque: F64
    multibody: MultibodySolution
    zmp_kinematics: F64 | None
    stability_margin: F64 | None
    limits: dict[str, tuple[float, float]]
    transmission_joints: dict[str, bool]
    source: dict[str, Any] = field(default_factory=dict)

    @property
    def tau(self) -> F64:
        """Total joint torques (N, n) [N·m] = multibody + transmission (§5.2)."""
        return self.tau_multibody + self.tau_transmission

    @property
    def power(self) -> F64:
        """Joint powers P = τ·θ̇ (N, n) [W]."""
        return self.tau * self.qd

    def joint_table(self, mask: NDArray[np.bool_] | None = None) -> dict[str, dict[str, float]]:
        """Per joint: peak torque [N·m], peak power [W], energy measures [J], peak speed.

        Args:
            mask: Optional (N,) sample selection (e.g. the heel-off phase).

        Returns:
            Joint → measures.
        """
        sel = np.ones(len(self.t), dtype=bool) if mask is None else mask
        w = sample_weights(self.t) * sel
        tau, power = self.tau, self.power
        out: dict[str, dict[str, float]] = {}
        for k, joint in enumerate(self.joints):
            p = power[:, k]
            out[joint] = {
                "peak_torque": _peak(tau[sel, k]),
                "peak_torque_multibody": _peak(self.tau_multibody[sel, k]),
                "peak_torque_transmission": _peak(self.tau_transmission[sel, k]),
                "peak_power": _peak(p[sel]),
                "peak_speed": _peak(self.qd[sel, k]),
                "energy": float(w @ np.abs(p)),
                # ∫|τ_part·θ̇| dt of each part alone (they need not add up to energy)
                "energy_multibody": float(w @ np.abs(self.tau_multibody[:, k] * self.qd[:, k])),
                "energy_transmission": float(
                    w @ np.abs(self.tau_transmission[:, k] * self.qd[:, k])
                ),
                "positive_work": float(w @ np.maximum(p, 0.0)),
                "net_work": float(w @ p),
            }
        return out

    def phase_energy(self) -> dict[str, dict[str, float]]:
        """Energy ∫|P| dt [J] per joint and phase (``DS``, ``SS_stance``, ``SS_swing``)."""
        w = sample_weights(self.t)
        masks = phase_masks(self.contact, self.joints)
        power = np.abs(self.power)
        return {
            joint: {ph: float((w * masks[ph][:, k]) @ power[:, k]) for ph in PHASES}
            for k, joint in enumerate(self.joints)
        }

    def totals(self) -> dict[str, float]:
        """Whole-robot energy [J]: ∫|P|, positive, net, bus; by phase; each part's ∫|P_part|.

        ``energy_multibody`` and ``energy_transmission`` are each their own ∫|τ_part·θ̇| dt
        (summed over joints): where the parts' powers have opposite signs they add up to
        more than ``energy``. The phase energies do add up to ``energy``.
        """
        w = sample_weights(self.t)
        power = self.power
        total = power.sum(axis=1)
        phases = self.phase_energy()
        out = {
            "energy": float(w @ np.abs(power).sum(axis=1)),
            "energy_multibody": float(w @ np.abs(self.tau_multibody * self.qd).sum(axis=1)),
            "energy_transmission": float(w @ np.abs(self.tau_transmission * self.qd).sum(axis=1)),
            "positive_work": float(w @ np.maximum(power, 0.0).sum(axis=1)),
            "net_work": float(w @ total),
            "bus_energy_regenerative": float(w @ np.maximum(total, 0.0)),
        }
        for ph in PHASES:
            out[f"energy_{ph}"] = float(sum(v[ph] for v in phases.values()))
        return out

    def violations(self) -> list[dict[str, Any]]:
        """Actuator limit violations: joint, kind, peak value, limit, first time, samples."""
        out: list[dict[str, Any]] = []
        for k, joint in enumerate(self.joints):
            peak_torque, max_speed = self.limits.get(joint, (math.inf, math.inf))
            for kind, values, limit, unit in (
                ("torque", self.tau[:, k], peak_torque, "N·m"),
                ("speed", self.qd[:, k], max_speed, "rad/s"),
            ):
                over = np.abs(values) > limit
                if over.any():
                    first = int(np.argmax(over))
                    out.append(
                        {
                            "joint": joint,
                            "kind": kind,
                            "peak": _peak(values),
                            "limit": float(limit),
                            "unit": unit,
                            "first_time_s": float(self.t[first]),
                            "samples": int(over.sum()),
                        }
                    )
        return out

    def feasibility(self) -> dict[str, Any]:
        """Counts of physically infeasible samples and the ZMP checks."""
        mb = self.multibody
        out: dict[str, Any] = {
            "samples": len(self.t),
            "infeasible_samples": int(mb.infeasible.sum()),
            "pull_samples": int(mb.pull.sum()),
            "cop_outside_samples": int(mb.cop_outside.sum()),
            "friction_samples": int(mb.friction.sum()),
            "max_residual": float(mb.residual.max()),
            "feasible": bool(not mb.infeasible.any()),
        }
        bad = np.flatnonzero(mb.infeasible)
        out["first_infeasible_time_s"] = float(self.t[bad[0]]) if len(bad) else None
        if self.zmp_kinematics is not None:
            diff = np.linalg.norm(mb.zmp - self.zmp_kinematics, axis=1)
            finite = np.isfinite(diff)
            out["zmp_max_difference_m"] = float(diff[finite].max()) if finite.any() else None
        if self.stability_margin is not None:
            out["min_stability_margin_m"] = float(np.nanmin(self.stability_margin))
            out["stable"] = bool(np.nanmin(self.stability_margin) >= 0.0)
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain content for ``summary.yaml`` (schema ``toeid/prediction/1``)."""
        phases = self.phase_energy()
        table: dict[str, dict[str, Any]] = {
            joint: {**row, "energy_by_phase": phases[joint]}
            for joint, row in self.joint_table().items()
        }
        return {
            "robot": self.robot,
            "rigid_feet": self.rigid_feet,
            "toe": self.toe,
            "ds_split": self.ds_split,
            "duration_s": float(self.t[-1] - self.t[0]),
            "samples": len(self.t),
            "joints": table,
            "totals": self.totals(),
            "feasibility": self.feasibility(),
            "limit_violations": self.violations(),
            "transmission_applied": self.transmission_joints,
            "source": self.source,
        }

    def to_frame(self) -> pd.DataFrame:
        """Time series: torques by part, power, contact wrenches, ZMP two ways, flags."""
        import pandas as pd

        return pd.DataFrame(self.to_columns())

    def to_columns(self) -> dict[str, NDArray[Any]]:
        """The :meth:`to_frame` table as named (N,) columns (no pandas needed)."""
        cols: dict[str, Any] = {"t_s": self.t, "phase": self.phase}
        for s in ("r", "l"):
            cols[f"{s}_contact"] = self.contact[s]
        for k, j in enumerate(self.joints):
            cols[f"{j}_qd_rad_s"] = self.qd[:, k]
            cols[f"{j}_tau_multibody_Nm"] = self.tau_multibody[:, k]
            cols[f"{j}_tau_transmission_Nm"] = self.tau_transmission[:, k]
            cols[f"{j}_tau_Nm"] = self.tau[:, k]
            cols[f"{j}_power_W"] = self.power[:, k]
        for k, j in enumerate(self.toe_joints):
            cols[f"{j}_angle_rad"] = self.toe_angle[:, k]
            cols[f"{j}_tau_passive_Nm"] = self.toe_torque[:, k]
        for s, w in self.multibody.foot_wrench.items():
            for c, name in enumerate(("fx_N", "fy_N", "fz_N", "cop_x_m", "cop_y_m", "mz_Nm")):
                cols[f"{s}_foot_{name}"] = w[:, c]
        cols["zmp_reactions_x_m"] = self.multibody.zmp[:, 0]
        cols["zmp_reactions_y_m"] = self.multibody.zmp[:, 1]
        if self.zmp_kinematics is not None:
            cols["zmp_kinematics_x_m"] = self.zmp_kinematics[:, 0]
            cols["zmp_kinematics_y_m"] = self.zmp_kinematics[:, 1]
        if self.stability_margin is not None:
            cols["stability_margin_m"] = self.stability_margin
        cols["pull"] = self.multibody.pull
        cols["cop_outside"] = self.multibody.cop_outside
        cols["friction"] = self.multibody.friction
        cols["residual"] = self.multibody.residual
        cols["method"] = self.multibody.method
        return cols

    def summary(self) -> str:
        """Terminal table: per joint peak torque, peak power, energy; totals; flags."""
        table = self.joint_table()
        feet = "rigid feet" if self.rigid_feet else "passive toes"
        lines = [
            f"{self.robot} ({feet}), ds_split={self.ds_split}, "
            f"{len(self.t)} samples over {self.t[-1] - self.t[0]:.3f} s",
            f"{'joint':<14}{'peak τ [N·m]':>14}{'peak P [W]':>12}{'E |P| [J]':>11}"
            f"{'E+ [J]':>9}{'net [J]':>9}{'|P| mb [J]':>11}{'|P| tr [J]':>11}",
        ]
        for joint, row in table.items():
            lines.append(
                f"{joint:<14}{row['peak_torque']:>14.2f}{row['peak_power']:>12.2f}"
                f"{row['energy']:>11.2f}{row['positive_work']:>9.2f}{row['net_work']:>9.2f}"
                f"{row['energy_multibody']:>11.2f}{row['energy_transmission']:>11.2f}"
            )
        tot = self.totals()
        lines.append(
            f"total: ∫|P| {tot['energy']:.2f} J, positive {tot['positive_work']:.2f} J, "
            f"net {tot['net_work']:.2f} J, shared bus {tot['bus_energy_regenerative']:.2f} J"
        )
        lines.append("by phase: " + ", ".join(f"{ph} {tot[f'energy_{ph}']:.2f} J" for ph in PHASES))
        lines.append(
            f"|P| mb and |P| tr are each their own ∫|τ_part·θ̇| dt ({tot['energy_multibody']:.2f}"
            f" + {tot['energy_transmission']:.2f} J): they do not add up to ∫|P| where the "
            "parts' powers have opposite signs; the phases do"
        )
        feas = self.feasibility()
        zmp = feas.get("zmp_max_difference_m")
        zmp_txt = f"; ZMP reactions vs Eq. 8 max {zmp:.2e} m" if zmp is not None else ""
        lines.append(
            f"infeasible samples {feas['infeasible_samples']}/{feas['samples']} (pull "
            f"{feas['pull_samples']}, CoP outside {feas['cop_outside_samples']}, friction "
            f"{feas['friction_samples']}){zmp_txt}"
        )
        if feas["infeasible_samples"] and self.ds_split != "qp":
            lines.append(
                f"  the {self.ds_split} split is not constrained to be physical in double "
                "support; the qp split (ds_split=qp) keeps every contact unilateral, in its "
                "friction cone "
                "and its CoP inside"
            )
        if "stable" in feas:
            lines.append(
                f"ZMP stability: {'stable' if feas['stable'] else 'UNSTABLE'} "
                f"(min margin {feas['min_stability_margin_m'] * 1e3:.1f} mm)"
            )
        viol = self.violations()
        if viol:
            for v in viol:
                lines.append(
                    f"LIMIT {v['joint']} {v['kind']}: peak {v['peak']:.2f} > {v['limit']:.2f} "
                    f"{v['unit']} from t = {v['first_time_s']:.3f} s ({v['samples']} samples)"
                )
        else:
            lines.append("actuator limits: no violation")
        return "\n".join(lines)


def _peak(values: F64) -> float:
    return float(np.abs(values).max()) if len(values) else 0.0


def predict(
    robot: Robot,
    traj: Trajectory,
    *,
    transmission: TransmissionFile | None = None,
    transmission_path: str = "transmission.yaml",
    ds_split: str = "pinv",
    friction: float = 0.6,
    dynamics: ContactModel | None = None,
    transmission_map: dict[str, JointTransmission | None] | None = None,
) -> Prediction:
    """Predict joint torques, powers and energy of a motion (paper §5–6).

    Args:
        robot: A :class:`toeid.robot.Robot` (with passive toes or rigid feet).
        traj: The motion (from the planner or a joints file).
        transmission: Parsed ``transmission.yaml``; ``None`` for multibody torques only.
        transmission_path: Its file name, for messages.
        ds_split: ``pinv`` (paper), ``zmp`` or ``qp``.
        friction: Friction coefficient μ for the cone check and the ``qp`` split.
        dynamics: A prepared model to reuse (must match ``robot``).
        transmission_map: An already checked joint → entry map
            (:func:`~toeid.dynamics.transmission.map_transmission`); replaces ``transmission``.

    Returns:
        The prediction.

    Raises:
        ParameterError: Bad transmission entries or options.
        ModelError: The trajectory does not match the robot.
    """
    dyn = dynamics or robot_dynamics(robot, ds_split=ds_split, friction=friction)
    joints = tuple(robot.actuated_joints)
    mapping = transmission_map
    if mapping is None:
        mapping = map_transmission(
            transmission, joints, passive=robot.toe_joints, path=transmission_path
        )
    mb = solve_trajectory(dyn, traj)
    vi = [robot.v_index(j) for j in joints]
    qd, qdd = traj.v[:, vi], traj.a[:, vi]
    tau_tr = transmission_torques(mapping, joints, qd, qdd)
    toe_q = (
        np.column_stack([traj.q[:, robot.q_index(j)] for j in robot.toe_joints])
        if robot.toe_joints
        else np.zeros((len(traj), 0))
    )
    limits = {
        j: (float(robot.limits[j].peak_torque), float(robot.limits[j].max_speed))
        for j in joints
        if j in robot.limits
    }
    toe = (
        {}
        if robot.rigid_feet
        else {
            "stiffness": float(robot.toe_stiffness),
            "damping": float(robot.toe_damping),
            "rest_angle": float(robot.toe_rest_angle),
        }
    )
    return Prediction(
        robot=robot.name,
        rigid_feet=bool(robot.rigid_feet),
        toe=toe,
        ds_split=dyn.ds_split,
        joints=joints,
        t=traj.t,
        contact=traj.contact,
        phase=traj.phase,
        qd=qd,
        qdd=qdd,
        tau_multibody=mb.tau,
        tau_transmission=tau_tr,
        toe_joints=tuple(robot.toe_joints),
        toe_angle=toe_q,
        toe_torque=mb.tau_passive,
        multibody=mb,
        zmp_kinematics=traj.zmp,
        stability_margin=traj.stability_margin,
        limits=limits,
        transmission_joints={j: mapping.get(j) is not None for j in joints},
        source=dict(traj.source),
    )
