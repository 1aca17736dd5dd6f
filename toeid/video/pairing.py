"""Choosing the toe's markers among the candidates followed, and saying why.

Both markers sit on one rigid link that turns about a fixed hinge, so while they
move their distance stays constant and their positions are one rotation about a
common fixed point. Among the candidates that move, the pair that best fits that
model is chosen, not the two strongest blobs. Every candidate weighed gets a row in
a table (position, size, polarity, how far it moved, and why it was or was not
chosen), which goes to the log and onto the error when the choice fails.
"""

from __future__ import annotations

import itertools
import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.errors import TrackingError
from toeid.video.follow import Follower
from toeid.video.link import RigidLink
from toeid.video.markers import MarkerSpec

__all__ = [
    "MOVING_PX",
    "Candidate",
    "MarkerSearchError",
    "choose_markers",
    "link_of",
    "rigid_fit",
    "rigid_pair",
    "rigid_pairs",
]

log = logging.getLogger(__name__)

MOVING_PX = 1.0  # a marker moving less than this over the clip counts as static [px]
#: Shown in a one-line error; the log and the exception hold them all.
SHOWN = 4


@dataclass(frozen=True)
class Candidate:
    """One round blob weighed as a marker.

    Attributes:
        x, y: Where it was found [px].
        radius: Its radius [px].
        polarity: ``dark``, ``light`` or ``color``.
        contrast: Contrast against its surroundings [grey levels or colour score].
        moved: Robust range of its motion [px].
        coverage: Fraction of the frames in which it was located.
        verdict: ``chosen``, or why not (``static``, ``mostly lost``,
            ``not rigid with the others``, ``moves less``).
    """

    x: float
    y: float
    radius: float
    polarity: str
    contrast: float
    moved: float
    coverage: float
    verdict: str

    def describe(self) -> str:
        """One short phrase for a message."""
        return (
            f"({self.x:.0f},{self.y:.0f}) r {self.radius:.0f} px {self.polarity}, "
            f"moved {self.moved:.1f} px: {self.verdict}"
        )


class MarkerSearchError(TrackingError):
    """Auto mode found no usable markers among the candidates it weighed.

    Attributes:
        candidates: Every candidate weighed, with the reason it was rejected.
    """

    def __init__(
        self,
        message: str,
        *,
        candidates: tuple[Candidate, ...],
        frame_range: tuple[int, int] | None = None,
    ):
        super().__init__(message, frame_range=frame_range)
        self.candidates = candidates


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
    pa, pb = a[both[keep]], b[both[keep]]
    moved_a, moved_b = _moved(pa), _moved(pb)
    slow_track, slow_moved = (pa, moved_a) if moved_a <= moved_b else (pb, moved_b)
    moving = _moving_frames(slow_track, slow_moved)
    if pa.shape[0] > 1500:  # plenty for six unknowns
        sel = np.linspace(0, pa.shape[0] - 1, 1500).astype(int)
        pa, pb = pa[sel], pb[sel]
    d = pb - pa
    dist = np.hypot(d[:, 0], d[:, 1])
    th = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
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
    sol, *_ = np.linalg.lstsq(rows, rhs, rcond=None)
    res = rows @ sol - rhs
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


def _track(f: Follower) -> NDArray[np.float64]:
    return np.stack([np.asarray(f.xs, dtype=np.float64), np.asarray(f.ys, dtype=np.float64)], 1)


#: Share of the frames holding both markers that must keep their distance.
MIN_INLIER_SHARE = 0.85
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
    a, b = _track(f), _track(g)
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
    # through many frames.
    return (
        fit.inlier_share >= MIN_INLIER_SHARE
        and fit.moving_frames >= MIN_MOVING_FRAMES
        and slow_moved > 3.0
        and fit.residual_px <= 1.0 + 0.05 * radius + 0.02 * fast
        and slow_res <= 0.5 + 0.15 * slow_moved
    )


