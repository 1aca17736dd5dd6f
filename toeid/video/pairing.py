"""Choosing the toe's markers among the candidates followed, and saying why.

Both markers sit on one rigid link that turns about a fixed hinge, so while they
move their distance stays constant and their positions are one rotation about a
common fixed point. Among the candidates that move, the pair that best fits that
model is chosen, not the two strongest blobs. Every candidate weighed gets a row in
a table (position, size, polarity, how far it moved, and why it was or was not
chosen), which goes to the log and onto the error when the choice fails.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

from toeid.errors import TrackingError
from toeid.video.follow import Follower
from toeid.video.link import RigidLink
from toeid.video.markers import MarkerSpec
from toeid.video.rigid import MIN_INLIER_SHARE, RigidFit, rank_pairs, track_of

__all__ = [
    "MOVING_PX",
    "Candidate",
    "MarkerSearchError",
    "choose_markers",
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
        "pass roi= around the toe link, or marker=dark|light|color:<name>"
        if spec.mode == "auto"
        else "pass roi= around the toe link, or check marker="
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
        if motion[i] <= MOVING_PX:
            verdicts[i] = "static"
        elif i >= len(followers):
            verdicts[i] = (
                "dropped while tracking: lost, or moving without a rigid partner "
                f"({100 * f.coverage():.0f} % located)"
            )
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
                "start= and end=)"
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
            "link, or use one-marker mode (markers=1, optionally pivot=x,y)",
            table,
            spec,
            frames,
        )
    ranked, fits = rank_pairs(pool, movers)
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
    link = RigidLink.from_tracks(track_of(a), track_of(b), fit.pivot, 1.0)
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
    held = min(
        (f for f in fits if f.inlier_share >= MIN_INLIER_SHARE), key=lambda f: f.distance_sd_px
    )
    slow = min(held.moved_a_px, held.moved_b_px)
    return (
        "not rigid with the others (with its best partner: distance varies "
        f"{held.distance_sd_px:.1f} px, rotation residual {held.residual_px:.1f} px, "
        f"the slower of the two moved {slow:.1f} px)"
    )


def _drop_frames(a: Follower, b: Follower, frames: tuple[int, ...]) -> None:
    """Count the frames in which the pair broke its rigid distance as lost for both."""
    for k in frames:
        for f in (a, b):
            f.xs[k] = math.nan
            f.ys[k] = math.nan
            if k < len(f.covs):
                f.covs[k] = (math.nan, math.nan, math.nan)


def _log(table: tuple[Candidate, ...]) -> None:
    for c in table:
        log.info(
            "marker candidate %s (contrast %.0f, located in %.0f %% of frames)",
            c.describe(),
            c.contrast,
            100 * c.coverage,
        )
