"""How a synthetic toe scene looks: shades, backdrop, look-alikes, marker styles.

:class:`SceneStyle` holds the shades of background, link, foot and markers, the
backdrop (flat, a lighting gradient, a vignette, a texture), static look-alikes,
two-tone markers with a highlight, and a soft shadow on the markers' path;
:func:`preset_style` gives the styles of the original sample clip.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError

__all__ = ["BACKDROPS", "MARKER_RGB", "SceneStyle", "luma", "preset_style"]

MARKER_RGB = {
    "red": (220, 40, 40),
    "green": (40, 190, 60),
    "blue": (40, 70, 220),
    "yellow": (230, 210, 40),
    "orange": (240, 130, 30),
    "magenta": (210, 50, 200),
    "cyan": (40, 200, 210),
}

BACKDROPS = ("flat", "gradient", "vignette", "textured")

RGB = tuple[int, int, int]


@dataclass(frozen=True)
class SceneStyle:
    """How a synthetic toe scene looks.

    Attributes:
        background: Backdrop colour (R, G, B) [0..255].
        link: Toe link colour.
        foot: Fixed foot colour.
        marker: Marker colour.
        marker_alt: Colour of the marker's outer half (two-tone ball), or None.
        backdrop: ``flat``, ``gradient`` (lighting falls across the frame, on
            everything), ``vignette`` (darker corners, on everything) or ``textured``
            (a random grain on the background, about a marker's size).
        lookalikes: Static round look-alikes of the marker's colour: two screw heads
            and a sticker on the foot, a rectangular label, a round blob on the
            background (and, on a textured backdrop, three more scattered ones).
        markers: Markers on the link: 2, or 1 (near the tip).
        highlight: A small specular highlight on each marker.
        shadow: Depth of a soft shadow across the tip marker's path, 0 (none) to 1.
        texture_seed: Seed of the texture and scattered look-alikes.
    """

    background: RGB = (70, 70, 70)
    link: RGB = (215, 215, 215)
    foot: RGB = (150, 150, 150)
    marker: RGB = (25, 25, 25)
    marker_alt: RGB | None = None
    backdrop: str = "flat"
    lookalikes: bool = False
    markers: int = 2
    highlight: bool = False
    shadow: float = 0.0
    texture_seed: int = 0

    def __post_init__(self) -> None:
        """Check the values."""
        if self.backdrop not in BACKDROPS:
            raise ParameterError(
                f"backdrop must be one of {', '.join(BACKDROPS)}, got {self.backdrop!r}"
            )
        if self.markers not in (1, 2):
            raise ParameterError(f"a scene has 1 or 2 markers, got {self.markers}")
        if not 0.0 <= self.shadow <= 1.0:
            raise ParameterError(f"shadow depth must be in 0..1, got {self.shadow}")
        for name in ("background", "link", "foot", "marker"):
            rgb = getattr(self, name)
            if len(rgb) != 3 or not all(0 <= c <= 255 for c in rgb):
                raise ParameterError(f"{name} must be an (R, G, B) colour in 0..255, got {rgb}")


def preset_style(polarity: str, color: str = "red", distractors: bool = False) -> SceneStyle:
    """The sample clip's styles: ``dark`` dots on a light link, ``light`` on dark, ``color``.

    Raises:
        ParameterError: Unknown polarity or colour.
    """
    if polarity == "dark":
        return SceneStyle((70,) * 3, (215,) * 3, (150,) * 3, (25,) * 3, lookalikes=distractors)
    if polarity == "light":
        return SceneStyle((170,) * 3, (45,) * 3, (95,) * 3, (245,) * 3, lookalikes=distractors)
    if polarity == "color":
        if color not in MARKER_RGB:
            raise ParameterError(f"unknown colour {color!r}; use one of {', '.join(MARKER_RGB)}")
        return SceneStyle(
            (90,) * 3, (200,) * 3, (140,) * 3, MARKER_RGB[color], lookalikes=distractors
        )
    raise ParameterError(f"polarity must be dark, light or color, got {polarity!r}")


def luma(rgb: tuple[float, float, float] | NDArray[np.float32]) -> float:
    """BT.601 luma of an (R, G, B) colour [0..255]."""
    r, g, b = (float(c) for c in rgb)
    return 0.299 * r + 0.587 * g + 0.114 * b
