"""The one reader of tabular input: bench logs, track files, trajectories, measured logs.

:func:`read_table` decodes the file, sniffs its layout (:mod:`toeid.io.layout`) and
returns a :class:`Table`: the cells (number columns parsed by pandas' C reader, the
rest as text), the column names, and the file line of every data row. Columns are then
looked up by name or by what they name and in which unit (:mod:`toeid.io.columns`),
and parsed to numbers with the table's decimal mark; a cell that is not a number is
refused with the file, the column, the line and the fix.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import DataError, ParameterError
from toeid.io.columns import Unit, find_column, parse_unit, split_name, units_of
from toeid.io.layout import (
    SNIFF_LINES,
    Layout,
    decode_table,
    is_number,
    sniff_layout,
    split_line,
)
from toeid.io.paths import check_input_file

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["MISSING", "Table", "read_table"]

#: Cells read as a missing value (case-insensitive), besides an empty cell.
MISSING = frozenset({"nan", "na", "n/a", "-", "none", "null"})
_NA_CELLS = sorted({"", *MISSING, *(m.upper() for m in MISSING), "NaN", "None", "Null"})
_SHOWN = 40  # characters of a cell quoted in a message
_GAP = re.compile(r"^[ \t]*(?:#|$)", re.MULTILINE)  # a blank or comment line


@dataclass(frozen=True, eq=False)
class Table:
    """A table's cells, its column names, and how it was read.

    Attributes:
        path: The file.
        names: Column names (the header's cells), or ``"0"``, ``"1"``, … without a header.
        header: Whether the file has a line of column names.
        cells: The cells, columns ``0 … len(names) - 1``: floats where the parser read
            a whole column as numbers (missing cells NaN), else stripped strings.
        layout: How the file was read (delimiter, decimal mark, header line).
        data_lines: 1-based file line of each data row.
        notes: What was skipped or assumed while reading.
    """

    path: Path
    names: tuple[str, ...]
    header: bool
    cells: pd.DataFrame
    layout: Layout
    data_lines: Sequence[int]
    notes: tuple[str, ...] = field(default=())

    def __len__(self) -> int:
        return len(self.cells)

    @property
    def decimal(self) -> str:
        """Decimal mark of the numbers, ``.`` or ``,``."""
        return self.layout.decimal

    def line_of(self, row: int) -> int:
        """File line (1-based) of data row ``row`` (0-based)."""
        return self.data_lines[row] if 0 <= row < len(self.data_lines) else row + 1

    def index(self, name: str) -> int | None:
        """The first column named ``name`` (spaces around it and case do not matter)."""
        want = name.strip().lower()
        return next((k for k, n in enumerate(self.names) if n.strip().lower() == want), None)

    def text(self, column: int) -> NDArray[np.str_]:
        """A column's cells as stripped strings, (N,)."""
        return np.asarray(self.cells[column].to_numpy(dtype=str), dtype=str)

    def parsed(self, column: int) -> bool:
        """Whether the parser read the whole column as numbers (else it holds text)."""
        return self.cells[column].dtype.kind in "fiu"

    def cell(self, row: int, column: int) -> str:
        """One cell's text."""
        return str(self.cells[column].iloc[row])

    def numbers(self, column: int, *, fix: str = "fix or drop those rows") -> NDArray[np.float64]:
        """A column as floats; empty and missing cells (``nan``, ``-``, ``null``…) are NaN.

        Args:
            column: Column index.
            fix: How to mend a bad cell, the end of the message.

        Returns:
            (N,) values.

        Raises:
            DataError: A cell is not a number; names the file, column, line and cell.
        """
        import pandas as pd

        col = self.cells[column]
        if self.parsed(column):
            return np.asarray(col.to_numpy(dtype=np.float64), dtype=np.float64)
        text = col.astype(str)
        if self.decimal == ",":
            text = text.str.replace(",", ".", regex=False)
        missing = (text == "") | text.str.lower().isin(MISSING)
        values = pd.to_numeric(text.where(~missing, None), errors="coerce")
        bad = np.flatnonzero(values.isna().to_numpy() & ~missing.to_numpy())
        if bad.size:
            i = int(bad[0])
            cell = self.cell(i, column)
            shown = repr(cell) if len(cell) <= _SHOWN else repr(cell[:_SHOWN]) + "…"
            raise DataError(
                f"{self.path}: column {self.label(column)!r}, line {self.line_of(i)} (data row "
                f"{i + 1}): {shown} is not a number ({bad.size} such cell(s)); {fix}"
            )
        return np.asarray(values.to_numpy(dtype=np.float64, na_value=np.nan), dtype=np.float64)

    def label(self, column: int) -> str:
        """A column's name, or ``#k`` in a headerless table."""
        return self.names[column] if self.header else f"#{column}"

    def find(self, bases: Iterable[str], quantities: Iterable[str]) -> tuple[int, Unit] | None:
        """The column naming one of ``bases`` in a unit of one of ``quantities``.

        ``find(("t", "time"), ("time",))`` finds ``t_s``, ``Time (ms)`` or ``t/us``.

        Returns:
            Its index and unit, or None.

        Raises:
            DataError: Two columns match, or one has a bracketed unit toeid does not know.
        """
        return find_column(self.names, bases, quantities, where=str(self.path))

    def si(self, column: int, unit: Unit) -> NDArray[np.float64]:
        """A column's numbers in SI (see :meth:`numbers`).

        Raises:
            DataError: A cell is not a number, or the unit needs a calibration.
        """
        if unit.scale is None:
            raise DataError(
                f"{self.path}: column {self.label(column)!r} is in {unit.symbol}, which needs "
                f"a calibration; name it in one of {', '.join(units_of(unit.quantity)[:2])}"
            )
        return self.numbers(column) * unit.scale

    def lookup(self, canonical: str) -> tuple[int, Unit | None] | None:
        """The column standing for a canonical name, in any unit of its quantity.

        ``"r_knee_rad"`` also finds ``r_knee [deg]`` or ``R_Knee (rad)``; ``"t_s"`` finds
        ``t/ms`` or ``Time (s)``; a name without a unit (``"base_qx"``, ``"r_contact"``)
        is matched by name alone.

        Returns:
            Its index and unit (None for a unitless name), or None when it is absent.

        Raises:
            DataError: Two columns match, or one has a bracketed unit toeid does not know.
        """
        col = split_name(canonical)
        if col.unit is None:
            k = self.index(canonical)
            return None if k is None else (k, None)
        bases = (col.base, "time") if col.base == "t" else (col.base,)
        return self.find(bases, (col.unit.quantity,))

    def missing(self, canonical: Iterable[str]) -> list[str]:
        """The canonical names no column stands for (see :meth:`lookup`)."""
        return [name for name in canonical if self.lookup(name) is None]

    def si_columns(self, canonical: Iterable[str]) -> NDArray[np.float64]:
        """Columns found by canonical name, in SI, as an (N, k) array.

        Raises:
            DataError: A column is absent (see :meth:`missing` to list them first), a cell
                is not a number, or a unit needs a calibration.
        """
        names = list(canonical)
        out = np.empty((len(self), len(names)), dtype=np.float64)
        for j, name in enumerate(names):
            hit = self.lookup(name)
            if hit is None:
                raise DataError(f"{self.path}: no column {name!r}; columns are {list(self.names)}")
            k, unit = hit
            out[:, j] = self.numbers(k) if unit is None else self.si(k, unit)
        return out


def read_table(
    path: str | os.PathLike[str], *, kind: str = "table", text_columns: Iterable[str] = ()
) -> Table:
    """Read a delimited text table, sniffing its layout (see :mod:`toeid.io.layout`).

    Args:
        path: The file.
        kind: What the file should be (``bench log``), for messages.
        text_columns: Names of label columns read as written: a cell ``none`` or ``NA`` there is
            the word, not a missing value.

    Returns:
        The table; its notes say what was skipped or assumed.

    Raises:
        DataError: Missing, unreadable, binary or empty file, no line of numbers, or a
            row with more fields than the header.
    """
    p = Path(path)
    try:
        check_input_file(p)  # a folder, a pipe or a device is called what it is
    except ParameterError as err:
        raise DataError(str(err)) from None
    try:
        raw = p.read_bytes()
    except OSError as err:
        raise DataError(f"{p}: cannot read ({err.strerror}); check the path") from err
    text = decode_table(raw)
    if text is None:
        raise DataError(f"{p}: not a text file; pass a {kind} as delimited text (CSV)")
    text = text.rstrip()  # trailing blank lines (and spaces) are no rows
    head = _head(text)
    if not head:
        raise DataError(f"{p}: the file is empty; pass a {kind} with data rows")
    layout = sniff_layout([line for _, line, _ in head])
    if layout is None:
        raise DataError(
            f"{p}: no data rows (no line of numbers in its first {len(head)} lines); "
            f"is it a {kind}?"
        )
    merged_units: int | None = None
    if layout.header is None:
        names: list[str] = []
        first, offset = head[layout.start][0] - 1, head[layout.start][2]
    else:
        names = list(layout.names or split_line(head[layout.header][1], layout.sep))
        number, line, start = head[layout.header]
        first, offset = number, start + len(line) + 1
        names_line = _names_over_units(names, head, layout)
        if names_line is not None:  # the line found is a units row under the names
            names = [f"{n} ({u})" if u else n for n, u in zip(names_line, names, strict=True)]
            merged_units = number
    body = text[offset:]  # the raw text from the first data line (or just below the header)
    numbers: Sequence[int]
    if _has_gaps(body):  # blank or # lines among the data: drop them
        kept = [(k + 1, x) for k, x in enumerate(body.split("\n"), first) if _kept(x)]
        numbers = tuple(k for k, _ in kept)
        body = "\n".join(x for _, x in kept)
    else:
        numbers = range(first + 1, first + 1 + (body.count("\n") + 1 if body else 0))
    sample = [line for n, line, _ in head if n > first]
    cells = _parse(
        p,
        body,
        numbers,
        layout,
        max([len(names), *(len(split_line(x, layout.sep)) for x in sample)]),
        {k for k, n in enumerate(names) if n.strip().lower() in {w.lower() for w in text_columns}},
    )
    width = max(len(names), len(cells.columns))
    if layout.header is not None and width > len(names):
        extra = cells.iloc[:, len(names) :]
        filled = np.flatnonzero(~(extra.isna() | extra.eq("")).all(axis=1).to_numpy())
        if filled.size:
            raise DataError(
                f"{p}: line {numbers[int(filled[0])]} has more fields than the header's "
                f"{len(names)} ({filled.size} such line(s)); every row needs the header's "
                "columns"
            )
    names += [""] * (width - len(names))
    # Trailing columns without a name and without a value ("1,2,3,," logs).
    while width > 1 and not names[width - 1] and _empty(cells[width - 1]):
        width -= 1
    cells = cells.iloc[:, :width]
    header = layout.header is not None
    notes = []
    skipped = layout.skipped - (merged_units is not None)  # the names line is not skipped
    if skipped > 0:
        notes.append(
            f"{p.name}: skipped {skipped} line(s) before the "
            + ("column names" if header else "data")
            + f" (from line {head[0][0]}: {head[0][1].strip()[:40]!r})"
        )
    if merged_units is not None:
        notes.append(f"{p.name}: read line {merged_units} as the units of the names above it")
    if layout.decimal == ",":
        notes.append(f"{p.name}: read decimal commas ({layout.sep_name}-separated)")
    return Table(
        path=p,
        names=tuple(names[:width]) if header else tuple(str(k) for k in range(width)),
        header=header,
        cells=cells,
        layout=layout,
        data_lines=numbers,
        notes=tuple(notes),
    )


def _names_over_units(
    cells: list[str], head: list[tuple[int, str, int]], layout: Layout
) -> list[str] | None:
    """The names line above a header line that holds only units (``ms,deg,mA``), if so.

    A logger often writes the names, then the units, then the data; the line nearest the
    data is then the units, and the names are the line above it, with as many fields.
    """
    units = [c.strip() for c in cells]
    if layout.header is None or layout.header == 0 or not any(units):
        return None
    if not all(not u or parse_unit(u) is not None for u in units):
        return None
    above = [c.strip() for c in split_line(head[layout.header - 1][1], layout.sep)]
    if len(above) != len(units) or not all(above):
        return None
    return None if any(is_number(c, layout.decimal) for c in above) else above


def _head(text: str) -> list[tuple[int, str, int]]:
    """(file line, text, offset of its first character) of the first kept lines."""
    head: list[tuple[int, str, int]] = []
    pos, number = 0, 0
    while pos <= len(text) and len(head) < SNIFF_LINES:
        end = text.find("\n", pos)
        end = len(text) if end < 0 else end
        number += 1
        line = text[pos:end]
        if _kept(line):
            head.append((number, line, pos))
        pos = end + 1
    return head


def _kept(line: str) -> bool:
    """Blank lines and ``#`` comment lines are never data."""
    return bool(line.strip()) and not line.lstrip().startswith("#")


def _has_gaps(body: str) -> bool:
    """Whether blank or ``#`` lines sit among the data lines (substring tests first: fast)."""
    if "\n\n" in body or "\n#" in body or not _kept(body.split("\n", 1)[0]):
        return True
    return ("\n " in body or "\n\t" in body) and _GAP.search(body) is not None


def _empty(col: pd.Series) -> bool:
    return bool(col.isna().all()) if col.dtype.kind in "fiu" else not col.ne("").any()


def _parse(
    path: Path, body: str, numbers: Sequence[int], layout: Layout, width: int, words: set[int]
) -> pd.DataFrame:
    """The data lines as a frame (pandas' C parser): number columns as floats, others text.

    Args:
        path: The file, for messages.
        body: The data lines, no blank or ``#`` lines among them.
        numbers: File line of each data line.
        layout: How to split them.
        width: Fields a row may have (the header's, or the widest sniffed line's).
        words: Columns read as text as written (no missing-value words).
    """
    import pandas as pd

    widest = max(width, 1)
    # per column (keys are the integer column names; the stubs say str)
    na_cells: dict[Any, list[str]] = {k: _NA_CELLS for k in range(widest) if k not in words}
    if not body.strip():
        return pd.DataFrame({k: pd.Series([], dtype=object) for k in range(widest)})
    try:
        frame = pd.read_csv(
            io.StringIO(body),
            sep=r"\s+" if layout.sep == " " else layout.sep,
            header=None,
            names=list(range(widest)),
            index_col=False,
            decimal=layout.decimal,
            na_values=na_cells,
            dtype={k: str for k in words},
            keep_default_na=False,
            skipinitialspace=True,
            skip_blank_lines=False,
            engine="c",
        )
    except (pd.errors.ParserError, ValueError) as err:
        reason = " ".join(str(err).split())
        m = re.search(r"line (\d+), saw (\d+)", reason)
        row = int(m.group(1)) - 1 if m else -1
        where = (
            f"line {numbers[row]} has {m.group(2)} fields"
            if m and 0 <= row < len(numbers)
            else reason[:120]
        )
        raise DataError(
            f"{path}: not a readable {layout.sep_name}-separated table ({where}); every row "
            f"needs at most the header's {widest} fields"
        ) from err
    for k in frame.columns:
        if frame[k].dtype.kind not in "fiu":
            frame[k] = frame[k].astype(object).where(frame[k].notna(), "").astype(str).str.strip()
    return frame
