"""``toeid predict`` in one call: plan (or read) the motion, predict, compare, sweep.

:func:`run_prediction` takes the parsed ``toe.yaml`` and ``transmission.yaml`` and returns
a :class:`~toeid.dynamics.report.PredictionReport`. With a rigid-foot comparison the
rigid walk is planned and predicted in a child process beside the toed one when a core
is idle (:func:`toeid.background.spare_core`), else after it. A plotting child
(:func:`toeid.dynamics.writer.start_plotter`) gets the plots' data as soon as it exists,
before the energy bookkeeping and the report.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from toeid.background import Background, spare_core
from toeid.dynamics.balance import EnergyBalance, energy_balance
from toeid.dynamics.compare import compare_predictions, same_lift_heel_off
from toeid.dynamics.measured import compare_measured
from toeid.dynamics.options import BYTES_PER_SAMPLE, PredictOptions
from toeid.dynamics.prediction import Prediction, predict
from toeid.dynamics.report import PredictionReport
from toeid.dynamics.rigid import pivot_distance, with_heel_off_pivot
from toeid.dynamics.sweep import SweepResult, sweep_toe
from toeid.dynamics.trajectory import Trajectory, read_joint_trajectory
from toeid.errors import ParameterError
from toeid.gait.toe_step import check_toe_step, dt_origin
from toeid.params.toe import ToeFile
from toeid.params.transmission import JointTransmission, TransmissionFile

if TYPE_CHECKING:
    from toeid.dynamics.uncertainty_result import UncertaintyResult
    from toeid.dynamics.writer import Plotter
    from toeid.gait import GaitParams
    from toeid.robot import Robot

__all__ = ["run_prediction"]

logger = logging.getLogger(__name__)

Mapping = dict[str, JointTransmission | None]
PathLike = str | os.PathLike[str]


def run_prediction(
    *,
    robot_file: PathLike | None = None,
    gait_file: PathLike | None = None,
    toe: ToeFile | None = None,
    toe_path: PathLike | None = None,
    transmission: TransmissionFile | None = None,
    transmission_path: PathLike | None = None,
    trajectory_csv: PathLike | None = None,
    measured_csv: PathLike | None = None,
    options: PredictOptions | None = None,
    plotter: Plotter | None = None,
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
        plotter: A plotting child, sent the plots' data once the predictions (and the
            sweep) exist; ``None`` for none.

    Returns:
        The report.

    Raises:
        ParameterError: Bad files or options; combinations that need the planner.
        KinematicsError: A gait the robot cannot walk.
        DataError: Bad trajectory or measurement files, or contacts that leave the robot
            unsupported.
    """
    from toeid.dynamics.transmission import map_transmission
    from toeid.gait import read_gait_file
    from toeid.robot import load_robot

    opts = options or PredictOptions()
    if trajectory_csv is not None and not opts.trajectory_given:
        opts = dataclasses.replace(opts, trajectory_given=True)
    if trajectory_csv is not None and gait_file is not None:
        raise ParameterError(
            "gait_file=FILE is the walk to plan; trajectory_csv=FILE gives the motion "
            "instead (drop one of them)",
            key="gait_file",
        )
    gait = _sampled(read_gait_file(gait_file), gait_file, opts)
    tpath = str(transmission_path or "transmission.yaml")
    if opts.rigid_feet:
        robot = load_robot(_path(robot_file), rigid_feet=True)
        if toe is not None:
            logger.warning("rigid_feet: the toe file's K and C are not used")
    else:
        robot = load_robot(_path(robot_file), toe=toe.toe_joint if toe is not None else None)
    where = dt_origin(opts.dt, gait_file)
    if not opts.trajectory_given:  # planning checks it too; here before the rigid job starts
        check_toe_step(robot, gait.dt, source=where)
    if opts.compare_rigid and robot.rigid_feet:
        raise ParameterError("the rigid comparison needs a robot with passive toes")
    if opts.sweeping and robot.rigid_feet:
        raise ParameterError("the K–C sweep needs a robot with passive toes")
    if opts.sweep_stiffness and not opts.trajectory_given:  # its stiffest toe is planned first
        k = max(opts.sweep_stiffness)
        stiffest = dataclasses.replace(robot, toe_stiffness=k)
        check_toe_step(stiffest, gait.dt, source=f"sweep_stiffness={k:g} at {where}")
    # Check the transmission file against the robot before any long computation.
    mapping = map_transmission(
        transmission, robot.actuated_joints, passive=robot.toe_joints, path=tpath
    )
    rigid_job = None
    if opts.compare_rigid:
        rigid_gait, pivot = _rigid_walk(robot, gait, opts)
        rigid_job = Background(
            lambda: _rigid_prediction(robot_file, rigid_gait, pivot, mapping, opts),
            parallel=spare_core(),
        )
    try:
        pred, traj, gait_summary, stability = _toed_walk(robot, gait, trajectory_csv, mapping, opts)
        if rigid_job is None and not opts.sweeping:
            _send_plots(plotter, pred, None, None)
        balance = _energy_balance(robot, traj, pred)
    except BaseException:
        if rigid_job is not None:
            rigid_job.cancel()
        raise
    rigid = comparison = None
    if rigid_job is not None:
        rigid = rigid_job.result()
        if not opts.sweeping:
            _send_plots(plotter, pred, rigid, None)
        comparison = compare_predictions(
            pred,
            rigid,
            heel_off_deg=(gait.heel_off_deg, rigid_gait.heel_off_deg),
            foot=robot.foot,
            pivot_m=pivot,
        )
    sweep = None
    if opts.sweeping:
        sweep = sweep_toe(
            robot_file,
            gait if opts.dt is None else dataclasses.replace(gait, dt=opts.dt),
            opts.sweep_stiffness or (robot.toe_stiffness,),
            opts.sweep_damping or (robot.toe_damping,),
            base_stiffness=robot.toe_stiffness,
            base_damping=robot.toe_damping,
            transmission_map=mapping,
            ds_split=opts.ds_split,
            friction=opts.friction,
            workers=opts.workers,
        )
        _send_plots(plotter, pred, rigid, sweep)
    measured = None
    if measured_csv is not None:
        ki = {j: (None if e is None else e.torque_constant) for j, e in mapping.items()}
        measured = compare_measured(pred, measured_csv, ki)
    uncertainty = None
    if opts.uncertainty is not None:
        uncertainty = _uncertainty(
            opts.uncertainty, pred, robot, gait, rigid, toe, transmission, tpath, opts
        )
    return PredictionReport(
        prediction=pred,
        robot=robot,
        trajectory=traj,
        rigid=rigid,
        comparison=comparison,
        sweep=sweep,
        measured=measured,
        gait_summary=gait_summary,
        stability=stability,
        provenance=_provenance(
            robot,
            gait,
            gait_file,
            opts,
            toe=toe_path,
            transmission=transmission_path,
            trajectory=trajectory_csv,
            measured=measured_csv,
        ),
        balance=balance,
        uncertainty=uncertainty,
    )


