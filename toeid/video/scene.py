"""The rendered scene of a synthetic clip: a hinged toe link with round markers.

Markers are drawn with supersampled pixel coverage (exact to 1/ss² of a pixel's
area), so their centroids are known to a few thousandths of a pixel; edges of the
link and foot use a one-pixel linear ramp. Pixel centres are at integer (x, y),
x to the right, y down; angles are counter-clockwise as seen.

How the scene looks is a :class:`toeid.video.style.SceneStyle`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.video.style import SceneStyle, luma

__all__ = ["Scene", "disk_coverage"]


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
    half: NDArray[np.float64] | None = None,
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
        half: (K, 2) unit directions: count only the half disk on their side.

    Returns:
        (h, w) coverage in [0, 1].
    """
    off = (np.arange(ss, dtype=np.float64) + 0.5) / ss - 0.5
    fx = (np.arange(w)[:, None] + x0 + off[None, :]).ravel()
    fy = (np.arange(h)[:, None] + y0 + off[None, :]).ravel()
    acc = np.zeros((h * ss, w * ss), dtype=np.float32)
    for k, (x, y) in enumerate(zip(cx, cy, strict=True)):
        dx, dy = fx[None, :] - x, fy[:, None] - y
        inside = (dx**2 + dy**2) <= r * r
        if half is not None:
            inside &= dx * half[k, 0] + dy * half[k, 1] > 0
        acc += inside
    cov: NDArray[np.float32] = (acc.reshape(h, ss, w, ss).mean(axis=(1, 3)) / len(cx)).astype(
        np.float32
    )
    return cov


def _texture(h: int, w: int, scale: float, rng: np.random.Generator) -> NDArray[np.float32]:
    """Smooth random grain of unit standard deviation and feature size ``scale`` [px]."""
    import cv2

    cell = max(2.0, scale)
    gh, gw = max(2, math.ceil(h / cell) + 2), max(2, math.ceil(w / cell) + 2)
    coarse = rng.normal(0.0, 1.0, (gh, gw)).astype(np.float32)
    fine = cv2.resize(coarse, (round(gw * cell), round(gh * cell)), interpolation=cv2.INTER_CUBIC)
    out: NDArray[np.float32] = np.ascontiguousarray(fine[:h, :w])
    out -= out.mean()
    out /= max(float(out.std()), 1e-6)
    return out


