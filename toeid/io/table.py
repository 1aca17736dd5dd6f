"""Reading a plain CSV table with the project's one-line errors."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.errors import DataError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["numeric_columns", "read_csv_table"]

_SHOWN = 40  # characters of a cell quoted in a message


def read_csv_table(path: str | os.PathLike[str]) -> pd.DataFrame:
    """Read a comma-separated file with a header line.

    Args:
        path: The file.

    Returns:
        Its content.

    Raises:
        DataError: The file is missing or is not a readable CSV file.
    """
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise DataError(f"{p}: file not found; check the path")
    try:
        frame = pd.read_csv(p)
    except UnicodeDecodeError as err:
        raise DataError(f"{p}: not a text file; pass a CSV table") from err
    except (ValueError, pd.errors.ParserError) as err:
        reason = " ".join(str(err).split())[:120]
        raise DataError(f"{p}: not a readable CSV table ({reason}); pass a CSV file") from err
    if len(frame.columns) < 2:
        raise DataError(
            f"{p}: not a CSV table (its header has {len(frame.columns)} column, no ','); "
            "pass a comma-separated file with a header line"
        )
    return frame


def numeric_columns(frame: pd.DataFrame, columns: Sequence[str], path: Path) -> NDArray[np.float64]:
    """The named columns as floats, refusing the first cell that is not a number.

    Args:
        frame: The table (from :func:`read_csv_table`).
        columns: Column names, all present.
        path: The file, for the message.

    Returns:
        (N, len(columns)) values; empty cells are NaN.

    Raises:
        DataError: A cell holds text; the message names the file, column and line.
    """
    import pandas as pd

    out = np.empty((len(frame), len(columns)), dtype=np.float64)
    for k, name in enumerate(columns):
        col = frame[name]
        if col.dtype.kind in "fiu":
            out[:, k] = col.to_numpy(dtype=np.float64)
            continue
        values = pd.to_numeric(col, errors="coerce")
        bad = np.flatnonzero(values.isna().to_numpy() & col.notna().to_numpy())
        if bad.size or col.dtype.kind == "b":
            i = int(bad[0]) if bad.size else 0
            cell = str(col.iloc[i])
            shown = repr(cell) if len(cell) <= _SHOWN else repr(cell[:_SHOWN]) + "…"
            raise DataError(
                f"{path}: column {name!r}, line {i + 2} (data row {i + 1}): {shown} is not "
                f"a number ({bad.size} such cell(s)); fix or drop those rows"
            )
        out[:, k] = values.to_numpy(dtype=np.float64)
    return out
