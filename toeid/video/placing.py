"""Placing a marker by its look or by its centroid.

A follower's threshold search gives a centroid (or none); :class:`LookPlacer`
matches the marker's look (:class:`toeid.video.appearance.Look`) beside it and
decides which places the marker: the centroid where it is a clean round blob; the
look while its track is much the smoother (a glittery two-tone ball whose flakes
flash, a glint sliding across it), and for a while where the threshold loses the
marker.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from toeid.video.appearance import LOOK, Look, Match
from toeid.video.centroid import Centroid
from toeid.video.regions import Bounds, Claim
from toeid.video.search import Followed, is_free
from toeid.video.tuning import TUNING

__all__ = ["LookPlacer", "Placed"]


def _column_medians(rows: NDArray[np.float64]) -> tuple[float, float]:
    """The median of each of the two columns of ``rows`` (finite), as ``np.median`` gives it.

    The same numbers as ``np.median(rows, axis=0)`` (the middle value, or the mean of
    the two middle ones) at a fifth of its cost on a few rows, made every few frames.
    """
    s = np.sort(rows, axis=0)
    k = len(s) // 2
    mid = s[k] if len(s) % 2 else (s[k - 1] + s[k]) / 2
    return float(mid[0]), float(mid[1])


class _Recent:
    """The last ``size`` rows of (centroid x, y, look x, y, their difference x, y) [px]."""

    def __init__(self, size: int):
        self._rows = np.empty((size, 6))
        self._n = 0

    @property
    def rows(self) -> NDArray[np.float64]:
        """The rows kept, oldest first (a view)."""
        return self._rows[: self._n]

    def __len__(self) -> int:
        return self._n

    def append(self, row: tuple[float, float, float, float, float, float]) -> None:
        """Add the newest row, dropping the oldest once full."""
        if self._n < len(self._rows):
            self._rows[self._n] = row
            self._n += 1
        else:
            self._rows[:-1] = self._rows[1:]
            self._rows[-1] = row

    def clear(self) -> None:
        """Forget every row."""
        self._n = 0

    def shift(self, dx: float, dy: float) -> None:
        """Move the look positions by (dx, dy) [px] (a look taken afresh at the centroid)."""
        rows = self._rows[: self._n]
        rows[:, 2] += dx
        rows[:, 3] += dy
        rows[:, 4] -= dx
        rows[:, 5] -= dy


class Placed(Followed, Protocol):
    """What placing reads of a follower beside what a search reads."""

    vx: float
    vy: float
    covs: list[tuple[float, float, float]]

    @property
    def near_half(self) -> float:
        """Half-size of the window about a prediction at rest [px]."""
        ...


@dataclass
class LookPlacer:
    """A marker's look, and whether it or the centroid places the marker.

    Attributes:
        look: The marker's grey template, taken where it was first located (None
            before that, and once the follower retired).
        recent: The last frames where both placed the marker: (centroid x, y, look
            x, y, centroid − look x, y) [px], oldest first.
        off: The median difference centroid − look [px]: positions from the look
            carry it (held while the look places the marker).
        run: Frames in a row the threshold has lost the marker.
        odd: Frames in a row its centroid was off its look, the look not used.
        by_look: True while the look places the marker better than its centroid.
        rest_until: Frame (count of the follower's frames) before which the look is
            left unmatched: its centroid was clearly the better
            (:attr:`LookSettings.calm`).
        calm: True when the last comparison of this look found the centroid clearly
            the better; a swing that then dies down is rested on too.
    """

    look: Look | None = None
    recent: _Recent = field(default_factory=lambda: _Recent(LOOK.history))
    off: tuple[float, float] = (0.0, 0.0)
    run: int = 0
    odd: int = 0
    by_look: bool = False
    rest_until: int = 0
    calm: bool = False
    #: The last look search, (frame, x, y, span) and its match: a frame's later
    #: passes (a place two followers want, the link) ask the same again.
    _last: tuple[tuple[int, float, float, float], Match | None] | None = None

    def place(
        self,
        f: Placed,
        gray: NDArray[np.uint8],
        found: Centroid | None,
        px: float,
        py: float,
        reach: float,
        bounds: Bounds,
        taken: list[Claim],
    ) -> Centroid | None:
        """The centroid ``found`` near (px, py) [px], or where the marker's look places it.

        A look that has matched well for a while and whose track is much
        smoother than the centroid's (flakes flashing, a glint sliding:
        :attr:`LookSettings.rough`) places the marker: where the centroid is, or
        is far off (on a flake, the other half), and where the threshold lost it
        for as long as it matches as usual. Positions from the look carry the median
        difference centroid − look (held while the look places the marker), so
        they are where the centroid is on average.
        """
        s = LOOK
        if found is not None and (self.look is None or self.odd > s.odd):
            # The first location, or a look at odds with the centroid for long (the
            # marker turned, a shade stayed on it): take it afresh.
            self._take_look(f, gray, found)
            return found
        look = self.look
        if look is None:
            return found
        grown = look.half > s.half * f.radius + s.pad + 1
        if len(f.xs) < self.rest_until and not self.by_look and not grown:
            return found  # the centroid places the marker either way
        if found is not None and not self.by_look and not grown:
            # The centroid places the marker: its look is next to it (a small window).
            x, y = found.x - self.off[0], found.y - self.off[1]
            span = s.pad + s.near * look.half
        else:
            # Only as far as the marker moves in a frame: a window widened by losses
            # holds look-alikes on a textured backdrop.
            x, y = px, py
            speed = math.hypot(f.vx, f.vy)
            span = min(reach, f.near_half + TUNING.window_speed * speed)
        key = (len(f.xs), x, y, span)
        if self._last is not None and self._last[0] == key:
            m = self._last[1]  # the same search again in this frame (another pass)
        else:
            m = None
            if span > s.quick and found is not None and not self.by_look and not grown:
                m = look.match(gray, x, y, s.quick, bounds)
                if m is not None and not (m.inside and m.score >= s.renew):
                    m = None
            if m is None:
                m = look.match(gray, x, y, span, bounds)
            self._last = (key, m)
        if m is None or m.score < s.min_score:
            return found
        look.score = (
            m.score if math.isnan(look.score) else look.score + 0.1 * (m.score - look.score)
        )
        diffs = self.recent.rows[:, 4:]
        # The offset and the choice between look and centroid are over the last
        # frames; every few frames is often enough to follow them.
        due = len(f.xs) % s.every == 0 or len(diffs) <= s.settle
        if not self.by_look and len(diffs) and due:
            self.off = _column_medians(diffs)
        lx, ly = m.x + self.off[0], m.y + self.off[1]
        trusted = len(diffs) >= s.settle and look.score >= s.trust
        usual = m.score >= s.keep * look.score and is_free(taken, lx, ly, f.radius)
        if found is None:
            # Lost to the threshold: carried by a look that matches as usual (the
            # marker may have gone, not just be hidden: its place then stops matching).
            self.run += 1
            # A look that holds more than the blob (a colour blob that is the
            # brightest part of a ball) carries it even while the centroid places it,
            # for a while; one that places the marker carries it as long as it matches
            # (a glittery ball's blob breaks up where its own shadow comes near).
            if not ((self.by_look or grown) and trusted and usual):
                return None
            if self.run > s.carry and not self.by_look:
                return None
            cov = f.covs[-1] if f.covs and math.isfinite(f.covs[-1][0]) else None
            r2 = 0.25 * f.radius**2
            return Centroid(
                lx,
                ly,
                f.mass_ref,
                f.bg_ref if f.bg_ref is not None else 0.0,
                f.peak_ref,
                cov if cov is not None else (r2, r2, 0.0),
            )
        miss = math.hypot(found.x - lx, found.y - ly)
        if miss > max(s.reach * f.radius + s.jump_px, look.half):
            # The centroid is on something else entirely, or the look is. Where the
            # look is the smoother, it is the centroid (a flake, the other half);
            # else the threshold's checks (mass, surroundings, the link) have said.
            self.run = 0
            # (And nearer the prediction than the centroid: at a few frames a cycle
            # a wide window may hold a look-alike.)
            nearer = math.hypot(lx - px, ly - py) < math.hypot(found.x - px, found.y - py)
            if self.by_look and trusted and usual and nearer:
                self.odd = 0
                return dataclasses.replace(found, x=lx, y=ly)  # the look's place, its mass
            self.odd += 1
            return found
        self.recent.append((found.x, found.y, m.x, m.y, found.x - m.x, found.y - m.y))
        if due:
            self._choose_by_look(trusted, len(f.xs))
        self.run = self.odd = 0
        if self.by_look and usual:
            return dataclasses.replace(found, x=lx, y=ly)
        if m.score < s.renew and not self.by_look:
            self._renew(f, gray, m, found)
        return found

    def _choose_by_look(self, trusted: bool, frame: int) -> None:
        """Let the look place the marker while its track is much the smoother one.

        Roughness is the rms second difference over the recent frames in which
        both placed the marker: noise, not the motion, at 8 or more frames a cycle.
        The marker must have moved over them by :attr:`LookSettings.moved`.
        """
        s = LOOK
        pairs = self.recent.rows[:, :4]
        if not trusted or len(pairs) < s.settle:
            self.by_look = False
            return
        # Held still, any look is smoother than a centroid in noise: it must move. A
        # swing that has died down after a clean centroid is rested on too.
        if np.ptp(pairs[:, :2], axis=0).max() < s.moved:
            self.by_look = False
            if self.calm:
                self._rest(frame)
            return
        d2 = pairs[2:] - 2 * pairs[1:-1] + pairs[:-2]
        cent = float(np.sqrt(np.mean(d2[:, 0] ** 2 + d2[:, 1] ** 2)))
        look = float(np.sqrt(np.mean(d2[:, 2] ** 2 + d2[:, 3] ** 2)))
        if self.by_look:
            self.by_look = look < s.smooth * cent
        else:
            self.by_look = look < s.rough * cent
            self.calm = look >= s.calm * cent
            if self.calm:
                self._rest(frame)

    def _rest(self, frame: int) -> None:
        """Leave the look unmatched from ``frame`` on for :attr:`LookSettings.rest` frames.

        It is then compared afresh over consecutive frames: the rows kept would span
        the rest.
        """
        self.rest_until = frame + LOOK.rest
        self.recent.clear()

    def _take_look(self, f: Placed, gray: NDArray[np.uint8], found: Centroid) -> None:
        """A fresh look at the centroid ``found``, with no history."""
        self.look = Look.take(gray, found.x, found.y, f.radius, grow=_grows(f))
        self.recent.clear()
        self.run = self.odd = 0
        self.by_look = self.calm = False
        self.rest_until = 0

    def _renew(self, f: Placed, gray: NDArray[np.uint8], m: Match, found: Centroid) -> None:
        """Take the look again, anchored at the centroid (the marker's look changed).

        The differences are shifted to match. Only the centroid anchors a new look:
        one anchored where the old look matched would slide over a glittery ball and
        off it, a match's error at a time. While the look places the marker it is
        kept as it is (a fixed template drifts least).
        """
        assert self.look is not None
        fresh = Look.take(gray, found.x, found.y, f.radius, grow=_grows(f))
        if fresh is None:
            return
        dx, dy = found.x - m.x, found.y - m.y
        self.recent.shift(dx, dy)
        fresh.score = self.look.score
        self.look = fresh


def _grows(f: Placed) -> bool:
    """True when the look may hold more than the blob.

    A colour blob may be the brightest part of a ball whose colour fades with its
    shading.
    """
    return f.blob.polarity == "color"
