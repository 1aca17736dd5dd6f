"""Read a marker track exported by another tool (Tracker, Kinovea, toeid's own --track-csv).

Accepted layouts, comma, semicolon or tab separated:

- time plus an angle column (``t,θ`` as Tracker writes it, ``angle_rad``, ``θ (deg)``);
- time plus two marker positions (``t,x1,y1,x2,y2``; Tracker's multi-track export with a
  ``#multi:`` line and a row of track names above ``t,x,y,x,y``);
- time plus one marker position: displacement along the principal axis of its motion, or
  its angle about a pivot given in the file's coordinates;
- toeid's ``--track-csv`` (``frame,t_s,x1_px,…,angle_rad|disp_px,bridged``).

Title rows above the header (Tracker writes the track name, e.g. ``mass A``) are skipped.
Units come from the header (``t (ms)``, ``θ (deg)``, ``x1_px``); a unit that has to be
guessed is announced as a warning. Pixel coordinates (a ``px`` unit) have y pointing down
and are flipped so that angles are counter-clockwise as seen, like toeid's own tracks;
other coordinates (Tracker's world units) are taken with y up.
"""

from __future__ import annotations

import csv
import logging
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from toeid.errors import DataError
from toeid.io.atomic import sha256_file

__all__ = ["TrackSeries", "read_track_csv"]

FloatArray = NDArray[np.float64]
AngleUnit = Literal["auto", "deg", "rad"]

log = logging.getLogger(__name__)

_UNIT = re.compile(r"[\(\[]\s*([^\)\]]*)\s*[\)\]]")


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
    source: dict[str, Any] = field(default_factory=dict)
    bridged: NDArray[np.bool_] | None = None


def _tokens(name: str) -> list[str]:
    core = _UNIT.sub(" ", name.lower())
    return [tok for tok in re.split(r"[\s_/\-.:]+", core) if tok]


def _unit(name: str) -> str:
    m = _UNIT.search(name)
    if m:
        return m.group(1).strip().lower()
    toks = re.split(r"[\s_/\-.:]+", name.lower())
    for tok in reversed(toks[1:]):
        if tok in ("s", "ms", "us", "deg", "degrees", "rad", "radians", "px", "m", "mm", "cm"):
            return tok
    return ""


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


def _number(cell: str, decimal_comma: bool) -> float:
    cell = cell.strip()
    if not cell:
        return math.nan
    if decimal_comma:
        cell = cell.replace(",", ".")
    try:
        value = float(cell)
    except ValueError:
        low = cell.lower()
        if low in ("nan", "na", "n/a", "-", "none", "null"):
            return math.nan
        raise
    if not abs(value) <= MAX_VALUE and not math.isnan(value):
        raise ValueError(f"'{cell[:40]}' is not a measurement (|value| > {MAX_VALUE:.0e})")
    return value


#: Lines at the top of a file searched for the header.
HEAD_LINES = 200


def _split(lines: list[str], delim: str, path: Path) -> list[list[str]]:
    if delim == " ":
        return [ln.split() for ln in lines]
    try:
        return [[c.strip() for c in row] for row in csv.reader(lines, delimiter=delim)]
    except csv.Error as err:
        raise DataError(
            f"{path}: not a readable CSV table ({err}); export the track as CSV"
        ) from err


def _kept(line: str) -> bool:
    return bool(line.strip()) and not line.lstrip().startswith("#")


class _Lines:
    """The file's lines: the first :data:`HEAD_LINES` kept ones at once, the rest on demand.

    Blank and ``#`` lines are not kept. Splitting and filtering a million lines in Python
    costs seconds; the fast parser gets the raw text below the header instead.
    """

    def __init__(self, text: str):
        self.text = text
        self.head: list[str] = []
        self.ends: list[int] = []  # offset just past each head line
        pos = 0
        while pos < len(text) and len(self.head) < HEAD_LINES:
            nl = text.find("\n", pos)
            stop = len(text) if nl < 0 else nl + 1
            line = text[pos:stop].rstrip("\r\n")
            if _kept(line):
                self.head.append(line)
                self.ends.append(stop)
            pos = stop

    def below(self, k: int) -> str:
        """The raw text after the k-th kept line (0-based)."""
        return self.text[self.ends[k] :]

    def after(self, k: int) -> list[str]:
        """Kept lines after the k-th kept line."""
        return [ln for ln in self.below(k).splitlines() if _kept(ln)]


