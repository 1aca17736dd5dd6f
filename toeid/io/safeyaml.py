"""The one YAML loader of toeid's files: YAML 1.2 core schema, no surprises, bounded size.

Every file toeid reads goes through :func:`parse_yaml`:

- Plain scalars resolve as in the YAML 1.2 core schema, not PyYAML's YAML 1.1: ``1:30``
  is the text "1:30", not the base-60 number 90; ``yes``, ``no``, ``on`` and ``off`` are
  text, only ``true`` and ``false`` are booleans; ``010`` is ten; ``1e-7`` is a number;
  a date is text.
- A key written twice in one mapping is refused (YAML 1.1 readers keep the last one
  silently), naming the key, its path and both lines.
- Aliases may not expand the document beyond :data:`MAX_NODES` values (a "billion
  laughs" file expands a few hundred bytes into gigabytes), no tags beyond YAML's own,
  at most :data:`MAX_DEPTH` levels of nesting.

:class:`ParamDumper` writes what :func:`parse_yaml` reads back equal: it quotes a text
that either schema would read as something else.
"""

from __future__ import annotations

import math
import re
from typing import Any

import yaml

from toeid.io.quote import quote

__all__ = [
    "MAX_DEPTH",
    "MAX_NODES",
    "FastParamDumper",
    "ParamDumper",
    "RefusedYaml",
    "parse_own_yaml",
    "parse_yaml",
]

MAX_DEPTH = 64
"""Deepest nesting of mappings and lists a parameter file may have."""
MAX_NODES = 100_000
"""Most values a parameter file may hold once its aliases are expanded."""


class RefusedYaml(yaml.YAMLError):
    """A YAML construct parameter files do not allow (alias bomb, tag, depth)."""

    def __init__(self, message: str, mark: yaml.Mark | None) -> None:
        super().__init__(message)
        self.message = message
        self.problem_mark = mark


_PLAIN_TAGS = frozenset(
    f"tag:yaml.org,2002:{name}" for name in ("str", "int", "float", "bool", "null", "map", "seq")
)


def _tag_refused(tag: str, mark: yaml.Mark | None) -> RefusedYaml:
    return RefusedYaml(
        f"tag {quote(tag.replace('tag:yaml.org,2002:', '!!'))}: tags are not allowed "
        "in parameter files; remove it",
        mark,
    )


def _too_deep(mark: yaml.Mark | None) -> RefusedYaml:
    return RefusedYaml(
        f"nested deeper than {MAX_DEPTH} levels; a parameter file is a shallow mapping", mark
    )


