"""Shared pieces of the fuzz tests: mutations of valid files, and the property they check.

The property of every reader: a clean :class:`~toeid.errors.ToeidError` or a valid
result, never another exception, within a memory bound (the same on any machine, where a
time bound is not; the readers' speed is measured in benchmarks/).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import yaml
from hypothesis import strategies as st

from toeid.errors import ToeidError

MEMORY_BOUND = 256e6  # [bytes] per call; a parameter file or log read needs a few MB

# Values a careless user (or an unlucky editor) puts into a YAML file.
scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-300, 1e308, -0.0, "", " ", "1e-7", "nan", ".inf", "~", "yes"]),
    st.text(max_size=30),
)
values = st.recursive(
    scalars,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=8,
)


def leaves(data: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path (keys and list indices) into a parsed YAML value, the root included."""
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += leaves(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += leaves(v, (*prefix, i))
    return out


def _replace(data: Any, path: tuple[Any, ...], new: Any, *, delete: bool = False) -> Any:
    if not path:
        return new
    head, rest = path[0], path[1:]
    if isinstance(data, dict):
        out = dict(data)
        if delete and not rest:
            out.pop(head, None)
        elif not rest:
            out[head] = new
        else:
            out[head] = _replace(data[head], rest, new, delete=delete)
        return out
    out_list = list(data)
    if delete and not rest:
        out_list.pop(head)
    else:
        out_list[head] = _replace(data[head], rest, new, delete=delete)
    return out_list


@st.composite
def mutated_yaml(draw: st.DrawFn, text: str) -> str:
    """A valid YAML document with one value replaced, one key deleted or added, or raw edits."""
    data = yaml.safe_load(text)
    kind = draw(st.sampled_from(["replace", "delete", "add", "splice", "text"]))
    if kind == "text":
        return draw(st.text(max_size=200))
    if kind == "splice":
        at = draw(st.integers(0, len(text)))
        cut = draw(st.integers(0, 20))
        junk = draw(st.text(alphabet="[]{}:,-&*!|>'\"#% \n\tab01.e", max_size=20))
        return text[:at] + junk + text[at + cut :]
    paths = leaves(data)
    path = draw(st.sampled_from(paths))
    if kind == "delete" and path:
        data = _replace(data, path, None, delete=True)
    elif kind == "add":
        target = draw(st.sampled_from([p for p in paths if _is_dict(data, p)] or [()]))
        key = draw(st.text(max_size=12))
        data = _replace(data, (*target, key), draw(values)) if target else {**data, key: 1}
    else:
        data = _replace(data, path, draw(values))
    return yaml.safe_dump(data, allow_unicode=True)


def _is_dict(data: Any, path: tuple[Any, ...]) -> bool:
    for k in path:
        data = data[k]
    return isinstance(data, dict)


def clean_or_valid(read: Callable[[], Any]) -> Any:
    """Call ``read``: a ToeidError or a result are fine; its allocation must stay bounded."""
    import tracemalloc

    tracemalloc.start()
    try:
        try:
            result = read()
        except ToeidError as err:
            assert str(err).strip() and "\n" not in str(err).strip(), repr(err)
            result = None
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < MEMORY_BOUND, f"allocated {peak / 1e6:.0f} MB"
    return result
