"""The options of ``toeid video``, checked before any work: finite, in range, named."""

from __future__ import annotations

import math

from toeid.errors import ParameterError

__all__ = ["MAX_FPS", "MIN_FPS", "check_video_options", "parse_numbers"]

#: Highest capture rate accepted [frames/s]: beyond the fastest high-speed cameras.
MAX_FPS = 1e6
#: Lowest capture rate accepted [frames/s]: a time-lapse cannot follow a vibration.
MIN_FPS = 1.0
#: Largest coordinate accepted in --pivot / --roi [px].
MAX_PIXELS = 1e6


def _finite(option: str, value: float | None, hint: str) -> None:
    if value is not None and not math.isfinite(value):
        raise ParameterError(f"{option}={value}: not a finite number; {hint}", key=option)


def parse_numbers(
    text: str | None, count: int, option: str, example: str
) -> tuple[float, ...] | None:
    """Parse ``count`` comma-separated finite numbers of an option.

    Args:
        text: The option's text, or None when not given.
        count: How many numbers it takes.
        option: Its name, for the message.
        example: A valid value, for the message.

    Returns:
        The numbers, or None.

    Raises:
        ParameterError: Not ``count`` numbers, or one of them not finite.
    """
    if text is None:
        return None
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != count:
        raise ParameterError(
            f"{option} expects {count} comma-separated numbers like {example}, got '{text}'"
        )
    if not all(math.isfinite(v) and abs(v) <= MAX_PIXELS for v in values):
        raise ParameterError(
            f"{option} {text}: every value must be a finite pixel coordinate "
            f"(|value| ≤ {MAX_PIXELS:.0e}), like {example}"
        )
    return values


def check_video_options(
    *,
    fps: float | None = None,
    start: float | None = None,
    end: float | None = None,
    lever: float | None = None,
    roi: tuple[float, ...] | None = None,
) -> None:
    """Check the numeric options of ``toeid video`` (J is checked by ``check_inertia``).

    Args:
        fps: Capture frame rate [frames/s].
        start: Start of the free decay [s].
        end: End of the free decay [s].
        lever: Marker-to-joint distance [px].
        roi: x, y, w, h [px].

    Raises:
        ParameterError: A value that is not finite or out of range, naming the option.
    """
    _finite("start", start, "give the start of the free decay in seconds, e.g. 0.5")
    _finite("end", end, "give the end of the free decay in seconds, e.g. 4.0")
    if end is not None and end <= 0:
        raise ParameterError(
            f"end must be > 0 s (from the clip's first frame), got {end}", key="end"
        )
    if fps is not None and not (math.isfinite(fps) and MIN_FPS <= fps <= MAX_FPS):
        raise ParameterError(
            f"fps must be a capture rate in [{MIN_FPS:g}, {MAX_FPS:.0e}] frames/s, got "
            f"{fps:g}; give the rate the camera recorded at, e.g. 240 or 960 for a phone's "
            "slow motion",
            key="fps",
        )
    if lever is not None and not (math.isfinite(lever) and 0 < lever <= MAX_PIXELS):
        raise ParameterError(
            f"lever must be the marker's distance from the joint in px (> 0), got {lever}",
            key="lever",
        )
    if roi is not None:
        x, y, w, h = roi
        if not (w >= 1 and h >= 1 and x >= 0 and y >= 0):
            raise ParameterError(
                f"roi={','.join(f'{v:g}' for v in roi)}: x, y must be ≥ 0 and w, h ≥ 1 px"
            )
