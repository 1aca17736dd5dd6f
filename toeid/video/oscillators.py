"""The independent oscillators in view: links, and markers swinging about a still one.

Two pendula side by side, or two toes, each make a rigid link of their own: the
toe's link is one of them, and which one only the user knows. Each oscillator
is named with where it is, how fast and how far it swings, and the region of
interest that holds it alone, so that the error which lists them says how to
pick one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toeid.video.follow import Follower
from toeid.video.hinge import (
    HINGE_SIGMAS,
    HingeFit,
    Swing,
    fit_hinge,
    still_at_hinge,
    swing_of,
)
from toeid.video.rigid import MIN_INLIER_SHARE, MIN_MOVING_FRAMES, RigidFit, track_of

__all__ = [
    "MIN_SWING_CYCLES",
    "Oscillator",
    "hinge_partner",
    "independent_links",
    "link_oscillator",
    "lone_swing",
    "marker_oscillator",
    "on_hinge",
    "roi_for",
    "still_position",
    "swing_cycles",
    "swing_for",
]


@dataclass(frozen=True)
class Oscillator:
    """One link, or one marker, that swings on its own.

    Attributes:
        movers: Indices (into the candidates weighed) of its moving markers,
            hinge side first.
        fixed: Index of the still marker at its hinge, if it has one.
        swing: Frequency and amplitude of its fastest-moving marker.
        hinge: Its hinge (x, y) [px], if known.
        roi: (x, y, w, h) [px]: the region that holds it (its markers' paths and
            its still marker) and no more.
    """

    movers: tuple[int, ...]
    fixed: int | None
    swing: Swing
    hinge: tuple[float, float] | None
    roi: tuple[int, int, int, int]

    def describe(self) -> str:
        """One phrase for a message: where it is, ωn, swing and the roi that picks it."""
        x, y = self.swing.centre
        where = f"marker at ({x:.0f},{y:.0f})"
        if self.hinge is not None:
            about = "the still marker" if self.fixed is not None else "a hinge"
            where += f" about {about} at ({self.hinge[0]:.0f},{self.hinge[1]:.0f})"
        amp = f"{self.swing.amplitude_px:.0f} px"
        if self.hinge is not None:
            arm = math.hypot(x - self.hinge[0], y - self.hinge[1])
            amp = f"{math.degrees(self.swing.amplitude_px / arm):.1f}° ({amp})" if arm else amp
        rx, ry, rw, rh = self.roi
        # A marker alone (no still one on its hinge) is no pair: one-marker mode.
        alone = " markers=1" if self.fixed is None and len(self.movers) == 1 else ""
        return (
            f"{where}: ωn ≈ {self.swing.omega:#.4g} rad/s, swing ±{amp}, "
            f"roi={rx},{ry},{rw},{rh}{alone} picks it"
        )


def still_position(f: Follower) -> tuple[float, float]:
    """Where a still marker is: the median of its locations [px]."""
    x, y = np.asarray(f.xs, dtype=np.float64), np.asarray(f.ys, dtype=np.float64)
    ok = np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        return f.blob.x, f.blob.y
    return float(np.median(x[ok])), float(np.median(y[ok]))


def _swings_cleanly(f: Follower, hinge: HingeFit) -> bool:
    """A marker runs on its circle through nearly all of the track (not grain it hops over).

    The same standards as a rigid pair's (:mod:`toeid.video.rigid`): located in
    :data:`MIN_INLIER_SHARE` of the frames, moving in :data:`MIN_MOVING_FRAMES`
    of them by more than a quarter of its radius, and the circle's residual a
    small part of its motion. The hinge lies clear of the marker (a circle through a
    marker's jitter has its centre in or next to the marker), the marker swings
    through less than 144° (a pendulum's swing; a look-alike drifting past bends no
    such arc) and no farther than the circle's diameter allows.
    """
    moved = f.motion()
    return (
        f.coverage() >= MIN_INLIER_SHARE
        and hinge.frames >= MIN_MOVING_FRAMES
        and moved > max(3.0, 0.25 * f.radius)
        and hinge.residual_px <= 1.0 + 0.05 * f.radius + 0.02 * moved
        and hinge.radius > 2.0 * f.radius + 5.0
        and hinge.turn_rad < 0.8 * math.pi
        and moved <= 2.2 * hinge.radius + 2.0  # on a circle of radius R, at most 2R
    )


def lone_swing(f: Follower) -> HingeFit | None:
    """The hinge a moving marker cleanly swings about, with no partner asked for."""
    hinge = fit_hinge(track_of(f))
    return hinge if hinge is not None and _swings_cleanly(f, hinge) else None


def on_hinge(fit: HingeFit, x: float, y: float, slack_px: float) -> bool:
    """True when (x, y) [px] lies on the fitted hinge: within 3 sd plus ``slack_px``."""
    off = math.hypot(x - fit.centre[0], y - fit.centre[1])
    return off <= HINGE_SIGMAS * fit.sd_towards(x, y) + slack_px


def hinge_partner(
    pool: list[Follower], mover: int, stills: list[int]
) -> tuple[int, HingeFit] | None:
    """The still marker on the hinge a moving marker turns about, with that hinge.

    Args:
        pool: Every candidate weighed.
        mover: Index of the moving marker.
        stills: Indices of the still candidates.

    Returns:
        (index of the still marker, the hinge fit), or None when the marker fixes
        no hinge, swings on grain, or no still marker lies on its hinge.
    """
    hinge = lone_swing(pool[mover])
    if hinge is None:
        return None
    spots = [(*still_position(pool[k]), pool[k].radius) for k in stills]
    k = still_at_hinge(hinge, spots)
    return None if k is None else (stills[k], hinge)


def roi_for(
    followers: list[Follower],
    fixed: tuple[float, float, float] | None,
    bounds: tuple[int, int, int, int],
) -> tuple[int, int, int, int]:
    """The region (x, y, w, h) [px] that holds these markers' paths, padded by their size.

    Args:
        followers: The oscillator's moving markers.
        fixed: (x, y, radius) [px] of its still marker, if any.
        bounds: (x0, y0, x1, y1) the region searched [px].

    Returns:
        The box, inside ``bounds``.
    """
    xs = [v for f in followers for v in f.xs if math.isfinite(v)]
    ys = [v for f in followers for v in f.ys if math.isfinite(v)]
    pad = 2.0 * max(f.radius for f in followers) + 6.0
    if fixed is not None:
        xs.append(fixed[0])
        ys.append(fixed[1])
        pad = max(pad, 2.0 * fixed[2] + 6.0)
    b0, b1, b2, b3 = bounds
    x0 = max(b0, math.floor(min(xs) - pad))
    y0 = max(b1, math.floor(min(ys) - pad))
    x1 = min(b2, math.ceil(max(xs) + pad))
    y1 = min(b3, math.ceil(max(ys) + pad))
    return x0, y0, max(8, x1 - x0), max(8, y1 - y0)


def swing_for(f: Follower, fps: float) -> Swing:
    """The swing of a follower's track (its first location, and no motion, if too short)."""
    s = swing_of(track_of(f), fps)
    return s if s is not None else Swing(0.0, 0.0, (f.blob.x, f.blob.y))


#: Cycles a marker must complete in view to count as swinging: fewer is drift (a
#: blob creeping with the light, a shadow, a slow sway), never an oscillator, as
#: the fit refuses fewer than two cycles above the noise.
MIN_SWING_CYCLES = 2.0


def swing_cycles(f: Follower, fps: float) -> float:
    """How many cycles of its dominant frequency a follower completes while located."""
    track = track_of(f)
    ok = np.flatnonzero(np.isfinite(track).all(axis=1))
    if ok.size < 2:
        return 0.0
    span = float(ok[-1] - ok[0]) / fps
    return swing_for(f, fps).omega * span / (2 * math.pi)


def independent_links(
    pool: list[Follower],
    movers: list[int],
    stills: list[int],
    ranked: list[tuple[float, int, int, RigidFit]],
) -> tuple[
    list[tuple[int, int, RigidFit]], list[tuple[int, int, HingeFit]], list[tuple[int, HingeFit]]
]:
    """The independent links among the movers: rigid pairs, markers on a still hinge, and alone.

    A rigid pair whose member is rigid with a member of a better pair is a third
    marker on that link, not a link of its own; the same for a moving marker, and
    for one whose fitted hinge is a link's. The rest swing on their own: a rigid
    pair, a marker with a still one on its fitted hinge, or a marker that swings
    cleanly about a hinge of its own with no marker there.

    Returns:
        (i, j, fit) of each rigid link, best first; (mover, still, hinge) of each
        moving marker with a still marker on its fitted hinge; (mover, hinge) of
        each marker swinging alone.
    """
    rigid = {frozenset((i, j)) for _, i, j, _ in ranked}
    used: set[int] = set()
    hinges: list[tuple[float, float]] = []

    def on_used(k: int) -> bool:
        return k in used or any(frozenset((k, u)) in rigid for u in used)

    def known_hinge(k: int, fit: HingeFit) -> bool:
        slack = 0.1 * fit.radius + 2 * pool[k].radius
        return any(on_hinge(fit, x, y, slack) for x, y in hinges)

    links = []
    for _, i, j, fit in ranked:
        if not (on_used(i) or on_used(j)):
            links.append((i, j, fit))
            used |= {i, j}
            hinges.append(fit.pivot)
    hinged = []
    alone = []
    for m in movers:
        if on_used(m):
            continue
        swing = lone_swing(pool[m])
        if swing is None or known_hinge(m, swing):
            continue
        found = hinge_partner(pool, m, [k for k in stills if k not in used])
        if found is not None:
            hinged.append((m, found[0], found[1]))
            used |= {m, found[0]}
        else:
            alone.append((m, swing))
            used.add(m)
        hinges.append(swing.centre)
    return links, hinged, alone


def link_oscillator(
    pool: list[Follower],
    i: int,
    j: int,
    fit: RigidFit,
    fps: float,
    bounds: tuple[int, int, int, int],
) -> Oscillator:
    """A rigid pair as an oscillator, described by its faster marker."""
    fast = i if fit.moved_a_px >= fit.moved_b_px else j
    return Oscillator(
        movers=(i, j),
        fixed=None,
        swing=swing_for(pool[fast], fps),
        hinge=fit.pivot if all(math.isfinite(v) for v in fit.pivot) else None,
        roi=roi_for([pool[i], pool[j]], None, bounds),
    )


def marker_oscillator(
    pool: list[Follower],
    m: int,
    s: int | None,
    fps: float,
    bounds: tuple[int, int, int, int],
    hinge: tuple[float, float] | None = None,
) -> Oscillator:
    """A moving marker (about a still one at its hinge, or a fitted ``hinge``) as an oscillator."""
    fixed = None if s is None else (*still_position(pool[s]), pool[s].radius)
    return Oscillator(
        movers=(m,),
        fixed=s,
        swing=swing_for(pool[m], fps),
        hinge=hinge if fixed is None else (fixed[0], fixed[1]),
        roi=roi_for([pool[m]], fixed, bounds),
    )
