"""Placing a marker by its look or by its centroid.

A follower's threshold search gives a centroid (or none); :class:`LookPlacer`
matches the marker's look (:class:`toeid.video.appearance.Look`) beside it and
decides which places the marker: the centroid where it is a clean round blob; the
look while its track is much the smoother (a glittery two-tone ball whose flakes
flash, a glint sliding across it), and for a while where the threshold loses the
marker. Two followers the look moves in step are on one object.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from toeid.video.appearance import LOOK, Look, Match
from toeid.video.centroid import Centroid
from toeid.video.motion import MarkerMotion

__all__ = ["LookPlacer"]


class LookPlacer(MarkerMotion):
    """A marker's motion state, and where its look or its centroid places it."""

    #: The last look search, (frame, x, y, span) and its match: a frame's later
    #: passes (a place two followers want, the link) ask the same again.
    _look_at: tuple[tuple[int, float, float, float], Match | None] | None = None

    def is_free(self, x: float, y: float, taken: list[tuple[float, float, float]]) -> bool:
        """True when (x, y) is not on a marker another follower already holds."""
        return all(math.hypot(x - tx, y - ty) > tr + self.radius + 1 for tx, ty, tr in taken)

    def retire(self) -> None:
        """Stop following: another follower holds the same object; no track is left."""
        self.retired = True
        n = len(self.xs)
        self.xs[:] = [math.nan] * n
        self.ys[:] = [math.nan] * n
        self.covs[:] = [(math.nan, math.nan, math.nan)] * n
        self.missed = max(self.missed, 1)
        self.look = None

    def _placed(
        self,
        gray: NDArray[np.uint8],
        found: Centroid | None,
        px: float,
        py: float,
        reach: float,
        bounds: tuple[int, int, int, int],
        taken: list[tuple[float, float, float]],
    ) -> Centroid | None:
        """The centroid ``found`` near (px, py) [px], or where the marker's look places it.

        A look that has matched well for a while and whose track is much
        smoother than the centroid's (flakes flashing, a glint sliding:
        :attr:`LookSettings.rough`) places the marker: where the centroid is, or
        is far off (on a flake, the other half), and for a few frames in a row
        where the threshold lost it. Positions from the look carry the median
        difference centroid − look (held while the look places the marker), so
        they are where the centroid is on average.
        """
        s = LOOK
        if found is not None and (self.look is None or self.look_odd > s.odd):
            # The first location, or a look at odds with the centroid for long (the
            # marker turned, a shade stayed on it): take it afresh.
            self._take_look(gray, found)
            return found
        look = self.look
        if look is None:
            return found
        grown = look.half > s.half * self.radius + s.pad + 1
        if found is not None and not self.by_look and not grown:
            # The centroid places the marker: its look is next to it (a small window).
            x, y = found.x - self.look_off[0], found.y - self.look_off[1]
            span = s.pad + s.near * look.half
        else:
            # Only as far as the marker moves in a frame: a window widened by losses
            # holds look-alikes on a textured backdrop.
            x, y = px, py
            speed = math.hypot(self.vx, self.vy)
            span = min(reach, 2.0 * (self.radius + self.blur / 2) + 4 + 0.75 * speed)
        key = (len(self.xs), x, y, span)
        if self._look_at is not None and self._look_at[0] == key:
            m = self._look_at[1]  # the same search again in this frame (another pass)
        else:
            m = None
            if span > s.quick and found is not None and not self.by_look and not grown:
                m = look.match(gray, x, y, s.quick, bounds)
                if m is not None and not (m.inside and m.score >= s.renew):
                    m = None
            if m is None:
                m = look.match(gray, x, y, span, bounds)
            self._look_at = (key, m)
        if m is None or m.score < s.min_score:
            return found
        look.score = (
            m.score if math.isnan(look.score) else look.score + 0.1 * (m.score - look.score)
        )
        diffs = self.look_diffs
        # The offset and the choice between look and centroid are over the last
        # frames; every few frames is often enough to follow them.
        due = len(self.xs) % s.every == 0 or len(diffs) <= s.settle
        if not self.by_look and diffs and due:
            off = np.median(np.asarray(diffs), axis=0)
            self.look_off = (float(off[0]), float(off[1]))
        lx, ly = m.x + self.look_off[0], m.y + self.look_off[1]
        trusted = len(diffs) >= s.settle and look.score >= s.trust
        usual = m.score >= s.keep * look.score and self.is_free(lx, ly, taken)
        if found is None:
            # Lost to the threshold: carried for a while by a look that matches as
            # usual (the marker may have gone, not just be hidden).
            self.look_run += 1
            # A look that holds more than the blob (a colour blob that is the
            # brightest part of a ball) carries it even while the centroid places it.
            if not ((self.by_look or grown) and trusted and usual) or self.look_run > s.carry:
                return None
            cov = self.covs[-1] if self.covs and math.isfinite(self.covs[-1][0]) else None
            r2 = 0.25 * self.radius**2
            return Centroid(
                lx,
                ly,
                self.mass_ref,
                self.bg_ref if self.bg_ref is not None else 0.0,
                self.peak_ref,
                cov if cov is not None else (r2, r2, 0.0),
            )
        miss = math.hypot(found.x - lx, found.y - ly)
        if miss > max(s.reach * self.radius + s.jump_px, look.half):
            # The centroid is on something else entirely, or the look is. Where the
            # look is the smoother, it is the centroid (a flake, the other half);
            # else the threshold's checks (mass, surroundings, the link) have said.
            self.look_run = 0
            # (And nearer the prediction than the centroid: at a few frames a cycle
            # a wide window may hold a look-alike.)
            nearer = math.hypot(lx - px, ly - py) < math.hypot(found.x - px, found.y - py)
            if self.by_look and trusted and usual and nearer:
                self.look_odd = 0
                return dataclasses.replace(found, x=lx, y=ly)  # the look's place, its mass
            self.look_odd += 1
            return found
        diffs.append((found.x - m.x, found.y - m.y))
        del diffs[: -s.history]
        self.look_pairs.append((found.x, found.y, m.x, m.y))
        del self.look_pairs[: -s.history]
        if due:
            self._choose_by_look(trusted)
        self.look_run = self.look_odd = 0
        if self.by_look and usual:
            return dataclasses.replace(found, x=lx, y=ly)
        if m.score < s.renew and not self.by_look:
            self._renew(gray, m, found)
        return found

    def _choose_by_look(self, trusted: bool) -> None:
        """Let the look place the marker while its track is much the smoother one.

        Roughness is the rms second difference over the recent frames in which
        both placed the marker: noise, not the motion, at 8 or more frames a cycle.
        The marker must have moved over them by :attr:`LookSettings.moved`.
        """
        s = LOOK
        pairs = np.asarray(self.look_pairs)
        # Held still, any look is smoother than a centroid in noise: it must move.
        if not trusted or len(pairs) < s.settle or np.ptp(pairs[:, :2], axis=0).max() < s.moved:
            self.by_look = False
            return
        d2 = pairs[2:] - 2 * pairs[1:-1] + pairs[:-2]
        cent = float(np.sqrt(np.mean(d2[:, 0] ** 2 + d2[:, 1] ** 2)))
        look = float(np.sqrt(np.mean(d2[:, 2] ** 2 + d2[:, 3] ** 2)))
        if self.by_look:
            self.by_look = look < s.smooth * cent
        else:
            self.by_look = look < s.rough * cent

    @property
    def _grows(self) -> bool:
        """True when the look may hold more than the blob.

        A colour blob may be the brightest part of a ball whose colour fades with
        its shading.
        """
        return self.blob.polarity == "color"

    def _take_look(self, gray: NDArray[np.uint8], found: Centroid) -> None:
        """A fresh look at the centroid ``found``, with no history."""
        self.look = Look.take(gray, found.x, found.y, self.radius, grow=self._grows)
        self.look_diffs.clear()
        self.look_pairs.clear()
        self.look_run = self.look_odd = 0
        self.by_look = False

    def _renew(self, gray: NDArray[np.uint8], m: Match, found: Centroid) -> None:
        """Take the look again, anchored at the centroid (the marker's look changed).

        The differences are shifted to match. Only the centroid anchors a new look:
        one anchored where the old look matched would slide over a glittery ball and
        off it, a match's error at a time. While the look places the marker it is
        kept as it is (a fixed template drifts least).
        """
        assert self.look is not None
        fresh = Look.take(gray, found.x, found.y, self.radius, grow=self._grows)
        if fresh is None:
            return
        dx, dy = found.x - m.x, found.y - m.y
        self.look_diffs[:] = [(a - dx, b - dy) for a, b in self.look_diffs]
        self.look_pairs[:] = [(a, b, c + dx, d + dy) for a, b, c, d in self.look_pairs]
        fresh.score = self.look.score
        self.look = fresh

    def moves_with(self, other: LookPlacer, frames: int = 16) -> bool:
        """True when ``other`` follows the same object: within its look, moving in step.

        Two followers on pieces of one object (the blue flakes of a two-tone ball)
        each placed by the object's look keep the same offset while they move; two
        markers on a turning link change theirs as it turns.

        Args:
            other: Another follower.
            frames: Frames looked back over.
        """
        if self.look is None or other.look is None or self.retired or other.retired:
            return False
        if len(self.xs) < frames or len(other.xs) < frames:
            return False
        near = max(self.look.template.shape[0], other.look.template.shape[0]) / 2
        if math.hypot(self.x - other.x, self.y - other.y) > near:
            return False
        dx = np.asarray(self.xs[-frames:]) - np.asarray(other.xs[-frames:])
        dy = np.asarray(self.ys[-frames:]) - np.asarray(other.ys[-frames:])
        both = np.isfinite(dx) & np.isfinite(dy)
        if both.sum() < 0.75 * frames:
            return False
        own = np.asarray(self.xs[-frames:])[both], np.asarray(self.ys[-frames:])[both]
        moved = max(float(np.ptp(own[0])), float(np.ptp(own[1])))
        # Most frames in step: a frame or two placed by a centroid on a flake may not be.
        dev = np.hypot(dx[both] - np.median(dx[both]), dy[both] - np.median(dy[both]))
        return moved >= 3.0 and float(np.percentile(dev, 75)) <= 1.0
