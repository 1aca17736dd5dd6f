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
from dataclasses import dataclass
from typing import NamedTuple

from toeid.errors import TrackingError
from toeid.video.follow import Follower
from toeid.video.hinge import HingeFit
from toeid.video.link import RigidLink
from toeid.video.markers import MarkerSpec
from toeid.video.oscillators import (
    MIN_SWING_CYCLES,
    Oscillator,
    hinge_partner,
    independent_links,
    link_oscillator,
    lone_swing,
    marker_oscillator,
    on_hinge,
    still_position,
    swing_cycles,
)
from toeid.video.rigid import MIN_INLIER_SHARE, RigidFit, rank_pairs, track_of
from toeid.video.tuning import TUNING

__all__ = [
    "Candidate",
    "LinkChoice",
    "MarkerSearchError",
    "OscillatorsError",
    "choose_link",
    "choose_markers",
]

log = logging.getLogger(__name__)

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


class OscillatorsError(MarkerSearchError):
    """Two or more links (or markers) swing on their own; which is the toe's is not known.

    Attributes:
        oscillators: Each one, with where it is, its swing and the roi that picks it.
    """

    def __init__(
        self,
        message: str,
        *,
        candidates: tuple[Candidate, ...],
        oscillators: tuple[Oscillator, ...],
        frame_range: tuple[int, int] | None = None,
    ):
        super().__init__(message, candidates=candidates, frame_range=frame_range)
        self.oscillators = oscillators


