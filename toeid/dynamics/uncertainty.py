"""The parameter files' uncertainty carried through a prediction (``predict --uncertainty N``).

:func:`propagate_uncertainty` draws N parameter sets (:mod:`toeid.dynamics.draws`) and runs
each as a full prediction on :class:`toeid.parallel.Engine` (this process, a local Dask
cluster or ``TOEID_SCHEDULER``'s): the toed walk is planned with the draw's K and C (the
swinging toe's Eq. 9 ODE), solved (Eq. 11) and given the draw's transmission (Eq. 12),
by the same calls as the deterministic prediction (:func:`toeid.gait.plan_walk`,
:func:`toeid.dynamics.predict`). A rigid-foot walk carries no toe parameter, so its
plan and multibody torques are the deterministic run's, and each draw re-evaluates its
transmission torques with the same transmission draw as the toed walk (paired draws).

The draws are made here, before any work is shipped, from one generator: a run is
reproduced exactly by its seed, wherever its draws run.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from toeid.dynamics.draws import ParameterDistribution, parameter_distribution
from toeid.dynamics.energy import PHASES
from toeid.dynamics.groups import group_energies, joint_group, joint_groups
from toeid.dynamics.prediction import Prediction
from toeid.dynamics.transmission import map_transmission, transmission_torques
from toeid.dynamics.uncertainty_result import UncertaintyResult
from toeid.errors import ParameterError

if TYPE_CHECKING:
    from toeid.gait import GaitParams
    from toeid.parallel.engine import EngineOptions
    from toeid.params.toe import ToeJointParams
    from toeid.params.transmission import TransmissionFile
    from toeid.robot import Robot

__all__ = ["MIN_DRAWS", "headline_numbers", "propagate_uncertainty", "quiet_warnings"]

logger = logging.getLogger(__name__)

#: Fewest draws that give an sd (one draw has no spread).
MIN_DRAWS = 2

#: A draw's headline numbers: toed walk, and the rigid walk (``None`` without one).
DrawResult = tuple[dict[str, float], dict[str, float] | None]


def headline_numbers(pred: Prediction) -> dict[str, float]:
    """The numbers the uncertainty is reported for, from one prediction.

    Whole-robot ∫|P| dt and its phases; per joint group (both legs, ``r_knee`` and
    ``l_knee`` → ``knee``) ∫|P| dt, per phase, and the larger peak torque and power of
    the two legs; the planner's minimum ZMP margin when known.

    Args:
        pred: A prediction.

    Returns:
        Name → value: ``energy``, ``energy_<phase>``, ``energy_<group>``,
        ``energy_<group>_<phase>`` [J], ``peak_torque_<group>`` [N·m],
        ``peak_power_<group>`` [W], ``min_zmp_margin_m`` [m].
    """
    totals = pred.totals()
    table = pred.joint_table()
    phases = pred.phase_energy()
    out = {"energy": totals["energy"], **{f"energy_{ph}": totals[f"energy_{ph}"] for ph in PHASES}}
    for g, (energy, per_phase) in group_energies(pred.joints, table, phases).items():
        out[f"energy_{g}"] = energy
        for ph in PHASES:
            out[f"energy_{g}_{ph}"] = per_phase[ph]
    groups = {g: [j for j in pred.joints if joint_group(j) == g] for g in joint_groups(pred.joints)}
    for g, members in groups.items():
        out[f"peak_torque_{g}"] = max(table[j]["peak_torque"] for j in members)
        out[f"peak_power_{g}"] = max(table[j]["peak_power"] for j in members)
    if pred.stability_margin is not None:
        out["min_zmp_margin_m"] = float(np.min(pred.stability_margin))
    return out


@dataclass(frozen=True, eq=False)
class DrawInputs:
    """What the engine ships to its workers once (they never open the user's files).

    Attributes:
        robot: The robot of the deterministic prediction.
        gait: Its gait (at the run's step).
        dt: The planner step given to :func:`toeid.gait.plan_walk` (``None``: the gait's).
        transmission: The transmission file (``None``: none).
        transmission_path: Its name, for messages.
        distribution: The parameters' distribution.
        ds_split: Double-support split.
        friction: Friction coefficient μ.
        rigid: The deterministic rigid-foot prediction, if compared.
    """

    robot: Robot
    gait: GaitParams
    dt: float | None
    transmission: TransmissionFile | None
    transmission_path: str
    distribution: ParameterDistribution
    ds_split: str
    friction: float
    rigid: Prediction | None = None


def draw_batch(
    inputs: DrawInputs, batch: Sequence[tuple[int, tuple[float, ...]]]
) -> list[tuple[int, DrawResult]]:
    """Engine task: the headline numbers of each draw (toed walk, and rigid feet)."""
    from toeid.dynamics.prediction import predict
    from toeid.dynamics.trajectory import Trajectory
    from toeid.gait import plan_walk

    out: list[tuple[int, DrawResult]] = []
    dist = inputs.distribution
    with quiet_warnings():
        for i, values in batch:
            x = np.asarray(values, dtype=float)
            robot = inputs.robot
            toe = dist.toe_at(x)
            if toe is not None:
                robot = dataclasses.replace(robot, toe_stiffness=toe[0], toe_damping=toe[1])
            tfile = inputs.transmission
            if tfile is not None:
                tfile = dist.transmission_at(x, tfile)
            mapping = map_transmission(
                tfile,
                robot.actuated_joints,
                passive=robot.toe_joints,
                path=inputs.transmission_path,
            )
            traj = Trajectory.from_gait(plan_walk(robot, inputs.gait, dt=inputs.dt))
            pred = predict(
                robot,
                traj,
                transmission_map=mapping,
                ds_split=inputs.ds_split,
                friction=inputs.friction,
            )
            rigid = None
            if inputs.rigid is not None:
                r = inputs.rigid
                rigid = headline_numbers(
                    dataclasses.replace(
                        r, tau_transmission=transmission_torques(mapping, r.joints, r.qd, r.qdd)
                    )
                )
            out.append((i, (headline_numbers(pred), rigid)))
    return out


def propagate_uncertainty(
    prediction: Prediction,
    robot: Robot,
    gait: GaitParams,
    *,
    draws: int,
    toe: ToeJointParams | None,
    transmission: TransmissionFile | None,
    transmission_path: str = "transmission.yaml",
    rigid: Prediction | None = None,
    dt: float | None = None,
    ds_split: str = "pinv",
    friction: float = 0.6,
    rng: np.random.Generator | int | None = None,
    engine: EngineOptions | None = None,
) -> UncertaintyResult:
    """Carry the parameter files' uncertainty through the prediction by Monte Carlo.

    Args:
        prediction: The deterministic prediction (the nominal numbers).
        robot: Its robot.
        gait: Its gait, at the run's step.
        draws: Number of parameter sets N (≥ 2).
        toe: The identified toe (``None``: rigid feet, K and C not drawn).
        transmission: The transmission file (``None``: none).
        transmission_path: Its name, for messages.
        rigid: The deterministic rigid-foot prediction; given, each draw also yields the
            rigid walk's numbers with the same transmission draw (paired).
        dt: The planner step of the deterministic run (``None``: the gait's).
        ds_split: Its double-support split.
        friction: Its friction coefficient μ.
        rng: A generator, or a seed for ``numpy.random.default_rng`` (``None``: a fresh
            seed, recorded in the result).
        engine: Where the draws run (default: a local cluster, or ``TOEID_SCHEDULER``).

    Returns:
        Mean, sd, 95 % interval and variance shares of every headline number.

    Raises:
        ParameterError: Fewer than 2 draws, or an sd too large for physical draws.
        KeyboardInterrupt: After the engine's futures are cancelled and its cluster closed.
    """
    from toeid.parallel.engine import Engine, EngineOptions

    if isinstance(draws, bool) or not isinstance(draws, int) or draws < MIN_DRAWS:
        raise ParameterError(
            f"uncertainty must be a number of draws >= {MIN_DRAWS} (one draw has no spread), "
            f"got {draws}",
            key="uncertainty",
        )
    seed: int | None = None
    if not isinstance(rng, np.random.Generator):
        entropy = np.random.SeedSequence().entropy if rng is None else rng
        seed = int(entropy) if isinstance(entropy, int) else None
        rng = np.random.default_rng(seed)
    dist = parameter_distribution(toe, transmission)
    x = dist.draw(draws, rng)
    inputs = DrawInputs(
        robot=robot,
        gait=gait,
        dt=dt,
        transmission=transmission,
        transmission_path=transmission_path,
        distribution=dist,
        ds_split=ds_split,
        friction=friction,
        rigid=rigid,
    )
    point_seconds = 4e-4 * len(prediction.t)
    start = time.perf_counter()
    options = engine or EngineOptions()
    with Engine[DrawResult](
        dataclasses.replace(options, task_seconds=max(point_seconds, options.task_seconds)),
        points=draws,
    ) as eng:
        where = eng.where
        got = eng.run(
            draw_batch,
            eng.share(inputs),
            [(i, tuple(map(float, row))) for i, row in enumerate(x)],
            point_seconds=point_seconds,
        )
    results = [got[i] for i in range(draws)]
    return UncertaintyResult.from_draws(
        dist,
        x,
        [r[0] for r in results],
        None if rigid is None else [r[1] or {} for r in results],
        nominal=headline_numbers(prediction),
        nominal_rigid=None if rigid is None else headline_numbers(rigid),
        seed=seed,
        seconds=time.perf_counter() - start,
        where=where,
    )


@contextlib.contextmanager
def quiet_warnings() -> Iterator[None]:
    """Hold back toeid's warnings while draws are made or run: the nominal run gave them."""
    log = logging.getLogger("toeid")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)
