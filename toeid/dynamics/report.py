"""What ``toeid predict`` computed: the report object, its ``summary.yaml`` and its text.

:func:`toeid.dynamics.run.run_prediction` makes a :class:`PredictionReport`;
:func:`toeid.dynamics.writer.write_prediction` writes it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from toeid.dynamics.balance import EnergyBalance
from toeid.dynamics.compare import Comparison
from toeid.dynamics.measured import MeasuredComparison
from toeid.dynamics.prediction import Prediction
from toeid.dynamics.sweep import SweepResult
from toeid.dynamics.trajectory import Trajectory
from toeid.dynamics.uncertainty_result import UncertaintyResult

if TYPE_CHECKING:
    from toeid.robot import Robot

__all__ = ["PREDICTION_SCHEMA", "SUMMARY_UNITS", "PredictionReport"]

PREDICTION_SCHEMA = "toeid/prediction/1"
#: Units of the unsuffixed numbers in ``summary.yaml`` (keys ending in _s, _m are in s, m).
SUMMARY_UNITS: dict[str, str] = {
    "peak_torque": "N·m",
    "peak_torque_multibody": "N·m",
    "peak_torque_transmission": "N·m",
    "peak_power": "W",
    "peak_speed": "rad/s",
    "energy": "J (∫|P| dt)",
    "positive_work": "J (∫max(P, 0) dt)",
    "net_work": "J (∫P dt)",
    "energy_by_phase": "J (∫|P| dt)",
    "energy_multibody": "J (∫|τ_multibody·θ̇| dt)",
    "energy_transmission": "J (∫|τ_transmission·θ̇| dt)",
    "bus_energy_regenerative": "J (∫max(ΣP, 0) dt)",
    "energy_balance": "J",
    "change_pct": "%",
    "toe.stiffness": "N·m/rad",
    "toe.damping": "N·m·s/rad",
    "toe.rest_angle": "rad",
    "heel_off_deg": "deg",
    "heel_off_pivot_m": "m",
    "ankle_lift_m": "m",
}

#: What ``summary.yaml`` says about its energies, beside the units.
ENERGY_NOTE = (
    "energy = ∫|P| dt of each joint's total power P = (τ_multibody + τ_transmission)·θ̇; "
    "energy_multibody and energy_transmission are each their own ∫|τ_part·θ̇| dt, so they "
    "add up to more than energy wherever the two parts' powers have opposite signs: they "
    "show which part dominates, not a split of energy; energy_by_phase and the totals' "
    "energy_DS, energy_SS_stance, energy_SS_swing split one integral by time and add up"
)


@dataclass(frozen=True, eq=False)
class PredictionReport:
    """Everything ``toeid predict`` computed.

    Attributes:
        prediction: The main prediction (passive toes unless the robot has rigid feet).
        robot: The robot used.
        trajectory: The analysed motion.
        rigid: The rigid-foot prediction, with ``compare_rigid``.
        comparison: Toes vs rigid, with ``compare_rigid``.
        sweep: The K–C sweep, when asked.
        measured: Predicted vs measured energy, with ``--measured``.
        gait_summary: The planner's summary lines (stability), if planned.
        stability: Stability block (stable, minimum margin, unstable stretches).
        provenance: Input files with SHA-256, options, toeid version.
        balance: Mechanical energy bookkeeping of the main prediction (multibody part).
        uncertainty: The headline numbers over the parameter files' uncertainty, with
            ``uncertainty=N``.
    """

    prediction: Prediction
    robot: Robot
    trajectory: Trajectory
    rigid: Prediction | None = None
    comparison: Comparison | None = None
    sweep: SweepResult | None = None
    measured: MeasuredComparison | None = None
    gait_summary: str = ""
    stability: dict[str, Any] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)
    balance: EnergyBalance | None = None
    uncertainty: UncertaintyResult | None = None

    def to_dict(self) -> dict[str, Any]:
        """Content of ``summary.yaml`` (schema ``toeid/prediction/1``)."""
        out: dict[str, Any] = {
            "schema": PREDICTION_SCHEMA,
            "units": SUMMARY_UNITS,
            "energy_note": ENERGY_NOTE,
            **self.prediction.to_dict(),
        }
        out["stability"] = self.stability
        if self.balance is not None:
            out["energy_balance"] = self.balance.to_dict()
        if self.comparison is not None and self.rigid is not None:
            out["rigid"] = {
                "joints": self.rigid.joint_table(),
                "totals": self.rigid.totals(),
                "feasibility": self.rigid.feasibility(),
                "limit_violations": self.rigid.violations(),
            }
            out["comparison"] = self.comparison.to_dict()
        if self.sweep is not None:
            out["sweep"] = self.sweep.to_dict()
        if self.measured is not None:
            out["measured"] = self.measured.to_dict()
        if self.uncertainty is not None:
            out["uncertainty"] = self.uncertainty.to_dict()
        out["provenance"] = self.provenance
        return out

    def summary(self) -> str:
        """Terminal summary."""
        parts = [self.prediction.summary()]
        if self.balance is not None:
            parts[0] += "\n" + self.balance.summary()
        if self.comparison is not None:
            parts.append(self.comparison.summary())
        if self.sweep is not None:
            parts.append(self.sweep.summary())
        if self.measured is not None:
            parts.append(self.measured.summary())
        if self.uncertainty is not None:
            parts.append(self.uncertainty.summary())
        return "\n\n".join(parts)