def _uncertainty(
    draws: int,
    pred: Prediction,
    robot: Robot,
    gait: GaitParams,
    rigid: Prediction | None,
    toe: ToeFile | None,
    transmission: TransmissionFile | None,
    tpath: str,
    opts: PredictOptions,
) -> UncertaintyResult:
    """The headline numbers over the parameter files' stated uncertainty (paired with rigid)."""
    from toeid.dynamics.uncertainty import propagate_uncertainty
    from toeid.parallel.engine import EngineOptions

    try:
        return propagate_uncertainty(
            pred,
            robot,
            gait,
            draws=draws,
            toe=None if toe is None or robot.rigid_feet else toe.toe_joint,
            transmission=transmission,
            transmission_path=tpath,
            rigid=rigid,
            dt=opts.dt,
            ds_split=opts.ds_split,
            friction=opts.friction,
            rng=opts.seed,
            engine=EngineOptions(scheduler=opts.scheduler, workers=opts.workers),
        )
    except ParameterError as err:
        if err.key != "dt":
            raise
        raise ParameterError(
            f"uncertainty={draws}: a draw of the toe's K from the toe file's sd: {err} (the "
            "nominal K passes; its draws reach stiffer toes)",
            key="dt",
        ) from err


def _sampled(gait: GaitParams, gait_file: PathLike | None, opts: PredictOptions) -> GaitParams:
    """The gait at the run's step, refused before any work if the walks would not fit.

    A given trajectory is not planned, so its memory is the table's, not the planner's.
    """
    if opts.trajectory_given:
        return gait
    walks = 2 if opts.compare_rigid or opts.sweeping else 1  # planned side by side
    try:
        return gait.sampled(opts.dt, bytes_per_sample=walks * BYTES_PER_SAMPLE, force=opts.force)
    except ParameterError as err:
        raise ParameterError(f"{dt_origin(opts.dt, gait_file)}: {err}", key="dt") from err


