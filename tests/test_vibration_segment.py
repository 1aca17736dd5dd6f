import math

import numpy as np
import pytest

from toeid.errors import ParameterError
from toeid.vibration import find_release, free_decay_signal, identify_toe

J = 1.906e-4


@pytest.mark.parametrize("fs", [30, 60, 120, 240, 960])
@pytest.mark.parametrize("seed", [0, 1])
def test_release_is_found_just_after_the_hold(fs, seed):
    t, theta = free_decay_signal(fs, hold=0.5, noise=math.radians(0.5), rng=seed)
    rel = find_release(t, theta)
    assert rel.held
    true_release = 0.5 + 0.3 / fs
    # The decay starts after the release, never on a held sample, and loses < 15 ms.
    assert true_release <= rel.time < true_release + 0.015 + 1 / fs
    assert rel.hold_level == pytest.approx(math.radians(12.0), abs=math.radians(0.3))


@pytest.mark.parametrize("fs", [60, 240, 960])
def test_release_of_a_strongly_damped_toe_is_found(fs):
    # ζ = 0.3: the hold's step outweighs the short swing in the spectrum of the whole clip.
    t, theta = free_decay_signal(fs, zeta=0.3, hold=0.5, noise=math.radians(0.1), rng=fs)
    rel = find_release(t, theta)
    assert rel.held
    assert 0.5 < rel.time < 0.52


def test_clip_starting_mid_swing_has_no_hold():
    t, theta = free_decay_signal(120, hold=0.0, noise=math.radians(0.1), rng=2)
    t, theta = t[30:], theta[30:]
    rel = find_release(t, theta)
    assert not rel.held
    assert rel.index == 0


@pytest.mark.parametrize("fs", [60, 240])
@pytest.mark.parametrize("noise_deg", [0.0, 0.05])
def test_a_hold_shorter_than_a_period_is_found(fs, noise_deg):
    # A ball on a string (1.2 Hz) held for 0.3 s: a third of a period. Fitting the
    # held samples as decay put ωn 0.65 % low on the two-tone ball scene.
    wn = 2 * math.pi * 1.2
    t, theta = free_decay_signal(
        fs, omega_n=wn, zeta=0.01, hold=0.3, duration=8.0, noise=math.radians(noise_deg), rng=fs
    )
    rel = find_release(t, theta)
    assert rel.held
    true_release = 0.3 + 0.3 / fs
    assert true_release <= rel.time < true_release + 0.05
    fit = identify_toe(t, theta, inertia=J)
    assert fit.omega_n == pytest.approx(wn, rel=2e-4)


@pytest.mark.parametrize("fs", [60, 240, 960])
@pytest.mark.parametrize("skip", [0.0, 0.25, 0.5])
def test_a_slow_toe_filmed_from_mid_swing_has_no_hold(fs, skip):
    # Starting anywhere in the swing, near a turning point too (skip 0.5 of a period:
    # the first minimum), the record opens with no still stretch.
    wn = 2 * math.pi * 1.2
    t, theta = free_decay_signal(
        fs, omega_n=wn, zeta=0.01, hold=0.0, duration=8.0, noise=math.radians(0.05), rng=3
    )
    k = round(skip * fs / 1.2) + 1
    rel = find_release(t[k:], theta[k:])
    assert not rel.held
    assert rel.index == 0


def test_decay_ends_where_it_sinks_into_the_noise():
    t, theta = free_decay_signal(120, duration=8.0, noise=math.radians(0.5), rng=4)
    ident = identify_toe(t, theta, inertia=J)
    # 10° → 3σ = 1.5°: e^(-ζωn·τ) = 0.15 → τ ≈ 1.7 s after the release at 0.5 s.
    assert 1.6 < ident.t_end < 3.5
    assert ident.t_end < t[-1] - 3.0


def test_start_and_end_overrides_are_used():
    t, theta = free_decay_signal(120, noise=math.radians(0.05), rng=5)
    ident = identify_toe(t, theta, inertia=J, start=0.8, end=2.0)
    assert ident.release is None
    assert ident.t_start == pytest.approx(0.8, abs=1 / 120)
    assert ident.t_end == pytest.approx(2.0, abs=1 / 120)
    assert ident.zeta == pytest.approx(0.0181, rel=0.03)


def test_empty_window_is_a_parameter_error():
    t, theta = free_decay_signal(120, rng=5)
    with pytest.raises(ParameterError, match=r"^end=1.0 s must be after start=2.0 s"):
        identify_toe(t, theta, inertia=J, start=2.0, end=1.0)
    with pytest.raises(ParameterError, match="widen the window"):
        identify_toe(t, theta, inertia=J, start=10.0)


