"""Following a marker by how it looks: a grey template matched in each new frame.

A glittery two-tone ball is several blobs to a threshold, changing from frame to
frame as its flakes flash and a glint slides across it; to a template it is one
object. :class:`Look` is a patch of the grey frame around a marker, matched with
normalised cross-correlation (``cv2.matchTemplate``, ``TM_CCOEFF_NORMED``) in a
window around the predicted position, its peak refined to a fraction of a pixel
by a parabola through each axis' neighbours. The template is not blended frame by
frame (each blend re-anchors it where the last match put it, and the errors add
up: on a generated glittery ball a 5 % blend drifted 1 px over 30 s, a fixed
template 0.04 px); it is taken again only when the match weakens.
:class:`toeid.video.follow.Follower` decides where its centroid or its look places
the marker better.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["LOOK", "Look", "LookSettings", "Match"]


@dataclass(frozen=True)
class LookSettings:
    """Tuning of the appearance follower.

    Attributes:
        half: Template half-size in marker radii: the marker and a rim of what is
            around it (its edge against the backdrop is what a glittery ball keeps).
        pad: Template half-size added [px], so a 3 px marker still has an edge.
        grow: Largest object a look holds, in marker radii (a blob that is the
            brightest part of a ball).
        beyond: Largest object a look holds, in px beyond the marker's radius.
        level: Grey levels by which the object differs from its surroundings.
        min_score: Correlation below which a match places nothing.
        trust: Usual correlation a look needs before it places the marker.
        renew: Correlation below which the template is taken again where the marker
            was placed (its look has changed: it turned, a shade came over).
        keep: Share of the usual correlation a match must reach to place a marker
            the threshold lost (a marker hidden under a finger matches far worse).
        carry: Frames in a row a look that does not place the marker may carry one
            the threshold lost (a marker behind a shade or a glint; not one gone for
            good, whose place stops matching). A look that places the marker carries
            it as long as it matches as usual.
        odd: Frames in a row the centroid may be off a look that does not place
            the marker before the look is taken again at the centroid.
        every: Frames between updates of the median difference and of the choice
            between look and centroid (both over ``history`` frames).
        history: Frames of (centroid − look) differences kept.
        settle: Differences needed before the look may place the marker.
        near: Window half-size, in template half-sizes (plus ``pad``), in which the
            look is looked for next to a centroid that places the marker.
        quick: Half-size of a first, smaller window there [px]: its best match is
            taken when it lies inside it and scores at least ``renew`` (a clean
            marker's look, within a pixel or two of where the centroid puts it);
            else the ``near`` window is searched. The correlation costs about the
            template's area times the window's: this saves about a third of it.
        rough: Ratio of the look's track roughness to the centroid's below which
            the look places the marker: a clean round blob's centroid is the
            smoother (~0.05 px of noise), a glittery ball's jumps as flakes flash.
        smooth: Ratio above which the centroid places it again (hysteresis).
        moved: Least motion over those frames for the comparison to count [px]
            (held still, any look is smoother than a centroid in sensor noise).
        reach: Distance off the look, in marker radii (plus ``jump_px``; at least
            the template's half side), beyond which a centroid is on another object
            than the look (or the look is): their difference is not kept.
        jump_px: Added to ``reach`` [px].
        calm: Ratio of the roughnesses at or above which the centroid is clearly the
            better (clean markers show ~1.0: both follow the same motion, the look
            adds its own noise) ...
        rest: ... and the look is left unmatched for this many frames, then
            compared afresh over ``settle`` frames in a row. A marker that has to be
            placed by its look shows a ratio well under ``rough`` from the first
            comparison; one whose centroid stays clean costs a fifth of the matching.
            After a rest the look may take over later where a swing has died down
            (the comparison then spans fewer frames).
    """

    half: float = 1.6
    pad: float = 3.0
    grow: float = 6.0
    beyond: float = 30.0
    level: float = 15.0
    min_score: float = 0.5
    trust: float = 0.7
    renew: float = 0.85
    keep: float = 0.75
    carry: int = 24
    odd: int = 8
    every: int = 4
    history: int = 60
    settle: int = 12
    near: float = 0.25
    quick: float = 3.0
    rough: float = 0.5
    smooth: float = 0.8
    moved: float = 3.0
    jump_px: float = 2.0
    reach: float = 3.0
    calm: float = 0.9
    rest: int = 48


LOOK = LookSettings()


class Match(NamedTuple):
    """Where a look matched: the marker's position [px] and the correlation (−1..1).

    ``inside`` is False when the best match lies on the edge of the searched window
    (a wider one may hold a better match beyond).
    """

    x: float
    y: float
    score: float
    inside: bool = True


def _object_radius(
    gray: NDArray[np.uint8], x: float, y: float, radius: float, s: LookSettings
) -> float:
    """Radius [px] of the object under (x, y): the part unlike its surroundings there.

    The surroundings' level is the median of the border of a window ``grow``
    radii wide; the object is the connected part that differs from it by more
    than ``level`` grey levels, and than half the difference at (x, y), and
    holds (x, y). At least ``radius``, at most
    ``grow`` radii or ``beyond`` px more than ``radius``.
    """
    import cv2

    most = min(s.grow * radius, radius + s.beyond)
    w = math.ceil(most + s.pad)
    ix, iy = round(x), round(y)
    x0, y0 = max(0, ix - w), max(0, iy - w)
    x1, y1 = min(gray.shape[1], ix + w + 1), min(gray.shape[0], iy + w + 1)
    win = gray[y0:y1, x0:x1].astype(np.float32)
    if win.shape[0] < 3 or win.shape[1] < 3:
        return radius
    border = np.concatenate([win[0], win[-1], win[1:-1, 0], win[1:-1, -1]])
    dev = np.abs(win - float(np.median(border)))
    cx, cy = ix - x0, iy - y0
    # Half the marker's own difference: a soft shadow beside a ball is less unlike
    # the wall than the ball is.
    own = float(np.median(dev[max(0, cy - 1) : cy + 2, max(0, cx - 1) : cx + 2]))
    mask = (dev > max(s.level, 0.5 * own)).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    n, lab = cv2.connectedComponents(mask, connectivity=8)
    k = int(lab[iy - y0, ix - x0])
    if n <= 1 or k == 0:
        return radius
    rows, cols = np.nonzero(lab == k)
    far = float(np.sqrt(((cols + x0 - x) ** 2 + (rows + y0 - y) ** 2).max()))
    return min(max(radius, far), most)


def _peak_offset(lo: float, mid: float, hi: float) -> float:
    """Sub-pixel offset of a peak from three samples (a parabola through them)."""
    d = lo - 2.0 * mid + hi
    if d >= 0.0:
        return 0.0
    return max(-0.5, min(0.5, 0.5 * (lo - hi) / d))


@dataclass
class Look:
    """A marker's look: a grey patch around it and where the marker is in the patch.

    Attributes:
        template: (2h+1, 2h+1) grey patch [grey levels].
        ax, ay: The marker's position in the patch [px].
        score: Running mean of recent correlations (what a good match reaches for
            this marker; NaN before the first).
    """

    template: NDArray[np.float32]
    ax: float
    ay: float
    score: float = math.nan

    @classmethod
    def take(
        cls,
        gray: NDArray[np.uint8],
        x: float,
        y: float,
        radius: float,
        *,
        grow: bool = False,
        s: LookSettings = LOOK,
    ) -> Look | None:
        """The look of the marker at (x, y) [px] of radius ``radius`` [px] in ``gray``.

        With ``grow``, the patch holds the whole object the marker is part of, up
        to :attr:`LookSettings.grow` radii: a colour blob may be only the brightest
        part of a ball (a colour score that fades with the shading).

        Returns:
            None where the patch leaves the frame.
        """
        size = _object_radius(gray, x, y, radius, s) if grow else radius
        h = math.ceil(s.half * size + s.pad)
        ix, iy = round(x), round(y)
        if ix - h < 0 or iy - h < 0 or ix + h + 1 > gray.shape[1] or iy + h + 1 > gray.shape[0]:
            return None
        patch = gray[iy - h : iy + h + 1, ix - h : ix + h + 1].astype(np.float32)
        if float(patch.std()) < 1.0:  # nothing to match on
            return None
        return cls(patch, h + (x - ix), h + (y - iy))

    @property
    def half(self) -> float:
        """Half the template's side [px]: the object and the rim it was taken with."""
        return 0.5 * float(self.template.shape[0] - 1)

    def match(
        self,
        gray: NDArray[np.uint8],
        x: float,
        y: float,
        reach: float,
        bounds: tuple[int, int, int, int],
    ) -> Match | None:
        """Find the look within ``reach`` [px] of (x, y) [px], inside ``bounds`` (x0, y0, x1, y1).

        Returns:
            The best match, or None where the window does not hold the template.
        """
        import cv2

        th, tw = self.template.shape
        # Window origin: the template's top-left at the prediction, ± reach.
        r = max(1, math.ceil(reach))
        ox = round(x - self.ax) - r
        oy = round(y - self.ay) - r
        x0, y0 = max(ox, bounds[0]), max(oy, bounds[1])
        x1 = min(ox + 2 * r + tw, bounds[2])
        y1 = min(oy + 2 * r + th, bounds[3])
        if x1 - x0 < tw + 2 or y1 - y0 < th + 2:
            return None
        win = gray[y0:y1, x0:x1].astype(np.float32)
        res: Any = cv2.matchTemplate(win, self.template, cv2.TM_CCOEFF_NORMED)
        _lo, best, _lo_at, (i, j) = cv2.minMaxLoc(res)
        if not math.isfinite(best):
            return None
        dx = (
            _peak_offset(res[j, i - 1], res[j, i], res[j, i + 1]) if 0 < i < res.shape[1] - 1 else 0
        )
        dy = (
            _peak_offset(res[j - 1, i], res[j, i], res[j + 1, i]) if 0 < j < res.shape[0] - 1 else 0
        )
        inside = 0 < i < res.shape[1] - 1 and 0 < j < res.shape[0] - 1
        return Match(x0 + i + dx + self.ax, y0 + j + dy + self.ay, float(best), inside)
