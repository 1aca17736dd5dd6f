"""Following candidate markers from frame to frame.

Each candidate found in the first frame gets a small tracker that predicts its
next position at constant velocity, re-locates it with sub-pixel moments in a
window around the prediction, and falls back to threshold + connected components
in a wider window when the marker jumped or was hidden. Beside the centroid it
matches the marker's look (:mod:`toeid.video.appearance`): where the centroid
jitters about the look (a glittery ball, a glint sliding across it), or the
threshold loses the marker for a few frames, the look places it.
Work per frame is a few small windows, never the whole image.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from toeid.video.centroid import Centroid, locate
from toeid.video.decode import ColorWindow
from toeid.video.markers import color_score
from toeid.video.motion import blur_length
from toeid.video.placing import LookPlacer
from toeid.video.surroundings import ring_spread

__all__ = ["Follower", "Partners"]

Partners = tuple[tuple[float, float, float], ...]

#: Largest |log(mass / reference)| of a location taken as the marker without
#: comparing it with others (a blur streak keeps the mass; grain rarely matches it).
_LIKE = 0.25


class Follower(LookPlacer):
    """One candidate marker being followed: its search of each new frame.

    The state it searches with (position, motion model, appearance references,
    the track so far) is :class:`toeid.video.motion.MarkerMotion`; where its look
    places the marker, :class:`toeid.video.placing.LookPlacer`.
    """

    #: The window being searched: its origin in the frame [px], and its colour range
    #: when it holds colour scores (for the first frame's look at a place).
    _origin: tuple[int, int] = (0, 0)
    _hsv: tuple[int, int, int, int, int, int] | None = None
    #: Markers other followers located in this frame, (x, y, distance from this
    #: one's marker in the last frame) [px]: a marker on the same rigid link keeps
    #: that distance.
    _partners: Partners = ()

    def step(
        self,
        gray: NDArray[np.uint8],
        bgr: ColorWindow | NDArray[np.uint8] | None,
        hsv: tuple[int, int, int, int, int, int] | None,
        bounds: tuple[int, int, int, int],
        taken: list[tuple[float, float, float]] | None = None,
    ) -> Centroid | None:
        """Locate the marker in a new frame and record the result.

        Args:
            gray: (H, W) luma image.
            bgr: (H, W, 3) colour image (colour markers only).
            hsv: Colour range (colour markers only).
            bounds: (x0, y0, x1, y1) region of interest [px].
            taken: (x, y, radius) of markers other followers located in this frame.
        """
        found = self.find_near(gray, bgr, hsv, bounds, taken or [])
        if found is None:
            found = self.find_wide(gray, bgr, hsv, bounds, taken or [])
        self.record(found)
        return found

    def find_near(
        self,
        gray: NDArray[np.uint8],
        bgr: ColorWindow | NDArray[np.uint8] | None,
        hsv: tuple[int, int, int, int, int, int] | None,
        bounds: tuple[int, int, int, int],
        taken: list[tuple[float, float, float]],
        partners: Partners = (),
    ) -> Centroid | None:
        """Look in a window around the predicted position (arguments as :meth:`step`).

        With ``partners`` (see :attr:`_partners`), a place that keeps its distance
        from one of them is preferred.
        """
        self._partners = partners
        if self.retired:
            return None
        px, py, half = self.window()
        if self.missed >= 2:
            self.blur = 0.0  # look for the marker as it looks when still
        r_eff = self.radius + self.blur / 2
        box = (px - half, py - half, px + half, py + half)
        found = self._search(gray, bgr, hsv, bounds, box, px, py, r_eff, True, taken)
        if found is None and self.mass_ref > 0:
            # A shadow or a contrast drop: before calling the marker lost, look again
            # near the prediction against the window's own levels, not the old ones.
            self.relaxed = True
            try:
                found = self._search(gray, bgr, hsv, bounds, box, px, py, r_eff, False, taken)
            finally:
                self.relaxed = False
        return self._placed(gray, found, px, py, half, bounds, taken)

    def find_at(
        self,
        gray: NDArray[np.uint8],
        bgr: ColorWindow | NDArray[np.uint8] | None,
        hsv: tuple[int, int, int, int, int, int] | None,
        bounds: tuple[int, int, int, int],
        px: float,
        py: float,
    ) -> Centroid | None:
        """Look in a small window around a position predicted by other means [px]."""
        self._partners = ()
        if self.retired:
            return None
        r_eff = self.radius + self.blur / 2
        half = 2.0 * r_eff + 4
        box = (px - half, py - half, px + half, py + half)
        return self._search(gray, bgr, hsv, bounds, box, px, py, r_eff, True, [])

    def find_wide(
        self,
        gray: NDArray[np.uint8],
        bgr: ColorWindow | NDArray[np.uint8] | None,
        hsv: tuple[int, int, int, int, int, int] | None,
        bounds: tuple[int, int, int, int],
        taken: list[tuple[float, float, float]],
        partners: Partners = (),
    ) -> Centroid | None:
        """Search the whole area swept so far, and more (low frame rate, a jump, a loss)."""
        self._partners = partners
        if not self.xs or self.retired:
            return None
        px, py, _ = self.window()
        r_eff = self.radius + self.blur / 2
        box = self.wide_box(bounds)
        return self._search(gray, bgr, hsv, bounds, box, px, py, r_eff, False, taken)

    def _search(
        self,
        gray: NDArray[np.uint8],
        bgr: ColorWindow | NDArray[np.uint8] | None,
        hsv: tuple[int, int, int, int, int, int] | None,
        bounds: tuple[int, int, int, int],
        box: tuple[float, float, float, float],
        px: float,
        py: float,
        r_eff: float,
        direct: bool,
        taken: list[tuple[float, float, float]],
    ) -> Centroid | None:
        pad = math.ceil(r_eff + 3.5) + 1
        bx0, by0, bx1, by1 = bounds
        x0 = max(bx0, int(box[0]) - pad)
        y0 = max(by0, int(box[1]) - pad)
        x1 = min(bx1, int(box[2]) + pad + 1)
        y1 = min(by1, int(box[3]) + pad + 1)
        if x1 - x0 <= 2 * pad or y1 - y0 <= 2 * pad:
            return None
        if self.blob.polarity == "color":
            assert bgr is not None and hsv is not None
            crop: NDArray[np.generic] = color_score(bgr[y0:y1, x0:x1], hsv)
        else:
            crop = gray[y0:y1, x0:x1]
        near = [(x - x0, y - y0, r) for x, y, r in taken]
        self._origin = (x0, y0)
        self._hsv = hsv if self.blob.polarity == "color" else None
        found = self._find(crop, px - x0, py - y0, r_eff, direct, near)
        if found is None:
            return None
        return Centroid(
            found.x + x0,
            found.y + y0,
            found.mass,
            found.background,
            found.peak,
            found.cov,
            found.full_cov,
        )

    def off_link(self, x: float, y: float, partners: Partners | None = None) -> float:
        """How far (x, y) [px] breaks the link to the best-fitting partner.

        In units of the marker's blurred size, at most 2; 0 without partners (by
        default those of the current search).
        """
        partners = self._partners if partners is None else partners
        if not partners:
            return 0.0
        miss = min(abs(math.hypot(x - px, y - py) - d) for px, py, d in partners)
        return min(miss / (self.radius + self.blur / 2 + 2.0), 2.0)

    def _off_link(self, c: Centroid) -> float:
        """:meth:`off_link` of a location in the search window."""
        return self.off_link(c.x + self._origin[0], c.y + self._origin[1])

    def _moved_in(self, crop: NDArray[np.generic], c: Centroid) -> bool:
        """False when ``c`` shows what the first frame showed there: static background.

        Only a place away from the marker's last and first places is checked.
        """
        if self.scene is None:
            return True
        x, y = c.x + self._origin[0], c.y + self._origin[1]
        near = self.radius + 2.0
        if math.hypot(x - self.x, y - self.y) <= near:
            return True
        if math.hypot(x - self.blob.x, y - self.blob.y) <= near:
            return True
        return not self.scene.unchanged(crop, self._origin, c.x, c.y, self.radius + 1.5, self._hsv)

    def _plausible(self, c: Centroid | None) -> bool:
        if c is None:
            return False
        if self.mass_ref <= 0:
            return True
        lo, hi = (0.2, 5.0) if self.relaxed else (0.5, 2.0)
        if not lo * self.mass_ref <= c.mass <= hi * self.mass_ref:
            return False
        # The marker sits on the link, whose shade about it changes only as the light
        # does, a little from frame to frame: a centroid whose surroundings are at
        # another level (the backdrop the link just left, grain) is something else.
        # A shadow coming over (the relaxed search) changes it gradually too.
        if self.bg_ref is None:
            return True
        return abs(c.background - self.bg_ref) <= max(12.0, 0.35 * self.peak_ref)

    def _find(
        self,
        crop: NDArray[np.generic],
        px: float,
        py: float,
        r_eff: float,
        direct: bool,
        taken: list[tuple[float, float, float]],
    ) -> Centroid | None:
        if direct:
            c = locate(crop, px, py, r_eff, sign=self.sign, iterations=2)
            if (
                c is not None
                and self._plausible(c)
                and self._moved_in(crop, c)
                and math.hypot(c.x - px, c.y - py) < 0.5 * r_eff + 1
                and self.is_free(c.x, c.y, taken)
                and (
                    # On the prediction: the marker itself; further off, check the
                    # surroundings (a window on grain finds a centroid anywhere).
                    math.hypot(c.x - px, c.y - py) < 0.25 * r_eff + 0.5
                    or self._plain(crop, c.x, c.y)
                )
            ):
                return self._widen(crop, c, r_eff)
        # The marker moved further than predicted, or reappears: search the window.
        import cv2

        arr = crop.astype(np.float32)
        # The link's own level next to the marker, not the window median: the
        # window may hold more background than link.
        thr = 0.5 * (self.peak_ref if self.peak_ref > 0 else self.blob.contrast)
        if self.relaxed and crop.dtype == np.uint8:
            # Contrast against the window's own levels at the marker's scale: a hat
            # a little wider than the marker keeps it and drops a broad shade. A square
            # (separable, constant cost per pixel) does it as well as a disk, which
            # costs in proportion to its size (0.3 s a frame for a 50 px marker).
            k = int(2 * r_eff + 5) | 1
            se = cv2.getStructuringElement(cv2.MORPH_RECT, (k, k))
            op = cv2.MORPH_BLACKHAT if self.sign < 0 else cv2.MORPH_TOPHAT
            con = cv2.morphologyEx(np.ascontiguousarray(crop), op, se).astype(np.float32)
            thr = 0.4 * float(con.max())
        else:
            bg = self.bg_ref if self.bg_ref is not None else float(np.median(arr))
            con = (arr - bg) * self.sign
            if self.relaxed:
                thr = min(thr, 0.4 * float(con.max()))
        # A streak spreads the marker's mass over its length and lowers its peak:
        # look again at half the level before calling the marker lost (the mass
        # check keeps grain and shades out).
        # With partners, a place at the upper level that breaks the link (grain the
        # streak outshines only at half the level) does not end the search.
        levels = (thr,) if self.relaxed else (thr, 0.5 * thr)
        best: tuple[float, Centroid] | None = None
        for level in levels:
            found = self._best_component(crop, con > level, px, py, r_eff, direct, taken)
            if found is not None and (best is None or found[0] < best[0]):
                best = found
            if best is not None and self._off_link(best[1]) < 0.5:
                break
        return None if best is None else best[1]

    def _best_component(
        self,
        crop: NDArray[np.generic],
        mask: NDArray[np.bool_],
        px: float,
        py: float,
        r_eff: float,
        direct: bool,
        taken: list[tuple[float, float, float]],
    ) -> tuple[float, Centroid] | None:
        """The plausible marker-sized component of ``mask`` nearest the prediction, and its cost.

        Components with plain surroundings come first: a marker on a plain link
        keeps them, grain in a textured backdrop does not, and at a few frames a
        cycle the prediction may lie nearer the grain than the marker. Busy ones
        count only right on the prediction, and never in the wide search
        (``direct`` False).
        """
        import cv2

        n, _lab, stats, cents = cv2.connectedComponentsWithStats(
            mask.astype(np.uint8), connectivity=8
        )
        if n <= 1:
            return None
        area_ref = math.pi * self.radius**2
        ranked = []
        for k in range(1, n):
            area = int(stats[k, 4])
            if area < 0.25 * area_ref or area > 6 * area_ref + 20:
                continue
            cx, cy = float(cents[k][0]), float(cents[k][1])
            d = math.hypot(cx - px, cy - py)
            if self.is_free(cx, cy, taken):
                plain = self._plain(crop, cx, cy)
                # Busy surroundings (the link's edge in the ring) only right on the
                # prediction: elsewhere they are grain.
                if plain or (direct and d < 0.5 * r_eff + 1):
                    ranked.append((not plain, d, cx, cy))
        ranked.sort()
        # Around a prediction, the nearest plausible one is taken when it looks like
        # the marker (its mass). Else the best match of the nearest few wins: in a
        # window wide enough to hold grain as near as the marker (a few frames a
        # cycle), and in a wide search, which has no prediction to trust (there the
        # distance only settles near ties; a streak keeps the mass).
        scale, weight = (0.5 * max(crop.shape), 1.0) if direct else (4.0 * r_eff + 10.0, 0.1)
        best: tuple[float, Centroid] | None = None
        for k, (busy, d, cx, cy) in enumerate(ranked):
            if k >= 12 and (best is not None or not direct):
                break
            cand = locate(crop, cx, cy, r_eff, sign=self.sign, iterations=3)
            if cand is None or not self._plausible(cand) or not self._moved_in(crop, cand):
                continue
            match = abs(math.log(cand.mass / self.mass_ref)) if self.mass_ref > 0 else 0.0
            off = self._off_link(cand)
            cost = float(busy) + weight * d / scale + match + off
            if direct and best is None and match < _LIKE and off < 0.5:
                return cost, self._widen(crop, cand, r_eff)
            if best is None or cost < best[0]:
                best = (cost, cand)
        return None if best is None else (best[0], self._widen(crop, best[1], r_eff))

    def _plain(self, crop: NDArray[np.generic], x: float, y: float) -> bool:
        """True unless the surroundings at (x, y) are far busier than the marker's own.

        A marker on a plain link keeps plain surroundings wherever it swings; grain
        in a textured backdrop that a wide search may land on does not. At the
        window's edge it cannot tell, and leaves it to the other checks.
        """
        spread = ring_spread(crop, x, y, self.radius)
        return spread is None or spread <= 2.0 * self.blob.ring_spread + 6.0

    def _widen(self, crop: NDArray[np.generic], c: Centroid, r_eff: float) -> Centroid:
        """Re-locate with a window that holds the whole blur streak.

        A streak longer than the window is cut, which pulls the centroid toward
        the window centre and understates the streak; grow until it fits.
        """
        # The streak the motion allows is judged once, from the narrow window's
        # centroid: a wider one that drifted onto the surroundings must not allow more.
        cap = self._streak(c, cap_only=True)
        c0 = c
        for _ in range(2):
            # Capped: past a few radii the window reaches the link's edges.
            need = min(self.radius + min(blur_length(c.cov), cap) / 2, 3 * self.radius)
            if need <= r_eff + 0.75:  # the window (r_eff + 1.5) holds the streak
                break
            r_eff = need + 1.5
            floor = round(0.25 * c.peak)
            wider = locate(crop, c.x, c.y, r_eff, sign=self.sign, iterations=2, floor=floor)
            if wider is None or not self._plausible(wider):
                break
            # A cut streak's centroid lies within half its length of the whole one's.
            if math.hypot(wider.x - c0.x, wider.y - c0.y) > cap / 2 + 1.0:
                break
            c = wider
        return c
