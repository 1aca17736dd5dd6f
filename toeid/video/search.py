"""Searching one window of a frame for a follower's marker.

A search is a function of its inputs: the frame (:class:`FrameView`), what the
follower knows of its marker (:class:`Followed`), the window and the prediction,
and the places others hold (:class:`toeid.video.regions.Claim`) or partners on the
link keep (:class:`toeid.video.regions.Partner`). It first tries a sub-pixel
centroid at the prediction, then threshold + connected components in the window
(at the marker's level and, for a blur streak, at half of it), ranks what it finds
by surroundings, distance, mass and the link, and grows the centroid's window to
hold a blur streak.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from toeid.video.centroid import Centroid, locate
from toeid.video.decode import ColorWindow
from toeid.video.markers import Blob, color_score
from toeid.video.regions import Bounds, Box, Claim, Partner
from toeid.video.still import StillScene
from toeid.video.surroundings import ring_spread
from toeid.video.tuning import TUNING, TrackerTuning

__all__ = [
    "ColourRange",
    "Followed",
    "FrameView",
    "blur_length",
    "find_in",
    "is_free",
    "off_link",
    "streak",
]

#: A colour marker's range (H1, H2, S1, S2, V1, V2) in OpenCV HSV units.
ColourRange = tuple[int, int, int, int, int, int]


@dataclass(frozen=True)
class FrameView:
    """The frame a search looks at.

    Attributes:
        gray: (H, W) luma image.
        bgr: (H, W, 3) colour image (colour markers only).
        hsv: Colour range (colour markers only).
        bounds: The region searched.
    """

    gray: NDArray[np.uint8]
    bgr: ColorWindow | NDArray[np.uint8] | None
    hsv: ColourRange | None
    bounds: Bounds


class Followed(Protocol):
    """What a search reads of a follower: how its marker looked, moved and was seen."""

    blob: Blob
    radius: float
    blur: float
    x: float
    y: float
    missed: int
    mass_ref: float
    peak_ref: float
    bg_ref: float | None
    scene: StillScene | None
    xs: list[float]

    @property
    def sign(self) -> float:
        """+1 for markers brighter than their surroundings (or colour), −1 for dark."""
        ...

    @property
    def size(self) -> float:
        """The marker's radius plus half its blur streak [px]."""
        ...


@dataclass(frozen=True)
class _Window:
    """One window being searched: its pixels, where they sit, and the search's context.

    Positions here are in the window's coordinates, except the partners'.
    """

    crop: NDArray[np.generic]
    origin: tuple[int, int]
    hsv: ColourRange | None
    px: float
    py: float
    r_eff: float
    direct: bool
    relaxed: bool
    taken: list[Claim]
    partners: tuple[Partner, ...]


def blur_length(cov: tuple[float, float, float]) -> float:
    """Streak length L [px] from second moments: λ1 − λ2 = L²/12 for a smeared disk."""
    cxx, cyy, cxy = cov
    half_diff = math.sqrt(max((cxx - cyy) ** 2 / 4 + cxy * cxy, 0.0))
    return math.sqrt(12 * 2 * half_diff)


def is_free(taken: list[Claim], x: float, y: float, radius: float) -> bool:
    """True when a marker of ``radius`` at (x, y) [px] is not on a place someone holds."""
    return all(math.hypot(x - tx, y - ty) > tr + radius + 1 for tx, ty, tr in taken)


def off_link(
    partners: tuple[Partner, ...], x: float, y: float, size: float, t: TrackerTuning = TUNING
) -> float:
    """How far (x, y) [px] breaks the link to the best-fitting partner.

    In units of the marker's blurred size ``size`` [px] (plus ``t.link_slack_px``),
    at most ``t.link_miss_cap``; 0 without partners.
    """
    if not partners:
        return 0.0
    miss = min(abs(math.hypot(x - px, y - py) - d) for px, py, d in partners)
    return min(miss / (size + t.link_slack_px), t.link_miss_cap)


