"""``toeid video``: toe stiffness and damping from a free-vibration clip (or a track file)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from toeid.errors import ParameterError

from .common import handle_errors
from .flags import flags_in_errors, flags_in_notes, with_flags

__all__ = ["video"]


def _progress(done: int, total: int) -> None:
    end = "\n" if done >= total else ""
    sys.stderr.write(f"\rtracking frame {done}/{total or '?'}{end}")
    sys.stderr.flush()


@handle_errors
def video(
    inertia: Annotated[
        float,
        typer.Option("--inertia", help="Toe link moment of inertia J about the joint, in kg·m²."),
    ],
    path: Annotated[
        Path | None,
        typer.Argument(
            metavar="VIDEO", help="The free-vibration clip (not needed with --from-track)."
        ),
    ] = None,
    inertia_sd: Annotated[
        float | None, typer.Option("--inertia-sd", help="Standard uncertainty of J, in kg·m².")
    ] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="toe.yaml to write.")] = Path(
        "toe.yaml"
    ),
    fps: Annotated[
        float | None,
        typer.Option("--fps", help="Capture frame rate, when the container lies (slow motion)."),
    ] = None,
    roi: Annotated[
        str | None, typer.Option("--roi", help="Region of interest x,y,w,h in pixels.")
    ] = None,
    marker: Annotated[
        str, typer.Option("--marker", help="auto | dark | light | color:<name or HSV range>.")
    ] = "auto",
    markers: Annotated[
        int,
        typer.Option(
            "--markers",
            help="Markers on the toe link: 2, 1 (one-marker mode) or 0 (markerless: the "
            "texture in --roi).",
        ),
    ] = 2,
    pivot: Annotated[
        str | None,
        typer.Option(
            "--pivot", help="One-marker mode: joint position x,y in pixels; gives the angle."
        ),
    ] = None,
    lever: Annotated[
        float | None,
        typer.Option(
            "--lever", help="One-marker mode without pivot: marker-to-joint distance in pixels."
        ),
    ] = None,
    start: Annotated[
        float | None,
        typer.Option("--start", help="Start of the free decay in s (default: the release)."),
    ] = None,
    end: Annotated[
        float | None,
        typer.Option(
            "--end", help="End of the free decay in s (default: where it sinks into noise)."
        ),
    ] = None,
    track_csv: Annotated[
        Path | None,
        typer.Option("--track-csv", help="Also write per-frame marker positions and angle."),
    ] = None,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Also write a diagnostic figure (PNG).")
    ] = None,
    from_track: Annotated[
        Path | None,
        typer.Option(
            "--from-track", help="Skip the video: read time + angle or marker positions (CSV)."
        ),
    ] = None,
) -> None:
    """Identify a passive toe's stiffness K and damping C from its free vibration."""
    from toeid.io import check_output_paths
    from toeid.vibration import (
        identify_track,
        plot_identification,
        read_track_csv,
        track_provenance,
        write_toe_file,
        write_track_csv,
    )
    from toeid.vibration.identify import check_inertia
    from toeid.vibration.options import check_video_options, parse_numbers
    from toeid.vibration.pipeline import TrackLike

    with flags_in_errors(_FLAGS):
        check_inertia(inertia, inertia_sd)
        roi_box = parse_numbers(roi, 4, "--roi", "100,50,400,300")
        pivot_xy = parse_numbers(pivot, 2, "--pivot", "320,240")
        check_video_options(fps=fps, start=start, end=end, lever=lever, roi=roi_box)
        outputs = {"-o": output, "--plot": plot, "--track-csv": track_csv}
        check_output_paths(outputs, [path, from_track], files=tuple(outputs))

        track: TrackLike
        if from_track is not None:
            if path is not None:
                raise ParameterError("give either VIDEO or --from-track, not both")
            video_only = [
                name
                for name, given in (("--fps", fps), ("--roi", roi), ("--track-csv", track_csv))
                if given is not None
            ] + (["--marker"] if marker != "auto" else [])
            if video_only:
                raise ParameterError(
                    f"{', '.join(video_only)} apply to a video; with --from-track drop them"
                )
            track = read_track_csv(
                from_track, pivot=None if pivot_xy is None else (pivot_xy[0], pivot_xy[1])
            )
        else:
            if path is None:
                raise ParameterError("missing VIDEO; give a clip, or --from-track CSV")
            from toeid.video import track_video

            box = (
                None
                if roi_box is None
                else (int(roi_box[0]), int(roi_box[1]), int(roi_box[2]), int(roi_box[3]))
            )
            track = track_video(
                path,
                roi=box,
                marker=marker,
                start=start,
                end=end,
                fps=fps,
                markers=markers,
                pivot=None if pivot_xy is None else (pivot_xy[0], pivot_xy[1]),
                progress=_progress if sys.stderr.isatty() else None,
            )
        ident = identify_track(
            track, inertia=inertia, inertia_sd=inertia_sd, start=start, end=end, lever=lever
        )
        # toe.yaml and the summary show the warnings with the flags that answer them
        ident = flags_in_notes(ident, _FLAGS, "warnings")
        provenance = track_provenance(track, lever=lever)
        from toeid.io import staged_outputs

        with staged_outputs():  # toe.yaml, the track and the plot appear together, or none
            write_toe_file(output, ident, provenance)
            written = [str(output)]
            if track_csv is not None:
                write_track_csv(track_csv, track)
                written.append(str(track_csv))
            if plot is not None:
                plot_identification(ident, plot)
                written.append(str(plot))
    typer.echo(with_flags(ident.summary(), _FLAGS))
    typer.echo(f"wrote {', '.join(written)}")


#: Keywords of the library's tracking and identification options → their flags.
_FLAGS = {
    "start": "--start",
    "end": "--end",
    "fps": "--fps",
    "lever": "--lever",
    "roi": "--roi",
    "marker": "--marker",
    "markers": "--markers",
    "pivot": "--pivot",
    "inertia": "--inertia",
    "inertia_sd": "--inertia-sd",
    "from_track": "--from-track",
}
