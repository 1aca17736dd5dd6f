"""Track the markers of a free-vibration clip and form the angle signal.

``track_video`` decodes the clip once, in three steps:

1. detect: find round candidate markers in the first used frame (or, while a
   marker is hidden at first, in a later one);
2. follow: follow all of them with small windows; drop the ones that never move
   (static look-alikes such as screw heads or a sticker on the fixed foot) as soon
   as the toe moves, look again for a marker hidden until then, and once the pair
   is known hold each frame's locations to its rigid link;
3. assemble: choose the toe's markers, build the time base from the frames' own
   timestamps, drop duplicated frames, bridge short dropouts and form the signal.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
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
from toeid.video.decode import DecodedFrame, VideoInfo, iter_frames
from toeid.video.follow import Follower
from toeid.video.link import RigidLink, hold_to_link
from toeid.video.markers import Blob, MarkerSpec, parse_marker
from toeid.video.markertrack import MarkerTrack
from toeid.video.pairing import LinkChoice, choose_link
from toeid.video.regions import Bounds, Claim
from toeid.video.rigid import link_of
from toeid.video.search import FrameView
from toeid.video.signal import bridge_gaps, estimate_blur, find_duplicates, marker_signal
from toeid.video.still import StillScene
from toeid.video.timebase import TimeBase, build_timebase
from toeid.video.tuning import TUNING

__all__ = ["MarkerTrack", "TimeBase", "track_video"]

log = logging.getLogger(__name__)


def _validate(
    roi: tuple[int, int, int, int] | None,
    start: float | None,
    end: float | None,
    markers: int,
    pivot: tuple[float, float] | None,
    info: VideoInfo,
) -> Bounds:
    if markers not in (1, 2):
        raise ParameterError(f"markers must be 1 or 2, got {markers} (or 0: markerless)")
    if pivot is not None and markers != 1:
        raise ParameterError("a pivot is only used in one-marker mode; pass markers=1")
    if start is not None and end is not None and end <= start:
        raise ParameterError(f"end={end} s must be after start={start} s", key="end")
    if start is not None and start < 0:
        raise ParameterError(f"start must be >= 0 s, got {start}", key="start")
    if roi is None:
        return Bounds(0, 0, info.width, info.height)
    return Bounds.from_roi(*info.check_roi(roi))


@dataclass
class _Clip:
    """The clip's frames between ``start`` and ``end``, with their clip times [s].

    Iterating decodes; what was seen so far (the stream's facts, how many frames
    were decoded, the last time reached) is kept for the steps after.
    """

    path: Path
    color: bool
    roi: tuple[int, int, int, int] | None
    start: float | None
    end: float | None
    fps: float | None
    markers: int
    pivot: tuple[float, float] | None
    info: VideoInfo | None = None
    bounds: Bounds = field(default_factory=lambda: Bounds(0, 0, 0, 0))
    n_decoded: int = 0
    expected: int = 0
    last_time: float = 0.0

    @property
    def rate(self) -> float:
        """The stream's nominal frame rate [1/s] (30 when it states none)."""
        return (self.info.nominal_fps if self.info is not None else 0.0) or 30.0

    @property
    def redetect_every(self) -> int:
        """Frames between looks for a marker hidden at first (~20 a second of capture)."""
        return max(2, round((self.fps or self.rate) / TUNING.detect_rate))

    def frames(self) -> Iterator[tuple[DecodedFrame, float]]:
        """Each frame in the span, with its clip time [s]."""
        scale = 1.0
        for info, fr in iter_frames(self.path, color=self.color):
            self.n_decoded = fr.index + 1
            if fr.index == 0:
                self.info = info
                self.bounds = _validate(
                    self.roi, self.start, self.end, self.markers, self.pivot, info
                )
                scale = self.rate / self.fps if self.fps is not None else 1.0
                self.expected = info.container_frames
                if self.expected and self.end is not None:
                    self.expected = min(self.expected, int(self.end * (self.fps or self.rate)) + 1)
            t = fr.time * scale if fr.time is not None else fr.index / (self.fps or self.rate)
            self.last_time = t
            if self.start is not None and t < self.start:
                continue
            if self.end is not None and t > self.end:
                self.n_decoded -= 1
                return
            yield fr, t


@dataclass(frozen=True)
class _Detection:
    """The candidates found, and the frame they were found in."""

    followers: list[Follower]
    frame: DecodedFrame
    time: float
    late: bool


