"""Video tracking: frames with timestamps, sub-pixel markers, the angle; toeid video's run."""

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