class _ParamLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` without foreign tags, with a nesting limit."""

    _depth = 0

    # index: a sequence position, or for a mapping value its key node (PyYAML's stub says int)
    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node | None:
        if self.check_event(yaml.AliasEvent):
            return super().compose_node(parent, index)  # sized in _check_expanded
        event = self.peek_event()  # type: ignore[no-untyped-call]
        tag = getattr(event, "tag", None)
        if tag is not None and tag != "!" and tag not in _PLAIN_TAGS:
            raise _tag_refused(tag, event.start_mark)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _too_deep(event.start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


# The YAML 1.2 core schema (https://yaml.org/spec/1.2.2/#1032-tag-resolution), in place of
# the YAML 1.1 resolvers PyYAML's loaders inherit (sexagesimal, yes/no, timestamps, merge).
_CORE = (
    ("null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    ("bool", r"^(?:true|True|TRUE|false|False|FALSE)$", list("tTfF")),
    ("int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", list("-+0123456789")),
    (
        "float",
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$",
        list("-+0123456789."),
    ),
)
_ParamLoader.yaml_implicit_resolvers = {}
for _name, _pattern, _first in _CORE:
    _ParamLoader.add_implicit_resolver(f"tag:yaml.org,2002:{_name}", re.compile(_pattern), _first)


# The same resolution through libyaml's scanner and composer, for text this process wrote
# (a writer's check of its own dump); None without libyaml. Its composer recurses in C
# without parse_yaml's nesting guard, hence never for a file read in.
_OwnLoader: type[Any] | None = None
try:
    from yaml._yaml import CParser
except ImportError:  # PyYAML built without libyaml
    pass
else:

    class _CParamLoader(CParser, yaml.constructor.SafeConstructor, yaml.resolver.Resolver):
        """``_ParamLoader``'s resolvers and constructors over libyaml's parser."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)

    _OwnLoader = _CParamLoader


def _construct_int(loader: yaml.SafeLoader, node: yaml.Node) -> int:
    text = str(node.value)
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text, 10)  # "010" is ten in YAML 1.2, not YAML 1.1's octal eight


def _construct_float(loader: yaml.SafeLoader, node: yaml.Node) -> float:
    text = str(node.value).lower()
    if text.endswith(".inf"):
        return -math.inf if text.startswith("-") else math.inf
    if text == ".nan":
        return math.nan
    return float(text)


_ParamLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)
_ParamLoader.add_constructor("tag:yaml.org,2002:float", _construct_float)
if _OwnLoader is not None:
    _OwnLoader.yaml_implicit_resolvers = _ParamLoader.yaml_implicit_resolvers
    _OwnLoader.yaml_constructors = _ParamLoader.yaml_constructors


class ParamDumper(yaml.SafeDumper):
    """``yaml.SafeDumper`` that quotes text another schema would read as something else.

    A text the YAML 1.1 or the 1.2 core schema reads as a number, boolean or null is
    quoted, so any YAML reader reads back what was written.
    """


for _name, _pattern, _first in _CORE:
    ParamDumper.add_implicit_resolver(f"tag:yaml.org,2002:{_name}", re.compile(_pattern), _first)

_UNICODE_BREAKS = ("\x85", "\u2028", "\u2029")


def _represent_str(dumper: yaml.SafeDumper, text: str) -> yaml.ScalarNode:
    # PyYAML writes a NEL into a plain or single-quoted scalar, where a reader folds it
    # into a space; double quotes escape it.
    style = '"' if any(c in text for c in _UNICODE_BREAKS) else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", text, style=style)


ParamDumper.add_representer(str, _represent_str)

# The same dumper over libyaml's emitter, in a quarter of the time (toe.yaml: 0.02 s →
# 0.005 s); None without libyaml. It asks the same resolvers what to quote, and writes
# the same text but for characters beyond U+FFFF (escaped) and a lone surrogate (a file
# name's undecodable byte), which it cannot write at all.
FastParamDumper: type[Any] | None = None
try:
    from yaml import CSafeDumper
except ImportError:  # PyYAML built without libyaml
    pass
else:

    class _CParamDumper(CSafeDumper):
        """:class:`ParamDumper`'s resolvers and representers over libyaml's emitter."""

    _CParamDumper.yaml_implicit_resolvers = ParamDumper.yaml_implicit_resolvers
    _CParamDumper.yaml_representers = ParamDumper.yaml_representers
    FastParamDumper = _CParamDumper


def _check_keys(node: yaml.Node) -> None:
    """Refuse a mapping that holds the same key twice (each node checked once)."""
    seen_nodes: set[int] = set()
    stack: list[tuple[yaml.Node, str]] = [(node, "")]
    while stack:
        n, path = stack.pop()
        if id(n) in seen_nodes:
            continue
        seen_nodes.add(id(n))
        if isinstance(n, yaml.SequenceNode):
            stack.extend((child, f"{path}[{i}]") for i, child in enumerate(n.value))
        elif isinstance(n, yaml.MappingNode):
            first: dict[tuple[str, str], yaml.Node] = {}
            for key, value in n.value:
                name = str(key.value) if isinstance(key, yaml.ScalarNode) else repr(key.value)
                dotted = f"{path}.{name}" if path else name
                earlier = first.setdefault((key.tag, name), key)
                if earlier is not key:
                    raise RefusedYaml(
                        f"key {quote(dotted)} is given twice (first at line "
                        f"{earlier.start_mark.line + 1}); keep one",
                        key.start_mark,
                    )
                stack.append((value, dotted))


def _check_expanded(node: yaml.Node) -> None:
    """Refuse a document whose aliases expand it beyond :data:`MAX_NODES` or :data:`MAX_DEPTH`.

    An alias is the same node object as its anchor, so sizes are memoised per node: a
    "billion laughs" file is measured in microseconds, never expanded.
    """
    _measure(node, {}, set())


def _measure(n: yaml.Node, size: dict[int, tuple[int, int]], active: set[int]) -> tuple[int, int]:
    """(values, depth) of node ``n`` with its aliases expanded, memoised in ``size``."""
    key = id(n)
    if key in size:
        return size[key]
    if key in active:
        raise RefusedYaml("an alias refers to the value that holds it; write it out", n.start_mark)
    active.add(key)
    children: list[yaml.Node] = []
    if isinstance(n, yaml.SequenceNode):
        children = list(n.value)
    elif isinstance(n, yaml.MappingNode):
        children = [x for pair in n.value for x in pair]
    count, depth = 1, 1
    for child in children:
        c, d = _measure(child, size, active)
        count += c
        depth = max(depth, d + 1)
        if count > MAX_NODES:
            raise RefusedYaml(
                f"it holds more than {MAX_NODES:,} values (aliases expanded); a "
                "parameter file is small: is it the right file, or an alias bomb?",
                n.start_mark,
            )
        if depth > MAX_DEPTH:
            raise RefusedYaml(
                f"its aliases nest it deeper than {MAX_DEPTH} levels; write the values out",
                n.start_mark,
            )
    active.discard(key)
    size[key] = (count, depth)
    return count, depth


def parse_yaml(text: str) -> object:
    """Parse YAML text with the parameter-file loader (no foreign tags, bounded size).

    Args:
        text: The YAML document.

    Returns:
        The parsed value.

    Raises:
        yaml.YAMLError: Invalid YAML, or a construct parameter files refuse.
    """
    return _parse(_ParamLoader(text), composed=False)


def _parse(loader: Any, *, composed: bool) -> object:
    """Compose, check and construct the one document of ``loader``, then dispose of it.

    ``composed``: make :class:`_ParamLoader`'s composing refusals on the composed
    document (a loader whose composer does not make them).
    """
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        if composed:
            _check_composed(node)
        _check_expanded(node)
        _check_keys(node)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _check_composed(node: yaml.Node) -> None:
    """``_ParamLoader.compose_node``'s refusals, made on a composed document.

    A tag other than YAML's own, nesting deeper than :data:`MAX_DEPTH`.
    """
    seen: set[int] = set()
    stack = [(node, 1)]
    while stack:
        n, depth = stack.pop()
        if id(n) in seen:
            continue
        seen.add(id(n))
        if n.tag not in _PLAIN_TAGS:
            raise _tag_refused(n.tag, n.start_mark)
        if depth > MAX_DEPTH:
            raise _too_deep(n.start_mark)
        if isinstance(n, yaml.SequenceNode):
            stack.extend((child, depth + 1) for child in n.value)
        elif isinstance(n, yaml.MappingNode):
            stack.extend((x, depth + 1) for pair in n.value for x in pair)


def parse_own_yaml(text: str) -> object:
    """Parse YAML this process wrote with :class:`ParamDumper`, as :func:`parse_yaml` would.

    The same resolution, constructors and refusals (checked on the composed document),
    with libyaml's scanner and composer when PyYAML has them: a writer's check that its
    dump reads back costs a sixth of :func:`parse_yaml`. Never for a file read in, whose
    nesting :func:`parse_yaml` bounds before composing it.

    Args:
        text: The YAML document.

    Returns:
        The parsed value.

    Raises:
        yaml.YAMLError: Invalid YAML, or a construct parameter files refuse.
    """
    if _OwnLoader is None:
        return parse_yaml(text)
    return _parse(_OwnLoader(text), composed=True)
