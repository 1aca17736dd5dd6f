"""Options of an identification run (``toeid video``), validated before any work.

Messages name an option by its keyword (``markers``, ``from_track=``) and carry it as
the error's ``key``; the command line maps keywords to its flags.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from toeid.errors import ParameterError
from toeid.vibration.options import check_video_options
from toeid.vibration.uncertainty import check_inertia

__all__ = ["MARKER_COUNTS", "IdentifyOptions"]

#: Markers on the toe link a clip may carry: two (the marker line's angle), one
#: (one-marker mode) or none (markerless: the texture in the roi).
MARKER_COUNTS = (0, 1, 2)


@dataclass(frozen=True)
class IdentifyOptions:
    """What to identify a toe from, and how.

    Exactly one of ``video`` and ``from_track`` is given.

    Attributes:
        inertia: Toe link moment of inertia J about the joint [kg·m²].
        video: The free-vibration clip.
        from_track: A track file (time + angle or marker positions, CSV) read instead
            of a clip.
        inertia_sd: Standard uncertainty of J [kg·m²].
        fps: Capture frame rate [frames/s] when the container lies (slow motion).
        roi: Region searched for the markers, (x, y, w, h) [px].
        marker: ``auto``, ``dark``, ``light`` or ``color:<name or HSV range>``.
        markers: Markers on the toe link: 2, 1 (one-marker mode) or 0 (markerless).
        pivot: One-marker mode or a track file: joint position (x, y) [px], which
            turns a marker's position into an angle.
        lever: One-marker mode without a pivot: marker-to-joint distance [px].
        start: Start of the free decay [s] (``None``: the detected release).
        end: End of the free decay [s] (``None``: where it sinks into the noise).
    """

    inertia: float
    video: Path | None = None
    from_track: Path | None = None
    inertia_sd: float | None = None
    fps: float | None = None
    roi: tuple[float, float, float, float] | None = None
    marker: str = "auto"
    markers: int = 2
    pivot: tuple[float, float] | None = None
    lever: float | None = None
    start: float | None = None
    end: float | None = None

    def __post_init__(self) -> None:
        check_inertia(self.inertia, self.inertia_sd)
        check_video_options(
            fps=self.fps, start=self.start, end=self.end, lever=self.lever, roi=self.roi
        )
        if self.markers not in MARKER_COUNTS:
            raise ParameterError(
                f"markers must be 1 or 2, got {self.markers} (or 0: markerless)", key="markers"
            )
        if self.from_track is None:
            if self.video is None:
                raise ParameterError("missing video=; give a clip, or from_track=CSV")
            return
        if self.video is not None:
            raise ParameterError("give either video= or from_track=, not both")
        video_only = [
            name for name, given in (("fps", self.fps), ("roi", self.roi)) if given is not None
        ] + (["marker"] if self.marker != "auto" else [])
        if video_only:
            raise ParameterError(
                f"{', '.join(f'{name}=' for name in video_only)} apply to a video; with "
                "from_track= drop them"
            )

    @property
    def box(self) -> tuple[int, int, int, int] | None:
        """The roi in whole pixels, as the tracker takes it."""
        if self.roi is None:
            return None
        x, y, w, h = self.roi
        return int(x), int(y), int(w), int(h)
