"""Track the markers of a free-vibration clip and form the angle signal.

``track_video`` decodes the clip once, finds round candidate markers in the first
used frame, follows all of them with small windows, keeps the ones that move (static
look-alikes such as screw heads or a sticker on the fixed foot are dropped as soon as
the toe moves), bridges short dropouts and builds the time base from the frames'
own timestamps.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from toeid.errors import ParameterError, VideoError
from toeid.video.candidates import (
    detect_candidates,
    fresh_candidates,
    hint,
    prune_static,
    raise_not_found,
    step_all,
)
from toeid.video.decode import iter_frames
from toeid.video.follow import Follower
from toeid.video.link import RigidLink, hold_to_link
from toeid.video.markers import Blob, parse_marker
from toeid.video.markertrack import MarkerTrack
from toeid.video.pairing import MOVING_PX, choose_link
from toeid.video.rigid import link_of
from toeid.video.signal import bridge_gaps, estimate_blur, find_duplicates, marker_signal
from toeid.video.still import StillScene
from toeid.video.timebase import TimeBase, build_timebase

__all__ = ["MarkerTrack", "TimeBase", "track_video"]

log = logging.getLogger(__name__)

#: How long into the clip the markers are looked for before giving up [s].
DETECT_S = 4.0
#: Frames between looks for the marker pair (and static look-alikes to drop); one
#: marker waits 32 frames, as it has no partner to check its motion against.
PRUNE_EVERY = 8


def _one_short(followers: list[Follower], markers: int, still_too: bool) -> bool:
    """True when fewer than ``markers`` followers move, and (unless ``still_too``) one does."""
    motion = [f.motion() for f in followers]
    if sum(m > 3.0 for m in motion) >= markers:
        return False
    return still_too or max(motion, default=0.0) > MOVING_PX


def _validate(
    roi: tuple[int, int, int, int] | None,
    start: float | None,
    end: float | None,
    markers: int,
    pivot: tuple[float, float] | None,
    width: int,
    height: int,
) -> tuple[int, int, int, int]:
    if markers not in (1, 2):
        raise ParameterError(f"markers must be 1 or 2, got {markers} (or 0: markerless)")
    if pivot is not None and markers != 1:
        raise ParameterError("a pivot is only used in one-marker mode; pass markers=1")
    if start is not None and end is not None and end <= start:
        raise ParameterError(f"end={end} s must be after start={start} s", key="end")
    if start is not None and start < 0:
        raise ParameterError(f"start must be >= 0 s, got {start}", key="start")
    if roi is None:
        return 0, 0, width, height
    x, y, w, h = (int(v) for v in roi)
    if w < 8 or h < 8 or x < 0 or y < 0 or x + w > width or y + h > height:
        raise ParameterError(
            f"roi={x},{y},{w},{h} is not inside the {width}x{height} frame "
            "(x,y,w,h with w,h >= 8); "
            f"e.g. roi=0,0,{width},{height}"
        )
    return x, y, x + w, y + h


def track_video(
    path: str | os.PathLike[str],
    *,
    roi: tuple[int, int, int, int] | None = None,
    marker: str = "auto",
    start: float | None = None,
    end: float | None = None,
    fps: float | None = None,
    markers: int = 2,
    pivot: tuple[float, float] | None = None,
    progress: Callable[[int, int], None] | None = None,
    max_gap: int = 4,
) -> MarkerTrack:
    """Track two markers on a vibrating toe link (or one) and return their signal.

    Args:
        path: Video file (anything FFmpeg reads: MP4/MOV from phones, AVI, MKV).
        roi: (x, y, w, h) region to search [px]; default the whole frame.
        marker: ``auto``, ``dark``, ``light``, ``color:<name>`` or
            ``color:H1-H2,S1-S2,V1-V2`` (OpenCV HSV, H in 0..179).
        start: Ignore frames before this clip time [s].
        end: Ignore frames after this clip time [s].
        fps: True capture rate [1/s] when the file is stored at another playback rate
            (slow motion); the timestamps are rescaled to it.
        markers: 2 (marker-line angle), 1 (one-marker mode) or 0 (markerless: the
            texture inside ``roi``, :func:`toeid.video.markerless.track_texture`).
            Two markers may be a moving one and a still one on its fitted hinge;
            the still one's positions are then its median position.
        pivot: One-marker mode: hinge position (x, y) [px]; the signal is then the
            angle about it. Without it, a still marker on the moving one's fitted
            hinge is the pivot, else the signal is the displacement along the
            motion's principal axis.
        progress: Called as ``progress(frames_done, frames_expected)`` (expected may
            be 0 when unknown).
        max_gap: Longest dropout always bridged by interpolation [frames]; a slow
            swing's limit is a quarter of its period if that is longer. Longer
            losses raise :class:`TrackingError`.

    Returns:
        The marker track.

    Raises:
        VideoError: Missing file, not a video, no frames.
        TrackingError: Markers not found, only one visible, lost for long, or two
            or more oscillators in view (:class:`toeid.video.pairing.OscillatorsError`,
            naming the roi of each).
        ParameterError: Bad option values.
    """
    if markers == 0:
        if marker != "auto":
            raise ParameterError(
                f"marker={marker!r} names a marker kind; markerless mode has none, drop it",
                key="marker",
            )
        from toeid.video.markerless import track_texture

        return track_texture(
            path, roi=roi, start=start, end=end, fps=fps, pivot=pivot, progress=progress
        )
    spec = parse_marker(marker)
    if fps is not None and not (np.isfinite(fps) and fps > 0):
        raise ParameterError(
            f"fps must be a positive frame rate, got {fps}; e.g. fps=240", key="fps"
        )
    if max_gap < 0:
        raise ParameterError(f"max_gap must be >= 0 frames, got {max_gap}")
    p = Path(path)
    color = spec.mode == "color"
    followers: list[Follower] = []
    bounds = (0, 0, 0, 0)
    kept_idx: list[int] = []
    kept_pts: list[float | None] = []
    info = None
    n_decoded = 0
    expected = 0
    scale = 1.0
    locked = False
    dropped: list[tuple[float, float, float]] = []
    off_limits: list[tuple[float, float, float]] = []
    static: list[Follower] = []
    detect_tries = 0
    first_index = 0
    last_time = 0.0
    best_blobs: list[Blob] = []
    best_frame = 0
    late_start: tuple[int, float] | None = None
    redetect_every = 8
    link: RigidLink | None = None
    scene: StillScene | None = None
    for info, fr in iter_frames(p, color=color):
        n_decoded = fr.index + 1
        if fr.index == 0:
            bounds = _validate(roi, start, end, markers, pivot, info.width, info.height)
            rate = info.nominal_fps or 30.0
            scale = rate / fps if fps is not None else 1.0
            expected = info.container_frames
            redetect_every = max(2, round((fps or rate) / 20))
            if expected and end is not None and rate:
                expected = min(expected, int(end * (fps or rate)) + 1)
        t_frame = (
            fr.time * scale
            if fr.time is not None
            else fr.index / ((fps or info.nominal_fps) or 30.0)
        )
        last_time = t_frame
        if start is not None and t_frame < start:
            continue
        if end is not None and t_frame > end:
            n_decoded -= 1
            break
        if not followers:
            # A marker may be hidden at first (a finger holding the toe): keep looking, in
            # every frame at first, then ~20 times a second, for up to DETECT_S of clip.
            detect_tries += 1
            rate_now = info.nominal_fps or 30.0
            if detect_tries > 5 and detect_tries % max(1, round(rate_now / 20)):
                continue
            blobs = detect_candidates(fr.gray, fr.bgr, spec, bounds)
            if len(blobs) < markers:
                if len(blobs) >= len(best_blobs):
                    best_blobs, best_frame = blobs, fr.index
                if fr.index > DETECT_S * rate_now:
                    raise_not_found(best_blobs, fr.index, spec)
                continue
            scene = StillScene.of(fr.gray, fr.bgr)
            followers = [
                Follower(blob=b, x=b.x, y=b.y, radius=b.radius, scene=scene) for b in blobs
            ]
            first_index = fr.index
            if detect_tries > 1:
                late_start = (fr.index, t_frame)
        elif (
            not locked
            and len(kept_idx) % redetect_every == 0
            and fr.index <= DETECT_S * (info.nominal_fps or 30.0)
            and _one_short(followers, markers, len(kept_idx) % (5 * redetect_every) == 0)
        ):
            # Fewer markers move than needed: one may have been hidden until now. Looked
            # for ~20 times a second once the toe moves, ~4 times a second before.
            blobs = detect_candidates(fr.gray, fr.bgr, spec, bounds)
            followers += fresh_candidates(blobs, followers, dropped, len(kept_idx), bounds, scene)
        step_all(followers, fr.gray, fr.bgr, spec.hsv, bounds, off_limits, link is None)
        kept_idx.append(fr.index)
        kept_pts.append(fr.time)
        n_kept = len(kept_idx)
        if link is not None:
            hold_to_link((followers[0], followers[1]), link, fr.gray, fr.bgr, spec.hsv, bounds)
        # Every 8 frames until the pair is known: the sooner its link holds each
        # frame's locations, the fewer jumps onto grain it has to mend.
        every = PRUNE_EVERY if markers == 2 else 32
        # One marker: a still candidate may be a second oscillator released later, so
        # none is dropped while markers are looked for (two markers: once the pair is
        # clear, which a later one cannot change).
        wait = markers == 1 and n_kept < DETECT_S * (info.nominal_fps or 30.0)
        if not locked and not wait and n_kept % every == 0 and len(followers) > markers:
            kept, locked = prune_static(followers, markers)
            # Dropped look-alikes stay where they are: keep them off limits. A dropped
            # follower that wandered (grain a textured backdrop showed it) marks no
            # look-alike: where it stopped may be on the markers' path.
            # A retired follower (it held the object another one holds) is neither.
            gone = [f for f in followers if f not in kept and not f.retired]
            static += gone
            still = [(f.x, f.y, f.radius) for f in gone if f.motion() <= MOVING_PX]
            dropped += still
            # One larger than the markers (a shade on the backdrop) is no place a
            # marker cannot be: it may pass over it, and the first frame's look at a
            # place keeps followers off it while it looks as it did.
            r_mark = 1.5 * min((f.radius for f in kept), default=math.inf)
            off_limits += [s for s in still if s[2] <= r_mark]
            followers = kept
        if link is None and markers == 2 and len(followers) == 2 and n_kept % PRUNE_EVERY == 0:
            # The pair is known: from now on each frame's locations must fit its link.
            link = link_of(followers[0], followers[1])
            locked = locked or link is not None
        if progress is not None and n_kept % 64 == 0:
            progress(n_decoded, expected)
    if info is None:
        raise VideoError(f"{str(p)!r} has no decodable frames; record or export the clip again")
    if not followers and detect_tries:
        raise_not_found(best_blobs, max(n_decoded - 1, best_frame), spec)
    if not kept_idx:
        raise VideoError(
            f"no frames of {str(p)!r} fall between start={start} and end={end}: the clip "
            f"runs from 0 to {last_time:.3f} s; check the times (seconds from its first frame)"
        )
    if progress is not None:
        progress(n_decoded, max(expected, n_decoded))
    followers = [f for f in followers if not f.retired]
    if len(followers) < markers:
        raise_not_found([f.blob for f in followers], first_index, spec)
    choice = choose_link(
        followers,
        markers,
        spec,
        (first_index, kept_idx[-1]),
        static=static,
        fps=fps or info.nominal_fps or 30.0,
        bounds=bounds,
        pivot=pivot,
    )
    chosen, table = choice.followers, choice.table
    # A still marker on the moving one's hinge: the link's fixed end (two markers), or
    # the pivot (one). Its track is its centroid noise; its median position is used.
    fixed_end = choice.fixed if markers == 2 else None
    if pivot is None and markers == 1:
        pivot = choice.fixed
    warns: list[str] = []
    if late_start is not None:
        warns.insert(
            0,
            f"{'markers' if markers > 1 else 'marker'} first seen in frame {late_start[0]} "
            f"({late_start[1]:.3f} s); the frames before are left out",
        )
    n_kept = len(kept_idx)
    tracks = [np.stack([np.asarray(f.xs), np.asarray(f.ys)], axis=1) for f in chosen]
    if fixed_end is not None:
        tracks[0] = np.tile(np.asarray(fixed_end, dtype=np.float64), (n_kept, 1))
    pos = np.stack(tracks, axis=1)
    idx = np.asarray(kept_idx, dtype=np.int64)
    # A repeated frame while the markers move is a duplicate the camera inserted.
    dups = find_duplicates(pos)
    keep = ~dups
    has_pts = all(v is not None for v in kept_pts)
    pts = np.asarray(kept_pts, dtype=np.float64) if has_pts else None
    tb, t, tb_warns = build_timebase(
        pts,
        indices=idx,
        keep=keep,
        nominal_fps=info.nominal_fps,
        fps=fps,
        duplicated=tuple(int(i) for i in np.asarray(kept_idx)[dups]),
        container_frames=info.container_frames,
        decoded_frames=n_decoded if end is None else 0,
    )
    warns = tb_warns + warns
    pos, idx = pos[keep], idx[keep]
    covs = [
        np.full((n_kept, 3), np.nan)[keep]
        if k == 0 and fixed_end is not None
        else np.asarray(f.covs)[keep]
        for k, f in enumerate(chosen)
    ]
    lost_hint = hint(spec) + ", or start= and end= to leave out the part where it is hidden"
    pos, bridged, sl, gap_warns = bridge_gaps(pos, t, idx, max_gap=max_gap, hint=lost_hint)
    warns += gap_warns
    t, idx, pos, bridged = t[sl], idx[sl], pos[sl], bridged[sl]
    covs = [c[sl] for c in covs]
    signal, quantity = marker_signal(pos, pivot)
    blur_px, frac = estimate_blur(pos, covs)
    radius = float(np.mean([f.radius for f in chosen]))
    if blur_px is not None and blur_px > 2 * radius:
        share = (
            f" (exposure ≈ {100 * min(frac, 1.0):.0f} % of the frame interval)"
            if frac is not None
            else ""
        )
        warns.append(
            f"motion blur of {blur_px:.1f} px at the fastest frames{share}; centroids of long "
            "streaks are biased, use more light or a shorter shutter"
        )
    for w in warns:
        log.warning("%s", w)
    tb = dataclasses.replace(tb, n_frames=int(t.size))
    source = {
        **info.provenance(),
        "roi": list(roi) if roi is not None else None,
        "marker": spec.text,
        "marker_polarity": "/".join(sorted({f.blob.polarity for f in chosen})),
        "start_s": start,
        "end_s": end,
        "fps_override": fps,
        "pivot_px": list(pivot) if pivot is not None else None,
        "fixed_marker_px": list(choice.fixed) if choice.fixed is not None else None,
        "candidates": len(table),
    }
    return MarkerTrack(
        t=t,
        positions=pos,
        bridged=bridged,
        signal=signal,
        quantity=quantity,
        timebase=tb,
        exposure_blur_px=blur_px,
        warnings=tuple(warns),
        source=source,
        frame_index=idx,
        exposure_fraction=frac,
        marker_radius_px=tuple(float(f.radius) for f in chosen),
    )
