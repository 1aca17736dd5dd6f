"""Rows of text cells as aligned console lines."""

from __future__ import annotations

from collections.abc import Collection, Sequence

__all__ = ["aligned"]


def aligned(
    rows: Sequence[Sequence[str]], *, left: Collection[int] = (0,), indent: str = ""
) -> list[str]:
    """Each column as wide as its widest cell, two spaces apart.

    Args:
        rows: The cells, a header first if there is one; every row as long.
        left: Columns aligned left (text); the others are aligned right (numbers).
        indent: Put before every line.

    Returns:
        One line per row, trailing spaces removed.
    """
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    return [
        (
            indent
            + "  ".join(
                t.ljust(widths[c]) if c in left else t.rjust(widths[c]) for c, t in enumerate(r)
            )
        ).rstrip()
        for r in rows
    ]
