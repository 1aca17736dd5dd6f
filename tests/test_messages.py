"""Library messages name options by keyword; only the commands in cli/ name flags."""

from __future__ import annotations


def test_no_library_message_names_a_flag():
    """The library names its options by keyword; cli/ maps them to flags.

    Every string in the code of these packages (docstrings aside, which may say
    which flag feeds a parameter) is checked, in every package of the library.
    """
    import ast
    import re
    from pathlib import Path

    import toeid

    def docstrings(tree: ast.AST) -> set[int]:
        ids = set()
        for node in ast.walk(tree):
            body = getattr(node, "body", None)
            if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
                ids.add(id(body[0].value))
        return ids

    root = Path(toeid.__file__).parent
    hits = []
    for package in sorted(p.name for p in root.iterdir() if (p / "__init__.py").exists()):
        for p in sorted((root / package).glob("*.py")):
            tree = ast.parse(p.read_text())
            skip = docstrings(tree)
            hits += [
                f"{p.relative_to(root)}:{node.lineno}"
                for node in ast.walk(tree)
                if isinstance(node, ast.Constant)
                and isinstance(node.value, str)
                and id(node) not in skip
                and re.search(r"(?<![\w-])--[a-z]", node.value)
            ]
    assert hits == []
