"""One validating loader for toeid's versioned YAML parameter files.

Every parameter file is a YAML mapping with a ``schema:`` key such as
``toeid/toe/1``. :func:`read_param_file` checks the schema, then builds a frozen
dataclass from the rest, rejecting unknown keys and wrong types with an error that
names ``file:dotted.key`` and the expected type. Raw dicts stop here.

The YAML is read by a restricted safe loader: aliases may not expand the document
beyond :data:`MAX_NODES` values (a "billion laughs" file expands a few hundred bytes
into gigabytes), no tags beyond YAML's own, at most :data:`MAX_DEPTH` levels of
nesting and :data:`MAX_BYTES` of text, and ``1e-7`` is a number (YAML 1.1 would read
it as a string because it has no dot).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import re
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

from toeid.errors import ParameterError
from toeid.io.atomic import atomic_write_text

__all__ = [
    "MAX_BYTES",
    "MAX_DEPTH",
    "MAX_NODES",
    "check_param_body",
    "dump_yaml",
    "from_mapping",
    "load_yaml",
    "parse_yaml",
    "read_param_file",
    "write_param_file",
    "write_yaml",
]

T = TypeVar("T")

MAX_DEPTH = 64
"""Deepest nesting of mappings and lists a parameter file may have."""
MAX_BYTES = 8 * 1024 * 1024
"""Largest parameter file read [bytes]; the shipped ones are a few kB."""
_SHOWN = 80  # characters of a value quoted in a message


class _Refused(yaml.YAMLError):
    """A YAML construct parameter files do not allow (alias bomb, tag, depth)."""

    def __init__(self, message: str, mark: Any) -> None:
        super().__init__(message)
        self.message = message
        self.problem_mark = mark


_PLAIN_TAGS = frozenset(
    f"tag:yaml.org,2002:{name}" for name in ("str", "int", "float", "bool", "null", "map", "seq")
)


class _ParamLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` without foreign tags, with a nesting limit."""

    _depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            return super().compose_node(parent, index)  # sized in _check_expanded
        event = self.peek_event()  # type: ignore[no-untyped-call]
        tag = getattr(event, "tag", None)
        if tag is not None and tag != "!" and tag not in _PLAIN_TAGS:
            raise _Refused(
                f"tag {_cut(tag.replace('tag:yaml.org,2002:', '!!'))}: tags are not allowed "
                "in parameter files; remove it",
                event.start_mark,
            )
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _Refused(
                    f"nested deeper than {MAX_DEPTH} levels; a parameter file is a shallow mapping",
                    event.start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


# YAML 1.1 floats need a dot ("1.0e-7"); people write "1e-7" and mean a number.
_ParamLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _cut(value: Any) -> str:
    """``repr(value)`` cut to about 80 characters, for messages."""
    if isinstance(value, str | bytes) and len(value) > 4 * _SHOWN:
        value = value[: 4 * _SHOWN]  # no need to repr a huge string in full
    text = repr(value) if not isinstance(value, list | dict | tuple) else _short_repr(value)
    return text if len(text) <= _SHOWN else text[: _SHOWN - 1] + "…"


def _short_repr(value: Any) -> str:
    """The repr of a container that stops after about 80 characters (never builds a huge string)."""
    out: list[str] = []
    size = 0
    stack: list[Any] = [value]
    while stack and size <= _SHOWN:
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
            piece = repr(item[: 4 * _SHOWN] if isinstance(item, str) else item)
        out.append(piece)
        size += len(piece)
    return "".join(out)


MAX_NODES = 100_000
"""Most values a parameter file may hold once its aliases are expanded."""


def _check_expanded(node: yaml.Node) -> None:
    """Refuse a document whose aliases expand it beyond :data:`MAX_NODES` or :data:`MAX_DEPTH`.

    An alias is the same node object as its anchor, so sizes are memoised per node: a
    "billion laughs" file is measured in microseconds, never expanded.
    """
    size: dict[int, tuple[int, int]] = {}
    active: set[int] = set()

    def measure(n: yaml.Node) -> tuple[int, int]:
        key = id(n)
        if key in size:
            return size[key]
        if key in active:
            raise _Refused("an alias refers to the value that holds it; write it out", n.start_mark)
        active.add(key)
        children: list[yaml.Node] = []
        if isinstance(n, yaml.SequenceNode):
            children = list(n.value)
        elif isinstance(n, yaml.MappingNode):
            children = [x for pair in n.value for x in pair]
        count, depth = 1, 1
        for child in children:
            c, d = measure(child)
            count += c
            depth = max(depth, d + 1)
            if count > MAX_NODES:
                raise _Refused(
                    f"it holds more than {MAX_NODES:,} values (aliases expanded); a "
                    "parameter file is small: is it the right file, or an alias bomb?",
                    n.start_mark,
                )
            if depth > MAX_DEPTH:
                raise _Refused(
                    f"its aliases nest it deeper than {MAX_DEPTH} levels; write the values out",
                    n.start_mark,
                )
        active.discard(key)
        size[key] = (count, depth)
        return count, depth

    measure(node)


def parse_yaml(text: str) -> Any:
    """Parse YAML text with the parameter-file loader (no foreign tags, bounded size).

    Args:
        text: The YAML document.

    Returns:
        The parsed value.

    Raises:
        yaml.YAMLError: Invalid YAML, or a construct parameter files refuse.
    """
    loader = _ParamLoader(text)
    try:
        node = loader.get_single_node()  # type: ignore[no-untyped-call]
        if node is None:
            return None
        _check_expanded(node)
        return loader.construct_document(node)  # type: ignore[no-untyped-call]
    finally:
        loader.dispose()  # type: ignore[no-untyped-call]


def load_yaml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Parse a YAML file that must hold a mapping.

    Args:
        path: The file.

    Returns:
        The parsed mapping.

    Raises:
        ParameterError: The file is missing, is not valid YAML, or is not a mapping.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"{p}: file not found; check the path", path=str(p))
    size = p.stat().st_size
    if size > MAX_BYTES:
        raise ParameterError(
            f"{p}: {size} bytes is too large for a parameter file (at most {MAX_BYTES}); "
            "is it the right file?",
            path=str(p),
        )
    try:
        data = parse_yaml(p.read_text(encoding="utf-8"))
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        if isinstance(err, _Refused):
            raise ParameterError(f"{p}{where}: {err.message}", path=str(p)) from err
        problem = str(getattr(err, "problem", "") or "")
        if isinstance(err, yaml.constructor.ConstructorError) and "tag" in problem:
            raise ParameterError(
                f"{p}{where}: tags are not allowed in parameter files; remove it", path=str(p)
            ) from err
        raise ParameterError(f"{p}: not valid YAML{where}; fix the syntax", path=str(p)) from err
    except RecursionError as err:  # a last resort: the depth limit stops this first
        raise ParameterError(f"{p}: nested too deeply; fix the file", path=str(p)) from err
    except UnicodeDecodeError as err:
        raise ParameterError(f"{p}: not a text file; pass a YAML file", path=str(p)) from err
    if not isinstance(data, dict):
        raise ParameterError(
            f"{p}: expected a YAML mapping at the top level, got {type(data).__name__}",
            path=str(p),
        )
    return data


