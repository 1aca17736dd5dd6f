"""Reading a plain CSV table with the project's one-line errors."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from toeid.errors import DataError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["read_csv_table"]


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
        return pd.read_csv(p)
    except (ValueError, pd.errors.ParserError) as err:
        raise DataError(f"{p}: not a readable CSV file ({err})") from err
