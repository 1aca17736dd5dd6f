"""Following one candidate marker from frame to frame.

Each candidate found in the first frame gets a :class:`Follower`: it predicts the
marker's next position (quadratic while followed, constant velocity across a
loss), searches a window about the prediction (:mod:`toeid.video.search`: a
sub-pixel centroid, else threshold + connected components), and falls back to a
wide search of the area swept so far when the marker jumped or was hidden. Beside
the centroid its look is matched (:class:`toeid.video.placing.LookPlacer`): where
the centroid jitters about the look (a glittery ball, a glint sliding across it),
or the threshold loses the marker for a few frames, the look places it. Two
followers their looks move in step are on one object. Work per frame is a few
small windows, never the whole image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from toeid.video.centroid import Centroid
from toeid.video.markers import Blob
from toeid.video.placing import LookPlacer
from toeid.video.regions import Bounds, Box, Claim, Partner
from toeid.video.search import FrameView, find_in, is_free, off_link, streak
from toeid.video.still import StillScene
from toeid.video.tuning import TUNING

__all__ = ["Follower"]


class _Before(NamedTuple):
    """A follower's motion and appearance before its last :meth:`Follower.record`."""

    x: float
    y: float
    vx: float
    vy: float
    ax: float
    ay: float
    blur: float
    mass_ref: float
    peak_ref: float
    bg_ref: float | None
    turns: int
    missed: int


