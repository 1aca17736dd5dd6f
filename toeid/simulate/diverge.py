"""A simulation that diverged: MuJoCo's instability warnings, turned into a refusal.

When a joint position, velocity or acceleration, or a control, is NaN, infinite or
huge (above ``mjMAXVAL``, 1e10), MuJoCo warns, counts it in ``MjData.warning`` and, for
the states, resets the data to the model's initial pose and carries on. Every step
after that simulates something else, so the first warning ends the run:
:func:`check_diverged` raises :class:`~toeid.errors.SimulationError` naming when, which
quantity of which joint, and what to lower.

MuJoCo's default warning handler prints to the terminal and appends to
``MUJOCO_LOG.TXT`` in the working directory; :func:`mujoco_warnings_logged` routes the
warnings to this module's logger instead, for as long as a run lasts.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator
from typing import TYPE_CHECKING

from toeid.errors import SimulationError

if TYPE_CHECKING:
    import mujoco

__all__ = ["check_diverged", "mujoco_warnings_logged"]

logger = logging.getLogger(__name__)

#: MuJoCo's warnings that mean the state or the control is no longer a number, with
#: what each is about (the warning's ``lastinfo`` is a dof or an actuator index).
_UNSTABLE = {
    "mjWARN_BADQPOS": ("position", "dof"),
    "mjWARN_BADQVEL": ("velocity", "dof"),
    "mjWARN_BADQACC": ("acceleration", "dof"),
    "mjWARN_BADCTRL": ("control", "actuator"),
}


@contextlib.contextmanager
def mujoco_warnings_logged() -> Iterator[None]:
    """Send MuJoCo's warnings to the log (debug) instead of the terminal and MUJOCO_LOG.TXT.

    MuJoCo's warning callback is process-wide; the previous one is restored on exit.
    """
    import mujoco

    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda text: logger.debug("MuJoCo: %s", text))
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


def _counts(d: mujoco.MjData) -> list[int]:
    import mujoco

    return [int(d.warning[getattr(mujoco.mjtWarning, w)].number) for w in _UNSTABLE]


def check_diverged(m: mujoco.MjModel, d: mujoco.MjData, *, time: float, run: str, fix: str) -> None:
    """Refuse a run once MuJoCo has flagged a state or a control that is not a number.

    Args:
        m: The model.
        d: The data after a step.
        time: The time the step reached [s] (``d.time`` is reset with the data).
        run: Which run, for the message (``"assisted run"``, ``"settling"``).
        fix: What to lower, for the message.

    Raises:
        SimulationError: A position, velocity, acceleration or control was NaN, infinite
            or huge; ``time`` and ``joint`` are set.
    """
    import mujoco

    counts = _counts(d)
    if not any(counts):
        return
    name = next(w for w, c in zip(_UNSTABLE, counts, strict=True) if c)
    what, kind = _UNSTABLE[name]
    index = int(d.warning[getattr(mujoco.mjtWarning, name)].lastinfo)
    if kind == "dof":
        joint = m.joint(int(m.dof_jntid[index])).name
    else:
        joint = m.actuator(index).name
    raise SimulationError(
        f"the {run} diverged at t = {time:.3f} s: MuJoCo found the {what} of {joint} NaN, "
        f"infinite or huge; {fix}",
        time=time,
        joint=joint,
    )
