"""Holding the chosen marker pair to the rigid link they sit on, frame by frame.

Once two followers are known to turn together about a fixed hinge, each frame's
pair of locations must keep the markers' distance, and each marker its distance
from the hinge. A location that breaks this is on something else: grain in a
textured backdrop, a look-alike the marker passed over. It is discarded and the
marker is looked for where the other marker's turn about the hinge puts it; a
marker lost in a frame (blur at a low frame rate, a shadow) is looked for there
too. Where neither works the frame counts as lost, never as a measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.video.centroid import Centroid
from toeid.video.follow import Follower
from toeid.video.search import FrameView

__all__ = ["RigidLink", "hold_to_link"]


@dataclass(frozen=True)
class RigidLink:
    """Two markers on one link turning about a fixed hinge.

    Attributes:
        pivot: The hinge (x, y) [px].
        radius_a: First marker's distance from the hinge [px].
        radius_b: Second marker's distance from the hinge [px].
        distance: Distance between the markers [px].
        tol: Largest departure from these distances of a location on the link [px].
    """

    pivot: tuple[float, float]
    radius_a: float
    radius_b: float
    distance: float
    tol: float

    def __post_init__(self) -> None:
        """Reject a hinge that is not a finite point."""
        if not all(math.isfinite(v) for v in (*self.pivot, self.radius_a, self.radius_b)):
            raise ValueError(f"a rigid link needs a finite hinge, got {self.pivot}")

    @classmethod
    def from_tracks(
        cls, a: NDArray[np.float64], b: NDArray[np.float64], pivot: tuple[float, float], tol: float
    ) -> RigidLink | None:
        """The link seen in two tracks with a fitted hinge, or None for a far hinge.

        A hinge more than ten link lengths away is a translation, where the
        distance from it tells nothing about which marker strayed.

        Args:
            a: (N, 2) first marker's positions [px], NaN where lost.
            b: (N, 2) second marker's positions [px].
            pivot: Fitted hinge [px].
            tol: Tolerance on the distances [px].
        """
        ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
        if ok.sum() < 8 or not all(math.isfinite(v) for v in pivot):
            return None
        p = np.asarray(pivot)
        ra = float(np.median(np.hypot(*(a[ok] - p).T)))
        rb = float(np.median(np.hypot(*(b[ok] - p).T)))
        d = float(np.median(np.hypot(*(b[ok] - a[ok]).T)))
        if max(ra, rb) > 10 * d:
            return None
        return cls((float(p[0]), float(p[1])), ra, rb, d, tol)

    def off(self, xy: tuple[float, float], which: int) -> float:
        """How far a location of marker ``which`` (0 or 1) is off its circle [px]."""
        r = self.radius_a if which == 0 else self.radius_b
        return abs(math.hypot(xy[0] - self.pivot[0], xy[1] - self.pivot[1]) - r)

    def predict(
        self, good: tuple[float, float], good_ref: tuple[float, float], bad_ref: tuple[float, float]
    ) -> tuple[float, float]:
        """Where the other marker is when the located one turned from ``good_ref`` to ``good``."""
        px, py = self.pivot
        turn = math.atan2(good[1] - py, good[0] - px) - math.atan2(
            good_ref[1] - py, good_ref[0] - px
        )
        c, s = math.cos(turn), math.sin(turn)
        dx, dy = bad_ref[0] - px, bad_ref[1] - py
        return px + c * dx - s * dy, py + s * dx + c * dy


def _last(f: Follower) -> tuple[float, float] | None:
    if not f.xs or not math.isfinite(f.xs[-1]):
        return None
    return f.xs[-1], f.ys[-1]


def _reference(a: Follower, b: Follower, link: RigidLink) -> int | None:
    """The latest earlier frame (of the last 64) where both were located on the link."""
    n = min(len(a.xs), len(b.xs)) - 1
    for k in range(n - 1, max(n - 64, -1), -1):
        pa, pb = (a.xs[k], a.ys[k]), (b.xs[k], b.ys[k])
        if not (math.isfinite(pa[0]) and math.isfinite(pb[0])):
            continue
        if link.off(pa, 0) <= link.tol and link.off(pb, 1) <= link.tol:
            return k
    return None


def hold_to_link(
    pair: tuple[Follower, Follower],
    link: RigidLink,
    view: FrameView,
) -> None:
    """Check this frame's locations of the pair against the link, and mend them.

    Args:
        pair: The two followers, in the order of ``link``'s radii.
        link: The link they sit on.
        view: The frame just recorded.
    """
    a, b = pair
    locs = [_last(a), _last(b)]
    bad = [loc is None or link.off(loc, k) > link.tol for k, loc in enumerate(locs)]
    if not bad[0] and not bad[1]:
        dist = math.hypot(locs[1][0] - locs[0][0], locs[1][1] - locs[0][1])  # type: ignore[index]
        if abs(dist - link.distance) <= link.tol:
            return
        bad = [True, True]  # each on its circle, but not turned together
    if bad[0] and bad[1]:
        for k, f in enumerate(pair):
            if locs[k] is not None:
                f.reject_last()
        return
    k_bad = 0 if bad[0] else 1
    good_loc = locs[1 - k_bad]
    assert good_loc is not None
    f_bad, f_good = pair[k_bad], pair[1 - k_bad]
    k_ref = _reference(a, b, link)
    found: Centroid | None = None
    if k_ref is not None:
        good_ref = (f_good.xs[k_ref], f_good.ys[k_ref])
        bad_ref = (f_bad.xs[k_ref], f_bad.ys[k_ref])
        px, py = link.predict(good_loc, good_ref, bad_ref)
        found = f_bad.find_at(view, px, py)
        if found is not None and (
            link.off((found.x, found.y), k_bad) > link.tol
            or abs(math.hypot(found.x - good_loc[0], found.y - good_loc[1]) - link.distance)
            > link.tol
        ):
            found = None
    f_bad.redo_last(found)
