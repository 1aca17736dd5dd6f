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

from toeid.video.markers import Blob, Centroid, color_score, locate

__all__ = ["Follower"]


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
    _saved: tuple[float, ...] = ()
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
        px = self.x + self.vx * reach + self.ax * acc
        py = self.y + self.vy * reach + self.ay * acc
        speed = math.hypot(self.vx, self.vy)
        acc = math.hypot(self.ax, self.ay)
        half = 2.0 * (self.radius + self.blur / 2) + 4 + 0.75 * speed + 1.5 * acc
        half *= min(1 + self.missed, 6)
        return px, py, math.ceil(min(half, 40 * self.radius + 40))

    def step(
        self,
        gray: NDArray[np.uint8],
        bgr: NDArray[np.uint8] | None,
        hsv: tuple[int, int, int, int, int, int] | None,
        bounds: tuple[int, int, int, int],
    ) -> Centroid | None:
        """Locate the marker in a new frame and record the result."""
        px, py, half = self.window()
        r_eff = self.radius + self.blur / 2
        pad = math.ceil(r_eff + 3.5) + 1
        bx0, by0, bx1, by1 = bounds
        x0 = max(bx0, int(px) - half - pad)
        y0 = max(by0, int(py) - half - pad)
        x1 = min(bx1, int(px) + half + pad + 1)
        y1 = min(by1, int(py) + half + pad + 1)
        found: Centroid | None = None
        if x1 - x0 > 2 * pad and y1 - y0 > 2 * pad:
            if self.blob.polarity == "color":
                assert bgr is not None and hsv is not None
                crop: NDArray[np.generic] = color_score(bgr[y0:y1, x0:x1], hsv)
            else:
                crop = gray[y0:y1, x0:x1]
            found = self._find(crop, px - x0, py - y0, r_eff)
            if found is not None:
                found = Centroid(
                    found.x + x0, found.y + y0, found.mass, found.background, found.peak, found.cov
                )
        self._record(found)
        return found

    def _plausible(self, c: Centroid | None) -> bool:
        if c is None:
            return False
        if self.mass_ref <= 0:
            return True
        return 0.5 * self.mass_ref <= c.mass <= 2.0 * self.mass_ref

    def _find(
        self, crop: NDArray[np.generic], px: float, py: float, r_eff: float
    ) -> Centroid | None:
        c = locate(crop, px, py, r_eff, sign=self.sign, iterations=2)
        if (
            c is not None
            and self._plausible(c)
            and math.hypot(c.x - px, c.y - py) < 0.5 * r_eff + 1
        ):
            if math.hypot(c.x - px, c.y - py) > 0.25:
                c = locate(crop, c.x, c.y, r_eff, sign=self.sign, iterations=2) or c
            return c
        # The marker moved further than predicted, or reappears: search the window.
        import cv2

        arr = crop.astype(np.float32)
        # The link's own level next to the marker, not the window median: the
        # window may hold more background than link.
        bg = self.bg_ref if self.bg_ref is not None else float(np.median(arr))
        con = (arr - bg) * self.sign
        thr = 0.5 * (self.peak_ref if self.peak_ref > 0 else self.blob.contrast)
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
            if d >= best_d:
                continue
            cand = locate(
                crop, float(cents[k][0]), float(cents[k][1]), r_eff, sign=self.sign, iterations=3
            )
            if self._plausible(cand):
                best, best_d = cand, d
        return best

    def reject_last(self) -> None:
        """Undo the last location (it was another follower's marker): count a miss."""
        if not self._saved or not self.xs or math.isnan(self.xs[-1]):
            return
        self.x, self.y, self.vx, self.vy, self.ax, self.ay, self.blur, m = self._saved
        self.missed = int(m) + 1
        self.xs[-1] = math.nan
        self.ys[-1] = math.nan
        self.covs[-1] = (math.nan, math.nan, math.nan)

    @property
    def reacquired(self) -> bool:
        """True when the last frame ended a loss."""
        return bool(self._saved) and self._saved[-1] > 0 and self.missed == 0

    def _record(self, c: Centroid | None) -> None:
        self._saved = (self.x, self.y, self.vx, self.vy, self.ax, self.ay, self.blur, self.missed)
        if c is None:
            self.missed += 1
            self.xs.append(math.nan)
            self.ys.append(math.nan)
            self.covs.append((math.nan, math.nan, math.nan))
            return
        gap = self.missed + 1
        vx, vy = (c.x - self.x) / gap, (c.y - self.y) / gap
        if self.xs:
            self.ax, self.ay = vx - self.vx, vy - self.vy
        self.vx, self.vy = vx, vy
        self.x, self.y = c.x, c.y
        self.missed = 0
        a = 0.1 if self.mass_ref > 0 else 1.0
        self.mass_ref += a * (c.mass - self.mass_ref)
        self.peak_ref += a * (c.peak - self.peak_ref)
        self.bg_ref = c.background
        cxx, cyy, cxy = c.cov
        tr, det = cxx + cyy, cxx * cyy - cxy * cxy
        lam_diff = math.sqrt(max(tr * tr / 4 - det, 0.0)) * 2
        self.blur = min(math.sqrt(12 * lam_diff), 20 * self.radius)
        self.xs.append(c.x)
        self.ys.append(c.y)
        self.covs.append(c.cov)

    def coverage(self) -> float:
        """Fraction of processed frames where the marker was located."""
        return float(np.isfinite(np.asarray(self.xs)).mean()) if self.xs else 0.0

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
