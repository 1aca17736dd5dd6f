"""Log layouts real loggers write: delimiters, decimal commas, preambles, numeric headers."""

import numpy as np
import pytest

from toeid.bench import ColumnSpec, read_bench_log
from toeid.errors import DataError
from toeid.io import read_table

T = 0.002 * np.arange(40)
Q = np.sin(3.0 * T)
CUR = 1.0 + np.cos(3.0 * T)


def _rows(fmt, sep=","):
    return [sep.join(fmt % v for v in row) for row in zip(T, Q, CUR, strict=True)]


def _check(trial):
    np.testing.assert_allclose(trial.t, T, atol=1e-9)
    np.testing.assert_allclose(trial.angle, Q, atol=1e-6)
    np.testing.assert_allclose(trial.current, CUR, atol=1e-6)


def test_semicolons_with_decimal_commas_and_spaces_in_names(tmp_path):
    lines = ["Zeit [s];Winkel [rad];Strom [A]"] + [r.replace(".", ",") for r in _rows("%.7f", ";")]
    path = tmp_path / "excel.csv"
    path.write_text("\n".join(lines))
    (trial,) = read_bench_log(path)
    _check(trial)
    assert any("decimal commas" in w for w in trial.warnings)


def test_metadata_lines_before_the_column_names_are_skipped_and_reported(tmp_path):
    lines = ["Logger v2.3, date 2024-03-01, rate 500 Hz", "Operator;A. B.", ""]
    lines += ["time,angle,current", *_rows("%.7f")]
    path = tmp_path / "meta.csv"
    path.write_text("\n".join(lines))
    (trial,) = read_bench_log(path)
    _check(trial)
    assert any("skipped 2 line(s) before the column names" in w for w in trial.warnings)
    bad = [*lines[:10], "0.5,oops,1", *lines[10:]]
    path.write_text("\n".join(bad))
    with pytest.raises(
        DataError, match=r"column 'angle', line 11 \(data row 7\): 'oops' is not a number"
    ):
        read_bench_log(path)


def test_tabs_trailing_empty_columns_bom_and_crlf(tmp_path):
    tab = tmp_path / "tab.tsv"
    tab.write_text("\n".join(["time\tangle\tcurrent", *_rows("%.7f", "\t")]))
    _check(read_bench_log(tab)[0])
    trailing = tmp_path / "trailing.csv"
    text = "\r\n".join(r + ",," for r in ["time,angle,current", *_rows("%.7f")])
    trailing.write_bytes(b"\xef\xbb\xbf" + text.encode())
    table = read_table(trailing)
    assert list(table.names) == ["time", "angle", "current"]
    _check(read_bench_log(trailing)[0])


def test_headerless_numeric_first_line_is_data_and_column_number_header_is_not(tmp_path):
    spec = ColumnSpec(time=0, angle=1, current=2)
    plain = tmp_path / "plain.csv"
    plain.write_text("\n".join(_rows("%.7f")))
    table = read_table(plain)
    assert not table.header and len(table) == T.size
    _check(read_bench_log(plain, spec)[0])
    numbered = tmp_path / "numbered.csv"
    numbered.write_text("\n".join(["0,1,2", *_rows("%.7f")]))
    table = read_table(numbered)
    assert table.header and len(table) == T.size
    _check(read_bench_log(numbered, spec)[0])


def test_header_with_numeric_names_and_a_text_status_column(tmp_path):
    lines = ["time,1,current,state"] + [r + ",OK" for r in _rows("%.7f")]
    path = tmp_path / "status.csv"
    path.write_text("\n".join(lines))
    table = read_table(path)
    assert table.header and list(table.names) == ["time", "1", "current", "state"]
    _check(read_bench_log(path, ColumnSpec(angle="1"))[0])


def test_space_aligned_columns_with_spaces_in_their_names(tmp_path):
    lines = ["Time (s)      Angle (rad)    Current (A)"]
    lines += [f"{a:<14.7f}{b:<15.7f}{c:.7f}" for a, b, c in zip(T, Q, CUR, strict=True)]
    path = tmp_path / "aligned.txt"
    path.write_text("\n".join(lines))
    table = read_table(path)
    assert list(table.names) == ["Time (s)", "Angle (rad)", "Current (A)"]
    (trial,) = read_bench_log(path)
    _check(trial)
    assert trial.columns["time"] == "Time (s) [s]"


def test_utf16_log_with_slash_units_and_a_header_in_any_case(tmp_path):
    lines = ["T/MS\tAngle/Deg\tCURRENT/MA"]
    lines += [
        f"{a * 1e3:.6f}\t{np.degrees(b):.9f}\t{c * 1e3:.6f}"
        for a, b, c in zip(T, Q, CUR, strict=True)
    ]
    path = tmp_path / "u16.tsv"
    path.write_bytes("\r\n".join(lines).encode("utf-16"))
    (trial,) = read_bench_log(path)
    _check(trial)
    assert trial.columns["time"] == "T/MS [ms]" and trial.columns["current"] == "CURRENT/MA [mA]"


def test_an_unknown_unit_in_a_used_column_is_refused_not_read_as_amperes(tmp_path):
    lines = ["time (s),angle (rad),current (kA)", *_rows("%.7f")]
    path = tmp_path / "ka.csv"
    path.write_text("\n".join(lines))
    with pytest.raises(DataError, match=r"column 'current \(kA\)': 'kA' is not a unit"):
        read_bench_log(path)
    # An option that sets the unit wins over the name.
    _check(read_bench_log(path, ColumnSpec(current_unit="A"))[0])


def test_a_missing_first_time_cell_drops_that_row_only(tmp_path):
    # Found by the long fuzzing profile: a number column with a gap is parsed as floats
    # (NaN in the gap), which the clock-time check must not take for text.
    lines = ["time,angle,current", *_rows("%.7f")]
    lines[1] = "," + lines[1].split(",", 1)[1]
    path = tmp_path / "gap.csv"
    path.write_text("\n".join(lines))
    (trial,) = read_bench_log(path)
    np.testing.assert_allclose(trial.t, T[1:], atol=1e-9)
    assert any("dropped 1 of 40 rows" in w for w in trial.warnings)


def test_huge_cells_in_a_headerless_log_give_the_column_listing_not_an_overflow(tmp_path):
    # Found by the long fuzzing profile (the old reader overflowed too): ±1e308 in a
    # column whose span the "which columns change" listing measures.
    path = tmp_path / "huge.csv"
    path.write_text(",,,1e308\n0,0,0.17,-1e308\n1,0.0018,0.175,-8.95\n2,0.0038,0.173,-8.9\n")
    with np.errstate(all="raise"), pytest.raises(DataError, match=r"columns that change: 3"):
        read_bench_log(path)
