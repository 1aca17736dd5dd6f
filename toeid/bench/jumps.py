"""Jumps in a logged angle that the joint's own motion cannot make (slips, wraps, glitches).

An encoder that slips or is re-homed, a 2π wrap, two logs pasted one after the other or
one misread sample put a jump into the angle that its derivatives turn into a huge
acceleration spike; the fit then trades J for it (a +0.05 rad step gives J 60× too low).
Around each sample the motion is followed by a robust line through the samples on
either side (the median of their sample-to-sample slopes, the median level); a jump is
where the lines before and after disagree, a misread sample one that is far from the
line through its neighbours. A gap in the timestamps splits the log: across it the
joint may have moved any amount (and the real DC-motor logs show the sample after a
pause read before it, the next one caught up).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from toeid.bench.timebase import mark_gaps
from toeid.errors import DataError

__all__ = ["JUMP_RULE", "AngleJump", "JumpRule", "check_angle_jumps", "find_angle_jumps"]


@dataclass(frozen=True)
class JumpRule:
    """When a change of the angle is a jump.

    A change counts when it exceeds the largest of three floors, so neither fast
    motion, nor noise, nor a coarse encoder reads as a jump.

    Attributes:
        window: Samples on each side that set the local motion; 8 follows the motion
            of a bench log (≥ 20 samples a cycle) within a fraction of one step, and
            its medians ignore one or two bad samples.
        percentile: The percentile of the sample-to-sample change |Δθ| over the
            samples that move (Δθ ≠ 0) taken as the log's normal change [%]; up to 5 %
            of bad samples leave the 95th as it is, and a log at rest most of the time
            is judged by its motion.
        motion_factor: × that normal change; 5 leaves out the largest change of the
            real DC-motor logs (2.2×) and catches a 0.05 rad slip in the shipped knee
            log (16×).
        noise_factor: × the robust sd (1.4826 MAD) of the samples about their local
            line; 30 keeps Gaussian noise (never past 6 sd in 10⁸ samples) out.
        resolution_factor: × the smallest logged step (the encoder's resolution);
            a few counts of backlash or quantisation are never a jump.
        wrap_tolerance: A jump within this fraction of 2π of one turn is called an
            encoder wrap.
    """

    window: int = 8
    percentile: float = 95.0
    motion_factor: float = 5.0
    noise_factor: float = 30.0
    resolution_factor: float = 10.0
    wrap_tolerance: float = 0.05


JUMP_RULE = JumpRule()


class AngleJump(NamedTuple):
    """A jump found in an angle.

    Attributes:
        row: The first sample after the jump, or the misread sample.
        size: Its size in [rad] (the level after minus the level before).
        single: Whether one sample is off (the samples on both sides agree).
        ratio: Its size over the log's typical sample-to-sample change (the
            ``rule.percentile``-th percentile).
    """

    row: int
    size: float
    single: bool
    ratio: float


def _lines(
    x: NDArray[np.float64], a: NDArray[np.float64], w: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Windows of ``w`` samples: their abscissae, values and median slope, one per start."""
    view = np.lib.stride_tricks.sliding_window_view
    slopes = np.diff(a) / np.diff(x)
    return view(x, w), view(a, w), np.median(view(slopes, w - 1), axis=1)


