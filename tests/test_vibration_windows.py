"""The NumPy peaks and window ranges give SciPy's results exactly."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.ndimage import maximum_filter1d, minimum_filter1d
from scipy.signal import find_peaks

from toeid.vibration.windows import peaks_apart, window_range

# Few distinct levels, so flat tops and equal neighbours are common.
signals = arrays(np.float64, st.integers(0, 300), elements=st.integers(-4, 4).map(float)) | arrays(
    np.float64, st.integers(0, 300), elements=st.floats(-1e6, 1e6)
)


@given(signals, st.integers(1, 40))
def test_peaks_apart_is_scipys_find_peaks_with_a_distance(x, distance):
    want = find_peaks(x, distance=distance)[0]
    got = peaks_apart(x, distance)
    if np.unique(x[find_peaks(x)[0]]).size == find_peaks(x)[0].size:
        np.testing.assert_array_equal(got, want)
    else:  # equal heights: SciPy's choice among them depends on its sort; the rule holds
        maxima = find_peaks(x)[0]
        assert np.isin(got, maxima).all() and (np.diff(got) >= distance).all()
        for m in np.setdiff1d(maxima, got):
            near = got[np.abs(got - m) < distance]
            assert near.size and x[near].max() >= x[m]


@given(arrays(np.float64, st.integers(1, 300), elements=st.floats(-1e6, 1e6)), st.data())
def test_window_range_is_max_minus_min_of_every_window(x, data):
    width = data.draw(st.integers(1, x.size))
    k0, n = width // 2, x.size - width + 1
    want = (
        maximum_filter1d(x, width, mode="nearest")[k0 : k0 + n]
        - minimum_filter1d(x, width, mode="nearest")[k0 : k0 + n]
    )
    np.testing.assert_array_equal(window_range(x, width), want)


def test_a_ringing_decay_has_one_peak_a_cycle():
    t = np.linspace(0, 10, 2401)
    rng = np.random.default_rng(1)
    x = np.exp(-0.1 * t) * np.cos(2 * np.pi * t) + 0.01 * rng.standard_normal(t.size)
    np.testing.assert_array_equal(peaks_apart(x, 168), find_peaks(x, distance=168)[0])
    assert peaks_apart(x, 168).size == 11  # t = 0, 1, … 10 s
