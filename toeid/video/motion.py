"""What a follower knows of its marker: positions, motion model, appearance.

A :class:`MarkerMotion` records each frame's location (or a loss), predicts the
next position from the last ones, keeps running references of the marker's mass,
peak contrast and surroundings, can undo the last location, and sums up how the
marker moved and where a wide search must look. Searching a frame for the marker is
:class:`toeid.video.follow.Follower`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from toeid.video.appearance import Look
from toeid.video.centroid import Centroid
from toeid.video.markers import Blob
from toeid.video.still import StillScene

__all__ = ["MarkerMotion", "blur_length"]


def blur_length(cov: tuple[float, float, float]) -> float:
    """Streak length L [px] from second moments: λ1 − λ2 = L²/12 for a smeared disk."""
    cxx, cyy, cxy = cov
    half_diff = math.sqrt(max((cxx - cyy) ** 2 / 4 + cxy * cxy, 0.0))
    return math.sqrt(12 * 2 * half_diff)


@dataclass
class MarkerMotion:
    """What a follower knows of its marker: where it was, how it moves, how it looks.

    Attributes:
        blob: How it looked when found.
        x, y: Last located position [px].
        vx, vy: Last velocity [px/frame].
        radius: Marker radius without blur [px].
        blur: Last blur length estimate [px].
        mass_ref: Running reference of the located mass.
        peak_ref: Running reference of the peak contrast.
        missed: Frames since the last successful location.
        turns: Reversals of the motion seen so far (velocity against the last one).
        relaxed: True while re-acquiring near the prediction with looser checks.
        xs, ys: Positions per processed frame (NaN where lost).
        covs: Second moments (xx, yy, xy) per processed frame [px²].
        scene: The first frame, to tell a place the marker moved to from static
            background that merely looks like it.
        look: The marker's grey template (:class:`toeid.video.appearance.Look`),
            taken where it was first located.
        look_diffs: Recent differences centroid − look position (x, y) [px].
        look_pairs: Recent (centroid x, y, look x, y) [px] where both placed it.
        look_off: The median difference centroid − look [px] positions from the
            look carry (held while the look places the marker).
        look_run: Frames in a row the threshold has lost the marker.
        look_odd: Frames in a row its centroid was off its look, the look not used.
        by_look: True while the look places the marker better than its centroid.
        retired: True once another follower was found to hold the same object.
    """

    blob: Blob
    x: float
    y: float
    radius: float
    vx: float = 0.0
    vy: float = 0.0
    ax: float = 0.0
    ay: float = 0.0
    blur: float = 0.0
    mass_ref: float = 0.0
    peak_ref: float = 0.0
    bg_ref: float | None = None
    missed: int = 0
    turns: int = 0
    relaxed: bool = False
    _saved: tuple[float, ...] = ()
    x_lo: float = math.inf
    x_hi: float = -math.inf
    y_lo: float = math.inf
    y_hi: float = -math.inf
    xs: list[float] = field(default_factory=list)
    ys: list[float] = field(default_factory=list)
    covs: list[tuple[float, float, float]] = field(default_factory=list)
    scene: StillScene | None = None
    look: Look | None = None
    look_diffs: list[tuple[float, float]] = field(default_factory=list)
    look_run: int = 0
    look_odd: int = 0
    look_pairs: list[tuple[float, float, float, float]] = field(default_factory=list)
    look_off: tuple[float, float] = (0.0, 0.0)
    by_look: bool = False
    retired: bool = False

    @property
    def sign(self) -> float:
        """+1 for markers brighter than their surroundings (or colour), −1 for dark."""
        return -1.0 if self.blob.polarity == "dark" else 1.0

    def window(self) -> tuple[float, float, int]:
        """Predicted centre [px] and the search half-size [px]."""
        gap = self.missed + 1
        # Quadratic extrapolation while followed; constant velocity across a loss.
        acc = 1.0 if self.missed == 0 else 0.0
        reach = min(gap, 2)  # a hidden marker does not keep flying off: search around it
        # A sampled oscillation changes its velocity by at most ~ω·dt of itself per
        # frame (about 1 at 6 frames a cycle): a larger step is a bad location, and
        # extrapolating it would send the window off the swing.
        speed = math.hypot(self.vx, self.vy)
        a_mag = math.hypot(self.ax, self.ay)
        cap = 1.0 if a_mag <= speed + 2.0 else (speed + 2.0) / a_mag
        px = self.x + self.vx * reach + self.ax * acc * cap
        py = self.y + self.vy * reach + self.ay * acc * cap
        acc = a_mag * cap
        base = 2.0 * (self.radius + self.blur / 2) + 4
        half = base + 0.75 * speed + 1.5 * acc
        if self.turns and math.isfinite(self.x_lo):
            # A free vibration stays within the range it has swung through since it
            # turned. At a few frames a cycle the extrapolation can leave that range
            # by more than the marker moves: centre the window back inside it, grown
            # so that the extrapolated place stays in view.
            cx = min(max(px, self.x_lo - base), self.x_hi + base)
            cy = min(max(py, self.y_lo - base), self.y_hi + base)
            half += math.hypot(px - cx, py - cy)
            px, py = cx, cy
        half *= min(1 + self.missed, 6)
        return px, py, math.ceil(min(half, 40 * self.radius + 40))

    def _streak(self, c: Centroid, *, cap_only: bool = False) -> float:
        """Blur length [px] at ``c``: from its moments, but no longer than the motion allows.

        With ``cap_only``, only the longest streak the motion allows [px].

        A streak is at most the distance moved in one frame interval (the exposure
        cannot be longer), give or take what the speed changes and ~2 px of coding
        noise (in the first frame, the detected blob's elongation). On a large
        marker a slight asymmetry of its surroundings (a lighting
        gradient, the link's end near it) reads as a long streak; believed, it widens
        the window onto those surroundings, which reads as a longer one.
        """
        length = math.inf if cap_only else blur_length(c.cov)
        if not self.xs:  # no motion seen yet: the detected shape's elongation
            return min(length, 2.0 * max(0.0, self.blob.extent - self.blob.radius) + 2.0)
        moved = math.hypot(c.x - self.x, c.y - self.y) / (self.missed + 1)
        return min(length, 1.5 * moved + 2.0)

    def reject_last(self) -> None:
        """Undo the last location (it was another follower's marker): count a miss."""
        if not self._saved or not self.xs or math.isnan(self.xs[-1]):
            return
        self._restore()
        m = self._saved[-1]
        self.missed = int(m) + 1
        self.xs[-1] = math.nan
        self.ys[-1] = math.nan
        self.covs[-1] = (math.nan, math.nan, math.nan)

    def redo_last(self, c: Centroid | None) -> None:
        """Replace the last frame's location (it was found off the link) with ``c``."""
        if not self._saved or not self.xs:
            return
        self._restore()
        m = self._saved[-1]
        self.missed = int(m)
        self.xs.pop()
        self.ys.pop()
        self.covs.pop()
        self.record(c)

    def _restore(self) -> None:
        """Motion and appearance as they were before the last :meth:`record`."""
        self.x, self.y, self.vx, self.vy, self.ax, self.ay, self.blur = self._saved[:7]
        self.mass_ref, self.peak_ref, bg = self._saved[7:10]
        self.bg_ref = None if math.isnan(bg) else bg
        self.turns = int(self._saved[10])

    @property
    def reacquired(self) -> bool:
        """True when the last frame ended a loss."""
        return bool(self._saved) and self._saved[-1] > 0 and self.missed == 0

    def record(self, c: Centroid | None) -> None:
        """Store this frame's location (None: lost) and update the motion model."""
        bg = math.nan if self.bg_ref is None else self.bg_ref
        # The appearance too: a location undone (off the link) must not have taught
        # the follower what its marker looks like.
        self._saved = (
            *(self.x, self.y, self.vx, self.vy, self.ax, self.ay, self.blur),
            *(self.mass_ref, self.peak_ref, bg, self.turns, self.missed),
        )
        if c is None:
            self.missed += 1
            self.xs.append(math.nan)
            self.ys.append(math.nan)
            self.covs.append((math.nan, math.nan, math.nan))
            return
        streak = self._streak(c)
        gap = self.missed + 1
        vx, vy = (c.x - self.x) / gap, (c.y - self.y) / gap
        if self.xs:
            self.ax, self.ay = vx - self.vx, vy - self.vy
            if vx * self.vx + vy * self.vy < 0 and math.hypot(vx, vy) > 1.0:
                self.turns += 1
        self.vx, self.vy = vx, vy
        self.x, self.y = c.x, c.y
        self.x_lo, self.x_hi = min(self.x_lo, c.x), max(self.x_hi, c.x)
        self.y_lo, self.y_hi = min(self.y_lo, c.y), max(self.y_hi, c.y)
        self.missed = 0
        a = 0.1 if self.mass_ref > 0 else 1.0
        self.mass_ref += a * (c.mass - self.mass_ref)
        self.peak_ref += a * (c.peak - self.peak_ref)
        self.bg_ref = c.background
        # Bounded: one bad frame must not blow the window up for good.
        self.blur = min(streak, 4 * self.radius + 4)
        self.xs.append(c.x)
        self.ys.append(c.y)
        self.covs.append(c.full_cov or c.cov)

    def wide_box(self, bounds: tuple[int, int, int, int]) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) [px] the wide search looks in: the area swept so far, and more."""
        bw, bh = bounds[2] - bounds[0], bounds[3] - bounds[1]
        m = max(6 * self.radius, 0.3 * min(bw, bh)) * min(1 + self.missed, 3)
        if math.isfinite(self.x_lo):
            return (self.x_lo - m, self.y_lo - m, self.x_hi + m, self.y_hi + m)
        return (self.x - m, self.y - m, self.x + m, self.y + m)  # never located yet

    def may_be(self, blob: Blob, bounds: tuple[int, int, int, int]) -> bool:
        """True when this follower is lost and ``blob`` looks like its marker within reach."""
        if self.missed == 0 or blob.polarity != self.blob.polarity:
            return False
        if not 0.5 <= blob.radius / self.radius <= 2.0:
            return False
        x0, y0, x1, y1 = self.wide_box(bounds)
        return x0 <= blob.x <= x1 and y0 <= blob.y <= y1

    @property
    def is_still(self) -> bool:
        """True while every location so far lies within 1 px."""
        return self.x_hi - self.x_lo < 1.0 and self.y_hi - self.y_lo < 1.0

    def coverage(self) -> float:
        """Fraction of processed frames where the marker was located."""
        return float(np.isfinite(np.asarray(self.xs)).mean()) if self.xs else 0.0

    def coverage_since_found(self) -> float:
        """Fraction of the frames since it was first located in which it was located."""
        x = np.asarray(self.xs)
        ok = np.isfinite(x)
        if not ok.any():
            return 0.0
        return float(ok[int(np.argmax(ok)) :].mean())

    def motion(self) -> float:
        """Robust motion range so far [px] (2nd to 98th percentile, larger axis)."""
        x = np.asarray(self.xs)
        y = np.asarray(self.ys)
        ok = np.isfinite(x)
        if ok.sum() < 2:
            return 0.0
        rx = np.percentile(x[ok], 98) - np.percentile(x[ok], 2)
        ry = np.percentile(y[ok], 98) - np.percentile(y[ok], 2)
        return float(max(rx, ry))
