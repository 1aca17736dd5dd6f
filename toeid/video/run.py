"""``toeid video`` in two calls: identify a toe from a clip or a track file, write the result.

:func:`run_identification` tracks the clip (or reads the track file), identifies ωn, ζ,
K and C from the free decay and records where they came from;
:func:`write_identification` writes ``toe.yaml`` with the optional track table and
figure, all together or none. An output that exists is replaced only when it is the
kind of file the run writes there (a toe parameter file, a toeid track table, a PNG),
so a mistyped name never overwrites a file of the user's.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from toeid.errors import ParameterError
from toeid.io.atomic import check_written_by_toeid
from toeid.io.paths import check_file_ending
from toeid.io.staged import staged_outputs
from toeid.params.toe import TOE_SCHEMA
from toeid.vibration.pipeline import (
    TrackLike,
    identify_track,
    track_provenance,
    write_toe_file,
    write_track_csv,
)
from toeid.vibration.result import ToeIdentification
from toeid.video.options import IdentifyOptions

__all__ = [
    "IdentificationReport",
    "check_identification_outputs",
    "run_identification",
    "write_identification",
]

PathLike = str | os.PathLike[str]

#: First line every toe parameter file toeid writes starts with.
TOE_MARK = f"schema: {TOE_SCHEMA}"
#: Start of the header of every track table toeid writes (``MarkerTrack.to_frame``).
TRACK_MARK = "frame,t_s,"
#: The eight bytes every PNG file starts with.
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@dataclass(frozen=True)
class IdentificationReport:
    """What an identification run found, and from what.

    Attributes:
        identification: ωn, ζ, K, C with their uncertainties, diagnostics and warnings.
        track: The tracked clip (:class:`toeid.video.MarkerTrack`) or the track file
            read (:class:`toeid.vibration.TrackSeries`).
        provenance: Input name and SHA-256, frames, time base, version (``toe.yaml``'s
            ``provenance`` section).
        options: The run's options.
    """

    identification: ToeIdentification
    track: TrackLike
    provenance: dict[str, Any]
    options: IdentifyOptions

    def summary(self) -> str:
        """The identification's lines for people (see :meth:`ToeIdentification.summary`)."""
        return self.identification.summary()


def run_identification(
    options: IdentifyOptions, *, progress: Callable[[int, int], None] | None = None
) -> IdentificationReport:
    """Identify a passive toe's stiffness K and damping C from its free vibration (Eq. 1).

    Args:
        options: The clip or track file, J, and the tracking and decay choices.
        progress: Called as ``progress(frames_done, frames_expected)`` while a clip is
            tracked (expected 0 when unknown).

    Returns:
        The report.

    Raises:
        VideoError: The clip is missing, not a video, or has no frames.
        TrackingError: The markers are not found or are lost for long.
        DataError: A bad track file.
        ParameterError: An option that does not suit the clip (a roi outside the frame).
        IdentificationError: No usable free decay.
    """
    track: TrackLike
    if options.from_track is not None:
        from toeid.vibration.trackcsv import read_track_csv

        track = read_track_csv(options.from_track, pivot=options.pivot)
    else:
        from toeid.video.track import track_video

        assert options.video is not None  # IdentifyOptions has one of them
        track = track_video(
            options.video,
            roi=options.box,
            marker=options.marker,
            start=options.start,
            end=options.end,
            fps=options.fps,
            markers=options.markers,
            pivot=options.pivot,
            progress=progress,
        )
    identification = identify_track(
        track,
        inertia=options.inertia,
        inertia_sd=options.inertia_sd,
        start=options.start,
        end=options.end,
        lever=options.lever,
    )
    return IdentificationReport(
        identification=identification,
        track=track,
        provenance=track_provenance(track, lever=options.lever),
        options=options,
    )


def check_identification_outputs(
    options: IdentifyOptions,
    output: PathLike,
    *,
    track_csv: PathLike | None = None,
    plot: PathLike | None = None,
    force: bool = False,
) -> None:
    """Refuse, before any work, outputs :func:`write_identification` would refuse.

    Args:
        options: The run's options.
        output: The ``toe.yaml`` to write.
        track_csv: The track table to write, if any.
        plot: The figure to write, if any.
        force: Replace existing files that are not of the kind written there.

    Raises:
        ParameterError: A track table asked of a track file, or an existing output
            that is not a toe parameter file (``output``), a toeid track table
            (``track_csv``) or a PNG (``plot``) while ``force`` is not set.
    """
    if track_csv is not None and options.from_track is not None:
        raise ParameterError(
            "track_csv= applies to a video; with from_track= drop it", key="track_csv"
        )
    check_written_by_toeid(output, option="output", mark=TOE_MARK, force=force)
    if track_csv is not None:
        check_written_by_toeid(track_csv, option="track_csv", mark=TRACK_MARK, force=force)
    if plot is not None:
        check_file_ending(plot, ".png", key="plot", kind="the figure is a PNG")
        check_written_by_toeid(
            plot, option="plot", mark=PNG_SIGNATURE, force=force, kind="a PNG image"
        )


def write_identification(
    report: IdentificationReport,
    output: PathLike,
    *,
    track_csv: PathLike | None = None,
    plot: PathLike | None = None,
    force: bool = False,
) -> list[Path]:
    """Write ``toe.yaml`` and the optional track table and figure, together or none.

    Args:
        report: From :func:`run_identification`.
        output: The ``toe.yaml`` (schema ``toeid/toe/1``).
        track_csv: Per-frame marker positions and angle, readable with ``from_track``.
        plot: The diagnostic figure (PNG).
        force: Replace existing files that are not of the kind written there.

    Returns:
        The files written, ``output`` first.

    Raises:
        ParameterError: As :func:`check_identification_outputs`.
        OutputError: An output cannot be written; none is.
    """
    check_identification_outputs(
        report.options, output, track_csv=track_csv, plot=plot, force=force
    )
    written = [Path(output)]
    with staged_outputs():  # toe.yaml, the track and the plot appear together, or none
        write_toe_file(output, report.identification, report.provenance)
        if track_csv is not None:
            write_track_csv(track_csv, report.track)
            written.append(Path(track_csv))
        if plot is not None:
            from toeid.vibration.plot import plot_identification

            plot_identification(report.identification, plot)
            written.append(Path(plot))
    return written
