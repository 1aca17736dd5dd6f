"""Read a marker track exported by another tool (Tracker, Kinovea, toeid's own --track-csv).

The file is read by :func:`toeid.io.read_table` (comma, semicolon, tab or space
separated, decimal commas where the cells have them, title lines skipped); its columns:

- time plus an angle column (``t,θ`` as Tracker writes it, ``angle_rad``, ``θ (deg)``);
- time plus two marker positions (``t,x1,y1,x2,y2``; Tracker's multi-track export with a
  ``#multi:`` line and a row of track names above ``t,x,y,x,y``);
- time plus one marker position: displacement along the principal axis of its motion, or
  its angle about a pivot given in the file's coordinates;
- toeid's ``--track-csv`` (``frame,t_s,x1_px,…,angle_rad|disp_px,bridged``).

Title rows above the header (Tracker writes the track name, e.g. ``mass A``) are skipped.
Units come from the header (``t (ms)``, ``θ (deg)``, ``x1_px``), spelled as the project's
one unit table (:mod:`toeid.io.columns`) knows them; a unit that has to be guessed is
announced as a warning. Pixel coordinates (a ``px`` unit) have y pointing down
and are flipped so that angles are counter-clockwise as seen, like toeid's own tracks;
other coordinates (Tracker's world units) are taken with y up.
"""

from __future__ import annotations

import logging
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, TypedDict

import numpy as np
from numpy.typing import NDArray

from toeid.errors import DataError
from toeid.io.atomic import sha256_file
from toeid.io.columns import split_name
from toeid.io.table import Table, read_table

__all__ = ["TrackSeries", "read_track_csv"]

FloatArray = NDArray[np.float64]
AngleUnit = Literal["auto", "deg", "rad"]

log = logging.getLogger(__name__)


class TrackFileSource(TypedDict, total=False):
    """Where a track file's series came from, for the provenance of ``toe.yaml``.

    Attributes:
        path: The file as given.
        name: Its file name.
        sha256: SHA-256 of the file.
        format: ``track-csv``.
        rows: Samples read.
        time_unit: Unit of the time column (``s (assumed)`` when the header has none).
        columns: The header.
        signal: Which columns make the signal and how.
        angle_unit: ``deg`` or ``rad``, for an angle column.
        y_axis: ``down`` (image rows) or ``up``, for marker positions.
        unit: Unit of a displacement from marker positions (``?`` when unknown).
    """

    path: str
    name: str
    sha256: str
    format: str
    rows: int
    time_unit: str
    columns: list[str]
    signal: str
    angle_unit: str
    y_axis: str
    unit: str


@dataclass(frozen=True)
class TrackSeries:
    """A time series read from a track file, ready for :func:`toeid.vibration.identify_track`.

    Attributes:
        t: Time in [s], shape (N,).
        signal: Angle in [rad] or displacement (file unit), shape (N,); NaN where missing.
        quantity: ``angle`` or ``displacement``.
        positions: Marker positions (file unit), shape (N, M, 2), or None for an angle column.
        exposure_blur_px: Always None (a track file does not say).
        warnings: What had to be guessed.
        source: Path, SHA-256, format, columns used and their units.
        bridged: (N,) True where the file's ``bridged`` column flags an interpolated
            frame (``toeid video --track-csv``); None without that column.
    """

    t: FloatArray
    signal: FloatArray
    quantity: Literal["angle", "displacement"]
    positions: FloatArray | None
    exposure_blur_px: float | None = None
    warnings: tuple[str, ...] = ()
    source: TrackFileSource = field(default_factory=lambda: TrackFileSource())
    bridged: NDArray[np.bool_] | None = None


def _tokens(name: str) -> list[str]:
    return [tok for tok in re.split(r"[\s_/\-.:]+", split_name(name).base) if tok]


def _role(name: str) -> str | None:
    toks = _tokens(name)
    if not toks:
        return None
    raw = name.strip().lower()
    if toks[0] in ("t", "time", "timestamp") or raw in ("t", "time"):
        return "time"
    if toks[0] in ("frame", "frames", "bridged", "index"):
        return "skip"
    # Tracker's point-mass table: polar angles of the velocity, acceleration, momentum
    # (never the toe's), and θr of the position about the coordinate origin.
    if toks[0] in ("θv", "θa", "θp", "pθ"):
        return "skip"
    if toks[0] == "θr":
        return "polar"
    if any(tok.startswith(("θ", "theta", "angle", "ang")) for tok in toks):
        return "angle"
    if any(tok in ("disp", "displacement") for tok in toks):
        return "displacement"
    if any(re.fullmatch(r"x\d*", tok) for tok in toks):
        return "x"
    if any(re.fullmatch(r"y\d*", tok) for tok in toks):
        return "y"
    return None


