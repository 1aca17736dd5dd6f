"""Jumps in a logged angle: found where and as large as they were put, and only there."""

import math

import numpy as np
import pytest

from toeid.bench import make_bench_trial, make_plateau_trial, sample_times
from toeid.bench.jumps import find_angle_jumps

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