def read_param_file(path: str | os.PathLike[str], cls: type[T], *, schema: str) -> T:
    """Read a versioned parameter file into the dataclass ``cls``.

    Args:
        path: The YAML file.
        cls: A dataclass whose fields are the file's top-level keys (``schema`` aside).
        schema: The expected schema, e.g. ``"toeid/toe/1"``.

    Returns:
        An instance of ``cls``.

    Raises:
        ParameterError: Wrong or missing schema, unknown key, missing key, wrong type,
            or a value the dataclass rejects; the message names the file and key.
    """
    data = load_yaml(path)
    found = data.pop("schema", None)
    if found is None:
        raise ParameterError(
            f"{path}:schema: missing; add 'schema: {schema}' at the top",
            path=str(path),
            key="schema",
        )
    if found != schema:
        kind, _, version = schema.rpartition("/")
        if isinstance(found, str) and found.rpartition("/")[0] == kind:
            hint = f"this toeid reads version {version}; regenerate the file with this version"
        else:
            hint = f"expected '{schema}'; is this the right file?"
        raise ParameterError(
            f"{path}:schema: {_cut(found)} is not supported; {hint}", path=str(path), key="schema"
        )
    return from_mapping(cls, data, path=str(path))


def from_mapping(cls: type[T], data: Any, *, path: str = "<input>", key: str = "") -> T:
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


