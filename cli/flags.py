"""Library option names in messages, rewritten as the flags that set them.

The library names an option by its Python keyword: ``inertia=VALUE``,
``asymmetric=True``, ``time_unit='ms'``, or a bare keyword with an underscore
(``dead_zone``); a :class:`~toeid.errors.ParameterError` about one option carries it
as ``key``. A command maps its keywords to its flags, so its messages say which flag
fixes what the library found wrong.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import re
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any, TypeVar

from toeid.errors import ToeidError
from toeid.io.atomic import OUT_DIR

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

T = TypeVar("T", bound="DataclassInstance")

__all__ = ["OUT_DIR_FLAGS", "flags_in_errors", "flags_in_notes", "with_flags"]

#: The library's keyword for the output folder it fills → the flag of the commands that
#: name it with ``-o`` (gait, predict, sweep, optimize).
OUT_DIR_FLAGS = {OUT_DIR: "-o"}

# keyword=value, the value a quoted string (or quoted choices joined by |) or a token
_KWARG = re.compile(
    r"(?<![\w.-])(?P<name>[a-z][a-z_]*)=(?P<value>'[^']*'(?:\|'[^']*')*|[^\s,;)]+)?"
)
_PLAIN = re.compile(r"[\w.|+-]+")


def with_flags(message: str, flags: Mapping[str, str], key: str | None = None) -> str:
    """A library message with each option keyword replaced by its flag.

    Args:
        message: The library's message.
        flags: Keyword → flag, e.g. ``{"dead_zone": "--dead-zone"}``.
        key: The option the message is about (a ``ParameterError``'s ``key``); a
            message that starts with it names it by its flag.

    Returns:
        The message as the command's user should read it.
    """

    def kwarg(m: re.Match[str]) -> str:
        flag = flags.get(m["name"])
        if flag is None:
            return m[0]
        value = m["value"]
        if value is None or value == "True":
            return flag
        unquoted = value.replace("'", "")
        return f"{flag} {unquoted if _PLAIN.fullmatch(unquoted) else value}"

    message = _KWARG.sub(kwarg, message)
    for name, flag in flags.items():
        if "_" in name:  # a bare keyword only where no prose word looks like it
            message = re.sub(rf"(?<![\w-]){re.escape(name)}(?![\w=-])", flag, message)
    if key is not None and key in flags and message.startswith(f"{key} "):
        message = flags[key] + message[len(key) :]
    return message


class _FlagsInWarnings(logging.Filter):
    """A logged warning names the command's flags, not the library's keywords."""

    def __init__(self, flags: Mapping[str, str]) -> None:
        super().__init__()
        self.flags = flags

    def filter(self, record: logging.LogRecord) -> bool:
        record.msg, record.args = with_flags(record.getMessage(), self.flags), ()
        return True


@contextlib.contextmanager
def flags_in_errors(flags: Mapping[str, str]) -> Iterator[None]:
    """Rewrite option keywords as flags: of a :class:`ToeidError` raised, and of warnings logged.

    Args:
        flags: Keyword → flag.

    Yields:
        Nothing; the error keeps its type and attributes, only its message changes.
    """
    handlers = list(logging.getLogger("toeid").handlers)
    rewrite = _FlagsInWarnings(flags)
    for handler in handlers:
        handler.addFilter(rewrite)
    try:
        yield
    except ToeidError as err:
        err.args = (with_flags(str(err), flags, getattr(err, "key", None)),)
        raise
    finally:
        for handler in handlers:
            handler.removeFilter(rewrite)


def flags_in_notes(result: T, flags: Mapping[str, str], *fields: str) -> T:
    """A frozen result whose text tuples (its warnings, problems) name flags, not keywords.

    What the command writes (``toe.yaml``, ``transmission.yaml``) and prints then says
    which flag answers each note.

    Args:
        result: A dataclass instance.
        flags: Keyword → flag.
        fields: Its fields that hold tuples of messages.

    Returns:
        A copy with those fields rewritten.
    """
    notes: dict[str, Any] = {
        name: tuple(with_flags(m, flags) for m in getattr(result, name)) for name in fields
    }
    return dataclasses.replace(result, **notes)