def _table(
    followers: list[Follower], verdicts: dict[int, str], motion: list[float]
) -> tuple[Candidate, ...]:
    rows = [
        Candidate(
            x=f.blob.x,
            y=f.blob.y,
            radius=f.blob.radius,
            polarity=f.blob.polarity,
            contrast=f.blob.contrast,
            moved=motion[i],
            coverage=f.coverage(),
            verdict=verdicts.get(i, "not weighed"),
        )
        for i, f in enumerate(followers)
    ]
    return tuple(sorted(rows, key=lambda c: (c.verdict != "chosen", -c.moved)))


def _fail(
    what: str, table: tuple[Candidate, ...], spec: MarkerSpec, frames: tuple[int, int]
) -> MarkerSearchError:
    _log(table)
    shown = "; ".join(c.describe() for c in table[:SHOWN])
    more = f"; and {len(table) - SHOWN} more" if len(table) > SHOWN else ""
    fix = (
        "pass --roi around the toe link, or --marker dark|light|color:<name>"
        if spec.mode == "auto"
        else "pass --roi around the toe link, or check --marker"
    )
    return MarkerSearchError(
        f"{what} ({len(table)} candidate(s) weighed: {shown}{more}); {fix}",
        candidates=table,
        frame_range=frames,
    )


def choose_markers(
    followers: list[Follower],
    markers: int,
    spec: MarkerSpec,
    frames: tuple[int, int],
    static: list[Follower] | None = None,
) -> tuple[list[Follower], tuple[Candidate, ...]]:
    """Pick the toe's markers among the followed candidates; order them hinge side first.

    Args:
        followers: The candidates still followed.
        markers: 2, or 1 in one-marker mode.
        spec: The marker option (for the hint in errors).
        frames: First and last frame index tracked.
        static: Candidates dropped earlier as static look-alikes (for the table).

    Returns:
        The chosen followers and the table of every candidate weighed.

    Raises:
        MarkerSearchError: No candidate moves (a still clip), fewer move than
            ``markers``, or no two moving ones behave as one rigid link.
    """
    pool = followers + list(static or [])
    motion = [f.motion() for f in pool]
    verdicts: dict[int, str] = {}
    movers = []
    for i, f in enumerate(pool):
        if i >= len(followers) or motion[i] <= MOVING_PX:
            verdicts[i] = "static"
        elif f.coverage() < 0.5:
            verdicts[i] = f"mostly lost ({100 * f.coverage():.0f} % located)"
        else:
            movers.append(i)
    if not movers:
        table = _table(pool, verdicts, motion)
        if any(c.verdict.startswith("mostly lost") for c in table):
            what = (
                f"no marker could be followed through frames {frames[0]}–{frames[1]}: the "
                "round blobs that move were lost in most frames (fast motion, a shadow, "
                "low contrast)"
            )
        else:
            what = (
                f"no marker moves in frames {frames[0]}–{frames[1]}: none of the round blobs "
                f"moved more than {MOVING_PX:g} px (a still clip, or the release is outside "
                "--start/--end)"
            )
        raise _fail(what, table, spec, frames)
    movers.sort(key=lambda i: -motion[i])
    if markers == 1:
        verdicts[movers[0]] = "chosen"
        for i in movers[1:]:
            verdicts[i] = "moves less than the chosen one"
        table = _table(pool, verdicts, motion)
        _log(table)
        return [pool[movers[0]]], table
    if len(movers) < 2:
        verdicts[movers[0]] = "the only one moving"
        table = _table(pool, verdicts, motion)
        raise _fail(
            "only one moving marker found among the candidates; put two markers on the toe "
            "link, or use one-marker mode (--markers 1, optionally --pivot x,y)",
            table,
            spec,
            frames,
        )
    ranked, fits = _rank_pairs(pool, movers, motion)
    best = ranked[0] if ranked else None
    if best is None:
        for i in movers:
            worst = [f for (a, b), f in fits.items() if i in (a, b) and f is not None]
            verdicts[i] = _why_not(worst)
        table = _table(pool, verdicts, motion)
        raise _fail(
            "no two moving candidates keep a constant distance about a fixed hinge",
            table,
            spec,
            frames,
        )
    _, i, j, fit = best
    _drop_frames(pool[i], pool[j], fit.outliers)
    for k in movers:
        if k not in (i, j):
            verdicts[k] = "not on the link with the chosen pair"
    verdicts[i] = verdicts[j] = "chosen"
    table = _table(pool, verdicts, motion)
    _log(table)
    a, b = pool[i], pool[j]
    link = RigidLink.from_tracks(_track(a), _track(b), fit.pivot, 1.0)
    if link is not None and abs(link.radius_a - link.radius_b) > 0.1 * link.distance:
        # Hinge side first: nearer the fitted hinge (a motion range can be cut by
        # frames lost at the swing's ends).
        chosen = [a, b] if link.radius_a < link.radius_b else [b, a]
    elif abs(fit.moved_a_px - fit.moved_b_px) <= 0.1 * max(fit.moved_a_px, fit.moved_b_px):
        chosen = sorted([a, b], key=lambda f: f.blob.x)  # translation: left to right
    else:
        chosen = [a, b] if fit.moved_a_px < fit.moved_b_px else [b, a]  # hinge side moves less
    log.info(
        "marker pair: distance %.1f px (sd %.2f), rotation residual %.2f px, "
        "%d frame(s) off the link's distance dropped",
        fit.distance_px,
        fit.distance_sd_px,
        fit.residual_px,
        len(fit.outliers),
    )
    return chosen, table


