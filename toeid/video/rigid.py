"""Whether two followed candidates move as one rigid link about a fixed hinge.

Both markers sit on one link that turns about a hinge, so while they move their
distance stays constant and their positions are one rotation about a common fixed
point. :func:`rigid_fit` fits that model to two tracks; the pair scores, the
tolerances and the link of a chosen pair follow from it.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.video.follow import Follower
from toeid.video.link import RigidLink

__all__ = [
    "MIN_INLIER_SHARE",
    "RigidFit",
    "link_of",
    "rank_pairs",
    "rigid_fit",
    "rigid_pair",
    "rigid_pairs",
    "track_of",
]


@dataclass(frozen=True)
class RigidFit:
    """How well two tracks fit one link turning about a fixed hinge.

    Frames in which the markers' distance strays from its median by more than the
    tolerance are outliers (one of the two was located on something else); the
    rotation and every figure below come from the other frames.

    Attributes:
        residual_px: RMS distance of the positions from the fitted rotation [px].
        distance_sd_px: Standard deviation of the markers' distance [px].
        distance_px: Median distance between the markers [px].
        pivot: Fitted hinge (x, y) [px] (far away for a translation).
        frames: Frames in which both were located.
        residual_a_px: RMS residual of the first track alone [px].
        residual_b_px: RMS residual of the second track alone [px].
        moved_a_px: Robust motion range of the first track (2nd to 98th
            percentile, larger axis) [px].
        moved_b_px: The same for the second track [px].
        inlier_share: Share of ``frames`` that keep the distance.
        outliers: Indices (into the tracks) of the frames that break it.
        moving_frames: Frames (of those that keep the distance) in which the member
            that moves less is off its median position by more than a tenth of its
            motion range (at least 1 px).
    """

    residual_px: float
    distance_sd_px: float
    distance_px: float
    pivot: tuple[float, float]
    frames: int
    residual_a_px: float = 0.0
    residual_b_px: float = 0.0
    moved_a_px: float = 0.0
    moved_b_px: float = 0.0
    inlier_share: float = 1.0
    outliers: tuple[int, ...] = ()
    moving_frames: int = 0


#: Residual of a frame [px, a and b summed] that breaks the turn whatever the fit's scatter.
_TURN_PX = 4.0


def _moved(p: NDArray[np.float64]) -> float:
    lo, hi = np.percentile(p, [2, 98], axis=0)
    return float(np.max(hi - lo))


def _moving_frames(p: NDArray[np.float64], moved: float) -> int:
    """Frames in which a track is off its median position by more than moved/10 (≥ 1 px)."""
    off = np.hypot(*(p - np.median(p, axis=0)).T)
    return int((off > max(1.0, 0.1 * moved)).sum())


def rigid_fit(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    *,
    tol_px: float = 2.0,
    min_share: float = 0.0,
) -> RigidFit | None:
    """Fit p_k(t) = R(Δθ(t))·q_k + (I − R(Δθ(t)))·P to two tracks, P the fixed hinge.

    Δθ is the turn of the line a → b from its median; q_k and P enter linearly, so
    the fit is one least-squares solve, over the frames whose a–b distance lies
    within ``tol_px`` of its median.

    Args:
        a: (N, 2) positions [px], NaN where lost.
        b: (N, 2) positions [px].
        tol_px: Largest departure of a frame's distance from the median [px].
        min_share: Below this share of frames within ``tol_px`` the rotation is
            not fitted (residuals and motions are then infinite): a quick
            rejection of unrelated blobs.

    Returns:
        The fit, or None with fewer than 8 frames holding both (within tolerance).
    """
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    if ok.sum() < 8:
        return None
    both = np.flatnonzero(ok)
    d_all = np.hypot(*(b[both] - a[both]).T)
    keep = np.abs(d_all - np.median(d_all)) <= tol_px
    if keep.sum() < 8:
        return None
    outliers = tuple(int(i) for i in both[~keep])
    if keep.mean() < min_share:
        inf = math.inf
        return RigidFit(
            inf,
            inf,
            float(np.median(d_all)),
            (inf, inf),
            int(ok.sum()),
            inf,
            inf,
            inf,
            inf,
            float(keep.mean()),
            outliers,
        )
    sol, res = _rotation(a[both[keep]], b[both[keep]])
    # A frame that keeps the distance but not the turn (one marker on grain further
    # along its own arc, where the prediction overshot a turning point) is an
    # outlier too: the fit is made again without it.
    r4 = res.reshape(4, -1)
    err = np.hypot(r4[0], r4[1]) + np.hypot(r4[2], r4[3])
    off_turn = err > max(_TURN_PX, 8.0 * float(np.median(err)))
    if off_turn.any() and (~off_turn).sum() >= 8:
        outliers = tuple(sorted(outliers + tuple(int(i) for i in both[keep][off_turn])))
        keep[np.flatnonzero(keep)[off_turn]] = False
        sol, res = _rotation(a[both[keep]], b[both[keep]])
    pa, pb = a[both[keep]], b[both[keep]]
    moved_a, moved_b = _moved(pa), _moved(pb)
    slow_track, slow_moved = (pa, moved_a) if moved_a <= moved_b else (pb, moved_b)
    moving = _moving_frames(slow_track, slow_moved)
    n = pa.shape[0]
    dist = np.hypot(*(pb - pa).T)
    ra = float(np.sqrt(np.mean(res[:n] ** 2 + res[n : 2 * n] ** 2)))
    rb = float(np.sqrt(np.mean(res[2 * n : 3 * n] ** 2 + res[3 * n :] ** 2)))
    return RigidFit(
        residual_px=float(np.sqrt((ra * ra + rb * rb) / 2)),
        distance_sd_px=float(np.std(dist)),
        distance_px=float(np.median(dist)),
        pivot=(float(sol[4]), float(sol[5])),
        frames=int(ok.sum()),
        residual_a_px=ra,
        residual_b_px=rb,
        moved_a_px=moved_a,
        moved_b_px=moved_b,
        inlier_share=float(keep.mean()),
        outliers=outliers,
        moving_frames=moving,
    )


def _rotation(
    pa: NDArray[np.float64], pb: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Least-squares (qa, qb, P) of the rotation model, and its residuals.

    Returns:
        The six unknowns, and the residuals of every frame: x of a, y of a, x of b,
        y of b, each (N,) in turn [px].
    """
    th = np.unwrap(np.arctan2(*(pb - pa).T[::-1]))
    dth = th - np.median(th)
    c, s = np.cos(dth), np.sin(dth)
    n = pa.shape[0]
    # Unknowns: qa (2), qb (2), P (2); rows: x and y of a, then of b.
    rows = np.zeros((4 * n, 6))
    rhs = np.concatenate([pa[:, 0], pa[:, 1], pb[:, 0], pb[:, 1]])
    for k, off in ((0, 0), (1, 2 * n)):
        rows[off : off + n, 2 * k] = c
        rows[off : off + n, 2 * k + 1] = -s
        rows[off + n : off + 2 * n, 2 * k] = s
        rows[off + n : off + 2 * n, 2 * k + 1] = c
        rows[off : off + n, 4] = 1 - c
        rows[off : off + n, 5] = s
        rows[off + n : off + 2 * n, 4] = -s
        rows[off + n : off + 2 * n, 5] = 1 - c
    # Plenty for six unknowns; the residuals are then of every frame.
    sel = np.linspace(0, n - 1, min(n, 1500)).astype(int)
    pick = np.concatenate([sel + k * n for k in range(4)])
    sol, *_ = np.linalg.lstsq(rows[pick], rhs[pick], rcond=None)
    return sol, rows @ sol - rhs


