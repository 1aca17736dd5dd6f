"""Reading a delimited bench log as text: delimiter, decimal mark, preamble and header.

Loggers write what they like: comma, semicolon, tab or space separated; decimal commas
from European spreadsheets (``0,002;1,57``); a few lines of metadata before the column
names; trailing empty columns; a byte-order mark. The layout is sniffed from the first
lines: the delimiter is the one that splits the data lines into the same number (> 1)
of fields; the data lines have numbers in the same fields (text columns such as a
status word may sit beside them); the line just before the first data line is the
header when it has as many fields and text where the data has numbers; anything above
is preamble, skipped and reported.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from toeid.errors import DataError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["LogTable", "read_table"]

SNIFF_LINES = 400
# Tried in this order; the first that splits the data lines consistently wins, so a
# semicolon file with decimal commas is not taken for a comma file.
_SEPARATORS = ("\t", ";", ",", " ")
_DECIMAL_COMMA = re.compile(r"^[+-]?\d*,\d+(?:[eE][+-]?\d+)?$")


@dataclass(frozen=True)
class LogTable:
    """A log's cells as text, with how its layout was read.

    Attributes:
        frame: The cells as strings, one column per field (columns named by the header,
            or 0, 1, … without one).
        header: Whether the file has a row of column names.
        sep: Field delimiter (``" "`` means any run of whitespace).
        decimal: Decimal mark of the numbers, ``.`` or ``,``.
        data_lines: 1-based file line of each data row, for error messages.
        notes: What was skipped or assumed while reading.
    """

    frame: pd.DataFrame
    header: bool
    sep: str
    decimal: str
    data_lines: tuple[int, ...]
    notes: tuple[str, ...] = field(default=())

    def line_of(self, row: int) -> int:
        """File line (1-based) of data row ``row`` (0-based)."""
        return self.data_lines[row] if 0 <= row < len(self.data_lines) else row + 1


def _split(line: str, sep: str) -> list[str]:
    text = line.strip("\r\n")
    if sep == " ":
        return text.split()
    return [c.strip() for c in text.split(sep)]


def _is_number(cell: str, decimal: str) -> bool:
    text = cell.strip()
    if decimal == ",":
        text = text.replace(",", ".")
    try:
        float(text)
    except ValueError:
        return False
    return True


def _numeric_share(cells: list[str], decimal: str) -> float:
    filled = [c for c in cells if c.strip()]
    return sum(_is_number(c, decimal) for c in filled) / len(filled) if filled else 0.0


def _pattern(cells: list[str], decimal: str) -> tuple[int, ...]:
    """Per field: 1 a number, 0 text, -1 empty."""
    return tuple(-1 if not c.strip() else int(_is_number(c, decimal)) for c in cells)


def _matches(line: tuple[int, ...], data: tuple[int, ...]) -> bool:
    """A line of the data's layout: numbers where the data has numbers (or empty)."""
    if len(line) != len(data) or not any(v == 1 for v in line):
        return False
    return all(v != 0 for v, d in zip(line, data, strict=True) if d == 1)


def _column_numbers(cells: list[str]) -> bool:
    """A header of column numbers, ``0,1,2,…`` or ``1,2,3,…``."""
    filled = [c.strip() for c in cells if c.strip()]
    if len(filled) < 3 or not all(c.isdigit() for c in filled):
        return False
    values = [int(c) for c in filled]
    return values in (list(range(len(values))), list(range(1, len(values) + 1)))