def _key_text(k: Any) -> str:
    """A key as shown in a dotted key: plain names as is, anything else quoted."""
    text = str(k)
    return text if _PLAIN_KEY.fullmatch(text) else _cut(text)


def _where(path: str, key: str) -> str:
    if len(key) > _SHOWN:
        key = key[: _SHOWN - 1] + "…"
    return f"{path}:{key}" if key else path


def _fail(path: str, key: str, message: str) -> ParameterError:
    return ParameterError(f"{_where(path, key)}: {message}", path=path, key=key or None)


def _type_name(tp: Any) -> str:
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


def _convert(tp: Any, value: Any, path: str, key: str) -> Any:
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
        raise _fail(path, key, f"expected {names}, got {_cut(value)}")
    if origin is typing.Literal:
        if value not in args:
            choices = ", ".join(repr(a) for a in args)
            raise _fail(path, key, f"{_cut(value)} is not one of {choices}")
        return value
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        return _convert_dataclass(tp, value, path, key)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise _fail(path, key, f"expected a number, got {_cut(value)}")
        if not math.isfinite(value):
            raise _fail(path, key, f"expected a finite number, got {_cut(value)}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _fail(path, key, f"expected an integer, got {_cut(value)}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise _fail(path, key, f"expected true or false, got {_cut(value)}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise _fail(path, key, f"expected a string, got {_cut(value)}")
        return value
    if origin in (list, tuple):
        if not isinstance(value, list | tuple):
            raise _fail(path, key, f"expected a list, got {_cut(value)}")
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
            raise _fail(path, key, f"expected a mapping, got {_cut(value)}")
        item = args[1] if len(args) == 2 else Any
        out = {}
        for k, v in value.items():
            sub = f"{key}.{_key_text(k)}" if key else _key_text(k)
            if not isinstance(k, str):
                raise _fail(path, sub, f"keys must be strings, got {_cut(k)}")
            out[k] = _convert(item, v, path, sub)
        return out
    raise TypeError(f"unsupported field type {tp!r} at {key}")  # a programming error


def _convert_dataclass(cls: type[Any], value: Any, path: str, key: str) -> Any:
    if not isinstance(value, Mapping):
        raise _fail(path, key, f"expected a mapping, got {_cut(value)}")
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


def _plain(value: Any) -> Any:
    """Turn numpy scalars/arrays, tuples and dataclasses into plain YAML types."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalar or array
        return _plain(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else value
    return value


def dump_yaml(data: Mapping[str, Any]) -> str:
    """Serialise a mapping (numpy values and dataclasses allowed) as block YAML."""
    return yaml.safe_dump(
        _plain(data), sort_keys=False, default_flow_style=False, width=100, allow_unicode=True
    )


def write_yaml(path: str | os.PathLike[str], data: Mapping[str, Any]) -> Path:
    """Write a mapping as YAML atomically.

    Args:
        path: Destination file.
        data: Content; put ``schema`` first.

    Returns:
        The destination path.
    """
    return atomic_write_text(path, dump_yaml(data))


def check_param_body(
    cls: type[Any], body: Mapping[str, Any], *, path: str | os.PathLike[str]
) -> None:
    """Validate a parameter file's content exactly as :func:`read_param_file` will see it.

    The content goes through YAML and back first, so anything the writer would turn
    into something else (numpy values, tuples, non-finite numbers) is checked as written.

    Args:
        cls: The dataclass the file's keys (``schema`` aside) must fit.
        body: The content without ``schema``.
        path: File name used in error messages.

    Raises:
        ParameterError: The content would not read back.
    """
    from_mapping(cls, parse_yaml(dump_yaml(body)), path=str(path))


def write_param_file(
    path: str | os.PathLike[str], cls: type[Any], body: Mapping[str, Any], *, schema: str
) -> Path:
    """Validate (see :func:`check_param_body`), then write a versioned parameter file atomically.

    Args:
        path: Destination file.
        cls: The dataclass :func:`read_param_file` will build from it.
        body: The content without ``schema``.
        schema: The schema written first, e.g. ``"toeid/toe/1"``.

    Returns:
        The destination path.

    Raises:
        ParameterError: The content would not read back; nothing is written.
    """
    check_param_body(cls, body, path=path)
    return write_yaml(path, {"schema": schema, **body})