#: Largest magnitude a cell may hold: beyond any time (ms since 1970 is 1.7e12),
#: position or angle a tracker exports, and far from float overflow in the fit.
MAX_VALUE = 1e15

_FIX = "export plain numbers (times in seconds or milliseconds, not timecodes)"


def _column(table: Table, k: int) -> FloatArray:
    """A used column's numbers, refusing text and magnitudes no tracker exports."""
    values = table.numbers(k, fix=_FIX)
    big = np.flatnonzero(np.abs(values) > MAX_VALUE)
    if big.size:
        i = int(big[0])
        raise DataError(
            f"{table.path}: column {table.label(k)!r}, line {table.line_of(i)} (data row "
            f"{i + 1}): {table.cell(i, k)[:40]!r} is not a measurement (|value| > "
            f"{MAX_VALUE:.0e}); {_FIX}"
        )
    return values


def _time_scale(path: Path, name: str) -> tuple[float, str]:
    """Factor to seconds and unit symbol of the time column ("" when it names none)."""
    col = split_name(name)
    if col.unit is None and col.unit_text is None:
        return 1.0, ""
    if col.unit is None or col.unit.quantity != "time":
        shown = col.unit.symbol if col.unit else col.unit_text
        raise DataError(f"{path}: time unit '{shown}' not understood; use s or ms")
    return float(col.unit.scale or 1.0), col.unit.symbol


def _angle_unit(path: Path, name: str) -> str | None:
    """``deg`` or ``rad`` as the angle column's name says, or None when it says nothing."""
    col = split_name(name)
    if col.unit is not None and col.unit.quantity == "angle" and col.unit.scale is not None:
        return col.unit.symbol
    if col.unit is not None or col.unit_text is not None:
        shown = col.unit.symbol if col.unit else col.unit_text
        raise DataError(
            f"{path}: angle column {name!r} is in '{shown}', not an angle unit; name it "
            "'θ (deg)' or 'θ (rad)'"
        )
    if "°" in name or "deg" in name.lower():
        return "deg"
    return "rad" if "rad" in name.lower() else None


