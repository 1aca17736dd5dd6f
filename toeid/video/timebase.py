"""The time base of a clip: frame times from its own timestamps, and what they imply.

Time comes from the container's presentation timestamps (PTS), not from a nominal
frame rate: repeated, dropped and irregular frames are found from the steps
between them, and slow-motion files are rescaled to the true capture rate.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError, VideoError
from toeid.vibration.sampling import regular_steps, sampling_rate

__all__ = ["TimeBase", "build_timebase"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TimeBase:
    """Where the frame times came from and what they say about the recording.

    Attributes:
        source: ``"pts"`` (container presentation times), ``"fps-override"`` (times
            rescaled to a user-given capture rate) or ``"nominal-fps"`` (no usable
            timestamps: frame index over the container's rate).
        nominal_fps: Frame rate the container claims [1/s].
        frame_rate: Frame rate of the times used, from their mean step between
            frames (gaps left out) [1/s] (:func:`toeid.vibration.sampling.sampling_rate`).
        variable_frame_rate: True when intervals vary beyond the timestamps' resolution.
        duplicated_frames: Decoded frame indices dropped as repeats of the
            previous frame while the markers were moving.
        dropped_frames: Number of frames missing from gaps in the timestamps.
        n_frames: Frames decoded and used.
        container_frames: Frame count the container declares (0 if it does not say).
        decoded_frames: Frames decoded from the start of the clip up to the last one used.
        interval_spread: (95th − 5th percentile) / mean step of the used intervals.
        scale_sd: Relative standard uncertainty of the times' scale: with ``fps`` on a
            variable-frame-rate clip, the standard error of its mean step (intervals that
            vary by chance average to the given rate only so closely); else 0.
        tick: Resolution of the times used [s] (the stream's time base, scaled with
            them; 0 if unknown): a step one tick longer than the others is rounding.
    """

    source: str
    nominal_fps: float
    frame_rate: float
    variable_frame_rate: bool
    duplicated_frames: tuple[int, ...]
    dropped_frames: int
    n_frames: int
    container_frames: int = 0
    decoded_frames: int = 0
    interval_spread: float = 0.0
    scale_sd: float = 0.0
    tick: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """Return the time base as plain YAML-ready values."""
        return {
            "source": self.source,
            "nominal_fps": float(self.nominal_fps),
            "frame_rate": float(self.frame_rate),
            "variable_frame_rate": bool(self.variable_frame_rate),
            "duplicated_frames": list(self.duplicated_frames),
            "dropped_frames": int(self.dropped_frames),
            "n_frames": int(self.n_frames),
            "container_frames": int(self.container_frames),
            "decoded_frames": int(self.decoded_frames),
            "interval_spread": float(self.interval_spread),
            "scale_sd": float(self.scale_sd),
            "tick": float(self.tick),
        }


def build_timebase(
    pts: NDArray[np.float64] | None,
    *,
    indices: NDArray[np.int64],
    keep: NDArray[np.bool_] | None = None,
    nominal_fps: float,
    fps: float | None,
    duplicated: tuple[int, ...],
    container_frames: int,
    decoded_frames: int,
    tick: float = 0.0,
) -> tuple[TimeBase, NDArray[np.float64], list[str]]:
    """Choose the frame times and describe them.

    Args:
        pts: (N,) presentation times [s] of the frames used, relative to the clip's
            first frame, or None when the container has none.
        indices: (N,) decoded frame indices of the frames used.
        keep: (N,) False for duplicates to leave out of the returned times (their
            slots still count as frames when looking for gaps).
        nominal_fps: Rate the container claims [1/s].
        fps: User override of the capture rate [1/s] (slow-motion clips), or None.
        duplicated: Decoded indices removed as duplicates.
        container_frames: Frame count the container declares.
        decoded_frames: Frames decoded.
        tick: Resolution of the timestamps [s] (the stream's time base; 0 if unknown):
            steps that differ by one tick are rounding, not a variable frame rate.

    Returns:
        The time base, the frame times [s] of the kept frames (clip time: the first
        decoded frame is at 0), and warnings.

    Raises:
        ParameterError: ``fps`` is not positive.
        VideoError: No timestamps and no rate to fall back on.
    """
    warnings: list[str] = []
    if fps is not None and not (np.isfinite(fps) and fps > 0):
        raise ParameterError(
            f"fps must be a positive frame rate, got {fps}; e.g. fps=240", key="fps"
        )
    usable = pts is not None and pts.size >= 2 and bool(np.all(np.isfinite(pts)))
    if usable and pts is not None:
        steps = np.diff(pts)
        if np.any(steps <= 0):
            warnings.append(
                f"{int(np.sum(steps <= 0))} frame timestamps do not increase; "
                "ignoring the timestamps and using the frame rate"
            )
            usable = False
    n = int(indices.size) if keep is None else int(np.sum(keep))
    if usable and pts is not None:
        t = pts.astype(np.float64)
        source = "pts"
        if fps is not None:
            # the mean step, not the median: a jittered or rounded clock's median step
            # misstates the rate the file plays at (and so every time, by its ratio)
            scale = sampling_rate(t, tick) / fps
            t, tick = t * scale, tick * scale
            source = "fps-override"
    else:
        rate = fps if fps is not None else nominal_fps
        if not rate or rate <= 0:
            raise VideoError(
                "the video has neither timestamps nor a frame rate; pass the capture rate with fps="
            )
        t = indices.astype(np.float64) / rate
        tick = 0.0  # frame indices over a rate: exact times
        source = "fps-override" if fps is not None else "nominal-fps"
    dt = np.diff(t)
    if dt.size:
        frame_rate = sampling_rate(t, tick)
        step = 1.0 / frame_rate
        rel = dt / step
        multiple = np.rint(rel)
        gaps = ~regular_steps(t, tick)
        dropped = int(np.sum(np.maximum(multiple[gaps] - 1, 0)))
        rounding = 0.1 + tick / step  # a step one tick long or short is the clock's rounding
        irregular = (np.abs(rel - multiple) > rounding) | (multiple < 1)
        vfr = int(np.sum(irregular)) >= max(2, int(0.01 * dt.size))
        regular = dt[~gaps]
        spread = float((np.percentile(regular, 95) - np.percentile(regular, 5)) / step)
    else:
        dropped, vfr, spread, frame_rate = 0, False, 0.0, float(fps or nominal_fps)
    scale_sd = 0.0
    if vfr and source == "fps-override" and usable:
        scale_sd = float(np.std(regular) / np.mean(regular) / np.sqrt(regular.size))
    if nominal_fps > 0 and source == "pts" and abs(frame_rate / nominal_fps - 1) > 0.02:
        warnings.append(
            f"container claims {nominal_fps:.3f} fps but the timestamps give {frame_rate:.3f} fps; "
            "using the timestamps"
        )
    if vfr:
        warnings.append(
            f"variable frame rate: frame intervals spread {100 * spread:.0f} % around "
            f"{1e3 * step:.2f} ms; using each frame's own timestamp"
        )
    if dropped:
        warnings.append(
            f"{dropped} frame(s) missing (gaps in the timestamps); the fit uses the true times"
        )
    if duplicated:
        warnings.append(
            f"{len(duplicated)} duplicated frame(s) dropped (first at frame {duplicated[0]}); "
            "the camera repeated frames it did not capture"
        )
    if container_frames and decoded_frames and container_frames != decoded_frames:
        warnings.append(
            f"container declares {container_frames} frames but {decoded_frames} decoded "
            "(edit list or truncated file); using the decoded frames"
        )
    if fps is not None and source == "fps-override" and nominal_fps > 0:
        log.info("time base rescaled from %.3f to %.3f fps", nominal_fps, fps)
    tb = TimeBase(
        source=source,
        nominal_fps=float(nominal_fps),
        frame_rate=float(frame_rate),
        variable_frame_rate=bool(vfr),
        duplicated_frames=tuple(int(i) for i in duplicated),
        dropped_frames=dropped,
        n_frames=n,
        container_frames=int(container_frames),
        decoded_frames=int(decoded_frames),
        interval_spread=spread,
        scale_sd=scale_sd,
        tick=float(tick),
    )
    out = t if keep is None else t[keep]
    return tb, out.astype(np.float64), warnings
