"""A restricted safe YAML loader for parameter files.

Aliases may not expand the document beyond :data:`MAX_NODES` values (a "billion
laughs" file expands a few hundred bytes into gigabytes), no tags beyond YAML's own,
at most :data:`MAX_DEPTH` levels of nesting, and ``1e-7`` is a number (YAML 1.1
would read it as a string because it has no dot).
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from toeid.io.quote import quote

__all__ = ["MAX_DEPTH", "MAX_NODES", "RefusedYaml", "parse_yaml"]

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
            raise RefusedYaml(
                f"tag {quote(tag.replace('tag:yaml.org,2002:', '!!'))}: tags are not allowed "
                "in parameter files; remove it",
                event.start_mark,
            )
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise RefusedYaml(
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
            raise RefusedYaml(
                "an alias refers to the value that holds it; write it out", n.start_mark
            )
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

    measure(node)


def parse_yaml(text: str) -> object:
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