class LinkChoice(NamedTuple):
    """The toe's markers among the candidates, and how the link's fixed end is known.

    Attributes:
        followers: The chosen markers, hinge side first. With ``fixed`` set and two
            markers, the first is the still marker at the hinge.
        table: Every candidate weighed, with its verdict.
        fixed: Position (x, y) [px] of a still marker on the moving marker's fitted
            hinge, when it is the link's fixed end (two markers) or the pivot (one).
    """

    followers: list[Follower]
    table: tuple[Candidate, ...]
    fixed: tuple[float, float] | None = None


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

    The same choice as :func:`choose_link`, without the fixed end.

    Returns:
        The chosen followers and the table of every candidate weighed.
    """
    choice = choose_link(followers, markers, spec, frames, static)
    return choice.followers, choice.table


def choose_link(
    followers: list[Follower],
    markers: int,
    spec: MarkerSpec,
    frames: tuple[int, int],
    static: list[Follower] | None = None,
    *,
    fps: float = 30.0,
    bounds: tuple[int, int, int, int] | None = None,
    pivot: tuple[float, float] | None = None,
) -> LinkChoice:
    """Pick the toe's markers among the followed candidates; order them hinge side first.

    Two markers are a pair that moves as one rigid link about a fixed hinge, or a
    moving marker and a still one on its fitted hinge (a dot on the joint). One
    marker is the one that moves most; a still marker on its fitted hinge is its
    pivot. Two or more such links (markers) that swing on their own are an error
    that names each, with the roi that picks it.

    Args:
        followers: The candidates still followed.
        markers: 2, or 1 in one-marker mode.
        spec: The marker option (for the hint in errors).
        frames: First and last frame index tracked.
        static: Candidates dropped earlier as static look-alikes (for the table).
        fps: Frame rate [1/s], for the frequencies an error names.
        bounds: (x0, y0, x1, y1) the region searched [px], for the roi an error names.
        pivot: One-marker mode: the pivot given (x, y) [px]; of two links in view,
            the one turning about it is taken.

    Returns:
        The choice.

    Raises:
        MarkerSearchError: No candidate moves (a still clip), fewer move than
            ``markers``, or no two moving ones behave as one rigid link.
        OscillatorsError: Two or more independent links (markers) swing.
    """
    pool = followers + list(static or [])
    motion = [f.motion() for f in pool]
    verdicts: dict[int, str] = {}
    movers = []
    for i, f in enumerate(pool):
        if motion[i] <= TUNING.static_px:
            verdicts[i] = "static"
        elif i >= len(followers):
            verdicts[i] = (
                "dropped while tracking: lost, or moving without a rigid partner "
                f"({100 * f.coverage():.0f} % located)"
            )
        elif f.coverage() < TUNING.located_share:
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
                f"moved more than {TUNING.static_px:g} px (a still clip, or the release is outside "
                "start= and end=)"
            )
        raise _fail(what, table, spec, frames)
    movers.sort(key=lambda i: -motion[i])
    stills = [i for i in range(len(pool)) if verdicts.get(i) == "static"]
    ranked, fits = rank_pairs(pool, movers)
    box = bounds if bounds is not None else (0, 0, 1 << 30, 1 << 30)
    if markers == 1:
        return _one_marker(pool, movers, stills, ranked, verdicts, motion, fps, box, frames, pivot)
    return _two_markers(
        pool, movers, stills, ranked, fits, verdicts, motion, fps, box, spec, frames
    )


def _two_markers(
    pool: list[Follower],
    movers: list[int],
    stills: list[int],
    ranked: list[tuple[float, int, int, RigidFit]],
    fits: dict[tuple[int, int], RigidFit | None],
    verdicts: dict[int, str],
    motion: list[float],
    fps: float,
    box: tuple[int, int, int, int],
    spec: MarkerSpec,
    frames: tuple[int, int],
) -> LinkChoice:
    """Two markers: the pair rigid about a fixed hinge, or a mover and a still one on its hinge.

    Links that drift (fewer than two cycles in view) are no second oscillator; two
    or more that swing are an error naming each (with the roi inside ``box``).
    """
    links, hinged, alone = independent_links(pool, movers, stills, ranked)
    if len(links) + len(hinged) + len(alone) > 1:
        # Links that drift (fewer than two cycles in view) are no second oscillator.
        def swings(*ks: int) -> bool:
            return max(swing_cycles(pool[k], fps) for k in ks) >= MIN_SWING_CYCLES

        kept = (
            [(i, j, fit) for i, j, fit in links if swings(i, j)],
            [(m, s, h) for m, s, h in hinged if swings(m)],
            [(m, h) for m, h in alone if swings(m)],
        )
        if any(kept):
            links, hinged, alone = kept
    if len(links) + len(hinged) + len(alone) > 1:
        oscs = [link_oscillator(pool, i, j, fit, fps, box) for i, j, fit in links]
        oscs += [marker_oscillator(pool, m, s, fps, box) for m, s, _ in hinged]
        oscs += [marker_oscillator(pool, m, None, fps, box, h.centre) for m, h in alone]
        raise _too_many(oscs, pool, verdicts, motion, frames)
    if hinged and not links:
        m, s, hinge = hinged[0]
        for k in movers:
            if k != m:
                verdicts[k] = "not on the link with the chosen pair"
        verdicts[m] = "chosen"
        verdicts[s] = "chosen: still, on the moving marker's hinge"
        table = _table(pool, verdicts, motion)
        _log(table)
        fixed = still_position(pool[s])
        log.info(
            "marker pair: a still marker at (%.1f, %.1f) on the hinge fitted to the moving "
            "one (%.1f, %.1f; radius %.1f px, residual %.2f px)",
            *fixed,
            *hinge.centre,
            hinge.radius,
            hinge.residual_px,
        )
        return LinkChoice([pool[s], pool[m]], table, fixed)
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
    for f in (pool[i], pool[j]):
        f.drop_frames(fit.outliers)  # they broke the pair's rigid distance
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
    return LinkChoice(chosen, table)


def _too_many(
    oscs: list[Oscillator],
    pool: list[Follower],
    verdicts: dict[int, str],
    motion: list[float],
    frames: tuple[int, int],
) -> OscillatorsError:
    """The error that names each oscillator in view and the roi that picks it."""
    oscs.sort(key=lambda o: o.swing.centre[0])
    for n, o in enumerate(oscs):
        for k in (*o.movers, *(() if o.fixed is None else (o.fixed,))):
            verdicts[k] = f"on oscillator {n + 1} of {len(oscs)}"
    table = _table(pool, verdicts, motion)
    _log(table)
    listed = "; ".join(f"{n + 1}) {o.describe()}" for n, o in enumerate(oscs))
    return OscillatorsError(
        f"{len(oscs)} oscillators swing on their own in frames {frames[0]}–{frames[1]}, "
        f"and which is the toe is not known: {listed}; pass the roi= of one",
        candidates=table,
        oscillators=tuple(oscs),
        frame_range=frames,
    )


def _one_marker(
    pool: list[Follower],
    movers: list[int],
    stills: list[int],
    ranked: list[tuple[float, int, int, RigidFit]],
    verdicts: dict[int, str],
    motion: list[float],
    fps: float,
    bounds: tuple[int, int, int, int],
    frames: tuple[int, int],
    pivot: tuple[float, float] | None,
) -> LinkChoice:
    """One-marker mode: the marker that moves most, and the still marker on its hinge.

    Movers rigid with one another, or turning about one hinge, are one link (the
    one moving most speaks for it). Two links that each swing cleanly (located in
    most frames, moving more than a quarter of their radius) are an error that
    names both. A given ``pivot`` picks the one link whose hinge it lies on; one
    that lies on no link's hinge is an error where the marker moving most swings
    evenly enough to tell.
    A marker completing fewer than two cycles in view drifts and is left out,
    unless every mover does.
    """
    drifting = [k for k in movers if swing_cycles(pool[k], fps) < MIN_SWING_CYCLES]
    for k in drifting:
        verdicts[k] = f"drifts: fewer than {MIN_SWING_CYCLES:g} cycles while in view"
    if len(drifting) < len(movers):
        movers = [k for k in movers if k not in drifting]
    rigid = {frozenset((i, j)) for _, i, j, _ in ranked}
    heads: list[tuple[int, HingeFit | None]] = []  # movers is sorted by motion
    for k in movers:
        fit = lone_swing(pool[k])
        slack = 0.0 if fit is None else 0.1 * fit.radius + 2 * pool[k].radius
        if any(frozenset((k, h)) in rigid for h, _ in heads) or any(
            fit is not None and g is not None and on_hinge(fit, *g.centre, slack) for _, g in heads
        ):
            continue
        heads.append((k, fit))
    clean = [
        (k, fit)
        for k, fit in heads
        if pool[k].coverage() >= MIN_INLIER_SHARE
        and motion[k] > max(TUNING.moves_px, 0.25 * pool[k].radius)
    ]
    head = movers[0]
    if pivot is not None:
        # The pivot given says which: the one link that turns about it (also where
        # it is not the one that moves most).
        about = [
            k
            for k, fit in heads
            if fit is not None and on_hinge(fit, *pivot, 0.1 * fit.radius + 2 * pool[k].radius)
        ]
        if len(about) == 1:
            clean, head = [(about[0], None)], about[0]
        elif not about:
            refused = _not_about(pool, verdicts, motion, frames, pivot, heads[0])
            if refused is not None:
                raise refused
    if len(clean) > 1:
        oscs = []
        for k, fit in clean:
            found = hinge_partner(pool, k, stills)
            s = None if found is None else found[0]
            hinge = None if fit is None else fit.centre
            oscs.append(marker_oscillator(pool, k, s, fps, bounds, hinge))
        raise _too_many(oscs, pool, verdicts, motion, frames)
    verdicts[head] = "chosen"
    for i in movers:
        if i != head and i not in drifting:
            verdicts[i] = (
                "moves less than the chosen one"
                if motion[i] <= motion[head]
                else ("not turning about the pivot given")
            )
    found = hinge_partner(pool, head, stills) if pivot is None else None
    fixed = None
    if found is not None:
        verdicts[found[0]] = "chosen as the pivot: still, on the moving marker's hinge"
        fixed = still_position(pool[found[0]])
        log.info("pivot: the still marker at (%.1f, %.1f) on the fitted hinge", *fixed)
    table = _table(pool, verdicts, motion)
    _log(table)
    return LinkChoice([pool[head]], table, fixed)


def _not_about(
    pool: list[Follower],
    verdicts: dict[int, str],
    motion: list[float],
    frames: tuple[int, int],
    pivot: tuple[float, float],
    head: tuple[int, HingeFit | None],
) -> MarkerSearchError | None:
    """The error for a pivot that the marker moving most does not turn about.

    Its angle about that pivot would be wrong. None when the marker swings too
    unevenly to tell.
    """
    k, fit = head
    if fit is None:
        return None
    f = pool[k]
    verdicts[k] = "not turning about the pivot given"
    table = _table(pool, verdicts, motion)
    _log(table)
    return MarkerSearchError(
        f"no moving marker turns about the pivot given ({pivot[0]:.0f},{pivot[1]:.0f}): "
        f"the one moving most, at ({f.blob.x:.0f},{f.blob.y:.0f}), turns about "
        f"({fit.centre[0]:.0f},{fit.centre[1]:.0f}) (radius {fit.radius:.0f} px); "
        "pass that link's pivot, or roi= around the marker you mean",
        candidates=table,
        frame_range=frames,
    )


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


def _log(table: tuple[Candidate, ...]) -> None:
    for c in table:
        log.info(
            "marker candidate %s (contrast %.0f, located in %.0f %% of frames)",
            c.describe(),
            c.contrast,
            100 * c.coverage,
        )