class Scene:
    """A toe link hinged on a fixed foot: static layers drawn once, link and markers per frame.

    Args:
        size: (width, height) [px].
        style: How the scene looks.
        radius: Marker radius [px].
        shadow_angle: Link angle [rad] at which the tip marker is in the shadow's centre.
    """

    def __init__(
        self,
        size: tuple[int, int],
        style: SceneStyle,
        radius: float,
        shadow_angle: float = 0.0,
    ) -> None:
        w, h = size
        self.w, self.h, self.r = w, h, radius
        self.style = style
        self.pivot = (0.3 * w, 0.55 * h)
        self.link_len, self.link_width, self.link_back = (
            0.62 * w,
            max(4 * radius, 0.17 * h),
            0.04 * w,
        )
        self.dist = (0.2 * w, 0.52 * w)
        self.marker_ids = (0, 1) if style.markers == 2 else (1,)
        rng = np.random.default_rng(style.texture_seed)
        self.link_rgb = np.array(style.link, np.float32)
        self.mark_rgb = np.array(style.marker, np.float32)
        self.alt_rgb = (
            np.array(style.marker_alt, np.float32) if style.marker_alt is not None else None
        )
        ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
        base = np.empty((h, w, 3), np.float32)
        base[:] = np.array(style.background, np.float32)
        if style.backdrop == "textured":
            grain = 28.0 * _texture(h, w, max(3.0, 1.5 * radius), rng)
            tint = 8.0 * _texture(h, w, 6.0 * max(3.0, radius), rng)
            base += grain[..., None] + tint[..., None] * np.array([1.0, -0.5, -0.5], np.float32)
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
        self.foot_rgb[:] = np.array(style.foot, np.float32)
        self.distractors: list[tuple[float, float, str]] = []
        if style.lookalikes:
            self._add_lookalikes(xs, ys, rng)
        fa = self.foot_alpha[..., None]
        self.still = self.base * (1 - fa) + self.foot_rgb * fa  # the scene without the link
        self.illum = self._illumination(xs, ys, shadow_angle)

    def _add_lookalikes(
        self, xs: NDArray[np.float32], ys: NDArray[np.float32], rng: np.random.Generator
    ) -> None:
        """Screw heads and a sticker on the foot, a label, round blobs on the background."""
        w, h, radius = self.w, self.h, self.r
        py = self.pivot[1]
        dark_marker = luma(self.mark_rgb) < luma(self.link_rgb)
        colored = float(np.ptp(self.mark_rgb)) > 60
        spots = [(0.09 * w, py - 0.07 * h), (0.21 * w, py + 0.07 * h), (0.16 * w, py - 0.07 * h)]
        kinds = ["screw", "screw", "sticker"]
        for (sx, sy), kind in zip(spots, kinds, strict=True):
            rgb = (
                self.mark_rgb
                if kind == "sticker" or not colored
                else np.array((25.0,) * 3, np.float32)
            )
            self._stamp(sx, sy, min(radius, 0.05 * h), rgb)
            self.distractors.append((float(sx), float(sy), kind))
        lx0, ly0 = 0.05 * w, py + 0.02 * h
        la = _ramp(
            np.minimum.reduce([xs - lx0, lx0 + 0.09 * w - xs, ys - ly0, ly0 + 0.06 * h - ys])
        )
        lab = (250.0,) * 3 if dark_marker else (20.0,) * 3
        self.foot_rgb = (
            self.foot_rgb * (1 - la[..., None]) + np.array(lab, np.float32) * la[..., None]
        )
        self.distractors.append((float(lx0 + 0.045 * w), float(ly0 + 0.03 * h), "label"))
        blobs = [(0.85 * w, 0.12 * h)]
        if self.style.backdrop == "textured":
            blobs += [(0.7 * w, 0.1 * h), (0.93 * w, 0.9 * h), (0.5 * w, 0.92 * h)]
        for bx, by in blobs:
            br = min(radius, 0.06 * h) * float(rng.uniform(0.8, 1.2))
            bcov = disk_coverage(np.array([bx]), np.array([by]), br, 0, 0, w, h, 2)
            self.base = self.base * (1 - bcov[..., None]) + self.mark_rgb * bcov[..., None]
            self.distractors.append((float(bx), float(by), "blob"))

    def _illumination(
        self, xs: NDArray[np.float32], ys: NDArray[np.float32], shadow_angle: float
    ) -> NDArray[np.float32] | None:
        """Light falling on the scene (multiplies everything), or None when even."""
        st = self.style
        illum: NDArray[np.floating[Any]] = np.ones_like(xs)
        if st.backdrop == "gradient":
            illum = 0.7 + 0.5 * (xs / self.w) * (0.6 + 0.4 * ys / self.h)
        elif st.backdrop == "vignette":
            r2 = ((xs - self.w / 2) ** 2 + (ys - self.h / 2) ** 2) / (
                (self.w / 2) ** 2 + (self.h / 2) ** 2
            )
            illum = 1.0 - 0.55 * r2
        if st.shadow > 0:
            mx, my = self.marker_xy(np.array([shadow_angle]), 1)
            sigma = 3.0 * self.r + 6  # a broad shade the marker passes through
            d2 = (xs - float(mx[0])) ** 2 + (ys - float(my[0])) ** 2
            illum = illum * (1.0 - st.shadow * np.exp(-d2 / (2 * sigma * sigma)))
        if st.backdrop in ("flat", "textured") and st.shadow == 0:
            return None
        return illum.astype(np.float32)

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

    def static_frame(self) -> NDArray[np.float32]:
        """The scene without the link, lit: (H, W, 3) float RGB."""
        if self.illum is None:
            return self.still
        lit: NDArray[np.float32] = (self.still * self.illum[..., None]).astype(np.float32)
        return lit

    def link_box(self, thetas: NDArray[np.float64]) -> tuple[int, int, int, int]:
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

    def _draw_marker(
        self,
        region: NDArray[np.float32],
        box: tuple[int, int, int, int],
        mx: NDArray[np.float64],
        my: NDArray[np.float64],
        thetas: NDArray[np.float64],
        r: float,
        rgb: NDArray[np.float32],
        ss: int,
        alt: NDArray[np.float32] | None = None,
    ) -> None:
        x0, y0, x1, y1 = box
        mx0, mx1 = math.floor(mx.min() - r - 2), math.ceil(mx.max() + r + 2)
        my0, my1 = math.floor(my.min() - r - 2), math.ceil(my.max() + r + 2)
        # Clip to the drawn box: a marker may hang over the frame's edge.
        mx0, my0 = max(mx0, x0), max(my0, y0)
        mx1, my1 = min(mx1, x1 - 1), min(my1, y1 - 1)
        if mx1 < mx0 or my1 < my0:
            return
        pw, ph = mx1 - mx0 + 1, my1 - my0 + 1
        cov = disk_coverage(mx, my, r, mx0, my0, pw, ph, ss)
        sl = region[my0 - y0 : my1 + 1 - y0, mx0 - x0 : mx1 + 1 - x0]
        sl[:] = sl * (1 - cov[..., None]) + rgb * cov[..., None]
        if alt is not None:  # the half away from the hinge, turning with the link
            along = np.stack([np.cos(thetas), -np.sin(thetas)], axis=1)
            cov2 = disk_coverage(mx, my, r, mx0, my0, pw, ph, ss, half=along)
            sl[:] = sl + (alt - rgb) * cov2[..., None]

    def render(self, thetas: NDArray[np.float64], hidden: set[int], ss: int) -> NDArray[np.float32]:
        """Draw one frame averaged over the sub-exposure angles ``thetas`` [rad].

        Returns:
            (H, W, 3) float RGB; only the box the link sweeps differs from
            :meth:`static_frame` (see :meth:`render_box`).
        """
        img = self.static_frame().copy()
        box, region = self.render_box(thetas, hidden, ss)
        x0, y0, x1, y1 = box
        img[y0:y1, x0:x1] = region
        return img

    def render_box(
        self, thetas: NDArray[np.float64], hidden: set[int], ss: int
    ) -> tuple[tuple[int, int, int, int], NDArray[np.float32]]:
        """The box the link sweeps during one exposure, and its lit pixels."""
        x0, y0, x1, y1 = box = self.link_box(thetas)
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
        for k in self.marker_ids:
            if k in hidden:
                continue
            mx, my = self.marker_xy(thetas, k)
            self._draw_marker(region, box, mx, my, thetas, self.r, self.mark_rgb, ss, self.alt_rgb)
            if self.style.highlight:
                hr = max(1.0, 0.22 * self.r)
                off = 0.4 * self.r
                white = np.array((250.0,) * 3, np.float32)
                self._draw_marker(region, box, mx - off, my - off, thetas, hr, white, ss)
        fa = self.foot_alpha[y0:y1, x0:x1, None]
        region = region * (1 - fa) + self.foot_rgb[y0:y1, x0:x1] * fa
        if self.illum is not None:
            region *= self.illum[y0:y1, x0:x1, None]
        return box, region
