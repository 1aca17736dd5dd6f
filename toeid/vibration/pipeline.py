"""From a track (video or file) to ``toe.yaml``: identification, provenance, writer."""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

import toeid
from toeid.errors import ParameterError
from toeid.io.atomic import atomic_write_text
from toeid.io.paramfile import write_param_file
from toeid.params.toe import TOE_SCHEMA, ToeFile
from toeid.vibration.identify import identify_toe
from toeid.vibration.result import ToeIdentification
from toeid.vibration.uncertainty import TRACKING_FLOOR

__all__ = ["identify_track", "track_provenance", "write_toe_file", "write_track_csv"]


class TrackLike(Protocol):
    """What :func:`identify_track` needs: a MarkerTrack or a TrackSeries."""

    @property
    def t(self) -> NDArray[np.float64]: ...
    @property
    def signal(self) -> NDArray[np.float64]: ...
    @property
    def quantity(self) -> Any: ...
    @property
    def exposure_blur_px(self) -> float | None: ...
    @property
    def warnings(self) -> tuple[str, ...]: ...
    @property
    def source(self) -> Mapping[str, object]: ...


def identify_track(
    track: TrackLike,
    *,
    inertia: float,
    inertia_sd: float | None = None,
    start: float | None = None,
    end: float | None = None,
    lever: float | None = None,
) -> ToeIdentification:
    """Identify the toe from a marker track.

    Args:
        track: A :class:`toeid.video.MarkerTrack` or a :class:`TrackSeries` from a file.
        inertia: J about the joint in [kg·m²].
        inertia_sd: Uncertainty of J in [kg·m²].
        start: First time of the free decay in [s] (default: detected release).
        end: Last time of the free decay in [s] (default: where it sinks into the noise).
        lever: Distance of the single marker from the joint, in the displacement's unit
            ([px] for a video): turns a displacement d into the angle d/lever [rad]
            (small-angle, 0.5 % at 10°).

    Returns:
        The identification; its warnings include the track's own. Its uncertainties
        include :data:`toeid.vibration.uncertainty.TRACKING_FLOOR`: a tracked angle (from
        this tracker or another) carries systematic errors the white-noise fit cannot see.

    Raises:
        ParameterError: A bad option (J ≤ 0, lever ≤ 0, lever with an angle signal).
        IdentificationError: No usable free decay.
    """
    signal = np.asarray(track.signal, dtype=float)
    bridged = getattr(track, "bridged", None)
    if bridged is not None and np.any(bridged):
        # Interpolated frames are guesses, not measurements (a cubic across a turning
        # point misses it by degrees): the fit uses only the frames where both markers
        # were seen.
        signal = np.where(np.asarray(bridged, dtype=bool), np.nan, signal)
    quantity = track.quantity
    from_lever = False
    if lever is not None:
        if not (math.isfinite(lever) and lever > 0):
            raise ParameterError(f"lever must be > 0 px, got {lever}", key="lever")
        if quantity != "displacement":
            raise ParameterError(
                "lever converts a one-marker displacement into an angle; this track already "
                "gives an angle, drop lever="
            )
        signal = signal / lever
        quantity = "angle"
        from_lever = True
    ident = identify_toe(
        np.asarray(track.t, dtype=float),
        signal,
        inertia=inertia,
        inertia_sd=inertia_sd,
        start=start,
        end=end,
        quantity=quantity,
        blur_px=track.exposure_blur_px,
        tracking_floor=_tracking_floor(track),
        tick=float(getattr(getattr(track, "timebase", None), "tick", 0.0)),
    )
    unit = str(track.source.get("unit", "px"))
    return dataclasses.replace(
        ident,
        input_warnings=tuple(track.warnings),
        rest_angle_known=not from_lever,
        displacement_unit="file units" if unit in ("", "?") else unit,
    )


def _tracking_floor(track: TrackLike) -> dict[str, float]:
    """The tracking's systematic uncertainty, with the time base's scale (on ωn) if any."""
    scale_sd = float(getattr(getattr(track, "timebase", None), "scale_sd", 0.0))
    return {**TRACKING_FLOOR, "time_scale": scale_sd} if scale_sd > 0 else dict(TRACKING_FLOOR)


def track_provenance(track: TrackLike, *, lever: float | None = None) -> dict[str, Any]:
    """Provenance of a track for ``toe.yaml``: input name and SHA-256, frames, time base.

    Args:
        track: The track the identification used.
        lever: The lever arm used to turn a displacement into an angle, if any.

    Returns:
        A plain mapping.
    """
    src = dict(track.source)
    out: dict[str, Any] = {
        "input": Path(str(src.get("path", src.get("name", "?")))).name,
        "input_sha256": src.get("sha256"),
        "frames": int(np.asarray(track.t).size),
    }
    timebase = getattr(track, "timebase", None)
    if timebase is not None:
        out["time_base"] = timebase.source
        out["timing"] = timebase.to_dict() if hasattr(timebase, "to_dict") else {}
    else:
        out["time_base"] = f"file time column ({src.get('time_unit', 's')})"
    out["source"] = {k: v for k, v in src.items() if k not in ("path", "name", "sha256", "columns")}
    if lever is not None:
        out["lever"] = lever
    out["toeid_version"] = toeid.__version__
    return out


def write_toe_file(
    path: str | os.PathLike[str], identification: ToeIdentification, provenance: dict[str, Any]
) -> Path:
    """Validate and write ``toe.yaml`` (schema ``toeid/toe/1``) atomically.

    The content is checked against :class:`toeid.params.ToeFile` before anything is written,
    so the file is always readable by :func:`toeid.params.read_toe_file`.

    Args:
        path: Destination file.
        identification: The result to write.
        provenance: From :func:`track_provenance` (or any plain mapping).

    Returns:
        The destination path.
    """
    body = {"toe_joint": identification.to_toe_yaml(), "provenance": provenance}
    return write_param_file(path, ToeFile, body, schema=TOE_SCHEMA)


def write_track_csv(path: str | os.PathLike[str], track: Any) -> Path:
    """Write a video track's per-frame table (``MarkerTrack.to_frame()``) as CSV atomically.

    The file can be read back with ``--from-track``.

    Args:
        path: Destination file.
        track: A :class:`toeid.video.MarkerTrack`.

    Returns:
        The destination path.
    """
    frame = track.to_frame()
    return atomic_write_text(path, frame.to_csv(index=False, float_format="%.9g"))