def _level(
    xs: NDArray[np.float64],
    vals: NDArray[np.float64],
    slope: NDArray[np.float64],
    at: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Median level of each window's samples carried along its slope to ``at``."""
    return np.asarray(np.median(vals + slope[:, None] * (at[:, None] - xs), axis=1))


def _changes(
    x: NDArray[np.float64], a: NDArray[np.float64], w: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Steps between the lines before and after each boundary, and each sample's offset.

    Returns:
        (n − 2w + 1,) steps at the boundaries after samples w−1 … n−w−1, and
        (n − 2w,) offsets of samples w … n−w−1 from the line through their neighbours.
    """
    n = a.size
    xs, vals, slope = _lines(x, a, w)
    k = np.arange(w - 1, n - w)
    at = 0.5 * (x[k] + x[k + 1])
    pre, post = slice(0, n - 2 * w + 1), slice(w, n - w + 1)
    steps = _level(xs[post], vals[post], slope[post], at) - _level(
        xs[pre], vals[pre], slope[pre], at
    )
    # A sample against the line through its w neighbours on each side (the slope the
    # mean of the two sides' medians: the sample itself is in neither).
    k = np.arange(w, n - w)
    before, after = slice(0, n - 2 * w), slice(w + 1, n - w + 1)
    both_x = np.concatenate([xs[before], xs[after]], axis=1)
    both_a = np.concatenate([vals[before], vals[after]], axis=1)
    both_slope = np.median(np.stack([slope[before], slope[after]]), axis=0)
    offsets = a[k] - _level(both_x, both_a, both_slope, x[k])
    return steps, offsets


def find_angle_jumps(
    t: NDArray[np.float64], angle: NDArray[np.float64], rule: JumpRule = JUMP_RULE
) -> list[AngleJump]:
    """Jumps and misread samples in a logged angle, in time order.

    Args:
        t: (N,) strictly increasing time in [s].
        angle: (N,) angle in [rad].
        rule: The thresholds.

    Returns:
        The jumps; a misread sample within ``rule.window`` samples of a jump is left out
        (the jump explains it).
    """
    w = rule.window
    steps = np.full(angle.size - 1, np.nan)  # at the boundary after each sample
    offsets = np.full(angle.size, np.nan)
    gap = mark_gaps(t)  # as the fit takes them: the joint may move any amount meanwhile
    ends = [0, *(np.flatnonzero(gap) + 1).tolist(), angle.size]
    for a, b in itertools.pairwise(ends):
        if b - a >= 4 * w:  # shorter stretches between gaps are not judged
            with np.errstate(over="ignore", invalid="ignore"):  # ±1e308 cells: no line
                steps[a + w - 1 : b - w], offsets[a + w : b - w] = _changes(t[a:b], angle[a:b], w)
    # Only the samples that move (so typical > 0): a log resting most of the time (idle
    # before and after one excitation) on a quantised encoder would otherwise have a
    # normal change of 0, and the bend of its excitation would read as misread samples.
    moves = np.abs(np.diff(angle))[~gap]
    moves = moves[moves > 0]
    if not np.any(np.isfinite(offsets)) or not moves.size:
        return []
    typical = float(np.percentile(moves, rule.percentile))
    noise = 1.4826 * float(np.nanmedian(np.abs(offsets)))
    floor = max(
        rule.motion_factor * typical,
        rule.noise_factor * noise,
        rule.resolution_factor * float(moves.min()),
    )
    found: list[AngleJump] = []
    with np.errstate(invalid="ignore"):
        big_steps = np.flatnonzero(np.abs(steps) > floor)
        bad = np.flatnonzero(np.abs(offsets) > floor)
    # The lines straddle a jump over several boundaries: it is where the angle itself
    # moves most in the jump's direction.
    for run in np.split(big_steps, np.flatnonzero(np.diff(big_steps) > w) + 1):
        if run.size:
            size = float(steps[run[np.argmax(np.abs(steps[run]))]])
            k = int(run[np.argmax(np.sign(size) * np.diff(angle)[run])])
            found.append(AngleJump(k + 1, size, False, abs(size) / typical))
    near = {j.row + d for j in found for d in range(-w, w + 1)}
    for k in bad.tolist():
        if k not in near:
            found.append(AngleJump(k, float(offsets[k]), True, abs(offsets[k]) / typical))
    return sorted(found)


def check_angle_jumps(
    t: NDArray[np.float64],
    angle: NDArray[np.float64],
    *,
    where: str,
    line_of: Callable[[int], int],
    rule: JumpRule = JUMP_RULE,
) -> None:
    """Refuse an angle with a jump its motion cannot make, naming the line and the size.

    Args:
        t: (N,) time in [s].
        angle: (N,) angle in [rad].
        where: The file and trial, for the message.
        line_of: Sample → file line.
        rule: The thresholds.

    Raises:
        DataError: The first jump or misread sample, what it looks like and the fix.
    """
    jumps = find_angle_jumps(t, angle, rule)
    if not jumps:
        return
    first, more = jumps[0], len(jumps) - 1
    typical = abs(first.size) / first.ratio
    line = line_of(first.row)
    ratio = f"{first.ratio:.0f}" if first.ratio < 1e4 else f"{first.ratio:.2g}"
    scale = (
        f"{ratio}× the log's normal sample-to-sample change "
        f"(≤ {typical:.2g} rad for {rule.percentile:g} % of its samples)"
    )
    also = f" ({more} more after it)" if more else ""
    if first.single:
        raise DataError(
            f"{where}: the angle sample at line {line} (t = {t[first.row]:.6g} s) is off by "
            f"{first.size:+.3g} rad from the samples around it, {scale}{also}; the joint "
            "cannot move so: fix or delete that row (an encoder read error)"
        )
    turns = first.size / (2.0 * math.pi)
    sizes = np.abs([j.size for j in jumps if not j.single])
    modulus = float(np.median(sizes))
    unwrap = "unwrap the angle (undo each wrap from its line on) or log the multi-turn "
    if round(turns) != 0 and abs(turns - round(turns)) < rule.wrap_tolerance:
        what = f"that is {abs(round(turns))} turn(s) of 2π: it looks like an encoder wrap; "
        what += unwrap + "position"
    elif (
        sizes.size > 1
        and np.ptp(sizes) < rule.wrap_tolerance * modulus
        and np.ptp(angle) < (1.0 + rule.wrap_tolerance) * modulus  # it never leaves one band
    ):
        what = (
            f"all {sizes.size} jumps are of ±{modulus:.3g} rad: it looks like an angle that "
            f"wraps at {modulus:.3g} rad (an encoder counter or a single-turn reading); "
            + unwrap
            + "position"
        )
    else:
        what = "the joint cannot move so: split the log there, or fix the encoder"
    raise DataError(
        f"{where}: the angle jumps by {first.size:+.3g} rad between lines "
        f"{line_of(first.row - 1)} and {line} (t = {t[first.row]:.6g} s), {scale}{also}; "
        f"{what}"
    )
