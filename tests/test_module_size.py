"""No module of toeid or its CLI grows past 600 lines.

A module holds one concept at the size that concept needs; past 600 lines it has almost
certainly grown a second one. The bound is a backstop, not a target: nothing is to be
split to fit it, only where the concept splits.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 600


def _long_modules(root: Path, limit: int) -> dict[str, int]:
    out = {}
    for package in ("toeid", "cli"):
        for path in sorted((root / package).rglob("*.py")):
            n = len(path.read_text(encoding="utf-8").splitlines())
            if n > limit:
                out[str(path.relative_to(root))] = n
    return out


def test_the_check_counts_lines(tmp_path):
    (tmp_path / "toeid").mkdir()
    (tmp_path / "cli").mkdir()
    (tmp_path / "toeid" / "short.py").write_text("x = 1\n" * 3)
    (tmp_path / "cli" / "long.py").write_text("x = 1\n" * 4)
    assert _long_modules(tmp_path, 3) == {"cli/long.py": 4}


def test_no_module_is_over_600_lines():
    assert _long_modules(ROOT, MAX_LINES) == {}
