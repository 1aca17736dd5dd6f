"""Frozen dataclasses built from parsed YAML, with errors that name ``file:dotted.key``."""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from toeid.errors import ParameterError
from toeid.io.quote import SHOWN, quote

__all__ = ["from_mapping"]

T = TypeVar("T")


def from_mapping(cls: type[T], data: object, *, path: str = "<input>", key: str = "") -> T:
    """Build a dataclass from a mapping, validating keys and types recursively.

    Supported field types: ``float``, ``int``, ``str``, ``bool``, ``X | None``,
    ``Literal[...]``, ``list[X]``, ``tuple[X, ...]``, ``dict[str, X]``, nested
    dataclasses and ``Any`` (kept as is).

    Args:
        cls: The dataclass type.
        data: The parsed YAML value.
        path: File name used in error messages.
        key: Dotted key of ``data`` inside the file, used in error messages.

    Returns:
        An instance of ``cls``.

    Raises:
        ParameterError: On the first invalid key or value.
    """
    return typing.cast(T, _convert(cls, data, path, key))


_PLAIN_KEY = re.compile(r"[A-Za-z0-9_.\-\[\]]+")


def _key_text(k: object) -> str:
    """A key as shown in a dotted key: plain names as is, anything else quoted."""
    text = str(k)
    return text if _PLAIN_KEY.fullmatch(text) else quote(text)


def _where(path: str, key: str) -> str:
    if len(key) > SHOWN:
        key = key[: SHOWN - 1] + "…"
    return f"{path}:{key}" if key else path


def _fail(path: str, key: str, message: str) -> ParameterError:
    return ParameterError(f"{_where(path, key)}: {message}", path=path, key=key or None)


def _type_name(tp: object) -> str:
    if tp is float:
        return "a number"
    if tp is int:
        return "an integer"
    if tp is str:
        return "a string"
    if tp is bool:
        return "true or false"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    origin = typing.get_origin(tp)
    if origin in (list, tuple):
        return "a list"
    if origin is dict:
        return "a mapping"
    return str(tp)


def _convert(tp: object, value: object, path: str, key: str) -> object:
    if tp is Any:
        return value
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        errors: list[ParameterError] = []
        for option in options:
            try:
                return _convert(option, value, path, key)
            except ParameterError as err:
                errors.append(err)
        if len(options) == 1:
            raise errors[0]
        names = " or ".join(_type_name(o) for o in options)
        raise _fail(path, key, f"expected {names}, got {quote(value)}")
    if origin is typing.Literal:
        if value not in args:
            choices = ", ".join(repr(a) for a in args)
            raise _fail(path, key, f"{quote(value)} is not one of {choices}")
        return value
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        return _convert_dataclass(tp, value, path, key)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise _fail(path, key, f"expected a number, got {quote(value)}")
        if not math.isfinite(value):
            raise _fail(path, key, f"expected a finite number, got {quote(value)}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _fail(path, key, f"expected an integer, got {quote(value)}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise _fail(path, key, f"expected true or false, got {quote(value)}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise _fail(path, key, f"expected a string, got {quote(value)}")
        return value
    if origin in (list, tuple):
        if not isinstance(value, list | tuple):
            raise _fail(path, key, f"expected a list, got {quote(value)}")
        if origin is tuple and not (len(args) == 2 and args[1] is Ellipsis):
            if len(value) != len(args):
                raise _fail(path, key, f"expected a list of {len(args)} items, got {len(value)}")
            return tuple(
                _convert(a, v, path, f"{key}[{i}]")
                for i, (a, v) in enumerate(zip(args, value, strict=True))
            )
        item = args[0] if args else Any
        items = [_convert(item, v, path, f"{key}[{i}]") for i, v in enumerate(value)]
        return tuple(items) if origin is tuple else items
    if origin is dict:
        if not isinstance(value, Mapping):
            raise _fail(path, key, f"expected a mapping, got {quote(value)}")
        item = args[1] if len(args) == 2 else Any
        out = {}
        for k, v in value.items():
            sub = f"{key}.{_key_text(k)}" if key else _key_text(k)
            if not isinstance(k, str):
                raise _fail(path, sub, f"keys must be strings, got {quote(k)}")
            out[k] = _convert(item, v, path, sub)
        return out
    raise TypeError(f"unsupported field type {tp!r} at {key}")  # a programming error


def _convert_dataclass(cls: type[Any], value: object, path: str, key: str) -> object:
    if not isinstance(value, Mapping):
        raise _fail(path, key, f"expected a mapping, got {quote(value)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for k in value:
        if k not in fields:
            sub = f"{key}.{_key_text(k)}" if key else _key_text(k)
            close = difflib.get_close_matches(str(k), list(fields), n=1) if len(str(k)) < 64 else []
            hint = f"did you mean '{close[0]}'? " if close else ""
            known = ", ".join(sorted(fields))
            raise _fail(path, sub, f"unknown key; {hint}expected one of: {known}")
    kwargs = {}
    for name, field in fields.items():
        sub = f"{key}.{name}" if key else name
        if name not in value:
            required = (
                field.default is dataclasses.MISSING
                and field.default_factory is dataclasses.MISSING
            )
            if required:
                raise _fail(path, sub, f"missing; add it ({_type_name(hints[name])})")
            continue
        kwargs[name] = _convert(hints[name], value[name], path, sub)
    try:
        return cls(**kwargs)
    except ParameterError as err:
        sub = f"{key}.{err.key}" if key and err.key else (err.key or key)
        raise _fail(path, sub, str(err)) from err
    except (ValueError, TypeError) as err:
        raise _fail(path, key, str(err)) from err
    except ArithmeticError as err:  # e.g. J·ωn² overflowing for ωn = 1e308
        raise _fail(
            path, key, f"a value is too large to compute with ({type(err).__name__}); fix it"
        ) from err
