"""What ``toeid simulate`` found: the report object, its ``summary.yaml`` and its text."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from toeid.dynamics.model import DS_SPLITS
from toeid.simulate.gains import DriveGains
from toeid.simulate.rollout import Run
from toeid.simulate.versus import headline, side_by_side, toes_vs_rigid

if TYPE_CHECKING:
    from toeid.dynamics.report import PredictionReport
    from toeid.simulate.model import SimModel
    from toeid.simulate.reference import Reference

__all__ = ["SIMULATION_SCHEMA", "SimulationReport"]

SIMULATION_SCHEMA = "toeid/simulation/1"
#: Units of the unsuffixed numbers in ``summary.yaml`` (keys ending in _s, _m, _deg, _Nm,
#: _N, _mg say theirs; _mg is a multiple of the robot's weight m·g).
SUMMARY_UNITS: dict[str, str] = {
    "energy.simulated": "J (∫|τ·θ̇| dt)",
    "energy.predicted": "J (∫|τ·θ̇| dt)",
    "change_pct": "% (simulated against predicted)",
    "pd_share": "RMS(τ − τ_ff) / RMS(τ)",
    "peak_force_over_mg": "weld force / (m·g)",
    "peak_ratio": "|tangential| / normal force",
    "inertia_stance": "kg·m²",
    "inertia_swing": "kg·m²",
    "kp_stance": "N·m/rad",
    "kd_stance": "N·m·s/rad",
    "kp_swing": "N·m/rad",
    "kd_swing": "N·m·s/rad",
    "bandwidth_hz": "Hz",
    "mass_kg": "kg",
}


@dataclass(frozen=True, eq=False)
class SimulationReport:
    """Everything ``toeid simulate`` computed.

    Attributes:
        sim: The simulation model.
        gains: The drives' PD gains.
        reference: The plan and prediction at the simulator's step.
        prediction: ``toeid predict``'s report on the same walk (the feedforward).
        assisted: The run with the pelvis welded to its plan.
        free: The run with the pelvis free.
        comparison: Per run (``assisted``, ``free``), :func:`~toeid.simulate.compare.compare_run`.
        options: The options as run.
        provenance: Input files with SHA-256, toeid and MuJoCo versions.
        rigid: The same walk simulated on the rigid-foot robot (``compare_rigid``), or
            ``None``.
    """

    sim: SimModel
    gains: DriveGains
    reference: Reference
    prediction: PredictionReport
    assisted: Run
    free: Run
    comparison: dict[str, dict[str, Any]]
    options: dict[str, Any] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)
    rigid: SimulationReport | None = None

    def walked(self) -> bool:
        """Whether the free run walked the whole plan."""
        return self.free.fall is None

    def to_dict(self) -> dict[str, Any]:
        """Content of ``summary.yaml`` (schema ``toeid/simulation/1``)."""
        out = {
            "schema": SIMULATION_SCHEMA,
            "units": SUMMARY_UNITS,
            **self._walk_dict(),
            "options": self.options,
            "provenance": self.provenance,
        }
        if self.rigid is not None:
            out["rigid"] = self.rigid._walk_dict()
            out["toes_vs_rigid"] = self._toes_vs_rigid(self.rigid)
        return out

    def _toes_vs_rigid(self, rigid: SimulationReport) -> dict[str, dict[str, dict[str, Any]]]:
        return toes_vs_rigid(
            headline(self.comparison, self.free.fall), headline(rigid.comparison, rigid.free.fall)
        )

    def _walk_dict(self) -> dict[str, Any]:
        """The blocks of one robot's walk (without schema, units, options, provenance)."""
        robot = self.sim.plan.robot
        free: dict[str, Any] = {
            "walked_whole_plan": self.walked(),
            "fall": None if self.free.fall is None else self.free.fall.to_dict(),
            "final_base_error_m": self._final_error(),
            "clipped_steps": self.free.clipped,
            **self.comparison["free"],
        }
        assisted = {"clipped_steps": self.assisted.clipped, **self.comparison["assisted"]}
        return {
            "robot": robot.name,
            "mass_kg": self.sim.mass,
            "rigid_feet": bool(robot.rigid_feet),
            "timestep_s": self.reference.timestep,
            "plan_dt_s": float(self.prediction.trajectory.t[1] - self.prediction.trajectory.t[0]),
            "steps": len(self.reference),
            "planned_stability": self.prediction.stability,
            "drive": {
                "bandwidth_hz": self.gains.bandwidth,
                "damping_ratio": self.gains.damping_ratio,
                "kp_scale": self.gains.kp_scale,
                "joints": self.gains.to_dict(),
            },
            "assisted": assisted,
            "free": free,
        }

    def _final_error(self) -> float | None:
        if self.free.fall is not None or not len(self.free):
            return None
        end = self.reference.qpos[-1, :3]
        return float(((self.free.qpos[-1, :3] - end) ** 2).sum() ** 0.5)

    def summary(self) -> str:
        """Terminal summary: the verdict, the help, the toe, energy, ZMP (and toes vs rigid)."""
        lines = self._verdict_lines() + self._comparison_lines()
        if self.rigid is not None:
            lines.append("the same gait with rigid feet:")
            lines.extend(f"  {line}" for line in self.rigid._verdict_lines())
            lines.append("passive toes against rigid feet:")
            lines.extend(side_by_side(self._toes_vs_rigid(self.rigid)))
        return "\n".join(lines)

    def _verdict_lines(self) -> list[str]:
        robot = self.sim.plan.robot
        feet = "rigid feet" if robot.rigid_feet else "passive toes"
        dur = self.reference.t[-1] - self.reference.t[0]
        lines = [
            f"{robot.name} ({feet}, {self.sim.mass:.1f} kg): {dur:.2f} s walk, "
            f"{len(self.reference)} steps of {self.reference.timestep * 1e3:g} ms; PD "
            f"{self.gains.bandwidth:g} Hz, ζ {self.gains.damping_ratio:g}, "
            f"kp_scale {self.gains.kp_scale:g}",
        ]
        if self.free.fall is None:
            err = self._final_error()
            lines.append(
                f"free run: walks the whole plan (pelvis {err * 1e3:.0f} mm from its planned end)"
                if err is not None
                else "free run: walks the whole plan"
            )
        else:
            lines.append(f"free run: {self.free.fall.summary()}")
        helped = self.comparison["assisted"]["help"]
        lines.append(
            f"assisted run: peak help {helped['peak_force_over_mg']:.3f} m·g at "
            f"t = {helped['peak_force_time_s']:.3f} s ({helped['peak_force_50ms_over_mg']:.3f} "
            f"m·g over 50 ms), RMS {helped['rms_force_over_mg']:.3f} m·g, 95th percentile "
            f"{helped['p95_force_over_mg']:.3f} m·g, peak moment {helped['peak_moment_Nm']:.1f} N·m"
        )
        return lines

    def _comparison_lines(self) -> list[str]:
        lines: list[str] = []
        for name in ("assisted", "free"):
            c = self.comparison[name]
            lines.append(f"{name} run against the plan and the prediction:")
            toe = c.get("toe")
            if toe is not None and toe["swing_vs_eq9"]["rms_deg"] is not None:
                sw = toe["swing_vs_eq9"]
                lines.append(
                    f"  swing toe vs Eq. 9: RMS {sw['rms_deg']:.3f}°, peak {sw['peak_deg']:.3f}°;"
                    f" toe reaction on the foot peak {toe['swing_reaction_torque_peak_Nm']:.3f}"
                    " N·m"
                )
            energy = c["energy"]
            parts = [
                f"{g} {e['simulated']:.1f}/{e['predicted']:.1f}"
                for g, e in energy.items()
                if g != "total"
            ]
            tot = energy["total"]
            pct = tot["change_pct"]
            lines.append(
                f"  energy simulated/predicted [J]: {', '.join(parts)}; total "
                f"{tot['simulated']:.1f}/{tot['predicted']:.1f}"
                + (f" ({pct:+.1f} %)" if pct is not None else "")
            )
            run = self.assisted if name == "assisted" else self.free
            if run.clipped:
                # a saturated PD is no longer the loop its gains describe: say why the
                # energy is off rather than leave a number that looks like a result
                lines.append(
                    f"  warning: drives at their peak torque in {run.clipped} of {len(run)} steps "
                    f"({100 * run.clipped / len(run):.0f} %): the PD saturates; lower "
                    f"kp_scale={self.gains.kp_scale:g} or bandwidth={self.gains.bandwidth:g}"
                )
            zmp = c["zmp"].get("all")
            if zmp and zmp["rms_difference_m"] is not None:
                lines.append(
                    f"  ZMP simulated vs planned: RMS {zmp['rms_difference_m'] * 1e3:.1f} mm, "
                    f"peak {zmp['peak_difference_m'] * 1e3:.1f} mm"
                )
            worst = max((r["rms_error_deg"] or 0.0, j) for j, r in c["tracking"].items())
            lines.append(f"  worst joint tracking: {worst[1]} RMS {worst[0]:.3f}°")
            slip = max((c["slip"][s]["peak_ratio_over_mu"] or 0.0) for s in "rl")
            lines.append(f"  peak tangential/normal force: {slip:.2f} μ")
            contact = c["contact"]
            parts = []
            for split in DS_SPLITS:
                rms = [contact[split][s]["DS"]["normal_force_rms_difference_mg"] for s in "rl"]
                if all(r is not None for r in rms):
                    parts.append(f"{split} {max(rms):.3f}")
            if parts:
                lines.append(
                    "  foot normal force in DS against each split, RMS of the worse foot [m·g]: "
                    + ", ".join(parts)
                )
        return lines
