"""Values quoted in error messages, cut to a readable length."""

from __future__ import annotations

__all__ = ["SHOWN", "quote"]

SHOWN = 80
"""Characters of a value quoted in a message."""


def quote(value: object) -> str:
    """``repr(value)`` cut to about 80 characters, for messages."""
    if isinstance(value, str | bytes) and len(value) > 4 * SHOWN:
        value = value[: 4 * SHOWN]  # no need to repr a huge string in full
    text = repr(value) if not isinstance(value, list | dict | tuple) else _short_repr(value)
    return text if len(text) <= SHOWN else text[: SHOWN - 1] + "…"


def _short_repr(value: object) -> str:
    """The repr of a container that stops after about 80 characters (never builds a huge string)."""
    out: list[str] = []
    size = 0
    stack: list[object] = [value]
    while stack and size <= SHOWN:
        item = stack.pop()
        if isinstance(item, str) and item in ("[", "]", "{", "}", ", ", ": "):
            piece = item
        elif isinstance(item, list | tuple):
            stack.append("]")
            for k, v in enumerate(reversed(item)):
                if k:
                    stack.append(", ")
                stack.append(v)
            piece = "["
        elif isinstance(item, dict):
            stack.append("}")
            entries = list(item.items())
            for k, (key, v) in enumerate(reversed(entries)):
                if k:
                    stack.append(", ")
                stack.extend([v, ": ", key])
            piece = "{"
        else:
            piece = repr(item[: 4 * SHOWN] if isinstance(item, str) else item)
        out.append(piece)
        size += len(piece)
    return "".join(out)
