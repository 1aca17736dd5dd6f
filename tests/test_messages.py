"""Library messages name options by keyword; only the commands in cli/ name flags."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import toeid

# a long flag (--plot), or a short one (-o) standing alone as a word of a message
_FLAG = re.compile(r"(?<![\w-])--[a-z]|(?<![\w-])-[a-zA-Z](?![\w-])")
# another program's command line that a message suggests (ffmpeg -i in.mov …) is no flag
_OTHER_COMMAND = re.compile(r"\bffmpeg\b[^)]*")


def _docstrings(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            ids.add(id(body[0].value))
    return ids


def _plot_formats(tree: ast.AST) -> set[int]:
    """Positional string arguments of ``ax.plot(...)``: format strings such as ``"-o"``."""
    return {
        id(arg)
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr == "plot"
        for arg in node.args
    }


def _flag_strings(source: str) -> list[int]:
    tree = ast.parse(source)
    skip = _docstrings(tree) | _plot_formats(tree)
    return [
        node.lineno
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant)
        and isinstance(node.value, str)
        and id(node) not in skip
        and _FLAG.search(_OTHER_COMMAND.sub("", node.value))
    ]


def test_no_library_message_names_a_flag():
    """The library names its options by keyword; cli/ maps them to flags.

    Every string in the code of the library (docstrings aside, which may say which flag
    feeds a parameter, and matplotlib format strings) is checked, in every package and
    top-level module: a long flag (``--plot``) or a bare short one (``-o``) is a hit.
    """
    root = Path(toeid.__file__).parent
    hits = [
        f"{p.relative_to(root)}:{line}"
        for p in sorted(root.rglob("*.py"))
        for line in _flag_strings(p.read_text())
    ]
    assert hits == []


def test_the_check_sees_short_and_long_flags():
    """The pattern catches both kinds of flag, and not a plot format or a hyphenated word."""
    caught = [
        'raise OutputError(f"{dest}: cannot write; choose a writable folder with -o")',
        'check({"-o": out})',
        'msg = "pass -o DIR"',
        'msg = "pass --plot"',
    ]
    passed = [
        'ax.plot(x, y, "-o", ms=2)',
        'msg = "a non-finite value; x-axis in m, e-3 scale"',
        'msg = "-5 is below zero"',
        'msg = "re-encode the clip (e.g. ffmpeg -i in.mov out.mp4)"',
    ]
    assert [bool(_flag_strings(s)) for s in caught] == [True] * len(caught)
    assert [bool(_flag_strings(s)) for s in passed] == [False] * len(passed)
