"""The frame the markers were first found in: what the static scene looks like.

A marker that moved to a new place changes the pixels there. A follower that lost
its marker and lands on grain in a textured backdrop, or on a static look-alike,
finds a place that looks as it did in that first frame. Lighting that drifts, or a
camera that shakes, changes every place, and then nothing is ruled out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.video.decode import ColorWindow
from toeid.video.markers import color_score

__all__ = ["StillScene"]

#: Mean |change| [grey levels or colour score] below which a place counts as
#: unchanged. Static grain in the textured scene-matrix clips changes by 0–1.5
#: levels (median over a 9×9 box), sensor noise of σ = 3 by about 3.4; a marker
#: or its streak moved in changes it by its contrast against what was there.
UNCHANGED_LEVELS = 5.0


@dataclass(frozen=True)
class StillScene:
    """The first used frame of a clip (copied: the decoder reuses its buffers).

    Attributes:
        gray: (H, W) luma image.
        bgr: Colour image (colour markers only).
    """

    gray: NDArray[np.uint8]
    bgr: ColorWindow | NDArray[np.uint8] | None = None

    @classmethod
    def of(cls, gray: NDArray[np.uint8], bgr: ColorWindow | NDArray[np.uint8] | None) -> StillScene:
        """The scene of one decoded frame."""
        return cls(gray.copy(), None if bgr is None else bgr.copy())

    def window(
        self,
        y0: int,
        y1: int,
        x0: int,
        x1: int,
        hsv: tuple[int, int, int, int, int, int] | None,
    ) -> NDArray[np.generic]:
        """The first frame's window, as a follower searches it (luma or colour score)."""
        if hsv is not None and self.bgr is not None:
            return color_score(self.bgr[y0:y1, x0:x1], hsv)
        return self.gray[y0:y1, x0:x1]

    def unchanged(
        self,
        now: NDArray[np.generic],
        origin: tuple[int, int],
        x: float,
        y: float,
        radius: float,
        hsv: tuple[int, int, int, int, int, int] | None,
    ) -> bool:
        """True when the disk at (x, y) of a searched window shows what the first frame did.

        Only the disk's box of the first frame is read (as luma, or as colour score
        with ``hsv``), so a check costs the same however wide the window.

        Args:
            now: The window searched.
            origin: (x0, y0) of the window in the frame [px].
            x: Centre's column in window coordinates [px].
            y: Centre's row in window coordinates [px].
            radius: Disk radius [px].
            hsv: Colour range when the window holds colour scores, else None.
        """
        h = math.ceil(radius)
        ix, iy = round(x), round(y)
        y0, y1 = max(0, iy - h), min(now.shape[0], iy + h + 1)
        x0, x1 = max(0, ix - h), min(now.shape[1], ix + h + 1)
        if y1 <= y0 or x1 <= x0:
            return False
        g = np.mgrid[y0:y1, x0:x1]
        disk = (g[1] - x) ** 2 + (g[0] - y) ** 2 <= radius * radius
        if not disk.any():
            return False
        ox, oy = origin
        then = self.window(y0 + oy, y1 + oy, x0 + ox, x1 + ox, hsv)
        a = now[y0:y1, x0:x1].astype(np.float32)[disk]
        b = then.astype(np.float32)[disk]
        return float(np.mean(np.abs(a - b))) < UNCHANGED_LEVELS
