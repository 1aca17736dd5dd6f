"""One validating loader for toeid's versioned YAML parameter files.

Every parameter file is a YAML mapping with a ``schema:`` key such as
``toeid/toe/1``. :func:`read_param_file` checks the schema, then builds a frozen
dataclass from the rest, rejecting unknown keys and wrong types with an error that
names ``file:dotted.key`` and the expected type. Raw dicts stop here.

The YAML is read by the restricted loader of :mod:`toeid.io.safeyaml` (no alias
bombs, no foreign tags, bounded depth) and at most :data:`MAX_BYTES` of text; the
dataclass is built by :func:`toeid.io.mapping.from_mapping`.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

from toeid.errors import ParameterError
from toeid.io.atomic import atomic_write_text
from toeid.io.mapping import from_mapping
from toeid.io.quote import quote
from toeid.io.safeyaml import (
    FastParamDumper,
    ParamDumper,
    RefusedYaml,
    parse_own_yaml,
    parse_yaml,
)

__all__ = [
    "MAX_BYTES",
    "check_param_body",
    "dump_yaml",
    "load_yaml",
    "read_param_file",
    "write_param_file",
    "write_yaml",
]

T = TypeVar("T")

MAX_BYTES = 8 * 1024 * 1024
"""Largest parameter file read [bytes]; the shipped ones are a few kB."""


def load_yaml(path: str | os.PathLike[str]) -> dict[str, object]:
    """Parse a YAML file that must hold a mapping.

    Args:
        path: The file.

    Returns:
        The parsed mapping.

    Raises:
        ParameterError: The file is missing, is not valid YAML, or is not a mapping.
    """
    from toeid.io.layout import decode_table
    from toeid.io.paths import check_input_file

    p = Path(path)
    check_input_file(p)
    size = p.stat().st_size
    if size > MAX_BYTES:
        raise ParameterError(
            f"{p}: {size} bytes is too large for a parameter file (at most {MAX_BYTES}); "
            "is it the right file?",
            path=str(p),
        )
    try:
        # UTF-16 with its byte-order mark (PowerShell 5's ``>``), UTF-8, else Latin-1
        text = decode_table(p.read_bytes())
        if text is None:
            raise ParameterError(f"{p}: not a text file; pass a YAML file", path=str(p))
        data = parse_yaml(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        if isinstance(err, RefusedYaml):
            raise ParameterError(f"{p}{where}: {err.message}", path=str(p)) from err
        problem = str(getattr(err, "problem", "") or "")
        if isinstance(err, yaml.constructor.ConstructorError) and "tag" in problem:
            raise ParameterError(
                f"{p}{where}: tags are not allowed in parameter files; remove it", path=str(p)
            ) from err
        if "'\\t'" in problem:
            raise ParameterError(
                f"{p}{where}: a tab, which YAML does not take for indentation or after a "
                "colon; use spaces",
                path=str(p),
            ) from err
        raise ParameterError(f"{p}: not valid YAML{where}; fix the syntax", path=str(p)) from err
    except RecursionError as err:  # a last resort: the depth limit stops this first
        raise ParameterError(f"{p}: nested too deeply; fix the file", path=str(p)) from err
    except OSError as err:  # a regular file the system cannot read (EIO: /proc/self/mem)
        raise ParameterError(
            f"{p}: cannot be read ({err.strerror or err}); pass a YAML file", path=str(p)
        ) from err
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
            f"{path}:schema: {quote(found)} is not supported; {hint}", path=str(path), key="schema"
        )
    return from_mapping(cls, data, path=str(path))


def _plain(value: object) -> object:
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


def dump_yaml(data: Mapping[str, object]) -> str:
    """Serialise a mapping (numpy values and dataclasses allowed) as block YAML."""
    plain = _plain(data)

    def dump(dumper: type[Any]) -> str:
        return yaml.dump(
            plain,
            Dumper=dumper,
            sort_keys=False,
            default_flow_style=False,
            width=100,
            allow_unicode=True,
        )

    if FastParamDumper is not None:
        try:
            return dump(FastParamDumper)
        except UnicodeEncodeError:  # a lone surrogate: PyYAML's own emitter escapes it
            pass
    return dump(ParamDumper)


def write_yaml(path: str | os.PathLike[str], data: Mapping[str, object]) -> Path:
    """Write a mapping as YAML atomically.

    Args:
        path: Destination file.
        data: Content; put ``schema`` first.

    Returns:
        The destination path.
    """
    return atomic_write_text(path, dump_yaml(data))


def check_param_body(
    cls: type[object], body: Mapping[str, object], *, path: str | os.PathLike[str]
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
    from_mapping(cls, parse_own_yaml(dump_yaml(body)), path=str(path))


def write_param_file(
    path: str | os.PathLike[str], cls: type[object], body: Mapping[str, object], *, schema: str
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
    text = dump_yaml(body)
    from_mapping(cls, parse_own_yaml(text), path=str(path))  # check_param_body, on this dump
    # A block mapping's text is its entries' lines, so the schema's line goes first
    # (the body's dump is not made twice: it is most of the writing's time).
    head = dump_yaml({"schema": schema})
    return atomic_write_text(path, head + text if body else head)
