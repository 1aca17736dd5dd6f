"""The one table reader: random layouts read back to the same values in SI, and its quirks.

The properties write a random numeric table in a random layout (delimiter, decimal comma,
byte-order mark, preamble, header or none, unit spelling, line ends, trailing empty
columns) and read it back with :func:`toeid.io.read_table`; the values must come back
exactly, scaled to SI by the unit the header names.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from toeid.errors import DataError
from toeid.io import read_table
from toeid.io.columns import UNITS, parse_unit, split_name

FUZZ = settings(suppress_health_check=[HealthCheck.function_scoped_fixture])

# (spelling, quantity, factor to SI): what a bench, tracker or spreadsheet writes.
SPELLINGS = [
    ("s", "time", 1.0),
    ("sec", "time", 1.0),
    ("ms", "time", 1e-3),
    ("us", "time", 1e-6),
    ("µs", "time", 1e-6),
    ("rad", "angle", 1.0),
    ("deg", "angle", math.pi / 180),
    ("°", "angle", math.pi / 180),
    ("degrees", "angle", math.pi / 180),
    ("rad/s", "angular_velocity", 1.0),
    ("deg/s", "angular_velocity", math.pi / 180),
    ("rpm", "angular_velocity", math.pi / 30),
    ("A", "current", 1.0),
    ("mA", "current", 1e-3),
    ("Nm", "torque", 1.0),
    ("N·m", "torque", 1.0),
    ("mNm", "torque", 1e-3),
    ("m", "length", 1.0),
    ("mm", "length", 1e-3),
    ("cm", "length", 1e-2),
]
STYLES = ["{b} [{u}]", "{b} ({u})", "{b}_{u}", "{b}/{u}", "{b} / {u}", "{b}-{u}"]
BASES = ["alpha", "beta", "gamma", "delta", "theta_dot", "motor current"]
PREAMBLES = ["Logger_v2.3", "# exported 2024-03-01", "Device=bench-7", "rate:500Hz", "#"]


@st.composite
def named_column(draw: st.DrawFn, base: str) -> tuple[str, str, float]:
    """A header cell for ``base`` with a random unit in a random spelling and case."""
    unit, quantity, scale = draw(st.sampled_from(SPELLINGS))
    style = draw(st.sampled_from(STYLES))
    if draw(st.booleans()):
        base, unit = base.upper(), unit.upper()
    return style.format(b=base, u=unit), quantity, scale


@st.composite
def laid_out_tables(draw: st.DrawFn) -> dict:
    """A numeric table, its header cells, and the text of one random layout of it."""
    width = draw(st.integers(2, 5))
    rows = draw(st.integers(3, 25))
    values = np.array(
        draw(
            st.lists(
                st.floats(-1e6, 1e6, allow_nan=False, allow_subnormal=False),
                min_size=width * rows,
                max_size=width * rows,
            )
        )
    ).reshape(rows, width)
    sep = draw(st.sampled_from([",", ";", "\t", " "]))
    comma = sep in (";", "\t") and draw(st.booleans())
    header = draw(st.booleans())
    bases = draw(st.permutations(BASES))[:width]
    columns = [draw(named_column(b)) for b in bases]
    joiner = "   " if sep == " " else sep  # names with spaces, space-aligned columns
    lines = [draw(st.sampled_from(PREAMBLES)) for _ in range(draw(st.integers(0, 3)))]
    trailing = sep != " " and draw(st.booleans())
    if header:
        lines.append(joiner.join(c[0] for c in columns) + (sep * 2 if trailing else ""))
    for row in values:
        cells = [repr(float(v)) for v in row]
        if comma:
            cells = [c.replace(".", ",") for c in cells]
        lines.append(joiner.join(cells) + (sep * 2 if trailing else ""))
    newline = draw(st.sampled_from(["\n", "\r\n"]))
    text = newline.join(lines) + draw(st.sampled_from(["", newline]))
    encoding = draw(st.sampled_from(["utf-8", "utf-8-sig", "utf-16"]))
    return {
        "values": values,
        "columns": columns,
        "bases": bases,
        "header": header,
        "sep": sep,
        "comma": comma,
        "raw": text.encode(encoding),
        "preamble": len(lines) - rows - int(header),
    }


@FUZZ
@given(case=laid_out_tables())
def test_a_table_in_any_layout_reads_back_to_the_same_values_in_si(tmp_path: Path, case) -> None:
    path = tmp_path / "table.csv"
    path.write_bytes(case["raw"])
    table = read_table(path)
    values = case["values"]
    assert len(table) == values.shape[0]
    assert len(table.names) == values.shape[1]
    assert table.header == case["header"]
    assert table.layout.decimal == ("," if case["comma"] else ".")
    assert table.layout.sep == case["sep"]
    first = case["preamble"] + int(case["header"]) + 1
    assert list(table.data_lines) == list(range(first, first + values.shape[0]))
    for k, ((name, quantity, scale), base) in enumerate(
        zip(case["columns"], case["bases"], strict=True)
    ):
        if not case["header"]:
            np.testing.assert_array_equal(table.numbers(k), values[:, k])
            continue
        assert table.names[k] == name
        hit = table.find((base.replace(" ", "_"),), (quantity,))
        assert hit is not None and hit[0] == k, name
        np.testing.assert_allclose(table.si(k, hit[1]), values[:, k] * scale, rtol=1e-15, atol=0)


@FUZZ
@given(case=laid_out_tables(), data=st.data())
def test_a_bad_cell_is_named_by_column_file_line_and_data_row(tmp_path: Path, case, data) -> None:
    values = case["values"]
    # Without a header a first row holding text reads as the header: a bad cell there
    # cannot be told from a column name.
    row = data.draw(st.integers(0 if case["header"] else 1, values.shape[0] - 1))
    col = data.draw(st.integers(0, values.shape[1] - 1))
    text = case["raw"].decode(
        "utf-16" if case["raw"][:2] in (b"\xff\xfe", b"\xfe\xff") else "utf-8-sig"
    )
    lines = text.split("\r\n" if "\r\n" in text else "\n")
    at = case["preamble"] + int(case["header"]) + row
    joiner = "   " if case["sep"] == " " else case["sep"]
    cells = lines[at].split(joiner)
    cells[col] = "twelve"
    lines[at] = joiner.join(cells)
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines), encoding="utf-8")
    table = read_table(path)
    label = case["columns"][col][0] if case["header"] else f"#{col}"
    with pytest.raises(DataError) as info:
        table.numbers(col)
    message = str(info.value)
    assert message.startswith(f"{path}: column {label!r}, line {at + 1} (data row {row + 1})")
    assert "'twelve' is not a number" in message and "\n" not in message


@given(
    base=st.sampled_from(BASES),
    spelling=st.sampled_from(sorted(UNITS)),
    style=st.sampled_from(STYLES),
)
def test_every_unit_spelling_is_split_off_in_every_style(base, spelling, style) -> None:
    col = split_name(style.format(b=base, u=spelling))
    assert col.base == base.replace(" ", "_")
    assert col.unit == UNITS[spelling]


def test_one_unit_table_scales_to_si() -> None:
    assert parse_unit("mA").scale == pytest.approx(1e-3)
    assert parse_unit("N m").symbol == "N·m"
    assert parse_unit("RPM").scale == pytest.approx(2 * math.pi / 60)
    assert parse_unit("counts").scale is None  # needs the counts per revolution
    assert parse_unit("kA") is None
    assert split_name("Current (kA)").unit_text == "kA"
    assert split_name("t/ms").base == "t" and split_name("t/ms").unit.symbol == "ms"


# Quirks of the readers the layer replaced, kept as regressions.


def test_blank_and_comment_lines_among_the_data_keep_file_line_numbers(tmp_path: Path) -> None:
    path = tmp_path / "gaps.csv"
    path.write_text("t_s,angle_deg\n0,1\n\n# pause\n0.1,2\n0.2,x\n", encoding="utf-8")
    table = read_table(path)
    assert list(table.data_lines) == [2, 5, 6]
    with pytest.raises(DataError, match=r"column 'angle_deg', line 6 \(data row 3\): 'x'"):
        table.numbers(1)


def test_a_row_wider_than_the_rest_is_refused_with_its_line(tmp_path: Path) -> None:
    rows = ["t,a,b", *(f"{k},{k},{k}" for k in range(500)), "1,2,3,4,5"]
    path = tmp_path / "wide.csv"
    path.write_text("\n".join(rows), encoding="utf-8")
    with pytest.raises(
        DataError, match=r"wide.csv: not a readable comma-separated table \(line 502"
    ):
        read_table(path)


def test_a_mid_line_hash_is_a_cell_not_a_comment(tmp_path: Path) -> None:
    path = tmp_path / "hash.csv"
    path.write_text("t,label\n0,#3\n1,ok\n", encoding="utf-8")
    assert list(read_table(path).text(1)) == ["#3", "ok"]


def test_missing_cells_are_nan_and_text_columns_stay_text(tmp_path: Path) -> None:
    path = tmp_path / "mixed.csv"
    path.write_text("t_s;x [mm];state\n0,5;NaN;OK\n1,5;-;\n2,5;3,25;done\n", encoding="utf-8")
    table = read_table(path)
    np.testing.assert_array_equal(table.numbers(0), [0.5, 1.5, 2.5])
    np.testing.assert_array_equal(table.si_columns(["x_m"])[:, 0], [np.nan, np.nan, 3.25 * 1e-3])
    assert list(table.text(2)) == ["OK", "", "done"]


def test_two_columns_for_one_quantity_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "twice.csv"
    path.write_text("t_s,r_knee_rad,r_knee [deg]\n0,1,57\n1,1,57\n", encoding="utf-8")
    with pytest.raises(DataError, match=r"'r_knee_rad' and 'r_knee \[deg\]' name the same thing"):
        read_table(path).lookup("r_knee_rad")


def test_an_unknown_bracketed_unit_is_named_not_guessed(tmp_path: Path) -> None:
    path = tmp_path / "ka.csv"
    path.write_text("t_s,r_knee (kA)\n0,1\n1,1\n", encoding="utf-8")
    with pytest.raises(DataError, match=r"column 'r_knee \(kA\)': 'kA' is not a unit toeid knows"):
        read_table(path).find(("r_knee",), ("current",))


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        (b"", "the file is empty"),
        (b"\n\n# only comments\n", "the file is empty"),
        (b"\x00\x01\x02binary", "not a text file"),
        (b"time,angle,current\n", "no data rows"),
    ],
)
def test_files_that_are_no_table_are_refused_in_one_line(tmp_path: Path, raw, message) -> None:
    path = tmp_path / "x.csv"
    path.write_bytes(raw)
    with pytest.raises(DataError, match=message) as info:
        read_table(path)
    assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)


def test_a_row_with_more_fields_than_the_header_is_refused_with_its_line(tmp_path: Path) -> None:
    path = tmp_path / "extra.csv"
    path.write_text("t,x\n0,1\n1,2,7\n2,3\n", encoding="utf-8")
    with pytest.raises(DataError, match=r"extra.csv: line 3 has more fields than the header's 2"):
        read_table(path)
    path.write_text("t\tx\n0\t1\t\n1\t2\t\n", encoding="utf-8")  # trailing tabs are no field
    assert read_table(path).names == ("t", "x")


def test_a_short_semicolon_file_with_decimal_commas_and_a_title_line(tmp_path: Path) -> None:
    # Found by the long Hypothesis profile: "0,0;0,0" splits into more fields at ","
    # than at ";", and a title line kept ";" under the old 80 % rule.
    path = tmp_path / "short.csv"
    path.write_text("Logger_v2.3\n0,5;1,0\n1,5;2,0\n2,5;3,0\n", encoding="utf-8")
    table = read_table(path)
    assert (table.layout.sep, table.layout.decimal, table.header) == (";", ",", False)
    np.testing.assert_array_equal(table.numbers(0), [0.5, 1.5, 2.5])


def test_a_preamble_as_long_as_the_data_does_not_hide_the_delimiter(tmp_path: Path) -> None:
    # Found by the long Hypothesis profile: three title lines above three data lines.
    path = tmp_path / "titled.csv"
    path.write_text(
        "Logger_v2.3\nLogger_v2.3\nLogger_v2.3\n0.5,1\n1.5,2\n2.5,3\n", encoding="utf-8"
    )
    table = read_table(path)
    assert (table.layout.sep, table.header, table.layout.skipped) == (",", False, 3)
    np.testing.assert_array_equal(table.numbers(0), [0.5, 1.5, 2.5])


def test_a_units_row_under_the_names_gives_each_name_its_unit(tmp_path: Path) -> None:
    """Loggers write names, then units, then data: the units row is no header of its own."""
    path = tmp_path / "daq.csv"
    path.write_text("Time,Angle,Current\nms,deg,mA\n0,10,-9140\n2,10.5,-9000\n4,11,-8800\n")
    table = read_table(path)
    assert table.names == ("Time (ms)", "Angle (deg)", "Current (mA)")
    assert table.notes == ("daq.csv: read line 2 as the units of the names above it",)
    assert table.numbers(0).tolist() == [0.0, 2.0, 4.0]
    # a line of names above names is left alone: the nearest is the header
    other = tmp_path / "titled.csv"
    other.write_text("Trial,Knee,Bench\nTime,Angle,Current\n0,10,-9\n2,10.5,-9\n4,11,-8\n")
    assert read_table(other).names == ("Time", "Angle", "Current")
