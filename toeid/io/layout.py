"""How a delimited text table is laid out: encoding, delimiter, decimal mark, header.

Loggers and trackers write what they like: comma, semicolon, tab or space separated;
decimal commas from European spreadsheets (``0,002;1,57``); title or metadata lines
before the column names; trailing empty columns; a byte-order mark; CRLF line ends.
The layout is sniffed from the first :data:`SNIFF_LINES` kept lines (blank lines and
lines starting with ``#`` are never data):

- the delimiter is the first of tab, ``;``, ``,`` and runs of spaces that splits 60 %
  of the later half of those lines (all of them in a file under 20 lines) into the same
  number (> 1) of fields; empty cells at the end of a line are no field;
- decimal commas are read only when unambiguous: a ``;`` or tab delimiter and more
  cells like ``1,25`` than like ``1.25``;
- the data lines have numbers in the same fields (text columns such as a status word
  or a contact label may sit beside them); the first line with numbers there starts
  the data;
- the header is the nearest line above it with as many fields, all names, or else text
  where the data has numbers; a first line ``0,1,2,…`` of column numbers is a header
  too. Without such a line the table is headerless. Lines above the header are
  preamble, skipped and reported.
"""

from __future__ import annotations

import csv
import re
from collections import Counter
from dataclasses import dataclass

__all__ = ["SNIFF_LINES", "Layout", "decode_table", "is_number", "sniff_layout", "split_line"]

SNIFF_LINES = 400
# Tried in this order; the first that splits the data lines consistently wins, so a
# semicolon file with decimal commas is not taken for a comma file.
_SEPARATORS = ("\t", ";", ",", " ")
_DECIMAL_COMMA = re.compile(r"^[+-]?\d*,\d+(?:[eE][+-]?\d+)?$")
_SEP_NAMES = {"\t": "tab", ";": "semicolon", ",": "comma", " ": "whitespace"}


@dataclass(frozen=True)
class Layout:
    """How a table's lines are to be read.

    Attributes:
        sep: Field delimiter (``" "`` means any run of whitespace).
        decimal: Decimal mark of the numbers, ``.`` or ``,``.
        header: Index in the kept lines of the line of column names, or None.
        names: The header's cells when they are not split by ``sep`` (space-aligned
            names holding single spaces), else None.
        start: Index in the kept lines of the first data line.
        skipped: Kept lines above the header (or the data, without one).
    """

    sep: str
    decimal: str
    header: int | None
    names: tuple[str, ...] | None
    start: int
    skipped: int

    @property
    def sep_name(self) -> str:
        """The delimiter in words (``semicolon``)."""
        return _SEP_NAMES[self.sep]


def decode_table(raw: bytes) -> str | None:
    """The text of a file's bytes (UTF-8 or UTF-16 with BOM, else Latin-1), LF line ends.

    Args:
        raw: The file's content.

    Returns:
        The text, or None when it is not text (NUL bytes without a UTF-16 BOM).
    """
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        try:
            text = raw.decode("utf-16")
        except UnicodeDecodeError:
            return None
    elif b"\x00" in raw[:4096]:
        return None
    else:
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError:
            text = raw.decode("latin-1")
    if "\r" in text:  # Windows and old Mac line ends
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    return text


def split_line(line: str, sep: str) -> list[str]:
    """A line's cells, stripped (quotes honoured; ``" "`` splits on runs of whitespace)."""
    if sep == " ":
        return line.split()
    try:
        row = next(csv.reader([line], delimiter=sep), [])
    except csv.Error:
        row = line.split(sep)
    return [c.strip() for c in row]


def is_number(cell: str, decimal: str = ".") -> bool:
    """Whether a cell reads as a number with that decimal mark."""
    text = cell.strip()
    if decimal == ",":
        text = text.replace(",", ".")
    try:
        float(text)
    except ValueError:
        return False
    return True


def _pattern(cells: list[str], decimal: str) -> tuple[int, ...]:
    """Per field: 1 a number, 0 text, -1 empty."""
    return tuple(-1 if not c else int(is_number(c, decimal)) for c in cells)


def _matches(line: tuple[int, ...], data: tuple[int, ...]) -> bool:
    """A line of the data's layout: numbers where the data has numbers (or empty)."""
    if len(line) != len(data) or not any(v == 1 for v in line):
        return False
    return all(v != 0 for v, d in zip(line, data, strict=True) if d == 1)


def _column_numbers(cells: list[str]) -> bool:
    """A header of column numbers, ``0,1,2,…`` or ``1,2,3,…``."""
    filled = [c for c in cells if c]
    if len(filled) < 3 or not all(c.isdigit() for c in filled):
        return False
    values = [int(c) for c in filled]
    return values in (list(range(len(values))), list(range(1, len(values) + 1)))


def _trim(cells: list[str]) -> list[str]:
    """Cells without the empty ones at the end (``1,2,3,,``: three fields)."""
    end = len(cells)
    while end > 1 and not cells[end - 1]:
        end -= 1
    return cells[:end]


