"""Peaks and sliding-window extremes of a 1-D signal, in NumPy.

``scipy.signal.find_peaks`` and ``scipy.ndimage.maximum_filter1d`` compute the same, but
importing either package costs about a second (more than fitting a decay); these are the
two pieces the decay fit needs, tested against SciPy's results.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["peaks_apart", "window_range"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def _local_maxima(x: FloatArray) -> IntArray:
    """Indices of local maxima; a flat top's middle sample (left-biased), as SciPy's."""
    d = np.diff(x)
    steps = np.flatnonzero(d != 0)  # x[steps[k] + 1 : steps[k + 1] + 1] is flat
    if steps.size < 2:
        return np.empty(0, dtype=np.int64)
    rise = d[steps[:-1]] > 0
    fall = d[steps[1:]] < 0
    left = steps[:-1][rise & fall] + 1
    right = steps[1:][rise & fall]
    return np.asarray((left + right) // 2, dtype=np.int64)


def peaks_apart(x: FloatArray, distance: int) -> IntArray:
    """Local maxima of ``x`` at least ``distance`` samples apart, the higher ones kept.

    The result of ``scipy.signal.find_peaks(x, distance=distance)[0]``: candidates are
    taken highest first (ties: the later one), and each removes the candidates closer
    than ``distance`` samples to it.

    Args:
        x: The signal, shape (N,).
        distance: Least separation of two peaks in [samples], >= 1.

    Returns:
        Peak indices, ascending.
    """
    peaks = _local_maxima(np.asarray(x, dtype=float))
    if distance <= 1 or peaks.size < 2:
        return peaks
    keep = np.ones(peaks.size, dtype=bool)
    order = np.argsort(x[peaks], kind="stable")[::-1]
    for i in order.tolist():
        if not keep[i]:
            continue
        j = i - 1
        while j >= 0 and peaks[i] - peaks[j] < distance:
            keep[j] = False
            j -= 1
        j = i + 1
        while j < peaks.size and peaks[j] - peaks[i] < distance:
            keep[j] = False
            j += 1
    return peaks[keep]


def _running_max(x: FloatArray, width: int) -> FloatArray:
    """max(x[i : i + width]) for every full window, O(N) (van Herk / Gil–Werman)."""
    n = x.size
    blocks = -(-n // width)
    padded = np.full(blocks * width, -np.inf)
    padded[:n] = x
    rows = padded.reshape(blocks, width)
    ahead = np.maximum.accumulate(rows, axis=1).ravel()  # max from each block's start
    behind = np.maximum.accumulate(rows[:, ::-1], axis=1)[:, ::-1].ravel()  # to its end
    m = n - width + 1
    return np.maximum(behind[:m], ahead[width - 1 : width - 1 + m])


def window_range(x: FloatArray, width: int) -> FloatArray:
    """Range (max − min) of every window ``x[k : k + width]``, shape (N − width + 1,).

    Args:
        x: The signal, shape (N,), N >= width.
        width: Window length in [samples], >= 1.
    """
    x = np.asarray(x, dtype=float)
    return _running_max(x, width) + _running_max(-x, width)
