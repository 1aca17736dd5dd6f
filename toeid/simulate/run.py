"""``toeid simulate`` in one call: model, prediction, the assisted and the free run."""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from toeid.simulate.options import SimulateOptions
from toeid.simulate.report import SimulationReport

if TYPE_CHECKING:
    from toeid.export.plan import ExportPlan

__all__ = ["simulate_walk"]

logger = logging.getLogger(__name__)

PathLike = str | os.PathLike[str]


class _Once(logging.Filter):
    """Pass each message once: the export and the prediction check the same files."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: set[str] = set()

    def filter(self, record: logging.LogRecord) -> bool:
        text = record.getMessage()
        if text in self.seen:
            return False
        self.seen.add(text)
        return True


@contextlib.contextmanager
def _each_warning_once() -> Iterator[None]:
    root = logging.getLogger("toeid")
    once = _Once()
    handlers = list(root.handlers)
    for h in handlers:
        h.addFilter(once)
    root.addFilter(once)
    try:
        yield
    finally:
        root.removeFilter(once)
        for h in handlers:
            h.removeFilter(once)


def simulate_walk(
    *,
    toe: PathLike,
    transmission: PathLike,
    robot: PathLike | None = None,
    gait: PathLike | None = None,
    options: SimulateOptions | None = None,
) -> SimulationReport:
    """Walk the planned gait in MuJoCo's forward dynamics, assisted and free.

    The model is ``toeid export``'s MJCF of the same files
    (:func:`toeid.simulate.model.build_sim_model`); the feedforward is ``toeid predict``'s
    torque on the same walk (:func:`toeid.dynamics.run_prediction`, in this process);
    the PD gains come from each joint's reflected inertia at the walk's first pose
    (:func:`toeid.simulate.gains.drive_gains`). With ``options.compare_rigid`` the same
    gait is planned, predicted and simulated again on the rigid-foot robot (the toes
    locked at their rest angle), and the report carries it as ``rigid``.

    Args:
        toe: ``toe.yaml``.
        transmission: ``transmission.yaml``.
        robot: Robot file (``None``: the shipped robot).
        gait: Gait file (``None``: the paper's walk).
        options: Run options.

    Returns:
        The report.

    Raises:
        ParameterError: Bad files or options.
        ModelError: The robot cannot be simulated, or has no toes.
        KinematicsError: A gait the robot cannot walk.
    """
    from toeid.export.plan import plan_export

    opts = options or SimulateOptions()
    with _each_warning_once():
        # a robot without toes is refused here: toe= names a toe it does not have
        plan = plan_export(transmission=transmission, toe=toe, robot=robot)
        files = {"toe": toe, "transmission": transmission, "robot": robot, "gait": gait}
        toed = _simulate_robot(plan, files, opts, rigid_feet=False)
        if not opts.compare_rigid:
            return toed
        rigid = _simulate_robot(plan, files, opts, rigid_feet=True)
    return dataclasses.replace(toed, rigid=rigid)


def _simulate_robot(
    plan: ExportPlan, files: dict[str, Any], opts: SimulateOptions, *, rigid_feet: bool
) -> SimulationReport:
    """Predict, build, and run both runs of one robot (toed, or its rigid-foot twin)."""
    import mujoco

    from toeid.dynamics import PredictOptions, map_transmission, predict, run_prediction
    from toeid.dynamics.model import DS_SPLITS
    from toeid.simulate.compare import compare_run
    from toeid.simulate.gains import drive_gains
    from toeid.simulate.model import build_sim_model
    from toeid.simulate.reference import build_reference
    from toeid.simulate.rollout import simulate_run

    tpath = files["transmission"]
    prediction = run_prediction(
        robot_file=files["robot"],
        gait_file=files["gait"],
        toe=None if rigid_feet else plan.toe_file,
        toe_path=None if rigid_feet else files["toe"],
        transmission=plan.transmission_file,
        transmission_path=tpath,
        options=PredictOptions(
            ds_split=opts.ds_split,
            friction=opts.friction,
            dt=opts.dt,
            force=opts.force,
            rigid_feet=rigid_feet,
        ),
    )
    if rigid_feet:
        plan = dataclasses.replace(plan, robot=prediction.robot, toes=())
    sim = build_sim_model(plan, weld_timeconst=opts.weld_timeconst)
    traj, pred = prediction.trajectory, prediction.prediction
    mapping = map_transmission(
        plan.transmission_file,
        prediction.robot.actuated_joints,
        passive=prediction.robot.toe_joints,
        path=str(tpath),
    )
    splits = {
        split: pred
        if split == pred.ds_split
        else predict(
            prediction.robot,
            traj,
            transmission_map=mapping,
            ds_split=split,
            friction=opts.friction,
        )
        for split in DS_SPLITS
    }
    ref = build_reference(sim, traj, pred)
    gains = drive_gains(
        sim,
        ref.qpos[0],
        bandwidth=opts.bandwidth,
        damping_ratio=opts.damping_ratio,
        kp_scale=opts.kp_scale,
    )
    labels: dict[str, Any] = {
        "phase": traj.phase,
        "contact": traj.contact,
        "settle": opts.settle,
    }
    assisted = simulate_run(sim, ref, gains, assisted=True, **labels)
    free = simulate_run(sim, ref, gains, assisted=False, fall=opts.fall, **labels)
    comparison = {
        run_name: compare_run(
            run, sim, ref, traj, splits, feedforward_split=pred.ds_split, friction=opts.friction
        )
        for run_name, run in (("assisted", assisted), ("free", free))
    }
    provenance = {
        **prediction.provenance,
        "mujoco_version": mujoco.__version__,
        "export_inputs": [
            {"role": f.role, "path": str(f.path), "sha256": f.sha256} for f in plan.inputs
        ],
    }
    return SimulationReport(
        sim=sim,
        gains=gains,
        reference=ref,
        prediction=prediction,
        assisted=assisted,
        free=free,
        comparison=comparison,
        options=_options_dict(opts),
        provenance=provenance,
    )


def _options_dict(opts: SimulateOptions) -> dict[str, Any]:
    return {
        "bandwidth_hz": opts.bandwidth,
        "damping_ratio": opts.damping_ratio,
        "kp_scale": opts.kp_scale,
        "weld_timeconst_s": opts.weld_timeconst,
        "settle_s": opts.settle,
        "ds_split": opts.ds_split,
        "friction": opts.friction,
        "dt_s": opts.dt,
        "compare_rigid": opts.compare_rigid,
        "fall": {
            "height_drop_m": opts.fall.height_drop,
            "tilt_deg": opts.fall.tilt_deg,
            "horizontal_m": opts.fall.horizontal,
        },
    }