def streak(m: Followed, c: Centroid, *, cap_only: bool = False, t: TrackerTuning = TUNING) -> float:
    """Blur length [px] at ``c``: from its moments, but no longer than the motion allows.

    With ``cap_only``, only the longest streak the motion allows [px].

    A streak is at most the distance moved in one frame interval (the exposure
    cannot be longer), give or take what the speed changes and ~2 px of coding
    noise (in the first frame, the detected blob's elongation). On a large marker a
    slight asymmetry of its surroundings (a lighting gradient, the link's end near
    it) reads as a long streak; believed, it widens the window onto those
    surroundings, which reads as a longer one.
    """
    length = math.inf if cap_only else blur_length(c.cov)
    if not m.xs:  # no motion seen yet: the detected shape's elongation
        return min(length, 2.0 * max(0.0, m.blob.extent - m.blob.radius) + t.streak_noise_px)
    moved = math.hypot(c.x - m.x, c.y - m.y) / (m.missed + 1)
    return min(length, t.streak_motion * moved + t.streak_noise_px)


def find_in(
    m: Followed,
    view: FrameView,
    box: Box,
    px: float,
    py: float,
    r_eff: float,
    *,
    direct: bool,
    relaxed: bool = False,
    taken: list[Claim] | None = None,
    partners: tuple[Partner, ...] = (),
    t: TrackerTuning = TUNING,
) -> Centroid | None:
    """Search ``box`` of the frame for ``m``'s marker, predicted at (px, py) [px].

    Args:
        m: The follower.
        view: The frame.
        box: Area to search [px] (padded by the centroid's window, clipped to the
            region).
        px: Predicted position, x [px].
        py: Predicted position, y [px].
        r_eff: The marker's radius plus half its blur streak [px].
        direct: Try a centroid at the prediction first, and count busy surroundings
            right on it (a window about a prediction); False in a wide search.
        relaxed: Looser mass checks, and contrast against the window's own levels
            (a shadow or a contrast drop over the marker).
        taken: Places others hold in this frame.
        partners: Markers on the link located in this frame: a place that keeps its
            distance from one of them is preferred.
        t: The tuning.

    Returns:
        The centroid in frame coordinates, or None.
    """
    pad = math.ceil(r_eff + 3.5) + 1
    bx0, by0, bx1, by1 = view.bounds
    x0 = max(bx0, int(box[0]) - pad)
    y0 = max(by0, int(box[1]) - pad)
    x1 = min(bx1, int(box[2]) + pad + 1)
    y1 = min(by1, int(box[3]) + pad + 1)
    if x1 - x0 <= 2 * pad or y1 - y0 <= 2 * pad:
        return None
    colour = m.blob.polarity == "color"
    if colour:
        assert view.bgr is not None and view.hsv is not None
        crop: NDArray[np.generic] = color_score(view.bgr[y0:y1, x0:x1], view.hsv)
    else:
        crop = view.gray[y0:y1, x0:x1]
    near = [Claim(x - x0, y - y0, r) for x, y, r in taken or ()]
    w = _Window(
        crop,
        (x0, y0),
        view.hsv if colour else None,
        px - x0,
        py - y0,
        r_eff,
        direct,
        relaxed,
        near,
        partners,
    )
    found = _find(m, w, t)
    if found is None:
        return None
    return Centroid(
        found.x + x0,
        found.y + y0,
        found.mass,
        found.background,
        found.peak,
        found.cov,
        found.full_cov,
    )


def _off_link(m: Followed, w: _Window, c: Centroid, t: TrackerTuning) -> float:
    """:func:`off_link` of a location in the window."""
    return off_link(w.partners, c.x + w.origin[0], c.y + w.origin[1], m.size, t)


def _moved_in(m: Followed, w: _Window, c: Centroid, t: TrackerTuning) -> bool:
    """False when ``c`` shows what the first frame showed there: static background.

    Only a place away from the marker's last and first places is checked.
    """
    if m.scene is None:
        return True
    x, y = c.x + w.origin[0], c.y + w.origin[1]
    near = m.radius + t.moved_near_px
    if math.hypot(x - m.x, y - m.y) <= near:
        return True
    if math.hypot(x - m.blob.x, y - m.blob.y) <= near:
        return True
    return not m.scene.unchanged(w.crop, w.origin, c.x, c.y, m.radius + t.scene_window_px, w.hsv)