def _detect(
    frames: Iterator[tuple[DecodedFrame, float]], clip: _Clip, spec: MarkerSpec
) -> _Detection:
    """Find the candidate markers in the first frame that shows enough of them.

    A marker may be hidden at first (a finger holding the toe): it keeps looking,
    in every frame at first, then ~20 times a second, for up to
    :attr:`TrackerTuning.detect_s` of clip.
    """
    t = TUNING
    tries = 0
    best: list[Blob] = []
    best_frame = 0
    for fr, time in frames:
        tries += 1
        if tries > t.detect_every_frame and tries % max(1, round(clip.rate / t.detect_rate)):
            continue
        blobs = detect_candidates(fr.gray, fr.bgr, spec, clip.bounds)
        if len(blobs) >= clip.markers:
            scene = StillScene.of(fr.gray, fr.bgr)
            followers = [Follower.of(b, scene) for b in blobs]
            return _Detection(followers, fr, time, late=tries > 1)
        if len(blobs) >= len(best):
            best, best_frame = blobs, fr.index
        if fr.index > t.detect_s * clip.rate:
            raise_not_found(best, fr.index, spec)
    if clip.info is None:
        raise VideoError(
            f"{str(clip.path)!r} has no decodable frames; record or export the clip again"
        )
    if tries:
        raise_not_found(best, max(clip.n_decoded - 1, best_frame), spec)
    raise VideoError(
        f"no frames of {str(clip.path)!r} fall between start={clip.start} and end={clip.end}: "
        f"the clip runs from 0 to {clip.last_time:.3f} s; check the times (seconds from its "
        "first frame)"
    )


@dataclass
class _Following:
    """Every candidate followed through the frames, and what was learnt of them.

    Attributes:
        followers: The candidates still followed.
        scene: The first frame tracked.
        spec: The marker option.
        clip: The clip.
        indices: Index of each frame followed.
        times: Presentation time of each [s] (None where the stream has none).
        locked: True once the markers are known; nothing is dropped after.
        off_limits: Places of still look-alikes dropped: no follower may take them.
        dropped: Those and the larger ones, where no new candidate is started.
        static: The followers dropped (for the table of candidates).
        link: The pair's rigid link, once known.
    """

    followers: list[Follower]
    scene: StillScene | None
    spec: MarkerSpec
    clip: _Clip
    indices: list[int] = field(default_factory=list)
    times: list[float | None] = field(default_factory=list)
    locked: bool = False
    off_limits: list[Claim] = field(default_factory=list)
    dropped: list[Claim] = field(default_factory=list)
    static: list[Follower] = field(default_factory=list)
    link: RigidLink | None = None

    def frame(self, fr: DecodedFrame, *, first: bool = False) -> None:
        """Follow every candidate into one frame (``first``: the detection frame)."""
        t = TUNING
        n = len(self.indices)
        if not first and self._looks_again(fr.index, n):
            # Fewer markers move than needed: one may have been hidden until now.
            blobs = detect_candidates(fr.gray, fr.bgr, self.spec, self.clip.bounds)
            self.followers += fresh_candidates(
                blobs, self.followers, self.dropped, n, self.clip.bounds, self.scene
            )
        view = FrameView(fr.gray, fr.bgr, self.spec.hsv, self.clip.bounds)
        step_all(self.followers, view, self.off_limits, self.link is None)
        self.indices.append(fr.index)
        self.times.append(fr.time)
        n += 1
        if self.link is not None:
            hold_to_link((self.followers[0], self.followers[1]), self.link, view)
        # Every few frames until the pair is known: the sooner its link holds each
        # frame's locations, the fewer jumps onto grain it has to mend.
        every = t.prune_every if self.clip.markers == 2 else t.prune_every_one
        # One marker: a still candidate may be a second oscillator released later, so
        # none is dropped while markers are looked for (two markers: once the pair is
        # clear, which a later one cannot change).
        markers = self.clip.markers
        wait = markers == 1 and n < t.detect_s * self.clip.rate
        if not self.locked and not wait and n % every == 0 and len(self.followers) > markers:
            self._prune()
        if (
            self.link is None
            and self.clip.markers == 2
            and len(self.followers) == 2
            and n % t.prune_every == 0
        ):
            # The pair is known: from now on each frame's locations must fit its link.
            self.link = link_of(self.followers[0], self.followers[1])
            self.locked = self.locked or self.link is not None

    def _looks_again(self, index: int, n: int) -> bool:
        """True when this frame is looked at for a marker hidden until now.

        Fewer markers move than needed: ~20 times a second once the toe moves, ~4
        times a second before, up to :attr:`TrackerTuning.detect_s` into the clip.
        """
        t = TUNING
        if self.locked or n % self.clip.redetect_every or index > t.detect_s * self.clip.rate:
            return False
        motion = [f.motion() for f in self.followers]
        if sum(m > t.moves_px for m in motion) >= self.clip.markers:
            return False
        slow = n % (t.detect_slow * self.clip.redetect_every) == 0
        return slow or max(motion, default=0.0) > t.static_px

    def _prune(self) -> None:
        """Drop static look-alikes, and keep them off limits."""
        kept, self.locked = prune_static(self.followers, self.clip.markers)
        # Dropped look-alikes stay where they are: keep them off limits. A dropped
        # follower that wandered (grain a textured backdrop showed it) marks no
        # look-alike: where it stopped may be on the markers' path.
        # A retired follower (it held the object another one holds) is neither.
        gone = [f for f in self.followers if f not in kept and not f.retired]
        self.static += gone
        still = [Claim(f.x, f.y, f.radius) for f in gone if f.motion() <= TUNING.static_px]
        self.dropped += still
        # One larger than the markers (a shade on the backdrop) is no place a
        # marker cannot be: it may pass over it, and the first frame's look at a
        # place keeps followers off it while it looks as it did.
        r_mark = TUNING.off_limits_size * min((f.radius for f in kept), default=math.inf)
        self.off_limits += [s for s in still if s.radius <= r_mark]
        self.followers = kept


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
    clip = _Clip(Path(path), spec.mode == "color", roi, start, end, fps, markers, pivot)
    frames = clip.frames()
    found = _detect(frames, clip, spec)
    run = _Following(found.followers, found.followers[0].scene, spec, clip)
    run.frame(found.frame, first=True)
    for fr, _time in frames:
        run.frame(fr)
        if progress is not None and len(run.indices) % TUNING.progress_every == 0:
            progress(clip.n_decoded, clip.expected)
    if progress is not None:
        progress(clip.n_decoded, max(clip.expected, clip.n_decoded))
    _check_span(len(run.indices), clip)
    followers = [f for f in run.followers if not f.retired]
    if len(followers) < markers:
        raise_not_found([f.blob for f in followers], found.frame.index, spec)
    choice = choose_link(
        followers,
        markers,
        spec,
        (found.frame.index, run.indices[-1]),
        static=run.static,
        fps=fps or clip.rate,
        bounds=clip.bounds,
        pivot=pivot,
    )
    warns: list[str] = []
    if found.late:
        warns.append(
            f"{'markers' if markers > 1 else 'marker'} first seen in frame {found.frame.index} "
            f"({found.time:.3f} s); the frames before are left out"
        )
    return _assemble(run, choice, clip, spec, max_gap, warns)