def _read_rows(path: Path) -> tuple[list[list[str]], _Lines, str]:
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise DataError(
            f"{path}: cannot read the track file ({err.strerror}); check the path"
        ) from err
    if b"\x00" in raw[:4096]:
        raise DataError(f"{path}: not a text file; pass a CSV exported from Tracker or Kinovea")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    if "\r" in text:  # Windows and old Mac line ends
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    lines = _Lines(text)
    if not lines.head:
        raise DataError(f"{path}: the track file is empty")
    sample = "\n".join(lines.head[:20])
    n_lines = min(len(lines.head), 20)
    # Tab, then semicolon (which implies decimal commas), then comma.
    delim = next((d for d in ("\t", ";", ",") if sample.count(d) >= n_lines / 2), "")
    delim = delim or " "
    return _split(lines.head, delim, path), lines, delim


def _parse_fast(
    block: str, *, delim: str, decimal_comma: bool, width: int, used: list[int]
) -> FloatArray | None:
    """The data block parsed by pandas' C reader, or None when it is not plain numbers.

    None sends the caller to the row-by-row parser, which names the offending row.

    Args:
        block: Raw text below the header (blank and ``#`` lines included).
        delim: Cell delimiter (``" "``: any whitespace).
        decimal_comma: Cells use a decimal comma.
        width: Number of header cells.
        used: Columns to parse.

    Returns:
        (rows, width) values, NaN in unused columns; or None.
    """
    import io

    import pandas as pd

    if not any(_kept(ln) for ln in block[:100_000].splitlines()):
        return None
    na = ["", "nan", "NaN", "NAN", "na", "NA", "n/a", "N/A", "-", "none", "None", "null", "NULL"]
    try:
        frame = pd.read_csv(
            io.StringIO(block),
            sep=r"\s+" if delim == " " else delim,
            header=None,
            names=list(range(width)),
            usecols=used,
            decimal="," if decimal_comma else ".",
            na_values=na,
            keep_default_na=False,
            skipinitialspace=True,
            comment="#",
            skip_blank_lines=True,
            engine="c",
            dtype=float,
        )
    except (ValueError, pd.errors.ParserError):
        return None
    data = np.full((len(frame), width), np.nan)
    for k in used:
        data[:, k] = frame[k].to_numpy(dtype=float)
    if not np.all(np.isnan(data) | (np.abs(data) <= MAX_VALUE)):
        return None
    return data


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
    if not p.is_file():
        raise DataError(f"{p}: track file not found; check the path")
    rows, lines, delim = _read_rows(p)
    decimal_comma = delim == ";"

    def numeric(row: list[str]) -> bool:
        ok = bad = 0
        for c in row:
            try:
                if not math.isnan(_number(c, decimal_comma)):
                    ok += 1
            except ValueError:
                bad += 1
        return ok >= 2 and ok > bad

    # The header is the first non-numeric row naming a time column; title rows above it
    # (Tracker's track names) are skipped.
    i_header = next(
        (i for i, row in enumerate(rows) if not numeric(row) and "time" in [_role(c) for c in row]),
        None,
    )
    if i_header is None:
        first = next((row for row in rows if not numeric(row)), rows[0])
        raise DataError(
            f"{p}: no time column in header {first}; name it t, time, t_s or 'Time (ms)' "
            "(expected e.g. 't,x1,y1,x2,y2' or 't,θ')"
        )
    first_data = i_header + 1
    header = rows[i_header]
    roles = [_role(h) for h in header]
    # θr is the angle about Tracker's origin, not the joint: positions are better, if any.
    has_xy = "x" in roles and "y" in roles
    roles = [
        ("skip" if has_xy or "angle" in roles else "angle") if r == "polar" else r for r in roles
    ]
    warnings: list[str] = []
    width = len(header)
    table: list[list[float]] = []
    # This command's own --track-csv flags the frames it interpolated.
    i_bridged = next((k for k, h in enumerate(header) if h.strip().lower() == "bridged"), None)
    flags: list[bool] = []
    used = [k for k, r in enumerate(roles) if r not in (None, "skip")]
    fast = None
    if i_bridged is None:
        fast = _parse_fast(
            lines.below(i_header),
            delim=delim,
            decimal_comma=decimal_comma,
            width=width,
            used=used,
        )
    data_rows = [] if fast is not None else _split(lines.after(i_header), delim, p)
    for lineno, row in enumerate(data_rows, start=first_data + 1):
        cells = (row + [""] * width)[:width]
        if i_bridged is not None:
            flags.append(cells[i_bridged].strip().lower() in ("true", "1"))
        try:
            table.append(
                [
                    _number(c, decimal_comma) if roles[k] not in (None, "skip") else math.nan
                    for k, c in enumerate(cells)
                ]
            )
        except ValueError as err:
            raise DataError(
                f"{p}: row {lineno} holds a non-numeric or out-of-range cell ({err}); export "
                "plain numbers (times in seconds or milliseconds, not timecodes)"
            ) from err
    if fast is None and not table:
        raise DataError(
            f"{p}: no data rows below the header {header}; export the track with its values"
        )
    data = fast if fast is not None else np.array(table, dtype=float)
    bridged = np.array(flags, dtype=bool) if i_bridged is not None else None
    i_time = roles.index("time")
    t_unit = _unit(header[i_time])
    scale = {"ms": 1e-3, "us": 1e-6, "µs": 1e-6, "s": 1.0, "sec": 1.0, "": 1.0}.get(t_unit)
    if scale is None:
        raise DataError(f"{p}: time unit '{t_unit}' not understood; use s or ms")
    t = data[:, i_time] * scale
    keep = np.isfinite(t)
    data, t = data[keep], t[keep]
    if bridged is not None:
        bridged = bridged[keep]
    steps = np.diff(t)
    if not t_unit and steps.size and float(np.median(steps)) >= 0.5:
        # No camera films a vibration at 2 frames/s: these are milliseconds (Kinovea).
        t, t_unit = t * 1e-3, "ms"
        warnings.append(
            f"time column '{header[i_time]}' has no unit and steps of "
            f"{float(np.median(steps)):.4g}; read as milliseconds, put the unit in the header "
            "(e.g. 'Time (ms)') if that is wrong"
        )
    if t.size < 20:
        raise DataError(f"{p}: only {t.size} rows with a time; a free decay needs at least 20")
    if np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0))
        raise DataError(f"{p}: time does not increase at row {i + 2} ({t[i]:.6g} → {t[i + 1]:.6g})")

    xs = [i for i, r in enumerate(roles) if r == "x"]
    ys = [i for i, r in enumerate(roles) if r == "y"]
    pairs = list(zip(xs, ys, strict=False))
    pos_unit = _unit(header[xs[0]]) if xs else ""
    pixels = "px" in pos_unit or any("px" in h.lower() for h in header)
    flip = -1.0 if pixels else 1.0
    positions = None
    if pairs:
        positions = np.stack([np.column_stack([data[:, a], data[:, b]]) for a, b in pairs], axis=1)
    source: dict[str, Any] = {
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
        unit = _unit(header[col])
        values = data[:, col]
        if not np.any(np.isfinite(values)):
            raise DataError(
                f"{p}: the angle column '{header[col]}' holds no numbers (header {header}); "
                "check the delimiter and that every column has a name"
            )
        if unit in ("deg", "degrees", "°") or "°" in header[col] or "deg" in header[col].lower():
            chosen = "deg"
        elif unit in ("rad", "radians") or "rad" in header[col].lower():
            chosen = "rad"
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
        signal = np.radians(values) if chosen == "deg" else values.copy()
        quantity = "angle"
        source.update(signal=f"angle column '{header[col]}'", angle_unit=chosen)
    elif len(pairs) >= 2:
        (x1, y1), (x2, y2) = positions[:, 0].T, positions[:, 1].T  # type: ignore[index]
        signal = _unwrap(np.arctan2(flip * (y2 - y1), x2 - x1))
        quantity = "angle"
        source.update(signal="marker-line angle atan2(Δy, Δx)", y_axis="down" if pixels else "up")
    elif len(pairs) == 1:
        x, y = positions[:, 0].T  # type: ignore[index]
        if pivot is not None:
            signal = _unwrap(np.arctan2(flip * (y - pivot[1]), x - pivot[0]))
            quantity = "angle"
            source.update(signal=f"angle about pivot {pivot}", y_axis="down" if pixels else "up")
        else:
            signal = _principal_displacement(x, y)
            quantity = "displacement"
            source.update(signal="displacement along the principal axis", unit=pos_unit or "?")
    elif "displacement" in roles:
        signal = data[:, roles.index("displacement")].copy()
        quantity = "displacement"
        source.update(signal=f"displacement column '{header[roles.index('displacement')]}'")
    else:
        raise DataError(
            f"{p}: no angle column and no marker positions in header {header}; expected "
            "'t,θ', 't,x,y' (one marker) or 't,x1,y1,x2,y2' (two markers)"
        )
    if not np.any(np.isfinite(signal)):
        raise DataError(f"{p}: the signal columns are empty")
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
