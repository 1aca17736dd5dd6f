"""Finding round markers in a frame and locating them to a fraction of a pixel.

Finding is cheap and coarse: a morphological hat (dark or light) or a colour mask,
a threshold, connected components, and a roundness test. Locating is the
intensity-weighted centroid on a small background-subtracted window (pixel centres
at integer coordinates, x to the right, y down), iterated so the window centres on
the marker.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError

__all__ = [
    "COLOR_NAMES",
    "Blob",
    "Centroid",
    "MarkerSpec",
    "color_score",
    "find_blobs",
    "locate",
    "parse_marker",
]

# OpenCV HSV ranges (H in 0..179, S and V in 0..255); H1 > H2 wraps through red.
COLOR_NAMES: dict[str, tuple[int, int, int, int, int, int]] = {
    "red": (170, 10, 90, 255, 50, 255),
    "orange": (8, 22, 90, 255, 50, 255),
    "yellow": (22, 38, 90, 255, 50, 255),
    "green": (40, 85, 70, 255, 40, 255),
    "cyan": (85, 100, 70, 255, 40, 255),
    "blue": (100, 130, 70, 255, 40, 255),
    "magenta": (140, 170, 70, 255, 40, 255),
}

_HSV_RANGE = re.compile(r"^(\d+)-(\d+),(\d+)-(\d+),(\d+)-(\d+)$")


@dataclass(frozen=True)
class MarkerSpec:
    """How markers look.

    Attributes:
        mode: ``"auto"``, ``"dark"``, ``"light"`` or ``"color"``.
        hsv: For ``"color"``: (H1, H2, S1, S2, V1, V2) in OpenCV units.
        text: The option as the user wrote it.
    """

    mode: str
    hsv: tuple[int, int, int, int, int, int] | None
    text: str

    @property
    def polarities(self) -> tuple[str, ...]:
        """The polarities to search: ``dark``, ``light`` or ``color``."""
        return ("dark", "light") if self.mode == "auto" else (self.mode,)


def parse_marker(text: str) -> MarkerSpec:
    """Parse a marker option: auto, dark, light, color:<name> or color:H1-H2,S1-S2,V1-V2.

    Raises:
        ParameterError: Unknown mode, colour name, or a malformed HSV range.
    """
    s = text.strip().lower()
    if s in ("auto", "dark", "light"):
        return MarkerSpec(s, None, text)
    if s.startswith("color:") or s.startswith("colour:"):
        arg = s.split(":", 1)[1].replace(" ", "")
        if arg in COLOR_NAMES:
            return MarkerSpec("color", COLOR_NAMES[arg], text)
        m = _HSV_RANGE.match(arg)
        if m:
            h1, h2, s1, s2, v1, v2 = (int(g) for g in m.groups())
            if h1 > 179 or h2 > 179 or s1 > s2 or v1 > v2 or s2 > 255 or v2 > 255:
                raise ParameterError(
                    f"marker HSV range {arg!r} is out of bounds; H in 0-179 (H1>H2 wraps), "
                    "S and V in 0-255 with S1<=S2 and V1<=V2"
                )
            return MarkerSpec("color", (h1, h2, s1, s2, v1, v2), text)
        raise ParameterError(
            f"unknown marker colour {arg!r}; use one of {', '.join(COLOR_NAMES)} "
            "or an HSV range like color:40-85,70-255,40-255"
        )
    raise ParameterError(
        f"unknown marker mode {text!r}; use auto, dark, light, color:<name> "
        "or color:H1-H2,S1-S2,V1-V2"
    )


def color_score(
    bgr: NDArray[np.uint8], hsv: tuple[int, int, int, int, int, int]
) -> NDArray[np.float32]:
    """Per-pixel likeness to a colour range, roughly linear in the marker's coverage.

    The score is the saturation [0..255] inside the hue range, fading to zero over
    8 hue units outside it, and zero below the value floor. A pixel half covered by
    a saturated sticker on a grey link has about half the saturation, so the
    score suits an intensity-weighted centroid.

    Args:
        bgr: (H, W, 3) uint8 image.
        hsv: (H1, H2, S1, S2, V1, V2) range.

    Returns:
        (H, W) float32 score in [0, 255].
    """
    import cv2

    img = cv2.cvtColor(np.ascontiguousarray(bgr), cv2.COLOR_BGR2HSV)
    h = img[..., 0].astype(np.float32)
    s = img[..., 1].astype(np.float32)
    v = img[..., 2]
    h1, h2, _s1, _s2, v1, v2 = hsv
    if h1 <= h2:
        centre, half = (h1 + h2) / 2.0, (h2 - h1) / 2.0
    else:  # wraps through 0
        centre, half = ((h1 + h2 + 180) / 2.0) % 180, (h2 + 180 - h1) / 2.0
    dh = np.abs(((h - centre + 90.0) % 180.0) - 90.0)
    member = np.clip(1.0 - (dh - half) / 8.0, 0.0, 1.0)
    out: NDArray[np.float32] = (s * member * ((v >= v1) & (v <= v2))).astype(np.float32)
    return out


@dataclass(frozen=True)
class Blob:
    """A candidate marker found in a whole frame.

    Attributes:
        x, y: Coarse centre [px].
        radius: Equivalent radius from the area above half contrast [px].
        extent: Half of the larger bounding-box side [px].
        contrast: Peak contrast against the surroundings [grey levels or score].
        roundness: Area over the area of the circle of the larger bbox side, in (0, 1].
        polarity: ``dark``, ``light`` or ``color``.
    """

    x: float
    y: float
    radius: float
    extent: float
    contrast: float
    roundness: float
    polarity: str


def _contrast_image(gray: NDArray[np.uint8], polarity: str, kernel: int) -> NDArray[np.uint8]:
    import cv2

    # A square element: separable, so the cost does not grow with its size.
    se = cv2.getStructuringElement(cv2.MORPH_RECT, (kernel, kernel))
    op = cv2.MORPH_BLACKHAT if polarity == "dark" else cv2.MORPH_TOPHAT
    out = cv2.morphologyEx(gray, op, se)
    return np.asarray(out, dtype=np.uint8)


def find_blobs(
    gray: NDArray[np.uint8],
    *,
    polarity: str,
    bgr: NDArray[np.uint8] | None = None,
    hsv: tuple[int, int, int, int, int, int] | None = None,
    min_contrast: float = 20.0,
    max_radius: float | None = None,
) -> list[Blob]:
    """Find round blobs of one polarity in a whole image (or ROI crop).

    Args:
        gray: (H, W) uint8 image.
        polarity: ``dark``, ``light`` or ``color``.
        bgr: (H, W, 3) image, needed for ``color``.
        hsv: Colour range, needed for ``color``.
        min_contrast: Weakest blob kept [grey levels or colour score].
        max_radius: Largest marker radius looked for [px]; default 1/10 of the
            shorter image side.

    Returns:
        Round blobs, strongest first.
    """
    import cv2

    h, w = gray.shape
    rmax = max_radius if max_radius is not None else max(6.0, min(h, w) / 10.0)
    if polarity == "color":
        if bgr is None or hsv is None:
            raise ValueError("colour search needs the BGR image and an HSV range")
        score = color_score(bgr, hsv)
        con = np.clip(score, 0, 255).astype(np.uint8)
    else:
        kernel = int(2 * rmax + 3) | 1
        con = _contrast_image(gray, polarity, kernel)
    peak = float(con.max()) if con.size else 0.0
    if peak < min_contrast:
        return []
    # A threshold at a fixed fraction of the strongest feature misses weak
    # markers next to a strong label; the noise floor keeps it off the grain.
    noise = 1.4826 * float(np.median(np.abs(con.astype(np.float32) - np.median(con))))
    thr = max(min_contrast / 2.0, 4.0 * noise, 0.25 * peak)
    mask = (con > thr).astype(np.uint8)
    n, labels, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
    blobs: list[Blob] = []
    for k in range(1, n):
        x0, y0, bw, bh, area = (int(v) for v in stats[k])
        if area < 5 or max(bw, bh) > 2 * rmax + 2:
            continue
        aspect = max(bw, bh) / max(1, min(bw, bh))
        fill = area / float(bw * bh)
        roundness = area / (np.pi * (max(bw, bh) / 2.0) ** 2)
        if aspect > 2.5 or fill < 0.45 or roundness < 0.6 or (fill > 0.92 and area > 30):
            continue  # elongated, ragged, or a filled rectangle (label, screw slot)
        sub = con[y0 : y0 + bh, x0 : x0 + bw]
        contrast = float(sub[labels[y0 : y0 + bh, x0 : x0 + bw] == k].max())
        if contrast < min_contrast:
            continue
        # Re-measure the size at half of this blob's own contrast.
        half = (sub > contrast / 2.0) & (labels[y0 : y0 + bh, x0 : x0 + bw] == k)
        area_half = max(int(half.sum()), 1)
        side = float(max(bw, bh))
        blobs.append(
            Blob(
                x=float(cents[k][0]),
                y=float(cents[k][1]),
                radius=float(np.sqrt(area_half / np.pi)),
                extent=side / 2.0,
                contrast=contrast,
                roundness=float(min(1.0, roundness)),
                polarity=polarity,
            )
        )
    blobs.sort(key=lambda b: -b.contrast * b.roundness)
    return blobs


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
_MASKS: dict[tuple[int, int, int, int], tuple[NDArray[np.uint8], NDArray[np.bool_]]] = {}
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


def _masks(
    h: int, radius: float, ox: float, oy: float
) -> tuple[NDArray[np.uint8], NDArray[np.bool_]]:
    """Inner disk (radius + 1.5) and background ring (to radius + 3.5) about an offset.

    The offset is rounded to 1/8 px: the disk edge lies over background pixels, so
    where it falls exactly does not move the centroid.
    """
    qx, qy = round(ox * _MASK_STEPS), round(oy * _MASK_STEPS)
    key = (h, round(radius * _MASK_STEPS), qx, qy)
    m = _MASKS.get(key)
    if m is None:
        g = _grids(h)
        dx, dy = g.x - qx / _MASK_STEPS, g.y - qy / _MASK_STEPS
        d2 = dx * dx + dy * dy
        r_in, r_out = radius + 1.5, radius + 3.5
        inner = d2 <= r_in * r_in
        side = 2 * h + 1
        m = (
            inner.astype(np.uint8).reshape(side, side),
            (~inner & (d2 <= r_out * r_out)).reshape(side, side),
        )
        if len(_MASKS) > 20000:
            _MASKS.clear()
        _MASKS[key] = m
    return m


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
    depend on the absolute brightness of the link.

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
    for it in range(max(1, iterations)):
        ix, iy = round(x), round(y)
        if ix - h < x0b or iy - h < y0b or ix + h + 1 > x1b or iy + h + 1 > y1b:
            return None
        inner, ring = _masks(h, radius, x - ix, y - iy)
        patch = image[iy - h : iy + h + 1, ix - h : ix + h + 1]
        if bg is None:  # the background hardly changes between passes
            vals = patch[ring]
            k = vals.size // 2
            bg = float(np.partition(vals, k)[k])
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
    return Centroid(x, y, m00, bg, float(cv2.minMaxLoc(raw)[1]), cov, full)
