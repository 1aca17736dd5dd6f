"""Video writing that gives the same bytes for the same frames on every machine.

By default FFmpeg's encoders cut each frame into one slice per core, and each count
codes a clip differently; libx264's macroblock-tree rate control reads look-ahead
memory it never initialised, so even one machine codes one clip differently from run to
run. A generated clip then differs between a developer's machine and a user's, and so
does every number measured on it. Every clip toeid writes goes through
:class:`ClipWriter`, which fixes both: libx264 on a fixed count of two frame threads
(its output depends on the count, not on the cores), no macroblock tree (``mbtree=0``,
a rate-control refinement phones' hardware encoders do not have either), and MPEG-4
Part 2 on one thread. Another build of FFmpeg or libx264 (another PyAV wheel) may still
code the same frames differently.
"""

from __future__ import annotations

import os
from fractions import Fraction
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["REPRODUCIBLE", "ClipWriter"]

#: libx264 options that make its output a function of its input alone.
REPRODUCIBLE = {"threads": "2", "x264-params": "mbtree=0"}


class ClipWriter:
    """An MP4 (or MOV) being written frame by frame; removed again if writing fails.

    Use as a context manager: the stream is flushed and the file closed on a normal
    exit; on an exception the partial file is deleted.

    Args:
        path: Output file.
        rate: Nominal frame rate [1/s].
        size: (width, height) [px].
        options: Encoder options (``crf``, ``preset``, ``bf``, ``g``, ``qp`` …); for
            libx264 the :data:`REPRODUCIBLE` ones are added.
        codec: ``libx264`` or ``mpeg4`` (MPEG-4 Part 2, as OpenCV's ``mp4v`` writes).
        pix_fmt: Coded pixel format.
        clock: Time-stamp ticks per second, or None for one tick per frame.
        bit_rate: Target bit rate [bit/s] instead of a quality option, or None.
        qscale: A fixed quantiser (MPEG-4 Part 2's ``-q``), or None.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        rate: float,
        size: tuple[int, int],
        options: dict[str, str] | None = None,
        codec: str = "libx264",
        pix_fmt: str = "yuv420p",
        clock: int | None = None,
        bit_rate: int | None = None,
        qscale: int | None = None,
    ) -> None:
        import av

        self.path = Path(path)
        fr = Fraction(rate).limit_denominator(1001)
        self._container = av.open(os.fspath(self.path), "w")
        try:
            stream: Any = self._container.add_stream(codec, rate=fr)
            stream.pix_fmt = pix_fmt
            stream.width, stream.height = size
            if bit_rate is not None:
                stream.bit_rate = bit_rate
            # Slice threads (PyAV's default) cut each frame into as many slices as the
            # process has cores, whatever ``threads`` says; MPEG-4 Part 2 has no others.
            if codec == "libx264":
                stream.options = {**(options or {}), **REPRODUCIBLE}
                stream.codec_context.thread_type = "FRAME"
            else:
                stream.options = dict(options or {})
                stream.codec_context.thread_count = 1
            if qscale is not None:  # a fixed quantiser (FF_QP2LAMBDA = 118)
                stream.codec_context.qscale = True
                stream.codec_context.global_quality = qscale * 118
            self.time_base = Fraction(1, clock) if clock is not None else 1 / fr
            stream.time_base = stream.codec_context.time_base = self.time_base
        except BaseException:
            self._discard()
            raise
        self.stream = stream
        self._rate = fr
        self._frames = 0

    def write(self, image: NDArray[np.uint8], pts: int | None = None) -> None:
        """Code one frame: RGB (H, W, 3) or grey (H, W) uint8, at ``pts`` clock ticks.

        Without ``pts`` the frame is the next one at the nominal rate.
        """
        import av

        fmt = "gray" if image.ndim == 2 else "rgb24"
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format=fmt)
        frame.pts = round(self._frames / (self._rate * self.time_base)) if pts is None else pts
        frame.time_base = self.time_base
        self._frames += 1
        for packet in self.stream.encode(frame):
            self._container.mux(packet)

    def __enter__(self) -> ClipWriter:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        if kind is not None:
            self._discard()
            return
        try:
            for packet in self.stream.encode():
                self._container.mux(packet)
        except BaseException:
            self._discard()
            raise
        self._container.close()

    def _discard(self) -> None:
        """Close the file and remove it: it holds part of a clip."""
        self._container.close()
        self.path.unlink(missing_ok=True)
