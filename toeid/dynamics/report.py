"""``toeid predict`` in one call: plan (or read) the motion, predict, compare, sweep, write.

:func:`run_prediction` takes the parsed ``toe.yaml`` and ``transmission.yaml`` and returns
a :class:`PredictionReport`; :func:`write_prediction` writes its output folder atomically:

- ``summary.yaml`` (schema ``toeid/prediction/1``);
- ``timeseries.csv`` (and ``timeseries_rigid.csv`` with ``--compare-rigid``);
- ``joints.csv``: the analysed motion in the ``--trajectory`` format;
- ``sweep.csv`` with a sweep;
- plots: ``zmp.png`` (Fig. 11), ``torque_power.png`` (Fig. 13), ``energy.png`` (Fig. 14),
  ``sweep_stiffness.png`` / ``sweep_damping.png`` (Figs. 15–18).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from toeid.dynamics.balance import EnergyBalance, energy_balance
from toeid.dynamics.compare import Comparison, compare_predictions, same_lift_heel_off
from toeid.dynamics.measured import MeasuredComparison, compare_measured
from toeid.dynamics.model import DS_SPLITS
from toeid.dynamics.prediction import Prediction, predict
from toeid.dynamics.sweep import SweepResult, sweep_toe
from toeid.dynamics.trajectory import Trajectory, read_joint_trajectory, trajectory_frame
from toeid.errors import ParameterError
from toeid.params.toe import ToeFile
from toeid.params.transmission import TransmissionFile

__all__ = [
    "PREDICTION_SCHEMA",
    "PredictOptions",
    "PredictionReport",
    "run_prediction",
    "write_prediction",
]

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
}

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class PredictOptions:
    """Options of a prediction run.

    Attributes:
        ds_split: ``pinv`` (paper), ``zmp`` or ``qp``.
        friction: Friction coefficient μ.
        compare_rigid: Also predict the same gait with rigid feet.
        sweep_stiffness: K values [N·m/rad] of a sweep (with ``sweep_damping``).
        sweep_damping: C values [N·m·s/rad] of a sweep.
        dt: Sampling step of the planner [s] (``None``: the gait file's).
        smooth: Savitzky–Golay window for ``--trajectory`` [s].
        workers: Processes for the sweep (``None``: all cores).
        plots: Write the PNG plots.
        rigid_feet: Predict with the toes locked into the feet (``toe.yaml`` unused).
        rigid_heel_off: Heel-off angle of the rigid-foot walk of ``compare_rigid``:
            ``None`` the gait file's (the paper's comparison), a number [deg], or
            ``"same-lift"`` (the angle that lifts the ankle as much as the toed foot's
            heel-off, see :func:`toeid.dynamics.compare.same_lift_heel_off`).
    """

    ds_split: str = "pinv"
    friction: float = 0.6
    compare_rigid: bool = False
    sweep_stiffness: tuple[float, ...] = ()
    sweep_damping: tuple[float, ...] = ()
    dt: float | None = None
    smooth: float | None = None
    workers: int | None = None
    plots: bool = True
    rigid_feet: bool = False
    rigid_heel_off: float | str | None = None

    def __post_init__(self) -> None:
        if self.ds_split not in DS_SPLITS:
            raise ParameterError(
                f"--ds-split {self.ds_split!r} is not one of {', '.join(DS_SPLITS)}",
                key="ds_split",
            )
        if not self.friction > 0:
            raise ParameterError(f"--friction must be > 0, got {self.friction}", key="friction")
        if self.rigid_feet and (self.compare_rigid or self.sweep_stiffness or self.sweep_damping):
            raise ParameterError(
                "--rigid-feet cannot be combined with --compare-rigid or a toe sweep",
                key="rigid_feet",
            )
        if self.rigid_heel_off is not None:
            if not self.compare_rigid:
                raise ParameterError("--rigid-heel-off needs --compare-rigid", key="rigid_heel_off")
            if isinstance(self.rigid_heel_off, str) and self.rigid_heel_off != "same-lift":
                raise ParameterError(
                    f"--rigid-heel-off {self.rigid_heel_off!r}: give an angle in degrees "
                    "or same-lift",
                    key="rigid_heel_off",
                )
            if not isinstance(self.rigid_heel_off, str) and not 0 <= self.rigid_heel_off < 60:
                raise ParameterError(
                    f"--rigid-heel-off must lie in [0, 60) deg, got {self.rigid_heel_off}",
                    key="rigid_heel_off",
                )
        if self.dt is not None and not self.dt > 0:
            raise ParameterError(f"--dt must be > 0, got {self.dt}", key="dt")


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
    """

    prediction: Prediction
    robot: Any
    trajectory: Trajectory
    rigid: Prediction | None = None
    rigid_robot: Any = None
    comparison: Comparison | None = None
    sweep: SweepResult | None = None
    measured: MeasuredComparison | None = None
    gait_summary: str = ""
    stability: dict[str, Any] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)
    balance: EnergyBalance | None = None

    def to_dict(self) -> dict[str, Any]:
        """Content of ``summary.yaml`` (schema ``toeid/prediction/1``)."""
        out: dict[str, Any] = {
            "schema": PREDICTION_SCHEMA,
            "units": SUMMARY_UNITS,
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
        return "\n\n".join(parts)


def _plan(robot: Any, gait: Any, dt: float | None) -> tuple[Trajectory, str, dict[str, Any]]:
    from toeid.gait import plan_walk

    result = plan_walk(robot, gait, dt=dt)
    traj = Trajectory.from_gait(result)
    stability = {
        "stable": bool(result.stable),
        "min_margin_m": float(result.margin.min()),
        "unstable_intervals": [
            {"start_s": float(a), "end_s": float(b), "why": str(why)}
            for a, b, why in result.stability.intervals
        ],
    }
    return traj, result.summary(), stability


def run_prediction(
    *,
    robot_file: str | os.PathLike[str] | None = None,
    gait_file: str | os.PathLike[str] | None = None,
    toe: ToeFile | None = None,
    toe_path: str | os.PathLike[str] | None = None,
    transmission: TransmissionFile | None = None,
    transmission_path: str | os.PathLike[str] | None = None,
    trajectory_csv: str | os.PathLike[str] | None = None,
    measured_csv: str | os.PathLike[str] | None = None,
    options: PredictOptions | None = None,
) -> PredictionReport:
    """Predict torque, power and energy of a gait with passive toes (paper §5–6).

    Args:
        robot_file: Robot file (``None``: the shipped SURENA-III-class robot).
        gait_file: Gait file (``None``: the paper's experiment gait).
        toe: Parsed ``toe.yaml``: its K and C replace the robot file's.
        toe_path: Its path (provenance).
        transmission: Parsed ``transmission.yaml``; ``None`` for multibody torques only.
        transmission_path: Its path (messages, provenance).
        trajectory_csv: Joint-angle file to analyse instead of planning.
        measured_csv: Current/torque log to compare the predicted energy with.
        options: Run options.

    Returns:
        The report.

    Raises:
        ParameterError: Bad files or options; combinations that need the planner.
        KinematicsError: A gait the robot cannot walk.
        DataError: Bad trajectory or measurement files.
    """
    import toeid
    from toeid.dynamics.transmission import map_transmission
    from toeid.gait import read_gait_file
    from toeid.io import sha256_file
    from toeid.robot import load_robot

    opts = options or PredictOptions()
    sweeping = bool(opts.sweep_stiffness or opts.sweep_damping)
    if trajectory_csv is not None and (opts.compare_rigid or sweeping):
        raise ParameterError(
            "--compare-rigid and the sweeps re-plan the walk; they cannot use --trajectory "
            "(drop one of them)"
        )
    tpath = str(transmission_path or "transmission.yaml")
    if opts.rigid_feet:
        robot = load_robot(_path(robot_file), rigid_feet=True)
        if toe is not None:
            logger.warning("--rigid-feet: the toe file's K and C are not used")
    else:
        robot = load_robot(_path(robot_file), toe=toe.toe_joint if toe is not None else None)
    # Check the transmission file against the robot before any long computation.
    mapping = map_transmission(
        transmission, robot.actuated_joints, passive=robot.toe_joints, path=tpath
    )
    gait = read_gait_file(gait_file)
    if trajectory_csv is not None:
        traj = read_joint_trajectory(trajectory_csv, robot, smooth=opts.smooth)
        gait_summary, stability = "", dict[str, Any]()
    else:
        traj, gait_summary, stability = _plan(robot, gait, opts.dt)
    pred = predict(
        robot,
        traj,
        transmission_map=mapping,
        ds_split=opts.ds_split,
        friction=opts.friction,
    )
    rigid = rigid_robot = comparison = None
    if opts.compare_rigid:
        if robot.rigid_feet:
            raise ParameterError("--compare-rigid needs a robot with passive toes")
        rigid_robot = load_robot(_path(robot_file), rigid_feet=True)
        rigid_gait = gait
        if opts.rigid_heel_off is not None:
            import dataclasses
            import math

            deg = (
                math.degrees(same_lift_heel_off(robot.foot, math.radians(gait.heel_off_deg)))
                if opts.rigid_heel_off == "same-lift"
                else float(opts.rigid_heel_off)
            )
            rigid_gait = dataclasses.replace(gait, heel_off_deg=deg)
        rtraj, _, _ = _plan(rigid_robot, rigid_gait, opts.dt)
        rigid = predict(
            rigid_robot,
            rtraj,
            transmission_map=mapping,
            ds_split=opts.ds_split,
            friction=opts.friction,
        )
        comparison = compare_predictions(
            pred, rigid, heel_off_deg=(gait.heel_off_deg, rigid_gait.heel_off_deg)
        )
    sweep = None
    if sweeping:
        if robot.rigid_feet:
            raise ParameterError("the K–C sweep needs a robot with passive toes")
        sweep = sweep_toe(
            robot_file,
            gait if opts.dt is None else _with_dt(gait, opts.dt),
            opts.sweep_stiffness or (robot.toe_stiffness,),
            opts.sweep_damping or (robot.toe_damping,),
            base_stiffness=robot.toe_stiffness,
            base_damping=robot.toe_damping,
            transmission_map=mapping,
            ds_split=opts.ds_split,
            friction=opts.friction,
            workers=opts.workers,
        )
    measured = None
    if measured_csv is not None:
        ki = {j: (None if e is None else e.torque_constant) for j, e in mapping.items()}
        measured = compare_measured(pred, measured_csv, ki)

    def file_info(path: str | os.PathLike[str] | None) -> dict[str, str] | None:
        if path is None:
            return None
        return {"path": str(path), "sha256": sha256_file(path)}

    provenance = {
        "toeid_version": toeid.__version__,
        "robot": robot.source,
        "gait_file": str(gait_file) if gait_file is not None else "shipped paper_experiment",
        "gait": gait.name,
        "toe_file": file_info(toe_path),
        "transmission_file": file_info(transmission_path),
        "trajectory_file": file_info(trajectory_csv),
        "measured_file": file_info(measured_csv),
        "options": {
            "ds_split": opts.ds_split,
            "friction": opts.friction,
            "compare_rigid": opts.compare_rigid,
            "sweep_stiffness": list(opts.sweep_stiffness),
            "sweep_damping": list(opts.sweep_damping),
            "dt": opts.dt,
            "smooth": opts.smooth,
            "rigid_feet": opts.rigid_feet,
            "rigid_heel_off": opts.rigid_heel_off,
        },
    }
    return PredictionReport(
        prediction=pred,
        robot=robot,
        trajectory=traj,
        rigid=rigid,
        rigid_robot=rigid_robot,
        comparison=comparison,
        sweep=sweep,
        measured=measured,
        gait_summary=gait_summary,
        stability=stability,
        provenance=provenance,
        balance=energy_balance(robot, traj, pred),
    )


def _path(path: str | os.PathLike[str] | None) -> Path | None:
    return None if path is None else Path(path)


def _with_dt(gait: Any, dt: float) -> Any:
    import dataclasses

    return dataclasses.replace(gait, dt=dt)


def write_prediction(
    out_dir: str | os.PathLike[str], report: PredictionReport, *, plots: bool = True
) -> list[Path]:
    """Write the output folder atomically (nothing appears if any part fails).

    Args:
        out_dir: The folder.
        report: What :func:`run_prediction` returned.
        plots: Also write the PNG plots.

    Returns:
        The written files (final paths).
    """
    from toeid.io import atomic_output_dir, write_yaml

    names: list[str] = []
    with atomic_output_dir(out_dir) as tmp:
        write_yaml(tmp / "summary.yaml", report.to_dict())
        names.append("summary.yaml")
        report.prediction.to_frame().to_csv(tmp / "timeseries.csv", index=False)
        names.append("timeseries.csv")
        trajectory_frame(report.trajectory, report.robot).to_csv(tmp / "joints.csv", index=False)
        names.append("joints.csv")
        if report.rigid is not None:
            report.rigid.to_frame().to_csv(tmp / "timeseries_rigid.csv", index=False)
            names.append("timeseries_rigid.csv")
        if report.sweep is not None:
            report.sweep.to_frame().to_csv(tmp / "sweep.csv", index=False)
            names.append("sweep.csv")
        if plots:
            from toeid.dynamics.plots import write_plots

            names += write_plots(tmp, report)
    return [Path(out_dir) / n for n in names]


def parse_range(text: str, *, name: str) -> tuple[float, ...]:
    """Parse ``a,b,c`` or ``start:stop:n`` (n values, log-spaced when written ``log:``).

    Args:
        text: The option value, e.g. ``0.7,7,70`` or ``0.5:50:5`` or ``log:0.5:50:5``.
        name: Option name for messages.

    Returns:
        The values.

    Raises:
        ParameterError: Unparsable text.
    """
    import numpy as np

    spec = text.strip()
    try:
        if ":" in spec:
            parts = spec.split(":")
            log = parts[0] == "log"
            if log:
                parts = parts[1:]
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if len(parts) != 3 or count < 1:
                raise ValueError(spec)
            if log:
                if start <= 0 or stop <= 0:
                    raise ValueError(spec)
                values: Sequence[float] = np.geomspace(start, stop, count).tolist()
            else:
                values = np.linspace(start, stop, count).tolist()
        else:
            values = [float(v) for v in spec.split(",") if v.strip()]
    except (ValueError, IndexError):
        raise ParameterError(
            f"{name} {text!r}: give values as a,b,c or start:stop:n or log:start:stop:n",
            key=name,
        ) from None
    if not values:
        raise ParameterError(f"{name} {text!r}: no value", key=name)
    return tuple(float(v) for v in values)
