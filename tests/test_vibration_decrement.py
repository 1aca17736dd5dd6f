import math

import numpy as np
import pytest

from toeid.vibration import (
    find_extrema,
    free_decay_signal,
    identify_toe,
    log_decrement,
    stiffness_and_damping,
)
from toeid.vibration.decrement import Extrema

WN, ZETA, J = 60.3324, 0.0181, 1.906e-4


def test_paper_arithmetic_gives_its_stiffness_and_damping():
    # Paper §2: ωn = 60.3324 rad/s, ζ = 0.0181, J = K/ωn² → K = 0.6938, C ≈ 0.0004.
    stiffness, _, damping, _ = stiffness_and_damping(WN, ZETA, J)
    assert stiffness == pytest.approx(0.6938, abs=5e-5)
    assert round(damping, 4) == 0.0004
    assert damping == pytest.approx(2 * ZETA * math.sqrt(stiffness * J))


def test_eq1_on_exact_peaks_returns_the_paper_values():
    # Build five cycles of exact peaks with the paper's ωn and ζ and apply Eq. 1.
    delta = 2 * math.pi * ZETA / math.sqrt(1 - ZETA**2)
    period = 2 * math.pi / (WN * math.sqrt(1 - ZETA**2))
    n = 5
    t = period * np.arange(n + 1)
    value = 0.17 * np.exp(-delta * np.arange(n + 1))
    ext = Extrema(t, value, np.ones(n + 1, dtype=np.int64))
    d = log_decrement(ext, side=1, n_cycles=5)
    assert d.n_cycles == n
    assert d.omega_n == pytest.approx(WN, rel=1e-12)
    assert d.zeta == pytest.approx(ZETA, rel=1e-12)
    assert d.period == pytest.approx(period)


def test_uncertainty_propagates_inertia_and_frequency():
    k, k_sd, c, c_sd = stiffness_and_damping(
        WN, ZETA, J, omega_n_sd=0.06, zeta_sd=0.0005, inertia_sd=0.1 * J
    )
    assert k_sd / k == pytest.approx(math.hypot(0.1, 2 * 0.06 / WN))
    assert c_sd / c == pytest.approx(math.sqrt(0.1**2 + (0.0005 / ZETA) ** 2 + (0.06 / WN) ** 2))


@pytest.mark.parametrize("fs", [120, 240])
def test_decrement_with_parabolic_peaks_is_accurate_on_a_clean_signal(fs):
    t, theta = free_decay_signal(fs, rest_angle=0.0, hold=0.0, phase_offset=0.0)
    ext = find_extrema(t, theta, period=2 * math.pi / WN)
    d = log_decrement(ext, side=1)
    assert d.omega_n == pytest.approx(WN, rel=2e-3)
    assert d.zeta == pytest.approx(ZETA, rel=0.01)


def test_extrema_ignore_noise_maxima_at_240_fps():
    t, theta = free_decay_signal(
        240, rest_angle=0.0, hold=0.0, duration=1.5, noise=math.radians(0.3), rng=3
    )
    ext = find_extrema(t, theta, period=2 * math.pi / WN)
    period = 2 * math.pi / (WN * math.sqrt(1 - ZETA**2))
    cycles = (t[-1] - t[0]) / period
    assert ext.sign[0] == -1  # the release itself is not a refined peak, the next trough is
    assert abs(np.count_nonzero(ext.sign == 1) - cycles) <= 1.0
    assert np.all(np.diff(ext.t) > 0.35 * period)
    assert np.all(ext.sign[1:] != ext.sign[:-1])


def test_absolute_angle_biases_the_decrement_but_identify_removes_the_rest_angle():
    # Eq. 1 needs θ relative to rest: a 2° rest angle left in gives ζ about 21 % low.
    rest = math.radians(2.0)
    t, theta = free_decay_signal(240, rest_angle=rest, hold=0.0, phase_offset=0.0)
    period = 2 * math.pi / WN
    wrong = log_decrement(find_extrema(t, theta, period=period), side=1, n_cycles=10)
    right = log_decrement(find_extrema(t, theta - rest, period=period), side=1, n_cycles=10)
    assert wrong.zeta < 0.85 * ZETA
    assert right.zeta == pytest.approx(ZETA, rel=0.01)
    ident = identify_toe(*free_decay_signal(240, rest_angle=rest, noise=1e-4, rng=1), inertia=J)
    assert ident.fit.theta_eq == pytest.approx(rest, abs=1e-4)
    assert ident.decrement is not None
    assert ident.decrement.zeta == pytest.approx(ZETA, rel=0.02)
    assert ident.to_toe_yaml()["rest_angle"] == pytest.approx(rest, abs=1e-4)
