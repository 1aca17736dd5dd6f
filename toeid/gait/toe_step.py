"""The largest sampling step that still shows the passive toe's ringing.

A swinging toe rings at ωn = √(K / (J + M·L²)) (Eq. 9). Its angle, the torques it feeds
and the energy summed over the samples follow it only with several samples a period: at
a tenth of the period 2π/ωn the shipped toe (ωn 60.3 rad/s, period 0.104 s) keeps its
swing range within 0.01° and the walk's ∫|P| within 0.15 % of the 1 ms walk's
(1315.9 J for 1314.0 J); at 0.04 s its swing's largest angle fell from 7.49° to 5.17°
and ∫|P| fell 3 % (1273.0 J).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from toeid.errors import DataError, ParameterError

if TYPE_CHECKING:
    from toeid.robot import Robot

__all__ = [
    "SAMPLES_PER_PERIOD",
    "check_log_step",
    "check_toe_step",
    "dt_origin",
    "toe_omega_n",
    "toe_step_limit",
]

#: Fewest samples per period 2π/ωn of the free toe.
SAMPLES_PER_PERIOD = 10


def toe_omega_n(robot: Robot) -> float | None:
    """The passive toe's natural frequency ωn = √(K / (J + M·L²)) [rad/s] (Eq. 9).

    Args:
        robot: The robot (its toe K and the toe link's inertia about the joint).

    Returns:
        ωn, or ``None`` for rigid feet or a toe without stiffness.
    """
    inertia = robot.toe_link.inertia_about_joint
    if robot.rigid_feet or not robot.toe_joints or robot.toe_stiffness <= 0 or inertia <= 0:
        return None
    return math.sqrt(robot.toe_stiffness / inertia)


def toe_step_limit(robot: Robot) -> float | None:
    """The largest sample step [s] for the robot's passive toe: 2π/(ωn·10).

    Args:
        robot: The robot.

    Returns:
        The step [s], or ``None`` where :func:`toe_omega_n` is.
    """
    wn = toe_omega_n(robot)
    return None if wn is None else 2.0 * math.pi / (wn * SAMPLES_PER_PERIOD)


def dt_origin(dt: float | None, gait_file: object = None) -> str:
    """Where a walk's sampling step comes from, to start its messages.

    Args:
        dt: The ``dt`` option, or ``None`` for the gait file's.
        gait_file: The gait file, or ``None`` for the shipped gait.

    Returns:
        ``dt=<value>`` (a command shows its flag) or ``<gait file>:dt``.
    """
    return f"dt={dt}" if dt is not None else f"{gait_file or 'the shipped gait'}:dt"


def check_toe_step(robot: Robot, dt: float, *, source: str | None = None) -> None:
    """Refuse a sampling step too coarse for the robot's passive toe.

    Args:
        robot: The robot.
        dt: The walk's sample step [s].
        source: Where ``dt`` comes from (:func:`dt_origin`), to start the message.

    Raises:
        ParameterError: ``dt`` above :func:`toe_step_limit` (``key`` is ``dt``).
    """
    limit = toe_step_limit(robot)
    if limit is None or dt <= limit:
        return
    from toeid.gait.toe import MIN_DT

    fix = (
        f"use dt <= {_down(limit)} s"
        if limit >= MIN_DT
        else f"no step from {MIN_DT:g} s up follows it: a toe this stiff is rigid, use "
        "rigid_feet=True"
    )
    start = "" if source is None else f"{source}: "
    raise ParameterError(f"{start}{_too_coarse(robot, f'a step of {dt:g} s', fix)}", key="dt")


def check_log_step(robot: Robot, step: float, *, path: str) -> None:
    """Refuse a motion log sampled too coarsely for the robot's passive toe.

    Args:
        robot: The robot.
        step: The log's median time step [s].
        path: The log, for the message.

    Raises:
        DataError: ``step`` above :func:`toe_step_limit`.
    """
    limit = toe_step_limit(robot)
    if limit is None or step <= limit:
        return
    fix = f"log the motion at a step of at most {_down(limit)} s"
    raise DataError(f"{path}: {_too_coarse(robot, f'its median time step {step:.4g} s', fix)}")


def _too_coarse(robot: Robot, step: str, fix: str) -> str:
    """The refusal of ``step`` (above :func:`toe_step_limit`), why, and ``fix``."""
    wn = toe_omega_n(robot)
    assert wn is not None  # a limit exists
    return (
        f"{step} is too coarse for the passive toe: it rings at ωn = {wn:.4g} rad/s (K "
        f"{robot.toe_stiffness:.4g} N·m/rad, J {robot.toe_link.inertia_about_joint:.4g} "
        f"kg·m²), a period 2π/ωn of {2 * math.pi / wn:.4g} s, and a step above a "
        f"{SAMPLES_PER_PERIOD}th of it misses the swing's peaks (its range, torques and "
        f"energy come out wrong); {fix}"
    )


def _down(value: float) -> str:
    """``value`` rounded down to 3 significant digits (so the step shown is allowed)."""
    digits = 2 - math.floor(math.log10(value))
    return f"{math.floor(value * 10**digits) / 10**digits:.{max(digits, 0)}f}"
