"""Video tracking: frames with timestamps, sub-pixel markers, the toe-angle signal."""

from toeid.video.markerless import TextureOptions, track_texture
from toeid.video.synth import ClipTruth, make_vibration_clip
from toeid.video.timebase import TimeBase
from toeid.video.track import MarkerTrack, track_video

__all__ = [
    "ClipTruth",
    "MarkerTrack",
    "TextureOptions",
    "TimeBase",
    "make_vibration_clip",
    "track_texture",
    "track_video",
]
