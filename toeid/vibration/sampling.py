"""The sampling rate of a record whose sample times jitter or skip.

A phone's variable frame rate, a container that rounds its timestamps to 1 ms (240 fps
stored as steps of 4 and 5 ms), a few dropped frames: the median step then misstates
the rate (250 fps for that 240 fps file), which the record's mean step between the
samples it holds does not. Steps of 1.5 medians (and a timestamp tick) or more are
gaps (missing samples), left out of the mean.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["regular_steps", "sampling_rate"]


def regular_steps(t: NDArray[np.float64], tick: float = 0.0) -> NDArray[np.bool_]:
    """Which steps of ``t`` are no gaps: shorter than 1.5 median steps and one ``tick``.

    ``tick`` is the times' resolution: a 960 fps clip in 1 ms ticks steps by 1 and 2 ms,
    and its 2 ms steps are rounding, not missing frames.
    """
    dt = np.diff(t)
    out: NDArray[np.bool_] = dt < 1.5 * float(np.median(dt)) + tick
    return out


def sampling_rate(t: NDArray[np.float64], tick: float = 0.0) -> float:
    """Samples per unit of ``t`` (at least two increasing times): 1 / the mean regular step."""
    dt = np.diff(t)
    return float(1.0 / np.mean(dt[regular_steps(t, tick)]))
