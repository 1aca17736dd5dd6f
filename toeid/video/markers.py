"""Finding round markers in a frame: the marker option, colour scores and blobs.

Finding is coarse: OpenCV's multi-threshold blob detector on the grey image (or a
colour score), each detection checked against its own surroundings. Locating a
marker to a fraction of a pixel is :mod:`toeid.video.centroid`.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError
from toeid.video.surroundings import ring_radii

__all__ = [
    "COLOR_NAMES",
    "Blob",
    "MarkerSpec",
    "color_score",
    "find_blobs",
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
        ring_spread: Spread (MAD) of the surroundings just outside it, of the
            pixels off the frame's clip levels [grey levels or score]: small for a
            marker on a plain link, large for grain in a texture.
    """

    x: float
    y: float
    radius: float
    extent: float
    contrast: float
    roundness: float
    polarity: str
    ring_spread: float = 0.0

    @property
    def score(self) -> float:
        """Rank among candidates: contrast and roundness, against plain surroundings.

        A marker on a link sits on an even patch (spread of a few grey levels from
        noise and coding); grain in a textured backdrop does not.
        """
        clean = 1.0 / (1.0 + (self.ring_spread / 4.0) ** 2)
        return self.contrast * self.roundness * clean


def _detector(lo: float, hi: float, polarity: str, rmin: float, rmax: float) -> Any:
    """OpenCV's multi-threshold blob detector for round blobs between two radii."""
    import cv2

    prm = cv2.SimpleBlobDetector.Params()
    prm.minThreshold = float(lo)
    prm.maxThreshold = float(hi) + 1.0
    # ~32 levels over the image's range: a marker 20 grey levels off its
    # surroundings is still seen at two or more of them.
    prm.thresholdStep = float(max(2.0, (hi - lo) / 32.0))
    prm.minRepeatability = 2
    prm.minDistBetweenBlobs = 2.0
    prm.filterByColor = True
    prm.blobColor = 0 if polarity == "dark" else 255
    prm.filterByArea = True
    prm.minArea = float(max(6.0, 0.6 * math.pi * rmin * rmin))
    prm.maxArea = float(1.3 * math.pi * rmax * rmax)
    prm.filterByCircularity = True
    prm.minCircularity = 0.55
    prm.filterByConvexity = True
    prm.minConvexity = 0.8
    prm.filterByInertia = True
    prm.minInertiaRatio = 0.3
    return cv2.SimpleBlobDetector.create(prm)


#: The opening that cuts a line 1-2 px wide off a marker and keeps the marker round
#: (a square would square it off).
_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], np.uint8)


def _measure(
    img: NDArray[np.uint8],
    x: float,
    y: float,
    r: float,
    polarity: str,
    min_contrast: float,
    *,
    limits: tuple[float, float] | None,
) -> Blob | None:
    """Check a detected blob against its own surroundings; None when it is not a marker.

    The background is the median of a ring just outside the blob, the contrast the
    core's extreme against it, and the shape the connected region beyond 30 % of
    that contrast (so a two-tone ball or a highlight stays one region); its size is
    measured at half contrast, unless that covers only part of it (two tones).
    """
    import cv2

    h, w = img.shape
    ring_in, ring_out = ring_radii(r)
    half = math.ceil(ring_out) + 1
    ix, iy = round(x), round(y)
    x0, y0 = max(0, ix - half), max(0, iy - half)
    x1, y1 = min(w, ix + half + 1), min(h, iy + half + 1)
    patch = img[y0:y1, x0:x1].astype(np.float32)
    yy, xx = np.mgrid[y0:y1, x0:x1]
    d2 = (xx - x) ** 2 + (yy - y) ** 2
    ring = (d2 >= ring_in * ring_in) & (d2 <= ring_out * ring_out)
    core = d2 <= max(0.6 * r, 1.0) ** 2
    if ring.sum() < 8 or not core.any():
        return None
    sign = -1.0 if polarity == "dark" else 1.0
    ring_vals = patch[ring]
    bg = float(np.median(ring_vals))
    # A pixel at the image's limit says nothing of the spread: grain on a backdrop
    # that saturates has its light half clipped to one level, and the deviation's
    # median over the whole ring is then 0 whatever the dark half holds. (Without 8
    # pixels off the limits, all of them count: a marker on a saturated link.)
    spread_vals = ring_vals
    if limits is not None:
        unclipped = ring_vals[(ring_vals > limits[0]) & (ring_vals < limits[1])]
        if unclipped.size >= 8:
            spread_vals = unclipped
    spread = float(np.median(np.abs(spread_vals - np.median(spread_vals))))
    con = (patch - bg) * sign
    contrast = float(np.percentile(con[core], 90))
    if contrast < min_contrast:
        return None
    mask = ((con > 0.3 * contrast) & (d2 < ring_in * ring_in)).astype(np.uint8)
    if r >= 3:
        # The rod or string a marker hangs on (a line 1-2 px wide, at a third of
        # the marker's contrast) is no part of its shape.
        opened = cv2.morphologyEx(mask, cv2.MORPH_OPEN, _CROSS)
        if int(opened.sum()) >= 5:
            mask = opened
    n, labels, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n <= 1:
        return None
    cx, cy = round(x) - x0, round(y) - y0
    k = int(labels[min(max(cy, 0), y1 - y0 - 1), min(max(cx, 0), x1 - x0 - 1)])
    if k == 0:
        k = 1 + int(np.argmax(stats[1:, 4]))
    _bx, _by, bw, bh, area = (int(v) for v in stats[k])
    if area < 5:
        return None
    aspect = max(bw, bh) / max(1, min(bw, bh))
    fill = area / float(bw * bh)
    roundness = area / (np.pi * (max(bw, bh) / 2.0) ** 2)
    if aspect > 2.5 or fill < 0.45 or roundness < 0.6 or (fill > 0.92 and area > 30):
        return None  # elongated, ragged, or a filled rectangle (label, screw slot)
    area_half = int(((con > 0.5 * contrast) & (labels == k)).sum())
    # A marker has an edge; a shade, a soft shadow or grain in a texture fades out.
    # (Twice the area above 60 % of the contrast is a two-tone marker at most.)
    area_high = int(((con > 0.6 * contrast) & (labels == k)).sum())
    low = ((con > 0.2 * contrast) & (d2 < ring_in * ring_in)).sum()
    if r > 5 and low > 2.7 * max(area_high, 1):
        return None
    if area_half < 0.6 * area:  # two tones: the weaker half is part of the marker
        area_half = area
    return Blob(
        x=float(cents[k][0]) + x0,
        y=float(cents[k][1]) + y0,
        radius=float(np.sqrt(max(area_half, 1) / np.pi)),
        extent=max(bw, bh) / 2.0,
        contrast=contrast,
        roundness=float(min(1.0, roundness)),
        polarity=polarity,
        ring_spread=spread,
    )