def track_of(f: Follower) -> NDArray[np.float64]:
    """(N, 2) positions of a follower [px], NaN where lost."""
    return np.stack([np.asarray(f.xs, dtype=np.float64), np.asarray(f.ys, dtype=np.float64)], 1)


#: Share of the frames holding both markers that must keep their distance.
MIN_INLIER_SHARE = 0.85
#: Worst pair score (residual + distance spread over the smaller motion) of a
#: marker pair. True pairs of the scene matrix score 0.0008–0.012 (every tenth
#: clip of seed 0); two grain blobs the passing link nudges by 3–5 px score ~0.9.
MAX_PAIR_SCORE = 0.1
#: Frames in which a pair must be seen turning (as many as a rotation fit needs).
MIN_MOVING_FRAMES = 8


def _tolerance(radius: float, distance: float) -> float:
    """How far a frame's marker distance may stray from its median [px].

    Markers on one link keep their distance to a few tenths of a pixel even in
    blur streaks at 30 fps (both centroids are means over the same exposure); a
    follower on another blob, or on grain, strays by much more.
    """
    return 1.5 + 0.05 * radius + 0.003 * distance


def _pair_fit(f: Follower, g: Follower) -> RigidFit | None:
    a, b = track_of(f), track_of(g)
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    if ok.sum() < 8:
        return None
    dist = float(np.median(np.hypot(*(b[ok] - a[ok]).T)))
    tol = _tolerance(0.5 * (f.radius + g.radius), dist)
    return rigid_fit(a, b, tol_px=tol, min_share=MIN_INLIER_SHARE)