def _why_not(fits: list[RigidFit]) -> str:
    """Why a candidate has no rigid partner: its best pair's weakest point."""
    if not fits:
        return "not rigid with the others (never located with another)"
    best = max(fits, key=lambda f: f.inlier_share)
    if best.inlier_share < MIN_INLIER_SHARE:
        return (
            "not rigid with the others (keeps its distance in at most "
            f"{100 * best.inlier_share:.0f} % of frames)"
        )
    sd = min(f.distance_sd_px for f in fits)
    return f"not rigid with the others (distance varies {sd:.1f} px, or one of them is still)"


def _drop_frames(a: Follower, b: Follower, frames: tuple[int, ...]) -> None:
    """Count the frames in which the pair broke its rigid distance as lost for both."""
    for k in frames:
        for f in (a, b):
            f.xs[k] = math.nan
            f.ys[k] = math.nan
            if k < len(f.covs):
                f.covs[k] = (math.nan, math.nan, math.nan)


def _rank_pairs(
    pool: list[Follower], movers: list[int], motion: list[float]
) -> tuple[list[tuple[float, int, int, RigidFit]], dict[tuple[int, int], RigidFit | None]]:
    """Rigid-enough pairs among ``movers``, best first, and every pair's fit."""
    ranked = []
    fits: dict[tuple[int, int], RigidFit | None] = {}
    for i, j in itertools.combinations(movers, 2):
        fit = _pair_fit(pool[i], pool[j])
        fits[(i, j)] = fit
        if fit is None or not _rigid_enough(fit, 0.5 * (pool[i].radius + pool[j].radius)):
            continue
        # Scaled by the smaller motion: two blobs that hardly move fit any model;
        # frames that break the distance count against the pair.
        slow = min(fit.moved_a_px, fit.moved_b_px)
        score = (fit.residual_px + fit.distance_sd_px) / slow / fit.inlier_share**2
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
    ranked, _ = _rank_pairs(followers, movers, motion)
    return [(score, followers[i], followers[j]) for score, i, j, _fit in ranked]


def link_of(a: Follower, b: Follower) -> RigidLink | None:
    """The rigid link two followers sit on, if they turn together about a finite hinge."""
    fit = _pair_fit(a, b)
    if fit is None or not _rigid_enough(fit, 0.5 * (a.radius + b.radius)):
        return None
    tol = _tolerance(0.5 * (a.radius + b.radius), fit.distance_px)
    return RigidLink.from_tracks(_track(a), _track(b), fit.pivot, tol)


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


def _log(table: tuple[Candidate, ...]) -> None:
    for c in table:
        log.info(
            "marker candidate %s (contrast %.0f, located in %.0f %% of frames)",
            c.describe(),
            c.contrast,
            100 * c.coverage,
        )