def _plausible(m: Followed, c: Centroid | None, relaxed: bool, t: TrackerTuning) -> bool:
    if c is None:
        return False
    if m.mass_ref <= 0:
        return True
    lo, hi = t.relaxed_mass_band if relaxed else t.mass_band
    if not lo * m.mass_ref <= c.mass <= hi * m.mass_ref:
        return False
    # The marker sits on the link, whose shade about it changes only as the light
    # does, a little from frame to frame: a centroid whose surroundings are at
    # another level (the backdrop the link just left, grain) is something else.
    # A shadow coming over (the relaxed search) changes it gradually too.
    if m.bg_ref is None:
        return True
    return abs(c.background - m.bg_ref) <= max(t.bg_step_levels, t.bg_step_peak * m.peak_ref)


def _find(m: Followed, w: _Window, t: TrackerTuning) -> Centroid | None:
    crop, px, py, r_eff = w.crop, w.px, w.py, w.r_eff
    if w.direct:
        c = locate(crop, px, py, r_eff, sign=m.sign, iterations=t.iterations_near)
        if (
            c is not None
            and _plausible(m, c, w.relaxed, t)
            and _moved_in(m, w, c, t)
            and math.hypot(c.x - px, c.y - py) < t.near_radii * r_eff + t.near_px
            and is_free(w.taken, c.x, c.y, m.radius)
            and (
                # On the prediction: the marker itself; further off, check the
                # surroundings (a window on grain finds a centroid anywhere).
                math.hypot(c.x - px, c.y - py) < t.on_radii * r_eff + t.on_px
                or _plain(m, crop, c.x, c.y, t)
            )
        ):
            return _widen(m, w, c, t)
    # The marker moved further than predicted, or reappears: search the window.
    import cv2

    arr = crop.astype(np.float32)
    # The link's own level next to the marker, not the window median: the
    # window may hold more background than link.
    thr = t.level_share * (m.peak_ref if m.peak_ref > 0 else m.blob.contrast)
    if w.relaxed and crop.dtype == np.uint8:
        # Contrast against the window's own levels at the marker's scale: a hat
        # a little wider than the marker keeps it and drops a broad shade. A square
        # (separable, constant cost per pixel) does it as well as a disk, which
        # costs in proportion to its size (0.3 s a frame for a 50 px marker).
        k = int(t.hat_radii * r_eff + t.hat_px) | 1
        se = cv2.getStructuringElement(cv2.MORPH_RECT, (k, k))
        op = cv2.MORPH_BLACKHAT if m.sign < 0 else cv2.MORPH_TOPHAT
        con = cv2.morphologyEx(np.ascontiguousarray(crop), op, se).astype(np.float32)
        thr = t.relaxed_level * float(con.max())
    else:
        bg = m.bg_ref if m.bg_ref is not None else float(np.median(arr))
        con = (arr - bg) * m.sign
        if w.relaxed:
            thr = min(thr, t.relaxed_level * float(con.max()))
    # A streak spreads the marker's mass over its length and lowers its peak:
    # look again at half the level before calling the marker lost (the mass
    # check keeps grain and shades out).
    # With partners, a place at the upper level that breaks the link (grain the
    # streak outshines only at half the level) does not end the search.
    levels = (thr,) if w.relaxed else (thr, t.streak_level * thr)
    best: tuple[float, Centroid] | None = None
    for level in levels:
        found = _best_component(m, w, con > level, t)
        if found is not None and (best is None or found[0] < best[0]):
            best = found
        if best is not None and _off_link(m, w, best[1], t) < t.on_link:
            break
    return None if best is None else best[1]