#: Grey levels at and beyond which a frame may clip [grey levels]: a limited-range
#: stream's luma spans 16..235 and is handed over unscaled (a full-range one clips
#: at 0 and 255, beyond these).
_CLIP_LEVELS = (16.0, 235.0)


def find_blobs(
    gray: NDArray[np.uint8],
    *,
    polarity: str,
    bgr: NDArray[np.uint8] | None = None,
    hsv: tuple[int, int, int, int, int, int] | None = None,
    min_contrast: float = 12.0,
    max_radius: float | None = None,
    min_radius: float = 2.0,
) -> list[Blob]:
    """Find round blobs of one polarity in a whole image (or ROI crop).

    The image is cut at some 32 levels over its range (OpenCV's
    ``SimpleBlobDetector``: circularity, convexity and inertia filters, a blob kept
    when it is found at two or more levels), so a marker is found wherever it is the
    locally darkest (or brightest) round thing, whatever the shading of the link and
    background around it. Each detection is then checked against its own
    surroundings (contrast, roundness, not a filled rectangle).

    Args:
        gray: (H, W) uint8 image.
        polarity: ``dark``, ``light`` or ``color``.
        bgr: (H, W, 3) image, needed for ``color``.
        hsv: Colour range, needed for ``color``.
        min_contrast: Weakest blob kept [grey levels or colour score].
        max_radius: Largest marker radius looked for [px]; default 1/4 of the
            shorter image side.
        min_radius: Smallest marker radius looked for [px].

    Returns:
        Round blobs, strongest first.
    """
    h, w = gray.shape
    rmax = max_radius if max_radius is not None else max(6.0, min(h, w) / 4.0)
    if polarity == "color":
        if bgr is None or hsv is None:
            raise ValueError("colour search needs the BGR image and an HSV range")
        img = np.clip(color_score(bgr, hsv), 0, 255).astype(np.uint8)
        pol = "light"
    else:
        img = np.ascontiguousarray(gray)
        pol = polarity
    # The whole range: a few small markers may be the only pixels at its ends.
    lo, hi = float(img.min()), float(img.max())
    if polarity == "color":
        lo = 0.0
    if hi - lo < min_contrast:
        return []
    keypoints = _detector(lo, hi, pol, min_radius, rmax).detect(img)
    limits = None if polarity == "color" else _CLIP_LEVELS
    blobs: list[Blob] = []
    for kp in keypoints:
        b = _measure(
            img,
            *(kp.pt[0], kp.pt[1], max(kp.size / 2.0, 1.5), pol, min_contrast),
            limits=limits,
        )
        if b is None or b.radius > rmax:
            continue
        if any(abs(b.x - o.x) + abs(b.y - o.y) < 0.7 * (b.radius + o.radius) for o in blobs):
            continue  # the same marker found at two scales
        blobs.append(dataclasses.replace(b, polarity=polarity))
    blobs.sort(key=lambda b: -b.score)
    return blobs