def test_lost_samples_are_left_out():
    t, theta = free_decay_signal(120, noise=math.radians(0.02), rng=6)
    theta = theta.copy()
    theta[200:203] = np.nan
    ident = identify_toe(t, theta, inertia=J)
    assert ident.zeta == pytest.approx(0.0181, rel=0.02)


def test_release_after_a_noise_free_hold_starts_on_the_first_moving_sample():
    # Repeated identical frames make the hold's noise estimate zero.
    t, theta = free_decay_signal(240, hold=0.5, noise=0.0)
    rel = find_release(t, theta)
    assert rel.held
    assert rel.index == 121  # release at 0.5 s + 0.3 frame: sample 121 is the first after it


@pytest.mark.parametrize("kind", ["grab", "shake"])
@pytest.mark.parametrize("fs", [120, 240])
def test_a_disturbance_after_the_decay_ends_the_segment(kind, fs):
    t, theta = free_decay_signal(fs, noise=math.radians(0.1), duration=4.0, rng=fs)
    theta = theta.copy()
    after = t > 2.5
    ramp = np.minimum((t[after] - 2.5) / 0.2, 1.0)
    if kind == "grab":  # the toe is grabbed and pushed to 12° off
        theta[after] += math.radians(12) * ramp
    else:  # the rig is knocked: a new swing at another frequency
        theta[after] += math.radians(6) * ramp * np.sin(40 * (t[after] - 2.5))
    ident = identify_toe(t, theta, inertia=J)
    assert 2.3 < ident.t_end <= 2.5
    assert any("disturbed at" in w for w in ident.warnings)
    assert ident.zeta == pytest.approx(0.0181, rel=0.02)


@pytest.mark.parametrize("fs", [30, 120, 960])
def test_an_undisturbed_decay_is_not_cut(fs):
    for seed in range(5):
        t, theta = free_decay_signal(fs, noise=math.radians(0.5), duration=4.0, rng=seed)
        ident = identify_toe(t, theta, inertia=J)
        assert not any("disturbed" in w for w in ident.warnings)


@pytest.mark.parametrize("seed", range(6))
def test_heavily_damped_toe_in_heavy_noise_is_released_and_refused(seed):
    # ζ = 0.2 with 1° noise on a 10° release: one sample's 10 ms change is noise-sized, and
    # the swing is gone in 2 cycles; the step of the mean still marks the release. Under
    # two cycles rise above the noise, too few for a number.
    from toeid.errors import IdentificationError

    t, theta = free_decay_signal(
        240, zeta=0.2, hold=0.5, duration=1.0, noise=math.radians(1.0), rng=seed
    )
    rel = find_release(t, theta)
    assert rel.held
    assert 0.5 < rel.time < 0.5 + 0.03
    with pytest.raises(IdentificationError, match=r"cycles above the noise"):
        identify_toe(t, theta, inertia=J)


def test_window_statistics_match_a_sliding_window():
    from toeid.vibration.segment import _window_range, window_stats

    x = np.random.default_rng(0).normal(size=500) + 1e3  # offset: cancellation-safe
    for w in (3, 8, 25):
        view = np.lib.stride_tricks.sliding_window_view(x, w)
        mean, sd = window_stats(x, w)
        np.testing.assert_allclose(mean, view.mean(axis=1), rtol=1e-12)
        np.testing.assert_allclose(sd, view.std(axis=1), rtol=1e-6)
        np.testing.assert_allclose(_window_range(x, w), np.ptp(view, axis=1))


def test_a_track_timed_at_a_billion_frames_per_second_is_identified_not_crashed():
    # The shipped clip's motion with its time axis read at 1e9 fps (a wrong --fps):
    # segmentation must not index past the record; ωn scales with the clock.
    t, theta = free_decay_signal(240, noise=math.radians(0.05), rng=6)
    scale = 240 / 1e9
    ident = identify_toe(t * scale, theta, inertia=J)
    assert ident.omega_n * scale == pytest.approx(60.3324, rel=1e-3)


def test_a_half_cycle_too_long_for_its_wide_swing_is_named_and_a_small_one_is_not():
    from toeid.vibration.segment import stalled_swing

    period = 0.1
    t = np.array([0.0, 0.05, 0.10, 0.15, 0.30, 0.35])  # 0.15 → 0.30: 1.5 periods
    wide = np.array([1.0, -0.95, 0.9, -0.86, 0.82, -0.78])
    assert stalled_swing(t, wide, noise_sd=0.001, period=period) == pytest.approx((0.15, 1.5, 0.84))
    small = wide * 0.004  # a swing of 3.4 noise sd: a joint coming to rest
    assert stalled_swing(t, small, noise_sd=0.001, period=period) is None
    steady = np.array([0.0, 0.05, 0.10, 0.15, 0.20, 0.25])
    assert stalled_swing(steady, wide, noise_sd=0.001, period=period) is None
