"""The noise floor: measured on the data, and never exactly zero."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toeid.vibration.noise import measure_noise_floor


def _decay(step: float, noise: float, rng: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    t = np.arange(0.0, 4.0, 1 / 240)
    wd = 60.0
    x = 0.2 * np.exp(-0.05 * 60.0 * t) * np.cos(wd * t)
    x = x + np.random.default_rng(rng).normal(0.0, noise, t.size)
    return t, np.round(x / step) * step, wd


def test_a_noisy_tail_gives_the_noise_sd():
    t, x, wd = _decay(1e-9, 1e-3)
    floor = measure_noise_floor(t, x, omega=wd)
    assert floor is not None and floor.source == "still tail"
    assert floor.sd == pytest.approx(1e-3, rel=0.25)


def test_an_exactly_still_tail_is_below_the_resolution_not_zero():
    # A track rounded to 1e-4 rad whose swing has died out: the tail is constant.
    step = 1e-4
    t, x, wd = _decay(step, 0.0)
    assert np.ptp(x[-200:]) == 0.0
    floor = measure_noise_floor(t, x, omega=wd)
    assert floor is not None and floor.source == "resolution"
    assert floor.sd == pytest.approx(step / math.sqrt(12.0), rel=1e-6)


def test_a_record_that_never_moves_has_no_floor():
    t = np.arange(0.0, 2.0, 1 / 240)
    assert measure_noise_floor(t, np.full(t.size, 0.3), omega=60.0) is None