def read_track_csv(
    path: str | os.PathLike[str],
    *,
    pivot: tuple[float, float] | None = None,
    angle_unit: AngleUnit = "auto",
) -> TrackSeries:
    """Read a track file into a time series of the toe angle (or a displacement).

    Args:
        path: The CSV file.
        pivot: Pivot (x, y) in the file's coordinates, for a one-marker track: the signal
            becomes the marker's angle about it. Without it one marker gives its
            displacement along the principal axis of motion.
        angle_unit: Unit of an angle column whose header does not say (``auto`` guesses
            degrees when values exceed 2π, and warns).

    Returns:
        The series.

    Raises:
        DataError: Missing file, no header, no time column, no angle or positions,
            non-numeric cells, fewer than 20 samples, or time not increasing.
    """
    p = Path(path)
    table = read_table(p, kind="track file")
    for note in table.notes:
        log.info("%s", note)
    header = list(table.names)
    roles = [_role(h) for h in header] if table.header else []
    if "time" not in roles:
        shown = header if table.header else "(none: the first line holds numbers)"
        raise DataError(
            f"{p}: no time column in header {shown}; name it t, time, t_s or 'Time (ms)' "
            "(expected e.g. 't,x1,y1,x2,y2' or 't,θ')"
        )
    # θr is the angle about Tracker's origin, not the joint: positions are better, if any.
    has_xy = "x" in roles and "y" in roles
    roles = [
        ("skip" if has_xy or "angle" in roles else "angle") if r == "polar" else r for r in roles
    ]
    warnings: list[str] = []
    width = len(header)
    if not len(table):
        raise DataError(
            f"{p}: no data rows below the header {header}; export the track with its values"
        )
    data = np.full((len(table), width), np.nan)
    for k, role in enumerate(roles):
        if role not in (None, "skip"):
            data[:, k] = _column(table, k)
    # This command's own --track-csv flags the frames it interpolated.
    i_bridged = table.index("bridged")
    bridged = None
    if i_bridged is not None:
        bridged = np.isin(np.char.lower(table.text(i_bridged)), ("true", "1"))
    i_time = roles.index("time")
    scale, t_unit = _time_scale(p, header[i_time])
    t = data[:, i_time] * scale
    keep = np.isfinite(t)
    data, t = data[keep], t[keep]
    if bridged is not None:
        bridged = bridged[keep]
    steps = np.diff(t)
    step = float(np.median(steps)) if steps.size else 0.0
    if not t_unit and step >= 0.5:
        # No camera films a vibration at 2 frames/s: these are milliseconds (Kinovea).
        t, t_unit = t * 1e-3, "ms"
        warnings.append(
            f"time column '{header[i_time]}' has no unit and steps of "
            f"{step:.4g}; read as milliseconds, put the unit in the header "
            "(e.g. 'Time (ms)') if that is wrong"
        )
    elif step >= 0.5:
        raise DataError(
            f"{p}: the time column '{header[i_time]}' steps by {step:.4g} s: no camera "
            "films a vibration at 2 frames a second or fewer; are the times in milliseconds? "
            f"then name the column '{_with_unit(header[i_time], 'ms')}'"
        )
    if t.size < 20:
        raise DataError(f"{p}: only {t.size} rows with a time; a free decay needs at least 20")
    if np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0))
        row = int(np.flatnonzero(keep)[i + 1])
        raise DataError(
            f"{p}: time does not increase at line {table.line_of(row)} "
            f"({t[i]:.6g} s → {t[i + 1]:.6g} s); sort the rows or drop the repeated ones"
        )

    xs = [i for i, r in enumerate(roles) if r == "x"]
    ys = [i for i, r in enumerate(roles) if r == "y"]
    pairs = list(zip(xs, ys, strict=False))
    pos_unit = _position_unit(header[xs[0]]) if xs else ""
    pixels = pos_unit == "px" or any("px" in h.lower() for h in header)
    flip = -1.0 if pixels else 1.0
    positions = None
    if pairs:
        positions = np.stack([np.column_stack([data[:, a], data[:, b]]) for a, b in pairs], axis=1)
    source: TrackFileSource = {
        "path": str(p),
        "name": p.name,
        "sha256": sha256_file(p),
        "format": "track-csv",
        "rows": int(t.size),
        "time_unit": t_unit or "s (assumed)",
        "columns": header,
    }
    quantity: Literal["angle", "displacement"]
    if "angle" in roles:
        col = roles.index("angle")
        named = _angle_unit(p, header[col])
        values = data[:, col]
        if not np.any(np.isfinite(values)):
            raise DataError(
                f"{p}: the angle column '{header[col]}' holds no numbers (header {header}); "
                "check the delimiter and that every column has a name"
            )
        if named is not None:
            chosen = named
        elif angle_unit != "auto":
            chosen = angle_unit
        else:
            big = float(np.nanmax(np.abs(values))) > 2 * math.pi
            # A toe does not swing over a radian (57°): a wider range is in degrees.
            wide = float(np.nanmax(values) - np.nanmin(values)) > 1.0
            chosen = "deg" if big or wide else "rad"
            why = (
                "degrees (values exceed 2π)"
                if big
                else "degrees (they span more than 1, too wide a swing in radians)"
                if wide
                else "radians"
            )
            warnings.append(
                f"angle column '{header[col]}' has no unit; read as {why}; put the unit in "
                "the header, e.g. 'θ (deg)', if that is wrong"
            )
        signal = _unwrap_branch(np.radians(values) if chosen == "deg" else values)
        quantity = "angle"
        source["signal"] = f"angle column '{header[col]}'"
        source["angle_unit"] = chosen
    elif len(pairs) >= 2:
        (x1, y1), (x2, y2) = positions[:, 0].T, positions[:, 1].T  # type: ignore[index]
        signal = _unwrap(np.arctan2(flip * (y2 - y1), x2 - x1))
        quantity = "angle"
        source["signal"] = "marker-line angle atan2(Δy, Δx)"
        source["y_axis"] = "down" if pixels else "up"
    elif len(pairs) == 1:
        x, y = positions[:, 0].T  # type: ignore[index]
        if pivot is not None:
            signal = _unwrap(np.arctan2(flip * (y - pivot[1]), x - pivot[0]))
            quantity = "angle"
            source["signal"] = f"angle about pivot {pivot}"
            source["y_axis"] = "down" if pixels else "up"
        else:
            signal = _principal_displacement(x, y)
            quantity = "displacement"
            source["signal"] = "displacement along the principal axis"
            source["unit"] = pos_unit or "?"
    elif "displacement" in roles:
        signal = data[:, roles.index("displacement")].copy()
        quantity = "displacement"
        source["signal"] = f"displacement column '{header[roles.index('displacement')]}'"
    else:
        raise DataError(
            f"{p}: no angle column and no marker positions in header {header}; expected "
            "'t,θ', 't,x,y' (one marker) or 't,x1,y1,x2,y2' (two markers)"
        )
    if not np.any(np.isfinite(signal)):
        raise DataError(f"{p}: the signal columns are empty")
    spikes = _spikes(signal)
    if spikes.size:
        rows = np.flatnonzero(keep)[spikes]
        lines = ", ".join(str(table.line_of(int(r))) for r in rows[:5])
        more = f" and {spikes.size - 5} more" if spikes.size > 5 else ""
        i = int(spikes[0])
        raise DataError(
            f"{p}: the signal jumps off its neighbours at line(s) {lines}{more} (at "
            f"{t[i]:.6g} s: {signal[i]:.4g} between {signal[i - 1]:.4g} and {signal[i + 1]:.4g} "
            f"{source.get('unit', 'rad') if quantity == 'displacement' else 'rad'}), far "
            "beyond the swing: a tracking glitch? fix or delete the row(s)"
        )
    swing = float(np.nanmax(signal) - np.nanmin(signal))
    if source.get("angle_unit") == "rad" and "angle" in roles and swing > math.pi:
        name = header[roles.index("angle")]
        raise DataError(
            f"{p}: the angle column '{name}' swings {swing:.4g} rad ({math.degrees(swing):.4g}°), "
            "more than half a turn: no toe vibrates so widely; are the values in degrees? "
            f"then name the column '{_with_unit(name, 'deg')}'"
        )
    for w in warnings:
        log.warning("%s", w)
    return TrackSeries(
        t=t,
        signal=signal,
        quantity=quantity,
        positions=positions,
        warnings=tuple(warnings),
        source=source,
        bridged=bridged,
    )