def _delimiter(lines: list[str]) -> tuple[str, int]:
    """Delimiter and field count of the data lines.

    The later half of the sniffed lines is the data (a preamble sits at the top); a short
    file is judged on all its lines. The first delimiter (in the order tab, ``;``, ``,``,
    spaces) that splits 60 % of them into the same number (> 1) of fields wins, else the
    one that splits the most alike.
    """
    sample = lines[len(lines) // 2 :] if len(lines) >= 20 else lines
    best: tuple[int, int, str] | None = None  # (lines alike, fields, delimiter)
    for sep in _SEPARATORS:
        counts = Counter(n for n in (len(_trim(split_line(x, sep))) for x in sample) if n > 1)
        if not counts:
            continue
        width, hits = max(counts.items(), key=lambda kv: (kv[1], -kv[0]))
        if hits >= 0.6 * len(sample):
            return sep, width
        if best is None or hits > best[0]:
            best = (hits, width, sep)
    return (best[2], best[1]) if best else (",", 1)


def _decimal_mark(sep: str, cells: list[str]) -> str:
    if sep not in (";", "\t"):
        return "."
    commas = sum(1 for c in cells if _DECIMAL_COMMA.match(c))
    dots = sum(1 for c in cells if "." in c and is_number(c))
    return "," if commas > dots else "."


def sniff_layout(lines: list[str]) -> Layout | None:
    """The layout of a table from its first kept lines.

    Args:
        lines: The first kept lines (not blank, not ``#``), at most :data:`SNIFF_LINES`.

    Returns:
        The layout, or None when no line has numbers in the data's fields.
    """
    if not lines:
        return None
    sep, width = _delimiter(lines)
    rows = [_trim(split_line(text, sep)) for text in lines]
    decimal = _decimal_mark(sep, [c for row in rows[len(rows) // 2 :] for c in row])
    # Which fields hold numbers in the data lines (the majority of the later half); the
    # first line with numbers there starts the data. Empty cells match either, and a
    # data line may leave its last cells empty ("0.5,1.2," or "0.5,1.2").
    patterns = [
        _pattern(row + [""] * (width - len(row)) if len(row) < width else row, decimal)
        for row in rows
    ]
    tail = [p for p, row in zip(patterns, rows, strict=True) if len(row) == width]
    tail = tail[len(tail) // 2 :] or tail
    data = Counter(tail).most_common(1)[0][0] if tail else None
    if data is None or not any(v == 1 for v in data):
        return None
    start = next(pos for pos, pat in enumerate(patterns) if _starts_data(pat, data))
    # Lines above the data with its number of fields; with spaces between the fields, a
    # line of names holding single spaces split at runs of 2+ ("Time (s)   Current (A)").
    cells: dict[int, list[str]] = {}
    for pos in range(start - 1, -1, -1):
        row = rows[pos]
        if len(row) != width and sep == " ":
            row = [c for c in re.split(r"\s{2,}|\t", lines[pos].strip()) if c]
        if pos == start - 1 and _names_of_wider(row, width, decimal):
            cells[pos] = row  # a last column mostly empty ("notes"): its cells are trimmed
            break
        if len(row) != width or _matches(_pattern(row, decimal), data):
            break
        cells[pos] = row
    header = _header_above({k: _pattern(v, decimal) for k, v in cells.items()}, data)
    names = None
    if header is not None and cells[header] != rows[header]:
        names = tuple(cells[header])
    if header is None and start + 1 < len(lines) and _column_numbers(rows[start]):
        header, start = start, start + 1
    top = header if header is not None else start
    return Layout(sep, decimal, header, names, start, top)


def _starts_data(line: tuple[int, ...], data: tuple[int, ...]) -> bool:
    """A data line, or one with text in extra last cells (a note in a mostly empty column)."""
    width = len(data)
    return _matches(line[:width], data) and all(v != 1 for v in line[width:])


def _names_of_wider(row: list[str], width: int, decimal: str) -> bool:
    """A line of names only, wider than the data lines as trimmed.

    It is the header of a table whose last columns are empty in the sniffed lines.
    """
    names = len(row) > width and all(row[width:])  # the extra cells are named
    return names and not any(c and is_number(c, decimal) for c in row)


def _header_above(block: dict[int, tuple[int, ...]], data: tuple[int, ...]) -> int | None:
    """The header among the lines just above the first data line (nearest first).

    The nearest line of names only wins (a bad first data row such as a timecode stays
    data); else the nearest line with text where the data has numbers.
    """
    numeric = [k for k, d in enumerate(data) if d == 1]
    for pos, pattern in block.items():
        if all(pattern[k] != 1 for k in numeric) and any(pattern[k] == 0 for k in numeric):
            return pos
    for pos, pattern in list(block.items())[:1]:
        if any(pattern[k] == 0 for k in numeric):
            return pos
    return None
