"""Locating a marker to a fraction of a pixel.

The intensity-weighted centroid on a small background-subtracted window (pixel
centres at integer coordinates, x to the right, y down), iterated so the window
centres on the marker.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Centroid", "locate"]


@dataclass(frozen=True)
class Centroid:
    """A sub-pixel marker location.

    Attributes:
        x, y: Centroid [px].
        mass: Sum of background-subtracted weights [grey levels × px²].
        background: Background level used [grey levels or score].
        peak: Largest weight in the window.
        cov: (xx, yy, xy) weighted second central moments [px²].
        full_cov: The same without a weight floor (the whole blur streak), if one
            was used; else equal to ``cov``.
    """

    x: float
    y: float
    mass: float
    background: float
    peak: float
    cov: tuple[float, float, float]
    full_cov: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class _Grid:
    """Flattened pixel offsets of a (2h+1)² window."""

    x: NDArray[np.float32]
    y: NDArray[np.float32]


_GRIDS: dict[int, _Grid] = {}
_Masks = tuple[NDArray[np.uint8], NDArray[np.bool_], NDArray[np.uint8]]
_MASKS: dict[tuple[int, int, int, int], _Masks] = {}
_MASK_STEPS = 8  # sub-pixel offsets of the window masks, per pixel


def _grids(h: int) -> _Grid:
    g = _GRIDS.get(h)
    if g is None:
        r = np.arange(-h, h + 1, dtype=np.float32)
        gx = np.broadcast_to(r[None, :], (2 * h + 1, 2 * h + 1)).ravel().copy()
        gy = np.broadcast_to(r[:, None], (2 * h + 1, 2 * h + 1)).ravel().copy()
        g = _Grid(gx, gy)
        _GRIDS[h] = g
    return g


def _masks(h: int, radius: float, ox: float, oy: float) -> _Masks:
    """Inner disk (radius + 1.5), background ring (to radius + 3.5) and the disk's rim.

    The rim is the disk's outer 1.5 px; all three lie about a sub-pixel offset.

    The offset and the radius are rounded to 1/8 px: the disk edge lies over
    background pixels, so where it falls exactly does not move the centroid. (The
    mask is made from the rounded values, so a result never depends on which
    radius filled the cache first.)
    """
    qx, qy = round(ox * _MASK_STEPS), round(oy * _MASK_STEPS)
    qr = round(radius * _MASK_STEPS)
    key = (h, qr, qx, qy)
    m = _MASKS.get(key)
    if m is None:
        g = _grids(h)
        dx, dy = g.x - qx / _MASK_STEPS, g.y - qy / _MASK_STEPS
        d2 = dx * dx + dy * dy
        r_in, r_out = qr / _MASK_STEPS + 1.5, qr / _MASK_STEPS + 3.5
        inner = d2 <= r_in * r_in
        side = 2 * h + 1
        m = (
            inner.astype(np.uint8).reshape(side, side),
            (~inner & (d2 <= r_out * r_out)).reshape(side, side),
            (inner & (d2 > (r_in - 1.5) ** 2)).astype(np.uint8).reshape(side, side),
        )
        if len(_MASKS) > 20000:
            _MASKS.clear()
        _MASKS[key] = m
    return m


#: Share of the window's weight above which the blob under the centre is the marker
#: alone and nothing is cut away.
_OWN_SHARE = 0.95
_KEEP = np.ones((5, 5), np.uint8)  # the kept blob grows by 2 px: its edge ramp


def _isolate(wgt: Any, rim: NDArray[np.uint8], cv2: Any) -> tuple[Any, float]:
    """The weights of the blob under the window's centre, others set to zero; their peak.

    A marker close to the link's edge has the scene beyond that edge in its window;
    where that is as bright (or dark) as the marker, against a ring on the link it
    weighs as much as the marker and pulls the centroid out by pixels. The marker is
    the connected part above a quarter of the peak that holds the window's centre
    (else the heaviest); apart from its 2 px edge ramp, the rest does not count.
    Nothing is looked for where no weight above that level reaches the window's rim
    (``rim``): the scene beyond an edge enters from outside the window.
    """
    peak = float(cv2.minMaxLoc(wgt)[1])
    if peak <= 0.0 or cv2.minMaxLoc(wgt, mask=rim)[1] <= 0.25 * peak:
        return wgt, peak
    n, lab = cv2.connectedComponents((wgt > 0.25 * peak).astype(np.uint8), connectivity=8)
    if n <= 2:
        return wgt, peak
    sums = np.bincount(lab.ravel(), weights=wgt.ravel().astype(np.float64), minlength=n)
    c = wgt.shape[0] // 2
    k = int(lab[c, c]) or int(np.argmax(sums[1:])) + 1
    if sums[k] >= _OWN_SHARE * sums[1:].sum():
        return wgt, peak
    keep = cv2.dilate((lab == k).astype(np.uint8), _KEEP)
    out = wgt * keep.astype(wgt.dtype)
    return out, float(cv2.minMaxLoc(out)[1])


def locate(
    image: NDArray[np.generic],
    x: float,
    y: float,
    radius: float,
    *,
    sign: float,
    iterations: int = 2,
    bounds: tuple[int, int, int, int] | None = None,
    floor: float = 0.0,
) -> Centroid | None:
    """Intensity-weighted centroid of one marker near (x, y).

    The window is a disk of ``radius + 1.5`` px around the current estimate; the
    background is the median of the ring from ``radius + 1.5`` to ``radius + 3.5`` px,
    subtracted before weighting (negative weights clipped), so the result does not
    depend on the absolute brightness of the link. Only the blob under the centre
    is weighed (:func:`_isolate`).

    Args:
        image: (H, W) grey image (uint8) or colour score (float).
        x: Start estimate, column [px].
        y: Start estimate, row [px].
        radius: Marker half-extent [px] (include motion blur).
        sign: +1 for markers brighter than the background (light, colour score),
            −1 for dark ones.
        iterations: Re-centring passes.
        bounds: (x0, y0, x1, y1) region the window must stay inside (exclusive
            upper bounds); default the image.
        floor: Weight subtracted after the background (keeps the faint, blurred
            edges of the link out of a wide window) [grey levels or score].

    Returns:
        The centroid, or None when the window leaves the bounds or holds no marker.
    """
    import cv2 as _cv2

    cv2: Any = _cv2  # OpenCV's stubs do not know its scalar operands
    x0b, y0b, x1b, y1b = bounds if bounds is not None else (0, 0, image.shape[1], image.shape[0])
    h = int(np.ceil(radius + 3.5))
    integer = image.dtype == np.uint8
    bg: float | None = None
    mom: dict[str, float] = {}
    wgt: Any = None
    raw: Any = None
    peak = 0.0
    for it in range(max(1, iterations)):
        ix, iy = round(x), round(y)
        if ix - h < x0b or iy - h < y0b or ix + h + 1 > x1b or iy + h + 1 > y1b:
            return None
        inner, ring, rim = _masks(h, radius, x - ix, y - iy)
        patch = image[iy - h : iy + h + 1, ix - h : ix + h + 1]
        if bg is None:  # the background hardly changes between passes
            vals = patch[ring]  # a copy: partitioned in place
            k = vals.size // 2
            vals.partition(k)
            bg = float(vals[k])
        if integer:
            # Saturating uint8 arithmetic is the clipped background subtraction
            # (the ring median of integers is an integer, so nothing is rounded).
            b = int(bg)
            if sign < 0:
                wgt = cv2.subtract(b, patch, mask=inner)
            else:
                wgt = cv2.subtract(patch, b, mask=inner)
        else:
            wgt = np.maximum((patch.astype(np.float32) - np.float32(bg)) * np.float32(sign), 0)
            wgt *= inner
        wgt, peak = _isolate(wgt, rim, cv2)
        raw = wgt
        if floor > 0:
            wgt = cv2.subtract(wgt, floor) if integer else np.maximum(wgt - np.float32(floor), 0)
        mom = cv2.moments(wgt)
        m00 = mom["m00"]
        if m00 <= 0.0:
            return None
        nx = ix - h + mom["m10"] / m00
        ny = iy - h + mom["m01"] / m00
        shift = math.hypot(nx - x, ny - y)
        x, y = nx, ny
        # Once the window holds the whole marker, another pass changes nothing.
        if it > 0 or shift < 0.3:
            break
    assert bg is not None
    m00 = mom["m00"]
    cov = (mom["mu20"] / m00, mom["mu02"] / m00, mom["mu11"] / m00)
    full = cov
    if floor > 0:  # the streak's whole length is in the weights without the floor
        mr = cv2.moments(raw)
        full = (mr["mu20"] / mr["m00"], mr["mu02"] / mr["m00"], mr["mu11"] / mr["m00"])
        m00 = mr["m00"]
    return Centroid(x, y, m00, bg, peak, cov, full)
