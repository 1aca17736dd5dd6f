"""Following candidate markers from frame to frame.

Each candidate found in the first frame gets a small tracker that predicts its
next position at constant velocity, re-locates it with sub-pixel moments in a
window around the prediction, and falls back to threshold + connected components
in a wider window when the marker jumped or was hidden. Work per frame is a few
small windows, never the whole image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from toeid.video.centroid import Centroid, locate
from toeid.video.decode import ColorWindow
from toeid.video.markers import Blob, color_score

__all__ = ["Follower"]


def _blur_length(cov: tuple[float, float, float]) -> float:
    """Streak length L [px] from second moments: λ1 − λ2 = L²/12 for a smeared disk."""
    cxx, cyy, cxy = cov
    half_diff = math.sqrt(max((cxx - cyy) ** 2 / 4 + cxy * cxy, 0.0))
    return math.sqrt(12 * 2 * half_diff)


@dataclass
class Follower:
    """One candidate marker being followed.

    Attributes:
        blob: How it looked when found.
        x, y: Last located position [px].
        vx, vy: Last velocity [px/frame].
        radius: Marker radius without blur [px].
        blur: Last blur length estimate [px].
        mass_ref: Running reference of the located mass.
        peak_ref: Running reference of the peak contrast.
        missed: Frames since the last successful location.
        relaxed: True while re-acquiring near the prediction with looser checks.
        xs, ys: Positions per processed frame (NaN where lost).
        covs: Second moments (xx, yy, xy) per processed frame [px²].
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
    relaxed: bool = False
    _saved: tuple[float, ...] = ()
    x_lo: float = math.inf
    x_hi: float = -math.inf
    y_lo: float = math.inf
    y_hi: float = -math.inf
    xs: list[float] = field(default_factory=list)
    ys: list[float] = field(default_factory=list)
    covs: list[tuple[float, float, float]] = field(default_factory=list)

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
        half = 2.0 * (self.radius + self.blur / 2) + 4 + 0.75 * speed + 1.5 * acc
        half *= min(1 + self.missed, 6)
        return px, py, math.ceil(min(half, 40 * self.radius + 40))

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
    ) -> Centroid | None:
        """Look in a window around the predicted position (arguments as :meth:`step`)."""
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
        return found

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
    ) -> Centroid | None:
        """Search the whole area swept so far, and more (low frame rate, a jump, a loss)."""
        if not self.xs:
            return None
        px, py, _ = self.window()
        r_eff = self.radius + self.blur / 2
        bw, bh = bounds[2] - bounds[0], bounds[3] - bounds[1]
        m = max(6 * self.radius, 0.3 * min(bw, bh)) * min(1 + self.missed, 3)
        if math.isfinite(self.x_lo):
            box = (self.x_lo - m, self.y_lo - m, self.x_hi + m, self.y_hi + m)
        else:  # never located yet: around where it was detected
            box = (self.x - m, self.y - m, self.x + m, self.y + m)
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

    def _free(self, x: float, y: float, taken: list[tuple[float, float, float]]) -> bool:
        """True when (x, y) is not on a marker another follower already holds."""
        return all(math.hypot(x - tx, y - ty) > tr + self.radius + 1 for tx, ty, tr in taken)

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
                and math.hypot(c.x - px, c.y - py) < 0.5 * r_eff + 1
                and self._free(c.x, c.y, taken)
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
        mask = (con > thr).astype(np.uint8)
        n, _lab, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n <= 1:
            return None
        area_ref = math.pi * self.radius**2
        best: Centroid | None = None
        best_d = math.inf
        for k in range(1, n):
            area = int(stats[k, 4])
            if area < 0.25 * area_ref or area > 6 * area_ref + 20:
                continue
            d = math.hypot(cents[k][0] - px, cents[k][1] - py)
            if d >= best_d or not self._free(float(cents[k][0]), float(cents[k][1]), taken):
                continue
            if not direct and not self._plain(crop, float(cents[k][0]), float(cents[k][1])):
                continue
            cand = locate(
                crop, float(cents[k][0]), float(cents[k][1]), r_eff, sign=self.sign, iterations=3
            )
            if cand is not None and self._plausible(cand):
                best, best_d = self._widen(crop, cand, r_eff), d
        return best

    def _plain(self, crop: NDArray[np.generic], x: float, y: float) -> bool:
        """True unless the surroundings at (x, y) are far busier than the marker's own.

        A marker on a plain link keeps plain surroundings wherever it swings; grain
        in a textured backdrop that a wide search may land on does not.
        """
        r_in, r_out = 1.3 * self.radius + 2.0, 1.3 * self.radius + 5.0
        h = math.ceil(r_out) + 1
        ix, iy = round(x), round(y)
        if ix - h < 0 or iy - h < 0 or ix + h + 1 > crop.shape[1] or iy + h + 1 > crop.shape[0]:
            return True  # at the window's edge: cannot tell, leave it to the other checks
        patch = crop[iy - h : iy + h + 1, ix - h : ix + h + 1].astype(np.float32)
        g = np.arange(-h, h + 1, dtype=np.float32)
        d2 = (g[None, :] - (x - ix)) ** 2 + (g[:, None] - (y - iy)) ** 2
        vals = patch[(d2 >= r_in * r_in) & (d2 <= r_out * r_out)]
        k = vals.size // 2
        dev = np.abs(vals - np.partition(vals, k)[k])
        spread = float(np.partition(dev, k)[k])
        return spread <= 2.0 * self.blob.ring_spread + 6.0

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
            need = min(self.radius + min(_blur_length(c.cov), cap) / 2, 3 * self.radius)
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
        length = math.inf if cap_only else _blur_length(c.cov)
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
            *(self.mass_ref, self.peak_ref, bg, self.missed),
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
