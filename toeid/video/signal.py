"""From marker positions to the signal: dropouts, angle or displacement, motion blur."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from toeid.errors import TrackingError
from toeid.video.hinge import principal_displacement, spectral_omega

__all__ = ["bridge_gaps", "estimate_blur", "find_duplicates", "marker_signal"]


def _runs(lost: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """(first, last) index of each run of True."""
    d = np.diff(np.concatenate([[0], lost.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1, strict=True))


def bridge_gaps(
    positions: NDArray[np.float64],
    t: NDArray[np.float64],
    frames: NDArray[np.int64],
    *,
    max_gap: int,
    hint: str,
) -> tuple[NDArray[np.float64], NDArray[np.bool_], slice, list[str]]:
    """Fill short dropouts by a cubic through two samples each side; fail on long ones.

    The bridged samples only keep the track continuous (the fit leaves them out),
    so a dropout is short when it is short against the motion: up to ``max_gap``
    frames, or a quarter of the markers' fastest period if that is longer (a slow
    pendulum filmed at 60 fps can lose its marker for 5 frames in a highlight and
    still be followed). Losses at the very start or end of the track are trimmed
    rather than extrapolated, and so is everything up to a long loss in the first
    third of the track (a finger on the toe at the release), with a warning.

    Args:
        positions: (N, M, 2) centroids [px], NaN where lost.
        t: (N,) times [s].
        frames: (N,) decoded frame indices (for messages).
        max_gap: Longest run of lost frames always filled [frames] (the limit is a
            quarter of the swing's period when that is longer).
        hint: How to fix a long loss, appended to the error.

    Returns:
        Filled positions, (N,) bridged flags, the slice of samples kept, warnings.

    Raises:
        TrackingError: A marker lost for longer than that inside the track, or for
            most of it.
    """
    pos = positions.copy()
    n = pos.shape[0]
    lost_any = np.asarray(np.isnan(pos).any(axis=(1, 2)), dtype=bool)
    good = np.flatnonzero(~lost_any)
    if good.size < max(8, n // 2):
        raise TrackingError(
            f"markers tracked in only {good.size} of {n} frames; {hint}",
            frame_range=(int(frames[0]), int(frames[-1])),
        )
    max_gap = max(max_gap, _quarter_period(pos, t))
    sl = slice(int(good[0]), int(good[-1]) + 1)
    warns = []
    if sl.start > 0 or sl.stop < n:
        warns.append(
            f"markers not found in the first {sl.start} and last {n - sl.stop} frame(s); "
            "those frames are left out"
        )
    # A long loss early on (a finger on the toe at the release) only cuts the start.
    early = [
        (m, a, b)
        for m in range(pos.shape[1])
        for a, b in _runs(np.isnan(pos[sl, m, 0]))
        if b - a + 1 > max_gap and sl.start + b < n // 3
    ]
    if early:
        m, a, b = max(early, key=lambda r: r[2])
        a, b = a + sl.start, b + sl.start
        resume = b + 1 + int(np.argmax(~lost_any[b + 1 :]))
        warns.append(
            f"marker {m + 1} lost from frame {int(frames[a])} to {int(frames[b])} near the start; "
            f"using the frames from {int(frames[resume])} ({t[resume]:.3f} s) on, pass start= "
            "to choose"
        )
        sl = slice(resume, sl.stop)
    bridged = np.zeros(n, dtype=bool)
    for m in range(pos.shape[1]):
        lost = np.isnan(pos[:, m, 0])
        lost[: sl.start] = False
        lost[sl.stop :] = False
        for a, b in _runs(lost):
            if b - a + 1 > max_gap:
                dur = float(t[min(b + 1, n - 1)] - t[max(a - 1, 0)])
                raise TrackingError(
                    f"marker {m + 1} lost from frame {int(frames[a])} to {int(frames[b])} "
                    f"({t[a]:.3f}–{t[b]:.3f} s: {dur:.2f} s, more than {max_gap} frames); "
                    f"{hint} (e.g. end={t[max(a - 1, 0)]:.3f} or start="
                    f"{t[min(b + 1, n - 1)]:.3f})",
                    frame_range=(int(frames[a]), int(frames[b])),
                )
            ok = ~np.isnan(pos[:, m, 0])
            before = np.flatnonzero(ok[:a])[-2:]
            after = a + np.flatnonzero(ok[a:])[:2]
            nb = np.concatenate([before, after])
            deg = min(3, nb.size - 1)
            tt = t[nb] - t[a]
            for k in (0, 1):
                coef = np.polyfit(tt, pos[nb, m, k], deg)
                pos[a : b + 1, m, k] = np.polyval(coef, t[a : b + 1] - t[a])
            bridged[a : b + 1] = True
    if bridged.any():
        warns.append(f"{int(bridged.sum())} frame(s) with a marker briefly lost were interpolated")
    return pos, bridged, sl, warns


def _quarter_period(pos: NDArray[np.float64], t: NDArray[np.float64]) -> int:
    """A quarter of the dominant period [frames] of the marker moving most (0 if unknown).

    From the spectrum of its velocity along its main direction: a velocity has no
    step where a held toe is released, which would otherwise pass for a slow swing.
    """
    dt = np.diff(t)
    if dt.size < 16 or not np.all(np.isfinite(dt)) or float(np.median(dt)) <= 0:
        return 0
    fps = 1.0 / float(np.median(dt))
    moves = [principal_displacement(pos[:, m]) for m in range(pos.shape[1])]
    spread = [-1.0 if d is None else float(np.ptp(d[0])) for d in moves]
    found = moves[int(np.argmax(spread))]
    if found is None or max(spread) <= 0:
        return 0
    omega = spectral_omega(np.diff(found[0]), fps)
    return int(0.25 * 2 * math.pi / omega * fps) if omega > 0 else 0


def marker_signal(
    positions: NDArray[np.float64], pivot: tuple[float, float] | None
) -> tuple[NDArray[np.float64], Literal["angle", "displacement"]]:
    """The vibration signal from marker positions.

    Two markers: θ = unwrap(atan2(−(y2 − y1), x2 − x1)), counter-clockwise as seen
    (image y points down). One marker with a pivot: the same angle of the line
    pivot → marker. One marker without: displacement along the principal axis of
    its motion [px] about its mean position, the axis pointing right (or up when
    vertical).

    Args:
        positions: (N, M, 2) centroids [px].
        pivot: Hinge (x, y) [px] for one-marker mode, or None.

    Returns:
        (N,) signal and its quantity.
    """
    if positions.shape[1] == 2:
        d = positions[:, 1] - positions[:, 0]
        return np.unwrap(np.arctan2(-d[:, 1], d[:, 0])), "angle"
    p = positions[:, 0]
    if pivot is not None:
        d = p - np.asarray(pivot, dtype=np.float64)
        return np.unwrap(np.arctan2(-d[:, 1], d[:, 0])), "angle"
    c = p - p.mean(axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    axis = vt[0]
    if axis[0] < -1e-9 or (abs(axis[0]) <= 1e-9 and axis[1] > 0):
        axis = -axis
    disp: NDArray[np.float64] = c @ axis
    return disp, "displacement"


def estimate_blur(
    positions: NDArray[np.float64], covs: list[NDArray[np.float64]]
) -> tuple[float | None, float | None]:
    """Motion-blur length at the fastest frames, from the markers' elongation.

    A disk of radius r smeared over a length L has variance r²/4 + L²/12 along the
    motion and r²/4 across it, so L = √(12·(λ1 − λ2)) of the weighted second
    moments. The still frames' elongation (pixel grid, noise) is removed in
    quadrature.

    Args:
        positions: (N, M, 2) centroids [px].
        covs: Per marker, (N, 3) second moments (xx, yy, xy) [px²].

    Returns:
        Blur length [px] and blur over the distance moved per frame interval
        (≈ exposure fraction); None when there are too few frames, and the fraction
        None when the frame rate is too low to know the speed.
    """
    m = int(
        np.argmax([np.nanstd(positions[:, k], axis=0).sum() for k in range(positions.shape[1])])
    )
    p = positions[:, m]
    cov = covs[m]
    if p.shape[0] < 20:
        return None, None
    speed = np.full(p.shape[0], np.nan)
    speed[1:-1] = np.hypot(*(p[2:] - p[:-2]).T) / 2.0
    step = np.full(p.shape[0], np.nan)
    step[1:-1] = np.hypot(*(p[1:-1] - p[:-2]).T)
    tr = cov[:, 0] + cov[:, 1]
    det = cov[:, 0] * cov[:, 1] - cov[:, 2] ** 2
    lam = 2 * np.sqrt(np.maximum(tr * tr / 4 - det, 0.0))
    ok = np.isfinite(speed) & np.isfinite(lam)
    if ok.sum() < 20:
        return None, None
    s, lam, one = speed[ok], lam[ok], step[ok]
    fast = s >= np.percentile(s, 90)
    slow = s <= np.percentile(s, 10)
    l2 = 12.0 * (float(np.median(lam[fast])) - float(np.median(lam[slow])))
    blur = float(np.sqrt(max(l2, 0.0)))
    v = float(np.median(s[fast]))
    # The speed per frame interval is only known when the motion is smooth on the
    # frame grid (one-frame and two-frame differences agree), not at a few frames a cycle.
    smooth = abs(float(np.median(one[fast])) / v - 1.0) < 0.15 if v > 0 else False
    frac = blur / v if v > 0.5 and smooth else None
    return blur, frac


def find_duplicates(pos: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Frames that repeat the previous image while the markers move.

    A camera that misses a capture re-sends the last image with a new timestamp;
    after lossy coding it is not bit-identical, but the markers stand still for one
    frame in the middle of a motion and then jump twice as far in the same
    direction. A turning point also stands still, but the motion reverses there.

    Args:
        pos: (N, M, 2) centroids [px].

    Returns:
        (N,) True for duplicated frames.
    """
    n = pos.shape[0]
    dups = np.zeros(n, dtype=bool)
    if n < 4:
        return dups
    flat = [tuple(row) for row in pos.reshape(n, -1).tolist()]

    def diff(a: int, b: int) -> list[float]:
        return [p - q for p, q in zip(flat[a], flat[b], strict=True)]

    def norm(v: list[float]) -> float:
        return math.sqrt(sum(c * c for c in v))

    k_prev, k = 0, 1  # the last two kept frames before i
    for i in range(2, n - 1):
        before = diff(k, k_prev)
        nb = norm(before)
        # NaN (lost) fails every comparison below, so such frames are kept.
        if not nb > 0.3 or not norm(diff(i, k)) < 0.15 * nb:
            k_prev, k = k, i
            continue
        j = i + 1  # the next frame that moved (a run of repeats stands still)
        while j < n - 1 and j - i < 4:
            if norm(diff(j, i)) >= 0.15 * nb:
                break
            j += 1
        after = diff(j, i)
        if sum(a * b for a, b in zip(after, before, strict=True)) > 0.5 * nb * nb:
            dups[i] = True
            continue
        k_prev, k = k, i
    return dups
