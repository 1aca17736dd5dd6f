"""Jumps in a logged angle: found where and as large as they were put, and only there."""

import math

import numpy as np
import pytest

from toeid.bench import bench_trial, make_bench_trial, make_plateau_trial, sample_times
from toeid.bench.jumps import check_angle_jumps, find_angle_jumps
from toeid.bench.signals import resample_trial

TRUTH = {"inertia": 0.787, "viscous": 5.375, "coulomb": 2.852}  # data/bench/truth.yaml, knee


def _trial(seed):
    rng = np.random.default_rng(seed)
    t = sample_times(10.0, dt=2e-3, jitter=1e-4, rng=rng)
    return t, make_bench_trial(t, **TRUTH, noise=0.15, counts_per_rev=16384, rng=rng).angle


@pytest.mark.parametrize("seed", range(5))
def test_a_clean_log_has_no_jump(seed):
    t, angle = _trial(seed)
    assert find_angle_jumps(t, angle) == []


def test_constant_speed_ramps_have_no_jump():
    t = sample_times(12.0, dt=1e-3)
    knots = ((0.0, 0.0), (1.0, 4.0), (5.0, 4.0), (6.0, -4.0), (10.0, -4.0), (11.0, 0.0))
    s = make_plateau_trial(t, knots=knots, **TRUTH, counts_per_rev=4096)
    assert find_angle_jumps(t, s.angle) == []


@pytest.mark.parametrize("size", [0.02, -0.05, 1.0, 2 * math.pi])
def test_a_step_is_found_at_its_row_with_its_size(size):
    t, angle = _trial(7)
    angle[3000:] += size
    (jump,) = find_angle_jumps(t, angle)
    assert (jump.row, jump.single) == (3000, False)
    assert jump.size == pytest.approx(size, abs=0.005)


def test_one_misread_sample_is_found_as_a_single_sample():
    t, angle = _trial(8)
    angle[1234] -= 0.3
    (jump,) = find_angle_jumps(t, angle)
    assert (jump.row, jump.single) == (1234, True)
    assert jump.size == pytest.approx(-0.3, abs=0.005)


def test_a_sample_read_before_a_pause_in_the_logging_is_no_jump():
    # As in a real DC-motor log: after a pause of 10 steps the first sample holds the
    # angle read before it, the next one has caught up; across a gap nothing is judged.
    t, angle = _trial(9)
    t[2000:] += 0.020
    angle[2000] = angle[1999]
    assert find_angle_jumps(t, angle) == []


def test_the_angle_is_judged_apart_across_the_gaps_the_fit_finds():
    # A step of 4.5 median steps is no gap, one of 5.5 is: a jump across the first is
    # found, across the second it is motion while nothing was logged.
    t, angle = _trial(10)
    t[1500:] += 3.5 * 2e-3
    t[3500:] += 4.5 * 2e-3
    angle[1500:] += 0.3
    angle[3500:] += 0.3
    (jump,) = find_angle_jumps(t, angle)
    assert jump.row == 1500
    trial = bench_trial("gaps", t, np.ones_like(t), velocity=np.gradient(angle, t))
    assert resample_trial(trial).gaps == ((t[3499], t[3500]),)


def _resting_log(hz, amplitude, start, stop, counts_per_rev):
    """10 s at 1 kHz, at rest but for a sine between ``start`` and ``stop`` [s], quantised."""
    t = np.arange(10_000) / 1000.0
    moving = (t >= start) & (t < stop)
    angle = np.where(moving, amplitude * np.sin(2 * math.pi * hz * (t - start)), 0.0)
    count = 2 * math.pi / counts_per_rev
    return t, np.round(angle / count) * count


@pytest.mark.parametrize("counts_per_rev", [16384, 4096])
def test_a_log_at_rest_but_for_one_burst_has_no_jump(counts_per_rev):
    # 96 % of the samples do not move: the normal change is that of the ones that do
    # (over all samples it was 0, and the burst's own bend read as misread samples).
    t, angle = _resting_log(5.0, 0.5, 5.0, 5.4, counts_per_rev)
    assert np.mean(np.diff(angle) == 0) > 0.95
    assert find_angle_jumps(t, angle) == []
    check_angle_jumps(t, angle, where="log.csv", line_of=lambda k: k + 2)


@pytest.mark.parametrize("counts_per_rev", [16384, 4096])
@pytest.mark.parametrize("rest", [False, True])
def test_a_step_in_a_3_hz_log_is_found_at_rest_or_not(counts_per_rev, rest):
    start, stop = (4.0, 6.0) if rest else (0.0, 10.0)
    t, angle = _resting_log(3.0, 0.3, start, stop, counts_per_rev)
    angle[5100:] += 0.05
    (jump,) = find_angle_jumps(t, angle)
    assert (jump.row, jump.single) == (5100, False)
    assert jump.size == pytest.approx(0.05, abs=0.005)