def _send_plots(
    plotter: Plotter | None, pred: Prediction, rigid: Prediction | None, sweep: SweepResult | None
) -> None:
    """Hand the plots' data to the plotting child (once)."""
    from toeid.dynamics.plots import PlotData

    if plotter is not None and not plotter.sent:
        plotter.send(PlotData(pred, rigid, sweep))


def _toed_walk(
    robot: Robot,
    gait: GaitParams,
    trajectory_csv: PathLike | None,
    mapping: Mapping,
    opts: PredictOptions,
) -> tuple[Prediction, Trajectory, str, dict[str, Any]]:
    """The main prediction: planned (or read) motion and torques."""
    gait_summary, stability = "", dict[str, Any]()
    if trajectory_csv is not None:
        traj = read_joint_trajectory(trajectory_csv, robot, smooth=opts.smooth)
    else:
        traj, gait_summary, stability = _plan(robot, gait, opts.dt)
    pred = predict(
        robot, traj, transmission_map=mapping, ds_split=opts.ds_split, friction=opts.friction
    )
    return pred, traj, gait_summary, stability


def _energy_balance(robot: Robot, traj: Trajectory, pred: Prediction) -> EnergyBalance:
    """The energy bookkeeping of the prediction; a warning when it does not close."""
    balance = energy_balance(robot, traj, pred)
    if not balance.closes:
        logger.warning(
            "the energy balance does not close: residual %.3g J is above the %.3g J the "
            "integration step explains (10/s²·dt²·∫Σ|P| dt); the motion's rates and "
            "accelerations may not belong to its angles, or the contacts to the motion",
            float(abs(balance.residual).max()),
            balance.tolerance,
        )
    return balance


def _rigid_walk(
    robot: Robot, gait: GaitParams, opts: PredictOptions
) -> tuple[GaitParams, float | None]:
    """The rigid walk's gait (heel-off angle) and heel-off pivot [m] (``None``: the tip)."""
    pivot = None if opts.rigid_pivot is None else pivot_distance(robot.foot, opts.rigid_pivot)
    rigid_gait = gait if opts.dt is None else dataclasses.replace(gait, dt=opts.dt)
    if opts.rigid_heel_off is not None:
        deg = (
            math.degrees(
                same_lift_heel_off(robot.foot, math.radians(gait.heel_off_deg), pivot=pivot)
            )
            if opts.rigid_heel_off == "same-lift"
            else float(opts.rigid_heel_off)
        )
        rigid_gait = dataclasses.replace(rigid_gait, heel_off_deg=deg)
    return rigid_gait, pivot


def _rigid_prediction(
    robot_file: PathLike | None,
    gait: GaitParams,
    pivot: float | None,
    mapping: Mapping,
    opts: PredictOptions,
) -> Prediction:
    from toeid.robot import load_robot

    rigid = load_robot(_path(robot_file), rigid_feet=True)
    if pivot is not None:
        rigid = with_heel_off_pivot(rigid, pivot)
    traj, _, _ = _plan(rigid, gait, None)
    return predict(
        rigid, traj, transmission_map=mapping, ds_split=opts.ds_split, friction=opts.friction
    )


def _plan(
    robot: Robot, gait: GaitParams, dt: float | None
) -> tuple[Trajectory, str, dict[str, Any]]:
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


def _provenance(
    robot: Robot,
    gait: GaitParams,
    gait_file: PathLike | None,
    opts: PredictOptions,
    **files: PathLike | None,
) -> dict[str, Any]:
    """Input files with SHA-256, options, toeid version."""
    import toeid
    from toeid.io import sha256_file

    def info(path: PathLike | None) -> dict[str, str] | None:
        return None if path is None else {"path": str(path), "sha256": sha256_file(path)}

    return {
        "toeid_version": toeid.__version__,
        "robot": robot.source,
        "gait_file": str(gait_file) if gait_file is not None else "shipped paper_experiment",
        "gait": gait.name,
        **{f"{kind}_file": info(path) for kind, path in files.items()},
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
            "rigid_pivot": opts.rigid_pivot,
            "uncertainty": opts.uncertainty,
            "seed": opts.seed,
        },
    }


def _path(path: PathLike | None) -> Path | None:
    return None if path is None else Path(path)