def _layout(lines: list[tuple[int, str]]) -> tuple[str, int]:
    """Delimiter and field count of the data lines (the tail of the sniffed lines)."""
    tail = lines[len(lines) // 2 :] or lines
    best: tuple[str, int] | None = None
    for sep in _SEPARATORS:
        counts = Counter(len(_split(text, sep)) for _, text in tail)
        width, hits = counts.most_common(1)[0]
        if width > 1 and hits >= 0.8 * len(tail):
            return sep, width
        if width > 1 and (best is None or width > best[1]):
            best = (sep, width)
    return best or (",", 1)


def read_table(path: Path) -> LogTable:
    """Read a delimited log's cells as text, finding its layout.

    Args:
        path: The log file.

    Returns:
        The cells and how they were read.

    Raises:
        DataError: Unreadable, empty, or no line of numbers.
    """
    import pandas as pd

    try:
        with path.open("r", encoding="utf-8-sig", errors="replace") as fh:
            head = [line for _, line in zip(range(SNIFF_LINES), fh, strict=False)]
    except OSError as err:
        raise DataError(f"{path}: cannot read ({err.strerror}); check the path") from err
    lines = [
        (k, text)
        for k, text in enumerate(head)
        if text.strip() and not text.lstrip().startswith("#")
    ]
    if not lines:
        raise DataError(f"{path}: the file is empty; pass a bench log with data rows")
    sep, width = _layout(lines)
    tail_cells = [c for _, text in lines[len(lines) // 2 :] for c in _split(text, sep)]
    decimal = "." if sep == "," else _decimal_mark(tail_cells)

    # Which fields hold numbers in the data lines (the majority of the sniffed tail);
    # the first line with numbers there starts the data, a line above it with text
    # there is the header. Empty cells (missing values) match either.
    patterns = [_pattern(_split(text, sep), decimal) for _, text in lines]
    tail = [p for p in patterns[len(patterns) // 2 :] if len(p) == width]
    data_pattern = Counter(tail).most_common(1)[0][0] if tail else None
    start = None
    if data_pattern is not None and any(v == 1 for v in data_pattern):
        for pos, pat in enumerate(patterns):
            if _matches(pat, data_pattern):
                start = pos
                break
    if start is None:
        raise DataError(
            f"{path}: no line of numbers in the first {len(head)} lines (delimiter "
            f"{_sep_name(sep)}); is it a bench log?"
        )
    header_pos: int | None = None
    if start > 0 and len(patterns[start - 1]) == width:
        above = patterns[start - 1]
        if any(d == 1 and a == 0 for a, d in zip(above, data_pattern or (), strict=True)):
            header_pos = start - 1
    names: list[str] | None = None
    if header_pos is None and start > 0 and sep == " ":
        # Space-aligned columns whose names hold spaces ("Time (s)   Current (A)").
        spaced = [c for c in re.split(r"\s{2,}|\t", lines[start - 1][1].strip()) if c]
        if len(spaced) == width and _numeric_share(spaced, decimal) < 0.5:
            header_pos, names = start - 1, spaced
    first_cells = _split(lines[start][1], sep)
    if header_pos is None and start + 1 < len(lines) and _column_numbers(first_cells):
        header_pos, start = start, start + 1

    notes: list[str] = []
    top = lines[header_pos if header_pos is not None else start][0]
    skipped = sum(1 for k, _ in lines if k < top)
    if skipped:
        notes.append(
            f"{path.name}: skipped {skipped} line(s) before the "
            + ("column names" if header_pos is not None else "data")
            + f" (from line 1: {lines[0][1].strip()[:40]!r})"
        )
    if decimal == ",":
        notes.append(f"{path.name}: read decimal commas ({_sep_name(sep)}-separated)")
    try:
        frame = pd.read_csv(
            path,
            sep=r"\s+" if sep == " " else sep,
            header=0 if header_pos is not None and names is None else None,
            skiprows=top + (1 if names is not None else 0),
            comment="#",
            skipinitialspace=True,
            dtype=str,
            keep_default_na=False,
            encoding="utf-8-sig",
            encoding_errors="replace",
            skip_blank_lines=True,
        )
    except (pd.errors.ParserError, UnicodeDecodeError, ValueError) as err:
        reason = " ".join(str(err).split())[:120]
        raise DataError(
            f"{path}: not a readable delimited table ({reason}); every row needs the header's "
            "number of columns"
        ) from err
    if names is not None and len(frame.columns) == len(names):
        frame.columns = names
    frame = _drop_empty_trailing(frame)
    data_lines = _data_lines(path, top + (1 if header_pos is not None else 0), len(frame))
    return LogTable(
        frame=frame,
        header=header_pos is not None,
        sep=sep,
        decimal=decimal,
        data_lines=data_lines,
        notes=tuple(notes),
    )


def _decimal_mark(cells: list[str]) -> str:
    commas = sum(1 for c in cells if _DECIMAL_COMMA.match(c.strip()))
    dots = sum(1 for c in cells if "." in c and _is_number(c, "."))
    return "," if commas > dots else "."


def _sep_name(sep: str) -> str:
    return {"\t": "tab", ";": "semicolon", ",": "comma", " ": "whitespace"}[sep]


def _drop_empty_trailing(frame: pd.DataFrame) -> pd.DataFrame:
    """Drop trailing columns that are empty in every row (``1,2,3,,`` logs)."""
    keep = len(frame.columns)
    while keep > 1:
        col = frame.iloc[:, keep - 1]
        name = str(frame.columns[keep - 1])
        if col.astype(str).str.strip().ne("").any() or not (
            name.startswith("Unnamed:") or isinstance(frame.columns[keep - 1], int)
        ):
            break
        keep -= 1
    return frame.iloc[:, :keep]


def _data_lines(path: Path, first: int, n_rows: int) -> tuple[int, ...]:
    """1-based line numbers of the data rows pandas read (blank and # lines skipped)."""
    out: list[int] = []
    with path.open("r", encoding="utf-8-sig", errors="replace") as fh:
        for k, text in enumerate(fh):
            if k < first or not text.strip() or text.lstrip().startswith("#"):
                continue
            out.append(k + 1)
            if len(out) >= n_rows:
                break
    return tuple(out)
