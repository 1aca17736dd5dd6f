"""The rendered scene of a synthetic clip: a hinged toe link with round markers.

Markers are drawn with supersampled pixel coverage (exact to 1/ss² of a pixel's
area), so their centroids are known to a few thousandths of a pixel; edges of the
link and foot use a one-pixel linear ramp. Pixel centres are at integer (x, y),
x to the right, y down; angles are counter-clockwise as seen.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError

__all__ = ["MARKER_RGB", "Scene", "disk_coverage"]

MARKER_RGB = {
    "red": (220, 40, 40),
    "green": (40, 190, 60),
    "blue": (40, 70, 220),
    "yellow": (230, 210, 40),
    "orange": (240, 130, 30),
    "magenta": (210, 50, 200),
    "cyan": (40, 200, 210),
}


def _ramp(d: NDArray[np.float32]) -> NDArray[np.float32]:
    """Coverage of a straight edge at signed distance ``d`` [px] (positive inside)."""
    out: NDArray[np.float32] = np.clip(d + 0.5, 0.0, 1.0).astype(np.float32)
    return out


def disk_coverage(
    cx: NDArray[np.float64],
    cy: NDArray[np.float64],
    r: float,
    x0: int,
    y0: int,
    w: int,
    h: int,
    ss: int,
) -> NDArray[np.float32]:
    """Mean supersampled coverage of disks, averaged over their positions.

    Args:
        cx: (K,) disk centres, x [px] (K > 1: positions during one exposure).
        cy: (K,) disk centres, y [px].
        r: Disk radius [px].
        x0: Column of the patch's first pixel.
        y0: Row of the patch's first pixel.
        w: Patch width [px].
        h: Patch height [px].
        ss: Samples per pixel along each axis.

    Returns:
        (h, w) coverage in [0, 1].
    """
    off = (np.arange(ss, dtype=np.float64) + 0.5) / ss - 0.5
    fx = (np.arange(w)[:, None] + x0 + off[None, :]).ravel()
    fy = (np.arange(h)[:, None] + y0 + off[None, :]).ravel()
    acc = np.zeros((h * ss, w * ss), dtype=np.float32)
    for x, y in zip(cx, cy, strict=True):
        inside = ((fx[None, :] - x) ** 2 + (fy[:, None] - y) ** 2) <= r * r
        acc += inside
    cov: NDArray[np.float32] = (acc.reshape(h, ss, w, ss).mean(axis=(1, 3)) / len(cx)).astype(
        np.float32
    )
    return cov


class Scene:
    """A toe link hinged on a fixed foot: static layers drawn once, link and markers per frame.

    Args:
        size: (width, height) [px].
        polarity: ``dark``, ``light`` or ``color`` markers.
        color: Sticker colour name for ``color``.
        radius: Marker radius [px].
        distractors: Add static look-alikes.
    """

    def __init__(
        self,
        size: tuple[int, int],
        polarity: str,
        color: str,
        radius: float,
        distractors: bool,
    ) -> None:
        w, h = size
        self.w, self.h, self.r = w, h, radius
        self.pivot = (0.3 * w, 0.55 * h)
        self.link_len, self.link_width, self.link_back = (
            0.62 * w,
            max(4 * radius, 0.17 * h),
            0.04 * w,
        )
        self.dist = (0.2 * w, 0.52 * w)
        if polarity == "dark":
            bg, link, mark, foot = (70,) * 3, (215,) * 3, (25,) * 3, (150,) * 3
        elif polarity == "light":
            bg, link, mark, foot = (170,) * 3, (45,) * 3, (245,) * 3, (95,) * 3
        elif polarity == "color":
            if color not in MARKER_RGB:
                raise ParameterError(
                    f"unknown colour {color!r}; use one of {', '.join(MARKER_RGB)}"
                )
            bg, link, mark, foot = (90,) * 3, (200,) * 3, MARKER_RGB[color], (140,) * 3
        else:
            raise ParameterError(f"polarity must be dark, light or color, got {polarity!r}")
        self.link_rgb = np.array(link, np.float32)
        self.mark_rgb = np.array(mark, np.float32)
        ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
        base = np.empty((h, w, 3), np.float32)
        base[:] = np.array(bg, np.float32)
        self.base = base
        # The fixed foot: a block left of the hinge, drawn over the link's root.
        px, py = self.pivot
        fh = 0.28 * h
        a = _ramp(
            np.minimum.reduce(
                [xs - 0.03 * w, px + 0.01 * w - xs, ys - (py - fh / 2), py + fh / 2 - ys]
            )
        )
        self.foot_alpha = a
        self.foot_rgb = np.empty((h, w, 3), np.float32)
        self.foot_rgb[:] = np.array(foot, np.float32)
        self.distractors: list[tuple[float, float, str]] = []
        if distractors:
            # Screw heads and a sticker on the foot (static, round, marker-like),
            # a rectangular label, and a round blob on the background.
            spots = [
                (0.09 * w, py - 0.07 * h),
                (0.21 * w, py + 0.07 * h),
                (0.16 * w, py - 0.07 * h),
            ]
            kinds = ["screw", "screw", "sticker"]
            for (sx, sy), kind in zip(spots, kinds, strict=True):
                rgb = (
                    self.mark_rgb
                    if kind == "sticker" or polarity != "color"
                    else np.array((25.0,) * 3, np.float32)
                )
                self._stamp(sx, sy, radius, rgb)
                self.distractors.append((float(sx), float(sy), kind))
            lx0, ly0 = 0.05 * w, py + 0.02 * h
            la = _ramp(
                np.minimum.reduce([xs - lx0, lx0 + 0.09 * w - xs, ys - ly0, ly0 + 0.06 * h - ys])
            )
            lab = (250.0,) * 3 if polarity != "light" else (20.0,) * 3
            self.foot_rgb = (
                self.foot_rgb * (1 - la[..., None]) + np.array(lab, np.float32) * la[..., None]
            )
            self.distractors.append((float(lx0 + 0.045 * w), float(ly0 + 0.03 * h), "label"))
            bx, by = 0.85 * w, 0.12 * h
            bcov = disk_coverage(np.array([bx]), np.array([by]), radius, 0, 0, w, h, 2)
            self.base = self.base * (1 - bcov[..., None]) + self.mark_rgb * bcov[..., None]
            self.distractors.append((float(bx), float(by), "blob"))
        fa = self.foot_alpha[..., None]
        self.still = self.base * (1 - fa) + self.foot_rgb * fa  # the scene without the link

    def _stamp(self, x: float, y: float, r: float, rgb: NDArray[np.float32]) -> None:
        x0, y0 = int(x - r - 2), int(y - r - 2)
        n = int(2 * r + 5)
        cov = disk_coverage(np.array([x]), np.array([y]), r, x0, y0, n, n, 8)
        sl = (slice(y0, y0 + n), slice(x0, x0 + n))
        self.foot_alpha[sl] = np.maximum(self.foot_alpha[sl], cov)
        self.foot_rgb[sl] = self.foot_rgb[sl] * (1 - cov[..., None]) + rgb * cov[..., None]

    def marker_xy(
        self, theta: NDArray[np.float64], k: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Image position (x, y) [px] of marker ``k`` (0: hinge side) at angles ``theta``."""
        px, py = self.pivot
        d = self.dist[k]
        return px + d * np.cos(theta), py - d * np.sin(theta)

    def _link_box(self, thetas: NDArray[np.float64]) -> tuple[int, int, int, int]:
        """Pixel box (x0, y0, x1, y1) holding the link at all ``thetas``."""
        px, py = self.pivot
        xs, ys = [], []
        for th in (thetas.min(), thetas.max()):
            c, s = math.cos(th), -math.sin(th)
            for u in (-self.link_back, self.link_len):
                for v in (-self.link_width / 2, self.link_width / 2):
                    xs.append(px + u * c - v * s)
                    ys.append(py + u * s + v * c)
        x0, y0 = max(0, math.floor(min(xs)) - 2), max(0, math.floor(min(ys)) - 2)
        x1, y1 = min(self.w, math.ceil(max(xs)) + 3), min(self.h, math.ceil(max(ys)) + 3)
        return x0, y0, x1, y1

    def render(self, thetas: NDArray[np.float64], hidden: set[int], ss: int) -> NDArray[np.float32]:
        """Draw one frame averaged over the sub-exposure angles ``thetas`` [rad].

        Only the box the link sweeps is redrawn; the rest is the static scene.
        """
        x0, y0, x1, y1 = self._link_box(thetas)
        img = self.still.copy()
        region = self.base[y0:y1, x0:x1].copy()
        ys, xs = np.mgrid[y0:y1, x0:x1].astype(np.float32)
        px, py = self.pivot
        alpha = np.zeros(xs.shape, np.float32)
        steps = thetas[:: max(1, len(thetas) // 4)]
        for th in steps:
            c, s = math.cos(th), -math.sin(th)
            u = (xs - px) * c + (ys - py) * s
            v = -(xs - px) * s + (ys - py) * c
            alpha += _ramp(
                np.minimum(
                    np.minimum(u + self.link_back, self.link_len - u),
                    self.link_width / 2 - np.abs(v),
                )
            )
        alpha /= len(steps)
        region[:] = region * (1 - alpha[..., None]) + self.link_rgb * alpha[..., None]
        for k in (0, 1):
            if k in hidden:
                continue
            mx, my = self.marker_xy(thetas, k)
            mx0, mx1 = math.floor(mx.min() - self.r - 2), math.ceil(mx.max() + self.r + 2)
            my0, my1 = math.floor(my.min() - self.r - 2), math.ceil(my.max() + self.r + 2)
            # Clip to the drawn box: a marker may hang over the frame's edge.
            mx0, my0 = max(mx0, x0), max(my0, y0)
            mx1, my1 = min(mx1, x1 - 1), min(my1, y1 - 1)
            if mx1 < mx0 or my1 < my0:
                continue
            cov = disk_coverage(mx, my, self.r, mx0, my0, mx1 - mx0 + 1, my1 - my0 + 1, ss)
            sl = region[my0 - y0 : my1 + 1 - y0, mx0 - x0 : mx1 + 1 - x0]
            sl[:] = sl * (1 - cov[..., None]) + self.mark_rgb * cov[..., None]
        fa = self.foot_alpha[y0:y1, x0:x1, None]
        img[y0:y1, x0:x1] = region * (1 - fa) + self.foot_rgb[y0:y1, x0:x1] * fa
        return img