#: Fewest frames tracked that can hold a free decay (the fit's own least number of samples).
MIN_FRAMES = 20


def _check_span(n: int, clip: _Clip) -> None:
    """Refuse a clip, or a ``start``–``end`` window, too short to hold a free decay."""
    if n >= MIN_FRAMES:
        return
    rate = clip.fps or clip.rate
    held = f"{n} frame{'s' if n != 1 else ''} ({n / rate:.3g} s at {rate:.4g} fps)"
    if clip.start is not None or clip.end is not None:
        raise ParameterError(
            f"start= and end= keep {held} of the clip; a free decay needs at least "
            f"{MIN_FRAMES} and two cycles: widen the window",
            key="start" if clip.start is not None else "end",
        )
    raise VideoError(
        f"the clip holds {held}; a free decay needs at least {MIN_FRAMES} frames and two "
        "cycles: film the toe from its release until it has rung down"
    )


def _assemble(
    run: _Following,
    choice: LinkChoice,
    clip: _Clip,
    spec: MarkerSpec,
    max_gap: int,
    warns: list[str],
) -> MarkerTrack:
    """The chosen markers' track: time base, duplicates dropped, gaps bridged, signal."""
    assert clip.info is not None
    info, markers, pivot = clip.info, clip.markers, clip.pivot
    chosen = choice.followers
    # A still marker on the moving one's hinge: the link's fixed end (two markers), or
    # the pivot (one). Its track is its centroid noise; its median position is used.
    fixed_end = choice.fixed if markers == 2 else None
    if pivot is None and markers == 1:
        pivot = choice.fixed
    n_kept = len(run.indices)
    tracks = [np.stack([np.asarray(f.xs), np.asarray(f.ys)], axis=1) for f in chosen]
    if fixed_end is not None:
        tracks[0] = np.tile(np.asarray(fixed_end, dtype=np.float64), (n_kept, 1))
    pos = np.stack(tracks, axis=1)
    idx = np.asarray(run.indices, dtype=np.int64)
    # A repeated frame while the markers move is a duplicate the camera inserted.
    dups = find_duplicates(pos)
    keep = ~dups
    has_pts = all(v is not None for v in run.times)
    pts = np.asarray(run.times, dtype=np.float64) if has_pts else None
    tb, t, tb_warns = build_timebase(
        pts,
        indices=idx,
        keep=keep,
        nominal_fps=info.nominal_fps,
        fps=clip.fps,
        duplicated=tuple(int(i) for i in idx[dups]),
        container_frames=info.container_frames,
        tick=info.tick,
        decoded_frames=clip.n_decoded if clip.end is None else 0,
    )
    turned = info.rotation_warning()
    warns = [*([turned] if turned else []), *tb_warns, *warns]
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
        "roi": list(clip.roi) if clip.roi is not None else None,
        "marker": spec.text,
        "marker_polarity": "/".join(sorted({f.blob.polarity for f in chosen})),
        "start_s": clip.start,
        "end_s": clip.end,
        "fps_override": clip.fps,
        "pivot_px": list(pivot) if pivot is not None else None,
        "fixed_marker_px": list(choice.fixed) if choice.fixed is not None else None,
        "candidates": len(choice.table),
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