def _best_component(
    m: Followed, w: _Window, mask: NDArray[np.bool_], t: TrackerTuning
) -> tuple[float, Centroid] | None:
    """The plausible marker-sized component of ``mask`` nearest the prediction, and its cost.

    Components with plain surroundings come first: a marker on a plain link
    keeps them, grain in a textured backdrop does not, and at a few frames a
    cycle the prediction may lie nearer the grain than the marker. Busy ones
    count only right on the prediction, and never in the wide search.
    """
    import cv2

    crop, px, py, r_eff, direct = w.crop, w.px, w.py, w.r_eff, w.direct
    n, _lab, stats, cents = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    if n <= 1:
        return None
    area_ref = math.pi * m.radius**2
    ranked = []
    for k in range(1, n):
        area = int(stats[k, 4])
        if area < t.area_min * area_ref or area > t.area_max * area_ref + t.area_pad_px:
            continue
        cx, cy = float(cents[k][0]), float(cents[k][1])
        d = math.hypot(cx - px, cy - py)
        if is_free(w.taken, cx, cy, m.radius):
            plain = _plain(m, crop, cx, cy, t)
            # Busy surroundings (the link's edge in the ring) only right on the
            # prediction: elsewhere they are grain.
            if plain or (direct and d < t.near_radii * r_eff + t.near_px):
                ranked.append((not plain, d, cx, cy))
    ranked.sort()
    # Around a prediction, the nearest plausible one is taken when it looks like
    # the marker (its mass). Else the best match of the nearest few wins: in a
    # window wide enough to hold grain as near as the marker (a few frames a
    # cycle), and in a wide search, which has no prediction to trust (there the
    # distance only settles near ties; a streak keeps the mass).
    if direct:
        scale, weight = t.near_scale * max(crop.shape), 1.0
    else:
        scale, weight = t.wide_scale_radii * r_eff + t.wide_scale_px, t.wide_weight
    best: tuple[float, Centroid] | None = None
    for k, (busy, d, cx, cy) in enumerate(ranked):
        if k >= t.max_ranked and (best is not None or not direct):
            break
        cand = locate(crop, cx, cy, r_eff, sign=m.sign, iterations=t.iterations_component)
        if cand is None or not _plausible(m, cand, w.relaxed, t) or not _moved_in(m, w, cand, t):
            continue
        match = abs(math.log(cand.mass / m.mass_ref)) if m.mass_ref > 0 else 0.0
        off = _off_link(m, w, cand, t)
        cost = float(busy) + weight * d / scale + match + off
        if direct and best is None and match < t.like_mass and off < t.on_link:
            return cost, _widen(m, w, cand, t)
        if best is None or cost < best[0]:
            best = (cost, cand)
    return None if best is None else (best[0], _widen(m, w, best[1], t))


def _plain(m: Followed, crop: NDArray[np.generic], x: float, y: float, t: TrackerTuning) -> bool:
    """True unless the surroundings at (x, y) are far busier than the marker's own.

    A marker on a plain link keeps plain surroundings wherever it swings; grain
    in a textured backdrop that a wide search may land on does not. At the
    window's edge it cannot tell, and leaves it to the other checks.
    """
    spread = ring_spread(crop, x, y, m.radius)
    return spread is None or spread <= t.busy_ratio * m.blob.ring_spread + t.busy_levels


def _widen(m: Followed, w: _Window, c: Centroid, t: TrackerTuning) -> Centroid:
    """Re-locate with a window that holds the whole blur streak.

    A streak longer than the window is cut, which pulls the centroid toward
    the window centre and understates the streak; grow until it fits.
    """
    # The streak the motion allows is judged once, from the narrow window's
    # centroid: a wider one that drifted onto the surroundings must not allow more.
    cap = streak(m, c, cap_only=True, t=t)
    r_eff = w.r_eff
    c0 = c
    for _ in range(t.widen_steps):
        # Capped: past a few radii the window reaches the link's edges.
        need = min(m.radius + min(blur_length(c.cov), cap) / 2, t.widen_cap_radii * m.radius)
        if need <= r_eff + t.widen_margin_px / 2:  # the window (r_eff + 1.5) holds it
            break
        r_eff = need + t.widen_margin_px
        floor = round(t.widen_floor * c.peak)
        wider = locate(
            w.crop, c.x, c.y, r_eff, sign=m.sign, iterations=t.iterations_near, floor=floor
        )
        if wider is None or not _plausible(m, wider, w.relaxed, t):
            break
        # A cut streak's centroid lies within half its length of the whole one's.
        if math.hypot(wider.x - c0.x, wider.y - c0.y) > cap / 2 + t.widen_drift_px:
            break
        c = wider
    return c
