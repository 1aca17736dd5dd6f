"""Fuzzing the track CSV reader: a clean ToeidError or a valid series, never anything else.

Random headers, delimiters, decimal commas, junk cells, huge, NaN and infinite values,
blank and comment lines, empty files. The property: ``read_track_csv`` either raises a
:class:`ToeidError` or returns a series with finite, strictly increasing times, at least
20 rows, a signal of the same length holding no infinity, within a time bound.
CI runs a fixed seed and a small budget (tests/conftest.py); ``HYPOTHESIS_PROFILE=long``
explores further.
"""

from __future__ import annotations

import math

import numpy as np
from fuzzing import clean_or_valid
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from toeid.vibration import read_track_csv

NAMES = [
    "t",
    "time",
    "t_s",
    "Time (ms)",
    "t (s)",
    "θ",
    "θ (deg)",
    "angle_rad",
    "x",
    "y",
    "x1",
    "y1",
    "x2",
    "y2",
    "x (px)",
    "Y (m)",
    "disp_px",
    "frame",
    "bridged",
    "θr",
    "vx",
    "",
    "mass A",
    "#multi:",
]
JUNK = ["", "nan", "NaN", "-", "abc", "1,5", "1.2.3", "0:00:01", "inf", "-inf", "1e400", "1e300"]

cells = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(min_value=-1e3, max_value=1e3).map(lambda v: f"{v:.6g}"),
    st.integers(min_value=-(10**20), max_value=10**20).map(str),
    st.sampled_from(JUNK),
    st.text(alphabet="0123456789.,;-eE+ \tabc\"'", max_size=8),
)


@st.composite
def track_files(draw: st.DrawFn) -> str:
    delim = draw(st.sampled_from([",", ";", "\t", " ", "|"]))
    width = draw(st.integers(min_value=1, max_value=6))
    header = draw(st.lists(st.sampled_from(NAMES), min_size=width, max_size=width))
    lines: list[str] = []
    if draw(st.booleans()):
        lines.append(draw(st.sampled_from(["mass A", "# comment", "", "#multi:"])))
    if draw(st.booleans()):
        lines.append(delim.join(header))
    n = draw(st.integers(min_value=0, max_value=60))
    regular = draw(st.booleans())
    step = draw(st.sampled_from([1 / 240, 1 / 30, 4.0, 1e-9, 1e6]))
    for i in range(n):
        if regular:
            row = [f"{i * step:.9g}"] + [
                f"{math.sin(0.3 * i + k):.5f}".replace(".", "," if delim == ";" else ".")
                for k in range(width - 1)
            ]
            if draw(st.integers(min_value=0, max_value=9)) == 0:
                row[draw(st.integers(min_value=0, max_value=width - 1))] = draw(cells)
        else:
            row = draw(st.lists(cells, min_size=0, max_size=width + 1))
        lines.append(delim.join(row))
    return "\n".join(lines) + draw(st.sampled_from(["", "\n", "\r\n"]))


def _check(path) -> None:
    series = clean_or_valid(lambda: read_track_csv(path))
    if series is not None:
        t = series.t
        assert t.ndim == 1 and t.size >= 20
        assert np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)
        assert series.signal.shape == t.shape
        assert not np.any(np.isinf(series.signal))
        assert np.any(np.isfinite(series.signal))
        assert series.quantity in ("angle", "displacement")


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(text=track_files())
def test_track_reader_gives_a_clean_error_or_a_valid_series(tmp_path, text):
    path = tmp_path / "track.csv"
    path.write_text(text, encoding="utf-8")
    _check(path)


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=400))
def test_track_reader_survives_arbitrary_bytes(tmp_path, data):
    path = tmp_path / "track.csv"
    path.write_bytes(data)
    _check(path)


def test_empty_file_is_a_clean_error(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_text("")
    _check(path)