@dataclass
class Follower:
    """One candidate marker being followed: where it was, how it moves, how it looks.

    Attributes:
        blob: How it looked when found.
        x, y: Last located position [px].
        radius: Marker radius without blur [px].
        vx, vy: Last velocity [px/frame].
        ax, ay: Last change of velocity [px/frame²].
        blur: Last blur length estimate [px] (0 once lost for
            :attr:`TrackerTuning.still_after` frames: looked for as when still).
        mass_ref: Running reference of the located mass.
        peak_ref: Running reference of the peak contrast.
        bg_ref: The surroundings' level at the last location.
        missed: Frames since the last successful location.
        turns: Reversals of the motion seen so far (velocity against the last one).
        x_lo, x_hi, y_lo, y_hi: Range of the locations so far [px].
        xs, ys: Positions per processed frame (NaN where lost).
        covs: Second moments (xx, yy, xy) per processed frame [px²].
        scene: The first frame, to tell a place the marker moved to from static
            background that merely looks like it.
        placer: The marker's look, and whether it or the centroid places the marker.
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
    x_lo: float = math.inf
    x_hi: float = -math.inf
    y_lo: float = math.inf
    y_hi: float = -math.inf
    xs: list[float] = field(default_factory=list)
    ys: list[float] = field(default_factory=list)
    covs: list[tuple[float, float, float]] = field(default_factory=list)
    scene: StillScene | None = None
    placer: LookPlacer = field(default_factory=LookPlacer)
    retired: bool = False
    _before: _Before | None = None

    @classmethod
    def of(cls, blob: Blob, scene: StillScene | None, *, frames_before: int = 0) -> Follower:
        """A follower for a blob just detected.

        Args:
            blob: The blob.
            scene: The first frame tracked.
            frames_before: Frames already processed (a marker hidden at first): they
                count as lost, and the blob's place is the range swept so far.
        """
        f = cls(blob=blob, x=blob.x, y=blob.y, radius=blob.radius, scene=scene)
        if frames_before:
            f.x_lo = f.x_hi = blob.x
            f.y_lo = f.y_hi = blob.y
            f.xs = [math.nan] * frames_before
            f.ys = [math.nan] * frames_before
            f.covs = [(math.nan, math.nan, math.nan)] * frames_before
        return f

    @property
    def sign(self) -> float:
        """+1 for markers brighter than their surroundings (or colour), −1 for dark."""
        return -1.0 if self.blob.polarity == "dark" else 1.0

    @property
    def size(self) -> float:
        """The marker's radius plus half its blur streak [px]."""
        return self.radius + self.blur / 2

    @property
    def near_half(self) -> float:
        """Half-size of the window about a prediction at rest [px] (the marker and its error)."""
        return TUNING.window_radii * self.size + TUNING.window_px

    @property
    def claim(self) -> Claim:
        """The place this follower's marker holds in the frame."""
        return Claim(self.x, self.y, self.size)

    # -- prediction ------------------------------------------------------------

    def window(self) -> tuple[float, float, int]:
        """Predicted centre [px] and the search half-size [px]."""
        t = TUNING
        gap = self.missed + 1
        # Quadratic extrapolation while followed; constant velocity across a loss.
        acc = 1.0 if self.missed == 0 else 0.0
        reach = min(gap, t.coast_frames)
        speed = math.hypot(self.vx, self.vy)
        a_mag = math.hypot(self.ax, self.ay)
        slack = speed + t.accel_slack_px
        cap = 1.0 if a_mag <= slack else slack / a_mag
        px = self.x + self.vx * reach + self.ax * acc * cap
        py = self.y + self.vy * reach + self.ay * acc * cap
        acc = a_mag * cap
        base = self.near_half
        half = base + t.window_speed * speed + t.window_accel * acc
        if self.turns and math.isfinite(self.x_lo):
            # A free vibration stays within the range it has swung through since it
            # turned. At a few frames a cycle the extrapolation can leave that range
            # by more than the marker moves: centre the window back inside it, grown
            # so that the extrapolated place stays in view.
            cx = min(max(px, self.x_lo - base), self.x_hi + base)
            cy = min(max(py, self.y_lo - base), self.y_hi + base)
            half += math.hypot(px - cx, py - cy)
            px, py = cx, cy
        half *= min(1 + self.missed, t.loss_growth)
        return px, py, math.ceil(min(half, t.window_max_radii * self.radius + t.window_max_px))

    def wide_box(self, bounds: Bounds) -> Box:
        """Where the wide search looks: the area swept so far, and more."""
        t = TUNING
        m = max(t.wide_radii * self.radius, t.wide_share * min(bounds.width, bounds.height))
        m *= min(1 + self.missed, t.wide_growth)
        if math.isfinite(self.x_lo):
            return Box(self.x_lo - m, self.y_lo - m, self.x_hi + m, self.y_hi + m)
        return Box.around(self.x, self.y, m)  # never located yet

    # -- searching a frame -----------------------------------------------------

    def step(self, view: FrameView, taken: list[Claim] | None = None) -> Centroid | None:
        """Locate the marker in a new frame and record the result.

        Args:
            view: The frame.
            taken: Places of markers other followers located in this frame.
        """
        found = self.find_near(view, taken or [])
        if found is None:
            found = self.find_wide(view, taken or [])
        self.record(found)
        return found

    def find_near(
        self, view: FrameView, taken: list[Claim], partners: tuple[Partner, ...] = ()
    ) -> Centroid | None:
        """Look in a window around the predicted position.

        Args:
            view: The frame.
            taken: Places other followers hold in this frame.
            partners: Markers on the link located in this frame: a place that keeps
                its distance from one of them is preferred.
        """
        if self.retired:
            return None
        px, py, half = self.window()
        box = Box.around(px, py, half)
        found = find_in(
            self, view, box, px, py, self.size, direct=True, taken=taken, partners=partners
        )
        if found is None and self.mass_ref > 0:
            # A shadow or a contrast drop: before calling the marker lost, look again
            # near the prediction against the window's own levels, not the old ones.
            found = find_in(
                self,
                view,
                box,
                px,
                py,
                self.size,
                direct=False,
                relaxed=True,
                taken=taken,
                partners=partners,
            )
        return self.placer.place(self, view.gray, found, px, py, half, view.bounds, taken)

    def find_at(self, view: FrameView, px: float, py: float) -> Centroid | None:
        """Look in a small window around a position predicted by other means [px]."""
        if self.retired:
            return None
        box = Box.around(px, py, self.near_half)
        return find_in(self, view, box, px, py, self.size, direct=True)

    def find_wide(
        self, view: FrameView, taken: list[Claim], partners: tuple[Partner, ...] = ()
    ) -> Centroid | None:
        """Search the whole area swept so far, and more (low frame rate, a jump, a loss)."""
        if not self.xs or self.retired:
            return None
        px, py, _ = self.window()
        box = self.wide_box(view.bounds)
        return find_in(
            self, view, box, px, py, self.size, direct=False, taken=taken, partners=partners
        )

    def is_free(self, x: float, y: float, taken: list[Claim]) -> bool:
        """True when this marker at (x, y) [px] is not on a place another follower holds."""
        return is_free(taken, x, y, self.radius)

    def off_link(self, x: float, y: float, partners: tuple[Partner, ...]) -> float:
        """How far (x, y) [px] breaks the link to the best-fitting partner (in sizes)."""
        return off_link(partners, x, y, self.size)

    # -- the record ------------------------------------------------------------

    def record(self, c: Centroid | None) -> None:
        """Store this frame's location (None: lost) and update the motion model."""
        # The appearance too: a location undone (off the link) must not have taught
        # the follower what its marker looks like.
        self._before = _Before(
            *(self.x, self.y, self.vx, self.vy, self.ax, self.ay, self.blur),
            *(self.mass_ref, self.peak_ref, self.bg_ref, self.turns, self.missed),
        )
        if c is None:
            self._lost(self.missed + 1)
            self.xs.append(math.nan)
            self.ys.append(math.nan)
            self.covs.append((math.nan, math.nan, math.nan))
            return
        t = TUNING
        blur = streak(self, c)
        gap = self.missed + 1
        vx, vy = (c.x - self.x) / gap, (c.y - self.y) / gap
        if self.xs:
            self.ax, self.ay = vx - self.vx, vy - self.vy
            if vx * self.vx + vy * self.vy < 0 and math.hypot(vx, vy) > t.turn_speed_px:
                self.turns += 1
        self.vx, self.vy = vx, vy
        self.x, self.y = c.x, c.y
        self.x_lo, self.x_hi = min(self.x_lo, c.x), max(self.x_hi, c.x)
        self.y_lo, self.y_hi = min(self.y_lo, c.y), max(self.y_hi, c.y)
        self.missed = 0
        a = t.ref_rate if self.mass_ref > 0 else 1.0
        self.mass_ref += a * (c.mass - self.mass_ref)
        self.peak_ref += a * (c.peak - self.peak_ref)
        self.bg_ref = c.background
        # Bounded: one bad frame must not blow the window up for good.
        self.blur = min(blur, t.blur_max_radii * self.radius + t.blur_max_px)
        self.xs.append(c.x)
        self.ys.append(c.y)
        self.covs.append(c.full_cov or c.cov)

    def _lost(self, missed: int) -> None:
        """Count the marker lost for ``missed`` frames in a row."""
        self.missed = missed
        if missed >= TUNING.still_after:
            self.blur = 0.0  # look for the marker as it looks when still

    def reject_last(self) -> None:
        """Undo the last location (it was another follower's marker): count a miss."""
        before = self._before
        if before is None or not self.xs or math.isnan(self.xs[-1]):
            return
        self._restore(before)
        self._lost(before.missed + 1)
        self.xs[-1] = math.nan
        self.ys[-1] = math.nan
        self.covs[-1] = (math.nan, math.nan, math.nan)

    def redo_last(self, c: Centroid | None) -> None:
        """Replace the last frame's location (it was found off the link) with ``c``."""
        before = self._before
        if before is None or not self.xs:
            return
        self._restore(before)
        self.missed = before.missed
        self.xs.pop()
        self.ys.pop()
        self.covs.pop()
        self.record(c)

    def _restore(self, b: _Before) -> None:
        """Motion and appearance as they were before the last :meth:`record`."""
        for name in _Before._fields:
            if name != "missed":  # the caller counts the frame
                setattr(self, name, getattr(b, name))

    @property
    def reacquired(self) -> bool:
        """True when the last frame ended a loss."""
        return self._before is not None and self._before.missed > 0 and self.missed == 0

    def drop_frames(self, frames: tuple[int, ...]) -> None:
        """Count these frames (indices into the track) as lost."""
        for k in frames:
            self.xs[k] = math.nan
            self.ys[k] = math.nan
            if k < len(self.covs):
                self.covs[k] = (math.nan, math.nan, math.nan)

    def retire(self) -> None:
        """Stop following: another follower holds the same object; no track is left."""
        self.retired = True
        self.drop_frames(tuple(range(len(self.xs))))
        self.missed = max(self.missed, 1)
        self.placer.look = None

    # -- what it saw -----------------------------------------------------------

    def may_be(self, blob: Blob, bounds: Bounds) -> bool:
        """True when this follower is lost and ``blob`` looks like its marker within reach."""
        if self.missed == 0 or blob.polarity != self.blob.polarity:
            return False
        lo, hi = TUNING.same_size
        if not lo <= blob.radius / self.radius <= hi:
            return False
        return self.wide_box(bounds).holds(blob.x, blob.y)

    def moves_with(self, other: Follower) -> bool:
        """True when ``other`` follows the same object: within its look, moving in step.

        Two followers on pieces of one object (the blue flakes of a two-tone ball)
        each placed by the object's look keep the same offset while they move; two
        markers on a turning link change theirs as it turns.

        Args:
            other: Another follower.
        """
        t = TUNING
        frames = t.in_step_frames
        look, other_look = self.placer.look, other.placer.look
        if look is None or other_look is None or self.retired or other.retired:
            return False
        if len(self.xs) < frames or len(other.xs) < frames:
            return False
        near = max(look.template.shape[0], other_look.template.shape[0]) / 2
        if math.hypot(self.x - other.x, self.y - other.y) > near:
            return False
        dx = np.asarray(self.xs[-frames:]) - np.asarray(other.xs[-frames:])
        dy = np.asarray(self.ys[-frames:]) - np.asarray(other.ys[-frames:])
        both = np.isfinite(dx) & np.isfinite(dy)
        if both.sum() < t.in_step_share * frames:
            return False
        own = np.asarray(self.xs[-frames:])[both], np.asarray(self.ys[-frames:])[both]
        moved = max(float(np.ptp(own[0])), float(np.ptp(own[1])))
        # Most frames in step: a frame or two placed by a centroid on a flake may not be.
        dev = np.hypot(dx[both] - np.median(dx[both]), dy[both] - np.median(dy[both]))
        return moved >= t.moves_px and float(np.percentile(dev, 75)) <= t.in_step_px

    @property
    def is_still(self) -> bool:
        """True while every location so far lies within :attr:`TrackerTuning.still_px`."""
        still = TUNING.still_px
        return self.x_hi - self.x_lo < still and self.y_hi - self.y_lo < still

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
        """Robust motion range so far [px] (percentile range, larger axis)."""
        x = np.asarray(self.xs)
        y = np.asarray(self.ys)
        ok = np.isfinite(x)
        if ok.sum() < 2:
            return 0.0
        lo, hi = TUNING.motion_percentiles
        rx = np.percentile(x[ok], hi) - np.percentile(x[ok], lo)
        ry = np.percentile(y[ok], hi) - np.percentile(y[ok], lo)
        return float(max(rx, ry))
