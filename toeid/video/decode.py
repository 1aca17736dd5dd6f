"""Frames with their own presentation timestamps.

Decoding goes through PyAV (FFmpeg): every decoded frame carries its presentation
timestamp (PTS), so time comes from the container, not from a nominal frame rate.
Grey frames are zero-copy views of the luma plane; colour frames are converted on
demand. The time base the timestamps imply is :mod:`toeid.video.timebase`.
"""

from __future__ import annotations

import dataclasses
import os
import queue
import threading
from collections.abc import Generator, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError, VideoError

__all__ = [
    "ColorWindow",
    "DecodedFrame",
    "VideoInfo",
    "iter_frames",
    "probe_video",
]

# Pixel formats whose first plane is 8-bit luma, read without conversion.
_LUMA_FORMATS = frozenset(
    {"yuv420p", "yuvj420p", "yuv422p", "yuvj422p", "yuv444p", "yuvj444p", "nv12", "nv21", "gray"}
)


@dataclass(frozen=True)
class VideoInfo:
    """What the container says about its video stream."""

    path: Path
    width: int
    height: int
    codec: str
    pix_fmt: str
    nominal_fps: float
    container_frames: int
    duration_s: float | None
    tick: float = 0.0  # resolution of the timestamps (the stream's time base) [s]
    rotation: int = 0  # degrees a player turns the stored picture (its display matrix)

    def frame_name(self) -> str:
        """The frame as messages name it: its stored size, and how a player turns it."""
        if not self.rotation:
            return f"the {self.width}x{self.height} frame"
        return (
            f"the {self.width}x{self.height} frame as stored (a player shows it turned by "
            f"{self.rotation}°; positions are the stored picture's)"
        )

    def check_roi(self, roi: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
        """``roi`` (x, y, w, h) [px] in whole pixels; refused unless 8 × 8 or more, in the frame."""
        x, y, w, h = (int(v) for v in roi)
        if w < 8 or h < 8 or x < 0 or y < 0 or x + w > self.width or y + h > self.height:
            raise ParameterError(
                f"roi={x},{y},{w},{h} is not inside {self.frame_name()} (x,y,w,h with "
                f"w,h >= 8); e.g. roi=0,0,{self.width},{self.height}",
                key="roi",
            )
        return x, y, w, h

    def rotation_warning(self) -> str | None:
        """What a turned clip means for the positions and the angle, or None if it is not."""
        if not self.rotation:
            return None
        return (
            f"the clip is stored {self.width}x{self.height} and shown turned by "
            f"{self.rotation}° (its display matrix): positions, roi=, pivot= and the rest "
            "angle are in the stored picture, as the track table and the figure show it"
        )

    def provenance(self) -> dict[str, object]:
        """The clip as a track's source records it: path, SHA-256, size, codec."""
        from toeid.io import sha256_file

        return {
            "path": str(self.path),
            "sha256": sha256_file(self.path),
            "width": self.width,
            "height": self.height,
            "codec": self.codec,
            "pix_fmt": self.pix_fmt,
        }


class ColorWindow:
    """BGR pixels of a YUV 4:2:0 frame, converted only where it is sliced.

    ``frame[y0:y1, x0:x1]`` returns the (h, w, 3) uint8 BGR window, as FFmpeg would
    convert it (BT.601 or BT.709 matrix, limited or full range), so colour markers
    cost a few small windows per frame instead of a whole-frame conversion.

    Args:
        y: (H, W) luma plane.
        u: (H/2, W/2) Cb plane.
        v: (H/2, W/2) Cr plane.
        bt709: Use the BT.709 matrix (else BT.601).
        full_range: Samples span 0..255 (else 16..235 / 16..240).
    """

    def __init__(
        self,
        y: NDArray[np.uint8],
        u: NDArray[np.uint8],
        v: NDArray[np.uint8],
        *,
        bt709: bool,
        full_range: bool,
    ) -> None:
        self.y, self.u, self.v = y, u, v
        self.shape = (y.shape[0], y.shape[1], 3)
        kr, kb = (0.2126, 0.0722) if bt709 else (0.299, 0.114)
        ys, cs = (1.0, 1.0) if full_range else (255 / 219, 255 / 224)
        self._y0 = 0.0 if full_range else 16.0
        self._ys = ys
        # R = Y + a·Cr, G = Y − b·Cb − c·Cr, B = Y + d·Cb
        self._a = 2 * (1 - kr) * cs
        self._d = 2 * (1 - kb) * cs
        self._b = 2 * (1 - kb) * kb / (1 - kr - kb) * cs
        self._c = 2 * (1 - kr) * kr / (1 - kr - kb) * cs

    def copy(self) -> ColorWindow:
        """The same view over copies of the planes (the decoder reuses its buffers)."""
        out = ColorWindow.__new__(ColorWindow)
        out.__dict__.update(self.__dict__)
        out.y, out.u, out.v = self.y.copy(), self.u.copy(), self.v.copy()
        return out

    def __getitem__(self, key: tuple[slice, slice]) -> NDArray[np.uint8]:
        rows, cols = key
        h, w = self.y.shape
        y0, y1, _ = rows.indices(h)
        x0, x1, _ = cols.indices(w)
        cy0, cx0 = y0 // 2, x0 // 2
        cy1, cx1 = (y1 + 1) // 2, (x1 + 1) // 2
        oy, ox = y0 - 2 * cy0, x0 - 2 * cx0

        def up(c: NDArray[np.uint8]) -> NDArray[np.float32]:
            big = np.repeat(np.repeat(c[cy0:cy1, cx0:cx1], 2, axis=0), 2, axis=1)
            out: NDArray[np.float32] = big[oy : oy + y1 - y0, ox : ox + x1 - x0].astype(
                np.float32
            ) - np.float32(128)
            return out

        lum = (self.y[y0:y1, x0:x1].astype(np.float32) - np.float32(self._y0)) * np.float32(
            self._ys
        )
        cb, cr = up(self.u), up(self.v)
        bgr = np.empty((y1 - y0, x1 - x0, 3), np.float32)
        bgr[..., 0] = lum + np.float32(self._d) * cb
        bgr[..., 1] = lum - np.float32(self._b) * cb - np.float32(self._c) * cr
        bgr[..., 2] = lum + np.float32(self._a) * cr
        out: NDArray[np.uint8] = np.clip(np.rint(bgr), 0, 255).astype(np.uint8)
        return out


@dataclass
class DecodedFrame:
    """One decoded frame.

    Attributes:
        index: Position in decode (presentation) order, 0-based.
        time: Presentation time [s] relative to the first frame, or None if absent.
        gray: (H, W) uint8 luma image (a view; valid until the next frame).
        bgr: Colour image, only when requested: sliced as ``bgr[y0:y1, x0:x1]`` it
            gives a (h, w, 3) uint8 BGR window (a :class:`ColorWindow` for 4:2:0
            video, converted lazily; an array otherwise).
    """

    index: int
    time: float | None
    gray: NDArray[np.uint8]
    bgr: ColorWindow | NDArray[np.uint8] | None = field(default=None)
    rotation: int = 0  # the first frame's: degrees a player turns the picture


def _open(path: Path) -> Any:
    import av

    if not path.exists():
        raise VideoError(f"video {str(path)!r} does not exist; check the path")
    if path.is_dir():
        raise VideoError(f"video {str(path)!r} is a folder; pass a video file")
    if path.stat().st_size == 0:
        raise VideoError(f"video {str(path)!r} is empty (0 bytes); record or copy it again")
    try:
        container = av.open(os.fspath(path), "r")
    except (av.error.FFmpegError, UnicodeDecodeError) as err:
        if path.suffix.lower() in _CONTAINERS and isinstance(err, av.error.InvalidDataError):
            raise VideoError(
                f"{str(path)!r} is named as a {path.suffix.lstrip('.').upper()} video but "
                "cannot be opened as one (InvalidDataError): the file is damaged or cut short "
                "(a recording stopped before the camera closed the file, or an unfinished "
                "copy); copy it from the camera again"
            ) from err
        raise VideoError(
            f"{str(path)!r} is not a readable video ({err.__class__.__name__}); "
            "pass an MP4/MOV/AVI/MKV file, or a track CSV with from_track="
        ) from err
    if not container.streams.video:
        container.close()
        raise VideoError(
            f"{str(path)!r} has no video stream (or not a single frame); "
            "pass the video file itself, not an audio file or an empty recording"
        )
    return container


def probe_video(path: str | os.PathLike[str]) -> VideoInfo:
    """Read the stream header of a video without decoding frames.

    Args:
        path: Video file.

    Returns:
        The stream's size, codec, nominal rate and declared frame count.

    Raises:
        VideoError: Missing file, not a video, or no video stream.
    """
    p = Path(path)
    container = _open(p)
    try:
        return _info(p, container)
    finally:
        container.close()


def _info(path: Path, container: Any) -> VideoInfo:
    stream = container.streams.video[0]
    ctx = stream.codec_context
    rate = stream.average_rate or stream.guessed_rate or stream.base_rate
    duration = None
    if stream.duration is not None and stream.time_base is not None:
        duration = float(stream.duration * stream.time_base)
    return VideoInfo(
        path=path,
        width=int(ctx.width),
        height=int(ctx.height),
        codec=str(ctx.name),
        pix_fmt=str(ctx.pix_fmt or ""),
        nominal_fps=float(rate) if rate else 0.0,
        container_frames=int(stream.frames or 0),
        duration_s=duration,
        tick=float(stream.time_base) if stream.time_base else 0.0,
    )


#: Endings of the video containers cameras write: such a file that FFmpeg cannot open is
#: a damaged video, not some other kind of file.
_CONTAINERS = frozenset({".mp4", ".m4v", ".mov", ".3gp", ".mkv", ".webm", ".avi", ".mts"})

#: Frames decoded ahead of the caller by the background thread (each holds its own
#: decoder buffer: a few hundred kB at 720p).
_AHEAD = 8


def iter_frames(
    path: str | os.PathLike[str], *, color: bool = False, threads: bool = True
) -> Iterator[tuple[VideoInfo, DecodedFrame]]:
    """Decode a video frame by frame with presentation times.

    Args:
        path: Video file.
        color: Also give a colour view of every frame (for coloured markers).
        threads: Decode in a background thread while the caller works on the frames
            (one thread: FFmpeg's own frame or slice threads, on two cores, took more
            CPU time for the same frames); False decodes in the calling thread.

    Yields:
        The stream information (same object each time) and the decoded frame.

    Raises:
        VideoError: Missing file, not a video, or a decoding failure.
    """
    p = Path(path)
    container = _open(p)
    frames: Generator[DecodedFrame, None, None] | None = None
    try:
        info = _info(p, container)
        frames = _decoded(p, container, color)
        if threads:
            frames = _ahead(frames)
        for frame in frames:
            if frame.index == 0 and frame.rotation:
                info = dataclasses.replace(info, rotation=frame.rotation)
            yield info, frame
    finally:
        if frames is not None:
            frames.close()  # with a background thread: stopped and joined
        container.close()


def _decoded(path: Path, container: Any, color: bool) -> Generator[DecodedFrame, None, None]:
    """The frames of the container's first video stream, in presentation order."""
    import av

    stream = container.streams.video[0]
    # FFmpeg's own threads (slice threads by default) took 6–8 % more CPU time beside the
    # tracker on two cores, for no less wall time; the frames are the same.
    stream.thread_count = 1
    t0: float | None = None
    index = 0
    try:
        for frame in container.decode(stream):
            t = frame.time
            if t is not None:
                if t0 is None:
                    t0 = float(t)
                t = float(t) - t0
            fmt = frame.format.name
            if fmt in _LUMA_FORMATS:
                plane = frame.planes[0]
                buf = np.frombuffer(plane, np.uint8)
                gray = buf.reshape(frame.height, plane.line_size)[:, : frame.width]
            else:
                gray = frame.to_ndarray(format="gray")
            bgr: ColorWindow | NDArray[np.uint8] | None = None
            if color:
                bgr = _color(frame, gray)
            turned = round(getattr(frame, "rotation", 0) or 0) if index == 0 else 0
            yield DecodedFrame(index=index, time=t, gray=gray, bgr=bgr, rotation=turned)
            index += 1
    except av.error.FFmpegError as err:
        raise VideoError(
            f"decoding {str(path)!r} failed at frame {index} ({err}); "
            "re-encode the clip (e.g. ffmpeg -i in.mov -c:v libx264 out.mp4)"
        ) from err


class _Failure(NamedTuple):
    """An exception raised in the background thread, for the caller to raise."""

    error: BaseException


_DONE = object()


def _ahead(
    frames: Generator[DecodedFrame, None, None],
) -> Generator[DecodedFrame, None, None]:
    """``frames``, produced by a background thread up to :data:`_AHEAD` ahead.

    FFmpeg releases the interpreter lock while it decodes, so the decoding runs
    beside the caller's work on the frames already handed over. When the caller
    stops early (or fails), the thread is stopped and joined before this returns.
    """
    handover: queue.Queue[object] = queue.Queue(maxsize=_AHEAD)
    stop = threading.Event()

    def produce() -> None:
        try:
            for frame in frames:
                handover.put(frame)
                if stop.is_set():
                    return
            handover.put(_DONE)
        except BaseException as err:  # handed to the caller, who raises it
            handover.put(_Failure(err))
        finally:
            frames.close()

    worker = threading.Thread(target=produce, name="toeid-decode", daemon=True)
    worker.start()
    try:
        while True:
            item = handover.get()
            if item is _DONE:
                return
            if isinstance(item, _Failure):
                raise item.error
            assert isinstance(item, DecodedFrame)
            yield item
    finally:
        stop.set()
        # Emptied, the queue takes the one frame the thread may still hand over
        # before it sees the stop.
        while True:
            try:
                handover.get_nowait()
            except queue.Empty:
                break
        worker.join()


def _color(frame: Any, gray: NDArray[np.uint8]) -> ColorWindow | NDArray[np.uint8]:
    """A lazily converted colour view of a 4:2:0 frame, or a whole BGR array."""
    fmt = frame.format.name
    if fmt not in ("yuv420p", "yuvj420p"):
        out: NDArray[np.uint8] = frame.to_ndarray(format="bgr24")
        return out
    planes = []
    for k in (1, 2):
        plane = frame.planes[k]
        buf = np.frombuffer(plane, np.uint8)
        planes.append(buf.reshape(plane.height, plane.line_size)[:, : plane.width])
    spc = int(getattr(frame, "colorspace", 2) or 2)
    rng = int(getattr(frame, "color_range", 0) or 0)
    return ColorWindow(
        gray, planes[0], planes[1], bt709=spc == 1, full_range=fmt == "yuvj420p" or rng == 2
    )
