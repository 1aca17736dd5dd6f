"""``toeid video``: toe stiffness and damping from a free-vibration clip (or a track file)."""

from __future__ import annotations

import dataclasses
import gc
import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from .common import file_name, handle_errors, own_process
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
    output: Annotated[
        Path, typer.Option("-o", "--output", help="toe.yaml to write.", parser=file_name)
    ] = Path("toe.yaml"),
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
        typer.Option(
            "--track-csv",
            help="Also write per-frame marker positions and angle.",
            parser=file_name,
        ),
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option("--plot", help="Also write a diagnostic figure (PNG).", parser=file_name),
    ] = None,
    from_track: Annotated[
        Path | None,
        typer.Option(
            "--from-track", help="Skip the video: read time + angle or marker positions (CSV)."
        ),
    ] = None,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Replace an existing -o, --track-csv or --plot file that is not a toe.yaml, "
            "a toeid track or a PNG.",
        ),
    ] = False,
) -> None:
    """Identify a passive toe's stiffness K and damping C from its free vibration."""
    if own_process() and not {"numpy", "cv2"} & set(sys.modules):  # they load below
        # The tracker and the decoding thread are this command's two threads: OpenBLAS's
        # second thread (spinning after the tracker's small matrix products) and OpenCV's
        # pool took their cores (640×480, 5 s: 10 % of the wall time, 25 % of the CPU
        # time). One thread each, unless the user chose otherwise (OpenBLAS also reads
        # GOTO_NUM_THREADS and OMP_NUM_THREADS).
        if not {"OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS"} & set(os.environ):
            os.environ["OPENBLAS_NUM_THREADS"] = "1"
        os.environ.setdefault("OPENCV_FOR_THREADS_NUM", "1")
    if own_process():
        # Tracking and identifying a clip leave no reference cycles (a test holds them
        # to that), so the collector only ever passes over live objects: the ~60 000
        # that numpy, PyAV, OpenCV and toeid load, again and again while they load
        # (0.015–0.020 s of a 5 s clip's run). Off, in this process alone: a caller's
        # program keeps its collector.
        gc.disable()
    from toeid.io import check_output_paths
    from toeid.vibration.options import parse_numbers
    from toeid.video.options import IdentifyOptions
    from toeid.video.run import (
        check_identification_outputs,
        run_identification,
        write_identification,
    )

    with flags_in_errors(_FLAGS):
        roi_box = parse_numbers(roi, 4, "--roi", "100,50,400,300")
        pivot_xy = parse_numbers(pivot, 2, "--pivot", "320,240")
        options = IdentifyOptions(
            inertia=inertia,
            video=path,
            from_track=from_track,
            inertia_sd=inertia_sd,
            fps=fps,
            roi=None if roi_box is None else (roi_box[0], roi_box[1], roi_box[2], roi_box[3]),
            marker=marker,
            markers=markers,
            pivot=None if pivot_xy is None else (pivot_xy[0], pivot_xy[1]),
            lever=lever,
            start=start,
            end=end,
        )
        outputs = {"-o": output, "--plot": plot, "--track-csv": track_csv}
        check_output_paths(outputs, [path, from_track], files=tuple(outputs))
        check_identification_outputs(options, output, track_csv=track_csv, plot=plot, force=force)
        report = run_identification(options, progress=_progress if sys.stderr.isatty() else None)
        # toe.yaml and the summary show the warnings with the flags that answer them
        ident = flags_in_notes(report.identification, _FLAGS, "warnings")
        report = dataclasses.replace(report, identification=ident)
        written = write_identification(report, output, track_csv=track_csv, plot=plot, force=force)
    typer.echo(with_flags(report.summary(), _FLAGS))
    typer.echo(f"wrote {', '.join(map(str, written))}")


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
    "video": "VIDEO",
    "output": "-o",
    "track_csv": "--track-csv",
    "plot": "--plot",
    "force": "--force",
}
