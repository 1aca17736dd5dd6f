"""The small shapes the tracker passes around: regions, search boxes, claims, partners.

A user gives a region of interest as ``x,y,w,h``; inside the tracker every box is
corners, ``(x0, y0, x1, y1)``: :class:`Bounds` in whole pixels (the region, upper
corner exclusive) and :class:`Box` in sub-pixel coordinates (a search area).
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["Bounds", "Box", "Claim", "Partner"]


class Bounds(NamedTuple):
    """The region searched [px]: ``x0 <= x < x1``, ``y0 <= y < y1``."""

    x0: int
    y0: int
    x1: int
    y1: int

    @classmethod
    def from_roi(cls, x: int, y: int, w: int, h: int) -> Bounds:
        """The region of an ``x,y,w,h`` roi."""
        return cls(x, y, x + w, y + h)

    @property
    def width(self) -> int:
        """Width [px]."""
        return self.x1 - self.x0

    @property
    def height(self) -> int:
        """Height [px]."""
        return self.y1 - self.y0


class Box(NamedTuple):
    """An area to search, corners (x0, y0) and (x1, y1) [px]."""

    x0: float
    y0: float
    x1: float
    y1: float

    @classmethod
    def around(cls, x: float, y: float, half: float) -> Box:
        """The square of half-side ``half`` centred on (x, y)."""
        return cls(x - half, y - half, x + half, y + half)

    def holds(self, x: float, y: float) -> bool:
        """True when (x, y) lies in the box (edges included)."""
        return self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1


class Claim(NamedTuple):
    """A marker someone holds in this frame: no other follower may take its place.

    Attributes:
        x, y: Its place [px].
        radius: How far about it is held [px] (0 for a still look-alike, which holds
            only its centre: a marker passing over a large one must not be pushed off).
    """

    x: float
    y: float
    radius: float


class Partner(NamedTuple):
    """A marker on the same rigid link as the one searched for, located in this frame.

    Attributes:
        x, y: Where it was located [px].
        distance: Its distance from the searched marker in the last frame [px]: on
            one rigid link the markers keep it.
    """

    x: float
    y: float
    distance: float