def _rigid_enough(fit: RigidFit, radius: float) -> bool:
    """Both members turn with one link through nearly all of the track.

    A look-alike that never moves (its centroid nudged by grain or by the link
    passing over it) does not follow the rotation the other member shows, so its
    own residual is a large part of its own motion.
    """
    slow_res, slow_moved = min(
        (fit.residual_a_px, fit.moved_a_px), (fit.residual_b_px, fit.moved_b_px), key=lambda v: v[1]
    )
    fast = max(fit.moved_a_px, fit.moved_b_px)
    # Two followers knocked off their look-alikes in the same few frames (the link
    # passing over them), then still again, also fit a rotation: the markers turn
    # through many frames. The centroid of a large blob on grain jitters by a fair
    # part of its radius (m019: 6 px at r 36 px, in step with another during the
    # hold): the slower member must move more than that.
    return (
        fit.inlier_share >= MIN_INLIER_SHARE
        and fit.moving_frames >= MIN_MOVING_FRAMES
        and slow_moved > max(3.0, 0.25 * radius)
        and fit.residual_px <= 1.0 + 0.05 * radius + 0.02 * fast
        and slow_res <= 0.5 + 0.15 * slow_moved
    )


def rank_pairs(
    pool: list[Follower], movers: list[int]
) -> tuple[list[tuple[float, int, int, RigidFit]], dict[tuple[int, int], RigidFit | None]]:
    """Rigid-enough pairs among ``movers``, best first, and every pair's fit."""
    ranked = []
    fits: dict[tuple[int, int], RigidFit | None] = {}
    for i, j in itertools.combinations(movers, 2):
        fit = _pair_fit(pool[i], pool[j])
        fits[(i, j)] = fit
        if fit is None or not _rigid_enough(fit, 0.5 * (pool[i].radius + pool[j].radius)):
            continue
        # A pair that shifts together without turning about a hinge near it (grain
        # that a textured backdrop's coding nudges in step) is no toe.
        if RigidLink.from_tracks(track_of(pool[i]), track_of(pool[j]), fit.pivot, 1.0) is None:
            continue
        # Scaled by the smaller motion: two blobs that hardly move fit any model;
        # frames that break the distance count against the pair.
        slow = min(fit.moved_a_px, fit.moved_b_px)
        score = (fit.residual_px + fit.distance_sd_px) / slow / fit.inlier_share**2
        if score <= MAX_PAIR_SCORE:
            ranked.append((score, i, j, fit))
    ranked.sort(key=lambda r: r[0])
    return ranked, fits


def rigid_pairs(followers: list[Follower]) -> list[tuple[float, Follower, Follower]]:
    """Pairs of followers that move as one rigid link so far, best first (during tracking).

    Args:
        followers: Candidates being followed.

    Returns:
        (score, first, second), lowest (best) score first; empty while no two
        candidates turn together (before the release, or only grain moves).
    """
    motion = [f.motion() for f in followers]
    movers = sorted((i for i, m in enumerate(motion) if m > 3.0), key=lambda i: -motion[i])
    ranked, _ = rank_pairs(followers, movers)
    return [(score, followers[i], followers[j]) for score, i, j, _fit in ranked]


def link_of(a: Follower, b: Follower) -> RigidLink | None:
    """The rigid link two followers sit on, if they turn together about a finite hinge."""
    fit = _pair_fit(a, b)
    if fit is None or not _rigid_enough(fit, 0.5 * (a.radius + b.radius)):
        return None
    tol = _tolerance(0.5 * (a.radius + b.radius), fit.distance_px)
    return RigidLink.from_tracks(track_of(a), track_of(b), fit.pivot, tol)


def rigid_pair(followers: list[Follower]) -> tuple[Follower, Follower] | None:
    """The pair that clearly moves as one rigid link, if one does (during tracking).

    Args:
        followers: Candidates that move.

    Returns:
        The pair, when it fits a rigid rotation and every other pair fits at least
        three times worse; else None (decide at the end).
    """
    ranked = rigid_pairs(followers)
    if not ranked or (len(ranked) > 1 and ranked[1][0] < 3 * ranked[0][0]):
        return None
    return ranked[0][1], ranked[0][2]
