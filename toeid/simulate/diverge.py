"""A simulation that diverged: MuJoCo's instability warnings, turned into a refusal.

When a joint position, velocity or acceleration, or a control, is NaN, infinite or
huge (above ``mjMAXVAL``, 1e10), MuJoCo warns, counts it in ``MjData.warning`` and, for
the states, resets the data to the model's initial pose and carries on. Every step
after that simulates something else, so the first warning ends the run:
:class:`DivergenceCheck`, made once per run and called after every step, raises
:class:`~toeid.errors.SimulationError` naming when, which quantity of which joint, and
what to lower.

MuJoCo's default warning handler prints to the terminal and appends to
``MUJOCO_LOG.TXT`` in the working directory; :func:`mujoco_warnings_logged` routes the
warnings to this module's logger instead, for as long as a run lasts.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np

from toeid.errors import SimulationError

if TYPE_CHECKING:
    import mujoco

__all__ = ["DivergenceCheck", "mujoco_warnings_logged"]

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


class DivergenceCheck:
    """Refuse a run once MuJoCo has flagged a state or a control that is not a number.

    Made once per run: the warnings' indices and a view of their counts in ``d`` are
    found here, so a step costs one count of non-zeros over that view (0.45 µs a call on
    the shipped robot, whose ``mj_step`` takes 14 µs); the message is built only on a hit.

    Args:
        m: The model.
        d: The data the run steps.
        fix: What to lower, for the message.
    """

    def __init__(self, m: mujoco.MjModel, d: mujoco.MjData, *, fix: str) -> None:
        import mujoco

        self._m, self._d, self._fix = m, d, fix
        self._index = {w: int(getattr(mujoco.mjtWarning, w)) for w in _UNSTABLE}
        lo, hi = min(self._index.values()), max(self._index.values())
        # a view, not a copy: it follows d's counts (the four are adjacent in mjtWarning;
        # were they not, a hit is checked against each below)
        self._counts = d.warning.number[lo : hi + 1]

    def __call__(self, *, time: float, run: str) -> None:
        """Check the data after a step.

        Args:
            time: The time the step reached [s] (``d.time`` is reset with the data).
            run: Which run, for the message (``"assisted run"``, ``"settling"``).

        Raises:
            SimulationError: A position, velocity, acceleration or control was NaN,
                infinite or huge; ``time`` and ``joint`` are set.
        """
        if np.count_nonzero(self._counts):
            self._refuse(time, run)

    def _refuse(self, time: float, run: str) -> None:
        m, warning = self._m, self._d.warning
        hit = [w for w, i in self._index.items() if warning[i].number]
        if not hit:
            return
        what, kind = _UNSTABLE[hit[0]]
        index = int(warning[self._index[hit[0]]].lastinfo)
        joint = m.joint(int(m.dof_jntid[index])).name if kind == "dof" else m.actuator(index).name
        raise SimulationError(
            f"the {run} diverged at t = {time:.3f} s: MuJoCo found the {what} of {joint} NaN, "
            f"infinite or huge; {self._fix}",
            time=time,
            joint=joint,
        )
