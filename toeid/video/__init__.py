"""Video tracking: frames with timestamps, sub-pixel markers, the angle; toeid video's run."""

# The names load on first use: ``toeid video`` imports the tracker and the run, not the
# clip generator or the markerless follower, and ``from toeid.video import X`` imports
# only X's module (and what it needs).

from __future__ import annotations

from typing import TYPE_CHECKING

from toeid.lazy import lazy_names

if TYPE_CHECKING:
    from toeid.video.markerless import TextureOptions, track_texture
    from toeid.video.options import IdentifyOptions
    from toeid.video.run import (
        IdentificationReport,
        check_identification_outputs,
        run_identification,
        write_identification,
    )
    from toeid.video.synth import ClipTruth, make_vibration_clip
    from toeid.video.timebase import TimeBase
    from toeid.video.track import MarkerTrack, track_video

__all__ = [
    "ClipTruth",
    "IdentificationReport",
    "IdentifyOptions",
    "MarkerTrack",
    "TextureOptions",
    "TimeBase",
    "check_identification_outputs",
    "make_vibration_clip",
    "run_identification",
    "track_texture",
    "track_video",
    "write_identification",
]

_HOME = {
    "ClipTruth": "synth",
    "IdentificationReport": "run",
    "IdentifyOptions": "options",
    "MarkerTrack": "markertrack",
    "TextureOptions": "markerless",
    "TimeBase": "timebase",
    "check_identification_outputs": "run",
    "make_vibration_clip": "synth",
    "run_identification": "run",
    "track_texture": "markerless",
    "track_video": "track",
    "write_identification": "run",
}

__getattr__, __dir__ = lazy_names(__name__, _HOME)
