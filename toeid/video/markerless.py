"""Markerless mode: follow a region's texture and give its displacement signal.

No markers on the toe (or a beam filmed as it is): Shi–Tomasi corners in the region
of interest are followed frame to frame by pyramidal Lucas–Kanade optical flow
(``cv2.calcOpticalFlowPyrLK``), each step checked forward–backward; a corner that
fails is dropped and new ones are found in the region when too few remain. The corners
that move over their life (the link, not the backdrop behind it) give the region's
displacement: each frame's median, over those corners, of a corner's displacement since
it was found (scaled by its swing relative to the region's) plus the region's
displacement then. Its principal axis gives the one-marker signal
(:func:`toeid.video.signal.marker_signal`): a displacement in pixels, or with a pivot
the angle about it. The result is a :class:`~toeid.video.markertrack.MarkerTrack` with
one "marker", the region's centre, and goes through the same identification.

Phase correlation of the whole region (``cv2.phaseCorrelate``) was measured against
this and dropped: the still backdrop that fills most of a region round a thin link
wins its correlation peak (on the real cantilever clip it found no decay at all).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError, TrackingError, VideoError
from toeid.video.decode import iter_frames
from toeid.video.markertrack import MarkerTrack
from toeid.video.signal import find_duplicates, marker_signal
from toeid.video.timebase import build_timebase

__all__ = ["TextureOptions", "track_texture"]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TextureOptions:
    """Tuning of the texture follower.

    Attributes:
        max_features: Corners followed at once [count]; 120 leave room for the few
            on the link when the region holds much still backdrop (60 lost the
            accelerometer block of the real cantilever clip among the laptop's corners).
        quality: Shi–Tomasi quality level, relative to the region's best corner; 0.01
            keeps the faint grain of a plain metal beam.
        min_distance_px: Least distance between corners [px].
        window_px: Lucas–Kanade window side [px]; 21 spans the edge of a thin beam
            and the texture either side of it.
        levels: Pyramid levels above the frame; 3 follow steps of up to ~8 windows
            (a fast swing at 30 fps moves ~10 px a frame).
        fb_px: Forward–backward error above which a step is dropped [px]; 0.5 passes
            the coding noise of a sharp corner and stops one that slid along an edge
            or onto a finger.
        reseed_below: Share of ``max_features`` below which new corners are found.
        moving_px: Least swing over its life for a corner to count as moving [px]
            (a corner on the still backdrop jitters by a few tenths under coding).
        moving_share: Least swing for a corner to count as moving, as a share of
            the 90th percentile of all swings (grain near the link that coding drags
            along by a pixel does not count).
        least_gain: Least swing relative to the region's (see ``_gains``) for a corner
            to count as moving with it; 0.3 drops corners mostly on still backdrop.
        margin_px: Context kept round the region for the follower [px]; a corner
            that leaves it is lost.
    """

    max_features: int = 120
    quality: float = 0.01
    min_distance_px: float = 4.0
    window_px: int = 21
    levels: int = 3
    fb_px: float = 0.5
    reseed_below: float = 0.6
    moving_px: float = 1.0
    moving_share: float = 0.2
    least_gain: float = 0.3
    margin_px: int = 48

    def __post_init__(self) -> None:
        """Reject values the follower cannot use."""
        checks = {
            "max_features": self.max_features >= 4,
            "quality": 0 < self.quality < 1,
            "min_distance_px": self.min_distance_px > 0,
            "window_px": self.window_px >= 5 and self.window_px % 2 == 1,
            "levels": 0 <= self.levels <= 6,
            "fb_px": self.fb_px > 0,
            "reseed_below": 0 < self.reseed_below <= 1,
            "moving_px": self.moving_px > 0,
            "moving_share": 0 <= self.moving_share < 1,
            "least_gain": 0 <= self.least_gain < 1,
            "margin_px": self.margin_px >= 0,
        }
        for name, ok in checks.items():
            if not ok:
                raise ParameterError(
                    f"TextureOptions.{name}={getattr(self, name)!r} is out of range; "
                    f"keep the default {getattr(TextureOptions, name)!r}",
                    key=name,
                )


@dataclass
class _Corners:
    """What the follower saw: per frame, the corners it holds and where they are."""

    ids: list[NDArray[np.int64]]
    xy: list[FloatArray]
    born: list[int]
    first: list[FloatArray]
    low: list[FloatArray]
    high: list[FloatArray]

    def add(self, ids: NDArray[np.int64], xy: FloatArray) -> None:
        self.ids.append(ids)
        self.xy.append(xy)
        for i, p in zip(ids.tolist(), xy, strict=True):
            self.low[i] = np.minimum(self.low[i], p)
            self.high[i] = np.maximum(self.high[i], p)

    def seed(self, frame: int, xy: FloatArray) -> NDArray[np.int64]:
        ids = np.arange(len(self.born), len(self.born) + xy.shape[0], dtype=np.int64)
        self.born += [frame] * xy.shape[0]
        self.first += list(xy)
        self.low += list(xy)
        self.high += list(xy)
        return ids


class _Follower:
    """Lucas–Kanade corners in a fixed window of the frame, forward–backward checked."""

    def __init__(self, box: tuple[int, int, int, int], size: tuple[int, int], opt: TextureOptions):
        x, y, w, h = box
        m = opt.margin_px
        self.x0, self.y0 = max(0, x - m), max(0, y - m)
        self.x1, self.y1 = min(size[0], x + w + m), min(size[1], y + h + m)
        self.box = (x - self.x0, y - self.y0, w, h)
        self.origin = np.array([self.x0, self.y0], dtype=np.float64)
        self.opt = opt
        self.prev: NDArray[np.uint8] | None = None
        self.pts = np.zeros((0, 2), np.float32)
        self.ids = np.zeros(0, np.int64)
        self.frame = -1

    def _seed(self, image: NDArray[np.uint8], corners: _Corners) -> None:
        import cv2

        want = self.opt.max_features - self.ids.size
        x, y, w, h = self.box
        mask = np.zeros(image.shape, np.uint8)
        mask[y : y + h, x : x + w] = 255
        r = max(1, round(self.opt.min_distance_px))
        for px, py in self.pts:
            cv2.circle(mask, (round(float(px)), round(float(py))), r, 0, -1)
        found = cv2.goodFeaturesToTrack(
            image, want, self.opt.quality, self.opt.min_distance_px, mask=mask, blockSize=7
        )
        if found is None:
            return
        new = found.reshape(-1, 2).astype(np.float32)
        ids = corners.seed(self.frame, new.astype(np.float64) + self.origin)
        self.pts = np.concatenate([self.pts, new])
        self.ids = np.concatenate([self.ids, ids])

    def step(self, gray: NDArray[np.uint8], corners: _Corners) -> None:
        """Follow the corners into this frame and record them; find more if too few are left."""
        import cv2

        self.frame += 1
        image = np.ascontiguousarray(gray[self.y0 : self.y1, self.x0 : self.x1])
        if self.prev is not None and self.ids.size:
            win = (self.opt.window_px, self.opt.window_px)
            crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01)
            p0 = self.pts.reshape(-1, 1, 2)
            p1, st1, _ = cv2.calcOpticalFlowPyrLK(
                self.prev, image, p0, None, winSize=win, maxLevel=self.opt.levels, criteria=crit
            )
            back, st2, _ = cv2.calcOpticalFlowPyrLK(
                image, self.prev, p1, None, winSize=win, maxLevel=self.opt.levels, criteria=crit
            )
            fb = np.hypot(*(back - p0).reshape(-1, 2).T)
            ok = (st1.ravel() == 1) & (st2.ravel() == 1) & (fb < self.opt.fb_px)
            self.ids, self.pts = self.ids[ok], p1.reshape(-1, 2)[ok]
        # the frame's corners before any new ones: only they link it to the frame before
        corners.add(self.ids, self.pts.astype(np.float64) + self.origin)
        if self.ids.size < self.opt.reseed_below * self.opt.max_features:
            self._seed(image, corners)
        self.prev = image


def _region_motion(
    corners: _Corners, roi: tuple[int, int, int, int], opt: TextureOptions
) -> tuple[FloatArray, int]:
    """The region's displacement from its moving corners, (N, 2) [px], and their count.

    Each frame's displacement is the median, over the moving corners it shares with
    earlier frames, of a corner's displacement since it was found plus the region's
    displacement in that frame. Corners at different places on a bending link swing by
    different amounts; anchoring each to the frame it was found in keeps that from adding
    up frame after frame, as summed steps of changing corners would.
    """
    if not corners.born:
        raise TrackingError(
            f"no texture to follow in roi={','.join(map(str, roi))}: not one corner in it; "
            "put the region over an edge or a textured part of the link"
        )
    swing = np.hypot(*(np.asarray(corners.high) - np.asarray(corners.low)).T)
    largest = float(swing.max())
    if largest < opt.moving_px:
        raise TrackingError(
            f"nothing moves in roi={','.join(map(str, roi))}: its {swing.size} corners swing "
            f"by at most {largest:.2f} px over the clip (less than {opt.moving_px:g} px); put "
            "the region round the vibrating part, or check start= and end="
        )
    moving = swing >= max(opt.moving_px, opt.moving_share * float(np.percentile(swing, 90)))
    gain = np.ones(swing.size)
    motion = _anchored(corners, moving, gain, roi)
    for _ in range(2):
        gain = _gains(corners, moving, motion, opt.moving_px)
        moving &= gain > opt.least_gain
        motion = _anchored(corners, moving, gain, roi)
    return motion, int(moving.sum())


def _anchored(
    corners: _Corners,
    moving: NDArray[np.bool_],
    gain: FloatArray,
    roi: tuple[int, int, int, int],
) -> FloatArray:
    """Each frame's median over the moving corners of (displacement / gain + anchor)."""
    born = np.asarray(corners.born)
    first = np.asarray(corners.first)
    offset = np.zeros_like(first)
    n = len(corners.ids)
    motion = np.zeros((n, 2))
    for k, (ids, xy) in enumerate(zip(corners.ids, corners.xy, strict=True)):
        use = moving[ids]
        if k and not use.any():
            _lost(k, n, roi)
        if k:
            ok = ids[use]
            scaled = (xy[use] - first[ok]) / gain[ok, None]
            motion[k] = np.median(scaled + offset[ok], axis=0)
        offset[born == k] = motion[k]
    return motion


def _gains(
    corners: _Corners, moving: NDArray[np.bool_], motion: FloatArray, least_px: float
) -> FloatArray:
    """Each corner's swing relative to the region's, by least squares over its life.

    A corner near a bending beam's clamp swings less than one near its tip, and one
    whose window holds still backdrop too follows only part of the motion; scaled by
    its gain, every corner measures the same motion, so the median does not jump when
    the corners it picks change. Gains are normalised to a median of 1 (the signal is
    in pixels of a typical moving corner); a corner whose life saw the region move less
    than ``least_px`` keeps gain 1.
    """
    born = np.asarray(corners.born)
    first = np.asarray(corners.first)
    num = np.zeros(born.size)
    den = np.zeros(born.size)
    for k, (ids, xy) in enumerate(zip(corners.ids, corners.xy, strict=True)):
        ref = motion[k] - motion[born[ids]]
        np.add.at(num, ids, np.sum((xy - first[ids]) * ref, axis=1))
        np.add.at(den, ids, np.sum(ref * ref, axis=1))
    span = np.zeros(born.size)
    life = np.bincount(np.concatenate(corners.ids), minlength=born.size)
    span[life > 0] = np.sqrt(den[life > 0] / life[life > 0])
    known = moving & (span >= 0.5 * least_px)
    gain = np.ones(born.size)
    gain[known] = num[known] / den[known]
    good = known & (gain > 0.1)
    if good.any():
        gain /= float(np.median(gain[good]))
        gain[moving & ~known] = 1.0
    return gain


def _lost(k: int, n: int, roi: tuple[int, int, int, int]) -> None:
    raise TrackingError(
        f"the texture in roi={','.join(map(str, roi))} was lost at frame {k} of the {n} "
        "followed: no moving corner carried over from the frame before; widen the region "
        "or pass start= after the frame where it is covered",
        frame_range=(k, k),
    )


def track_texture(
    path: str | os.PathLike[str],
    *,
    roi: tuple[int, int, int, int] | None,
    start: float | None = None,
    end: float | None = None,
    fps: float | None = None,
    pivot: tuple[float, float] | None = None,
    progress: Callable[[int, int], None] | None = None,
    options: TextureOptions | None = None,
) -> MarkerTrack:
    """Follow the texture inside a region of a clip and give its vibration signal.

    Args:
        path: Video file (anything FFmpeg reads).
        roi: (x, y, w, h) region on the vibrating part [px]; required.
        start: Ignore frames before this clip time [s].
        end: Ignore frames after this clip time [s].
        fps: True capture rate [1/s] of a slow-motion file.
        pivot: Joint position (x, y) [px]: the signal is then the angle of the region's
            centre about it [rad], else its displacement along the motion's principal
            axis [px].
        progress: Called as ``progress(frames_done, frames_expected)``.
        options: Follower tuning; default :class:`TextureOptions`.

    Returns:
        A one-"marker" track of the region's centre (x right, y down) [px]: the
        centre in the first used frame plus the region's displacement.

    Raises:
        ParameterError: No region, or one outside the frame; bad times or rate.
        VideoError: Missing file, not a video, no frames in the time range.
        TrackingError: No texture in the region, nothing in it moves, or it is lost.
    """
    opt = options if options is not None else TextureOptions()
    if roi is None:
        raise ParameterError(
            "markerless mode follows the texture inside roi=x,y,w,h: put it round the "
            "vibrating part (the link or the beam's free end), e.g. roi=100,50,120,80",
            key="roi",
        )
    if fps is not None and not (math.isfinite(fps) and fps > 0):
        raise ParameterError(f"fps must be a positive frame rate, got {fps}", key="fps")
    if start is not None and end is not None and end <= start:
        raise ParameterError(f"end={end} s must be after start={start} s", key="end")
    p = Path(path)
    corners = _Corners(ids=[], xy=[], born=[], first=[], low=[], high=[])
    follower: _Follower | None = None
    box = (0, 0, 0, 0)
    idx: list[int] = []
    pts: list[float | None] = []
    info = None
    scale = 1.0
    n_decoded = 0
    for info, fr in iter_frames(p):
        n_decoded = fr.index + 1
        if fr.index == 0:
            box = info.check_roi(roi)
            scale = (info.nominal_fps or 30.0) / fps if fps is not None else 1.0
        rate = (fps or info.nominal_fps) or 30.0
        t_frame = fr.time * scale if fr.time is not None else fr.index / rate
        if start is not None and t_frame < start:
            continue
        if end is not None and t_frame > end:
            n_decoded -= 1
            break
        if follower is None:
            follower = _Follower(box, (info.width, info.height), opt)
        follower.step(fr.gray, corners)
        idx.append(fr.index)
        pts.append(fr.time)
        if progress is not None and len(idx) % 64 == 0:
            progress(n_decoded, info.container_frames)
    if info is None:
        raise VideoError(f"{str(p)!r} has no decodable frames; record or export the clip again")
    if len(idx) < 2:
        raise VideoError(
            f"{len(idx)} frame(s) of {str(p)!r} fall between start={start} and end={end}; "
            "check the times (seconds from its first frame)"
        )
    motion, n_moving = _region_motion(corners, box, opt)
    x, y, w, h = box
    pos = (motion + np.array([x + (w - 1) / 2, y + (h - 1) / 2]))[:, None, :]
    index = np.asarray(idx, dtype=np.int64)
    dups = find_duplicates(pos)
    keep = ~dups
    times = np.asarray(pts, dtype=np.float64) if all(v is not None for v in pts) else None
    tb, t, warns = build_timebase(
        times,
        indices=index,
        keep=keep,
        nominal_fps=info.nominal_fps,
        fps=fps,
        duplicated=tuple(int(i) for i in index[dups]),
        container_frames=info.container_frames,
        tick=info.tick,
        decoded_frames=n_decoded if end is None else 0,
    )
    turned = info.rotation_warning()
    if turned:
        warns.insert(0, turned)
    pos, index = pos[keep], index[keep]
    signal, quantity = marker_signal(pos, pivot)
    for msg in warns:
        log.warning("%s", msg)
    log.info("markerless: %d corners in roi %s, %d moving", len(corners.born), box, n_moving)
    if progress is not None:
        progress(n_decoded, max(info.container_frames, n_decoded))
    tb = dataclasses.replace(tb, n_frames=int(t.size))
    source = {
        **info.provenance(),
        "roi": list(box),
        "marker": "none (texture in roi, Lucas–Kanade optical flow)",
        "corners": len(corners.born),
        "moving_corners": n_moving,
        "start_s": start,
        "end_s": end,
        "fps_override": fps,
        "pivot_px": list(pivot) if pivot is not None else None,
    }
    return MarkerTrack(
        t=t,
        positions=pos,
        bridged=np.zeros(t.size, dtype=bool),
        signal=signal,
        quantity=quantity,
        timebase=tb,
        exposure_blur_px=None,
        warnings=tuple(warns),
        source=source,
        frame_index=index,
    )
