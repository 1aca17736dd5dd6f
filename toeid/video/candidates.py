"""Choosing which round blobs are the toe's markers.

All round blobs of the first used frame are followed; the ones that move are the
markers, the ones that never move (screw heads, a sticker on the fixed foot) are
dropped as soon as the toe clearly moves, and stay off limits afterwards.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from toeid.errors import TrackingError
from toeid.video.centroid import Centroid
from toeid.video.decode import ColorWindow
from toeid.video.follow import Follower
from toeid.video.markers import Blob, MarkerSpec, find_blobs
from toeid.video.regions import Bounds, Claim, Partner
from toeid.video.search import FrameView
from toeid.video.still import StillScene
from toeid.video.tuning import TUNING

__all__ = [
    "detect_candidates",
    "drop_nested",
    "fresh_candidates",
    "hint",
    "prune_static",
    "raise_not_found",
    "resolve_conflicts",
    "step_all",
]

MAX_CANDIDATES = 32


def detect_candidates(
    gray: NDArray[np.uint8],
    bgr: ColorWindow | NDArray[np.uint8] | None,
    spec: MarkerSpec,
    bounds: Bounds,
) -> list[Blob]:
    """Round blobs of every polarity the marker option allows, strongest first."""
    x0, y0, x1, y1 = bounds
    sub_bgr = bgr[y0:y1, x0:x1] if bgr is not None else None
    blobs: list[Blob] = []
    for pol in spec.polarities:
        for b in find_blobs(gray[y0:y1, x0:x1], polarity=pol, bgr=sub_bgr, hsv=spec.hsv):
            blobs.append(dataclasses.replace(b, x=b.x + x0, y=b.y + y0, polarity=pol))
    blobs = drop_nested(blobs)
    blobs.sort(key=lambda b: -b.score)
    return blobs[:MAX_CANDIDATES]


def drop_nested(blobs: list[Blob]) -> list[Blob]:
    """Drop blobs that lie inside a larger, comparably strong blob of the other polarity.

    A highlight on a ball, or the light half of a two-tone sticker, is one marker
    with the larger blob. A marker on or near a large shade of its own polarity (a
    vignette's darker corner) stays a marker, and so does one at the rim of a faint
    shade of the other polarity (the link's end against a vignette): a highlight
    lies well inside its ball, which stands out about as much as the highlight does.

    Args:
        blobs: Candidates of every polarity.

    Returns:
        The candidates kept, in their order.
    """
    t = TUNING
    return [
        b
        for b in blobs
        if not any(
            o.polarity != b.polarity
            and o.radius > t.nested_size * b.radius
            and math.hypot(b.x - o.x, b.y - o.y) < o.radius - t.nested_inside * b.radius
            and o.contrast >= t.nested_contrast * b.contrast
            for o in blobs
        )
    ]


def fresh_candidates(
    blobs: list[Blob],
    followers: list[Follower],
    dropped: list[Claim],
    n_frames: int,
    bounds: Bounds,
    scene: StillScene | None = None,
) -> list[Follower]:
    """Followers for blobs that appeared after tracking began (a marker hidden at first).

    Blobs on a followed marker or on a rejected look-alike are skipped, and so are
    blobs that look like the marker of a follower lost nearby (a marker that jumped
    at a low frame rate): that follower finds it again, while a new follower on it
    would keep it from doing so. The new followers count as lost in the
    ``n_frames`` frames already processed.

    Args:
        blobs: Candidates detected in the current frame.
        followers: The candidates already followed.
        dropped: Places of look-alikes already rejected.
        n_frames: Frames processed so far.
        bounds: The region searched.
        scene: The first frame, handed to the new followers.

    Returns:
        New followers (at most MAX_CANDIDATES in all).
    """
    held = [f.claim for f in followers] + dropped
    out: list[Follower] = []
    for b in blobs:
        if len(followers) + len(out) >= MAX_CANDIDATES:
            break
        pad = TUNING.held_px
        if any(abs(b.x - x) + abs(b.y - y) <= 2 * (b.radius + r) + pad for x, y, r in held):
            continue
        if any(f.may_be(b, bounds) for f in followers):
            continue
        out.append(Follower.of(b, scene, frames_before=n_frames))
        held.append(Claim(b.x, b.y, b.radius))
    return out


def hint(spec: MarkerSpec) -> str:
    """How to fix a marker search that failed."""
    if spec.mode == "auto":
        return (
            "pass roi= around the toe link, or name the markers with marker=dark|light|color:<name>"
        )
    return "pass roi= around the toe link, or check marker= (dark, light or color:<name>)"


def raise_not_found(blobs: list[Blob], frame: int, spec: MarkerSpec) -> None:
    """Raise the TrackingError for too few markers found up to ``frame``."""
    if not blobs:
        raise TrackingError(
            f"no round {spec.mode if spec.mode != 'auto' else 'dark or light'} markers found "
            f"in frames 0–{frame} (too little contrast, out of focus, or smaller than ~3 px "
            f"across); {hint(spec)}",
            frame_range=(0, frame),
        )
    b = blobs[0]
    raise TrackingError(
        f"only one marker visible (at x={b.x:.0f}, y={b.y:.0f} px, frames 0-{frame}); "
        "put two markers "
        "on the toe link, or use one-marker mode (markers=1, optionally pivot=x,y)",
        frame_range=(0, frame),
    )


def resolve_conflicts(followers: list[Follower]) -> None:
    """Two followers on one marker: the one that was lost (or predicted worse) lets go."""
    n = len(followers)
    for i in range(n):
        a = followers[i]
        if a.missed:
            continue
        for j in range(i + 1, n):
            b = followers[j]
            # Two followers on one marker converge on one centroid; two markers,
            # even touching ones, are a sum of radii apart.
            if b.missed:
                continue
            if a.moves_with(b):
                # Pieces of one object, each placed by its look: one follower.
                if a.coverage() < b.coverage():
                    a.retire()
                    break
                b.retire()
                continue
            apart = 0.5 * (a.radius + b.radius) + TUNING.same_marker_px
            if math.hypot(a.x - b.x, a.y - b.y) > apart:
                continue
            if a.reacquired and not b.reacquired:
                a.reject_last()
                break
            b.reject_last()


def prune_static(followers: list[Follower], markers: int) -> tuple[list[Follower], bool]:
    """Drop static look-alikes once the toe clearly moves.

    With two markers the toe moves once two candidates turn together as one rigid
    link; with one, once a candidate moves by more than 3 px and is seen in most
    frames. Followers that wander over grain in a textured backdrop move too, but
    not as one link: counting them would drop the true markers while they are still
    held before the release. Then the ones that stay still (screw heads, grain) and
    the ones mostly lost (look-alikes the link passes over) go, and the pair that
    moves as one rigid link is kept when no other pair comes close. Returns the
    followers kept, and whether the choice is final.
    """
    from toeid.video.rigid import rigid_pairs

    motion = [f.motion() for f in followers]
    cover = [f.coverage_since_found() for f in followers]
    moving, located = TUNING.moves_px, TUNING.located_share
    movers = [
        f for f, m, c in zip(followers, motion, cover, strict=True) if m > moving and c >= located
    ]
    if len(movers) < markers:
        return followers, False
    if markers == 2 and len(movers) > 2:
        # Followers lost in most frames since found wander over grain or a
        # look-alike the link covers; every frame they search wide, and they are
        # no markers: drop them before the pair is known.
        followers = [f for f, c in zip(followers, cover, strict=True) if c >= located]
        motion = [f.motion() for f in followers]
        cover = [f.coverage_since_found() for f in followers]
    ranked = rigid_pairs(movers) if markers == 2 else []
    if markers == 2 and not ranked:
        return followers, False
    if markers == 2 and (len(ranked) == 1 or ranked[1][0] >= TUNING.pair_margin * ranked[0][0]):
        return [ranked[0][1], ranked[0][2]], True
    kept = [
        f
        for f, m, c in zip(followers, motion, cover, strict=True)
        if m >= TUNING.static_px and c >= located
    ]
    return kept, len(kept) == markers


def _moves(f: Follower, c: Centroid) -> bool:
    """True when ``f`` has moved, or moves in this frame to ``c`` (the release)."""
    return not f.is_still or math.hypot(c.x - f.x, c.y - f.y) >= TUNING.still_px


def _partners(
    f: Follower,
    followers: list[Follower],
    found: list[Centroid | None],
    *,
    recent: bool = False,
    motions: list[float] | None = None,
) -> tuple[Partner, ...]:
    """Where ``f``'s possible partners on the link were located in this frame.

    A partner is a moving follower whose distance from ``f``'s marker stayed within
    2 px (or 1 %) over the last 8 frames both were located in (3 at least), the last
    of them the last frame, and that moves (in this frame, at the release): on one
    rigid link the markers keep it (:class:`toeid.video.tuning.TrackerTuning`'s
    ``partner_*``). Still ones (grain, screw heads) and ones that wander over grain
    are none.

    With ``recent``, the distance need only have held over the last 3 of those
    frames or more, in which the partner moved by more than ``moves_px`` (before
    the release any two still followers keep theirs), and the partner must have
    moved less than ``f`` so far: at a few frames a cycle a marker far from the
    hinge may have jumped onto grain a few frames before, and the link to the
    marker nearer the hinge that held since is what brings it back. (Followers on
    grain that wander with the link keep their distances for a few frames too;
    one is not pulled to fit another that moves as much.) ``motions``: each
    follower's :meth:`Follower.motion`, when the caller has them.
    """
    t = TUNING
    if f.missed or len(f.xs) < t.partner_least:
        return ()
    fx, fy = np.asarray(f.xs[-t.partner_frames :]), np.asarray(f.ys[-t.partner_frames :])
    out = []
    f_motion: float | None = None
    for i, (g, c) in enumerate(zip(followers, found, strict=True)):
        if c is None or g is f or g.missed or len(g.xs) < fx.size:
            continue
        if not _moves(g, c):
            continue  # not moving yet, or never
        gx, gy = np.asarray(g.xs[-fx.size :]), np.asarray(g.ys[-fx.size :])
        d = np.hypot(fx - gx, fy - gy)
        ok = np.isfinite(d)
        d, gx, gy = d[ok], gx[ok], gy[ok]
        if d.size < t.partner_least:
            continue
        spread = max(t.partner_px, t.partner_share * float(d[-1]))
        if not recent:
            if float(np.ptp(d)) <= spread:
                out.append(Partner(c.x, c.y, float(d[-1])))
            continue
        broke = np.flatnonzero(np.abs(d - d[-1]) > spread)
        held = d.size - (int(broke[-1]) + 1 if broke.size else 0)
        if held < t.partner_least:
            continue
        moved = max(float(np.ptp(gx[-held:])), float(np.ptp(gy[-held:])))
        if moved <= t.moves_px:
            continue
        if motions is None:
            motions = [h.motion() for h in followers]
        if f_motion is None:
            f_motion = next(m for h, m in zip(followers, motions, strict=True) if h is f)
        if motions[i] < f_motion:
            out.append(Partner(c.x, c.y, float(np.median(d[-held:]))))
    return tuple(out)


def _keep_links(
    followers: list[Follower], found: list[Centroid | None], view: FrameView, dropped: list[Claim]
) -> None:
    """Look again for a moving marker whose place breaks its distance to every other.

    At a few frames a cycle a marker far from the hinge jumps further than its
    window's grain lies from the prediction, and its blur streak may show only at
    half the level. Its partner on the link, nearer the hinge, is found; the place
    that keeps the distance to it is then preferred (:meth:`Follower.off_link`).
    The followers furthest from their predictions look first: the marker that
    moves most is the one that jumps, and the ones found near their predictions
    must not be moved to fit it.

    A marker that jumped beyond its window onto grain a few frames before has no
    such partner (the distance must have held over all of the last 8 frames), and
    one stuck on still grain never gets one back. A partner nearer the hinge (it
    moved less so far) that kept the distance over the last few frames (:func:`_partners`
    with ``recent``) then has the area swept so far searched for the place that
    keeps the link: the window about a poor prediction may not reach it.
    """
    if len(followers) < 2:
        return
    t = TUNING
    order = []
    for k, (f, c) in enumerate(zip(followers, found, strict=True)):
        if c is None or f.missed or not _moves(f, c):
            continue
        px, py, _half = f.window()
        order.append((-math.hypot(c.x - px, c.y - py), k))
    motions: list[float] | None = None  # each follower's motion, once a recent pass needs it
    for _err, k in sorted(order):
        f, c = followers[k], found[k]
        assert c is not None
        for recent, search in ((False, f.find_near), (True, f.find_wide)):
            if recent and motions is None:
                motions = [g.motion() for g in followers]
            mates = _partners(f, followers, found, recent=recent, motions=motions)
            if not mates:
                continue
            if f.off_link(c.x, c.y, mates) < t.on_link:
                break  # on the link with its partners
            # As in step_all: a still look-alike holds only its own centre.
            others = dropped + [
                Claim(o.x, o.y, 0.0 if g.is_still else g.size)
                for g, o in zip(followers, found, strict=True)
                if o is not None and g is not f
            ]
            again = search(view, others, mates)
            if again is not None and f.off_link(again.x, again.y, mates) < t.on_link:
                found[k] = again
                break


def step_all(
    followers: list[Follower], view: FrameView, dropped: list[Claim], links: bool = True
) -> None:
    """Locate every follower's marker in one frame and record it.

    Args:
        followers: The candidates being followed.
        view: The frame.
        dropped: Places of look-alikes already rejected.
        links: Look again for a marker whose place breaks its distance to every
            partner (off once the pair's link holds every frame's locations).
    """
    t = TUNING
    # Followers on track look near their prediction first; only then do the
    # lost ones search (wider), so they cannot take a marker another one holds.
    taken: list[Claim] = []
    # A still look-alike holds only its own centre: a marker passing over a large
    # one (a shade on the backdrop) must not be pushed off.
    still = [(f, Claim(f.x, f.y, 0.0)) for f in followers if f.missed == 0 and f.is_still]
    found: list[Centroid | None] = [None] * len(followers)
    # Each follower on track looks first as if it were alone. A place two of them
    # want goes to the one whose marker was nearest it in the last frame; the other
    # looks again around it. A follower that jumped onto junk next to a marker must
    # not take the marker from the follower that held it a frame ago.
    live = [k for k, f in enumerate(followers) if f.missed == 0]
    wanted: dict[int, tuple[Centroid | None, float]] = {}
    for k in live:
        f = followers[k]
        c = f.find_near(view, dropped + [s for g, s in still if g is not f])
        wanted[k] = (c, math.inf if c is None else math.hypot(c.x - f.x, c.y - f.y))
    for k in sorted(live, key=lambda k: wanted[k][1]):
        f = followers[k]
        c = wanted[k][0]
        if c is not None and not f.is_free(c.x, c.y, taken):
            c = f.find_near(view, taken + dropped + [s for g, s in still if g is not f])
        found[k] = c
        if c is not None:
            taken.append(Claim(c.x, c.y, f.size))
    for k, f in enumerate(followers):
        if found[k] is None:
            others = taken + dropped + [s for g, s in still if g is not f]
            c = None if f.missed == 0 else f.find_near(view, others)
            # A look-alike that never moved and is now covered (the link passes over
            # it) comes back where it was: the wide search is for markers that moved.
            # (A follower lost since before this frame has no partners.)
            recover = f.missed <= t.recover_frames or f.missed % t.recover_every == 0
            if c is None and (not f.is_still or recover):
                c = f.find_wide(view, others, _partners(f, followers, found))
            found[k] = c
            if c is not None:
                taken.append(Claim(c.x, c.y, f.size))
    if links:
        _keep_links(followers, found, view, dropped)
    for f, c in zip(followers, found, strict=True):
        f.record(c)
    resolve_conflicts(followers)