def _spikes(x: FloatArray) -> NDArray[np.intp]:
    """Single samples off both neighbours by more than half the signal's whole range.

    Both neighbours agree and the sample stands apart from them by 50 times the typical
    sample's distance from its neighbours' mean and half the range of the record's
    middle 98 %: no swing sampled often enough to fit does that, a tracking glitch does.
    """
    if x.size < 3:
        return np.empty(0, dtype=np.intp)
    off = np.abs(x[1:-1] - 0.5 * (x[:-2] + x[2:]))
    finite = np.isfinite(off)
    if not finite.any():
        return np.empty(0, dtype=np.intp)
    typical = float(np.median(off[finite]))
    lo, hi = np.nanpercentile(x, [1, 99])
    agree = np.abs(x[2:] - x[:-2]) < 0.5 * off
    with np.errstate(invalid="ignore"):
        far = finite & agree & (off > 50 * typical) & (off > 0.5 * (hi - lo))
    return np.flatnonzero(far) + 1


def _position_unit(name: str) -> str:
    """The unit a position column names (``px``, ``m``, a word toeid does not know), or ""."""
    col = split_name(name)
    return col.unit.symbol if col.unit else (col.unit_text or "")


def _with_unit(name: str, unit: str) -> str:
    """The column name with its unit replaced: ``theta (rad)`` → ``theta (deg)``."""
    base = re.sub(r"\s*[\[(][^\])]*[\])]\s*$|_(rad|deg|s|ms)$", "", name.strip()) or name
    return f"{base} ({unit})"


def _unwrap_branch(angle: FloatArray) -> FloatArray:
    """An angle given in (−π, π] made continuous where it crosses ±π (Tracker's θ does).

    Only a step from near one end of the range to near the other is a wrap (both sides
    beyond ±π/2, of opposite signs); any other jump is left for the glitch check.
    """
    out = np.asarray(angle, dtype=float).copy()
    good = np.flatnonzero(np.isfinite(out))
    a = out[good]
    step = np.diff(a)
    wraps = (
        (np.abs(step) > math.pi) & (np.abs(a[:-1]) > math.pi / 2) & (np.abs(a[1:]) > math.pi / 2)
    )
    wraps &= np.sign(a[:-1]) != np.sign(a[1:])
    if wraps.any():
        turns = np.concatenate([[0.0], np.cumsum(np.where(wraps, -np.sign(step), 0.0))])
        out[good] = a + 2 * math.pi * turns
    return out


def _unwrap(angle: FloatArray) -> FloatArray:
    """Unwrap the finite samples only (np.unwrap spreads a NaN to everything after it)."""
    out = angle.copy()
    good = np.isfinite(angle)
    out[good] = np.unwrap(angle[good])
    return out


def _principal_displacement(x: FloatArray, y: FloatArray) -> FloatArray:
    """Project one marker's positions on the principal axis of its motion."""
    good = np.isfinite(x) & np.isfinite(y)
    if np.count_nonzero(good) < 2:
        return np.full(x.size, np.nan)
    xy = np.column_stack([x[good], y[good]])
    centre = xy.mean(axis=0)
    _, _, vt = np.linalg.svd(xy - centre, full_matrices=False)
    axis = vt[0]
    out = np.full(x.size, np.nan)
    out[good] = (xy - centre) @ axis
    return out
