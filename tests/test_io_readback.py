"""A writer's read-back of its own dump (``parse_own_yaml``) sees what ``parse_yaml`` sees."""

from __future__ import annotations

import random

import pytest
import yaml

from toeid.io.paramfile import dump_yaml
from toeid.io.safeyaml import RefusedYaml, parse_own_yaml, parse_yaml

#: Texts that YAML reads as something else unless quoted, and ones that fold or escape.
TRICKY = [
    *("", "yes", "no", "on", "off", "true", "null", "~", "1:30", "010", "0o17", "0x1f"),
    *("1e-7", ".inf", "-.inf", ".nan", "1_000", "2024-01-01", "<<", "-", "---", "..."),
    *("a: b", "#x", " lead", "trail ", "a\nb", "a\n", "\n", "'q'", '"q"', "@x", "`x", "|"),
    *("x" * 150, " ".join(["word"] * 40), "N·m·s²/rad²", "ω\u2028ζ\x85", "tab\there"),
]
ALPHABET = [*"ab Z09:#-?!&*%@`'\",.[]{}|>~=\\/\t\n", "\x85", "\u2028", "é", "·", "🙂", "\ufeff"]


def _bodies() -> list[dict[str, object]]:
    rng = random.Random(0)
    out: list[dict[str, object]] = []
    for s in TRICKY:
        out += [{"k": s}, {s or "empty": 1}, {"l": [s, s]}, {"n": {"m": s}}]
    for _ in range(300):
        s = "".join(rng.choice(ALPHABET) for _ in range(rng.randint(0, 130)))
        out.append(
            {
                "text": s,
                "numbers": [s, 1.5, None, True, -3, 1e300, float("inf"), -0.0, 10**30, 1e-320],
                "nested": {"x": s, s: [[]], "empty": {}},
            }
        )
    return out


def _nested(levels: int) -> list[object]:
    out: list[object] = []
    for _ in range(levels - 1):
        out = [out]
    return out


def _same(a: object, b: object) -> bool:
    """Equal values of equal types all the way down (1 and 1.0 and True differ)."""
    return repr(a) == repr(b)


@pytest.mark.parametrize("body", _bodies())
def test_a_dump_reads_back_the_same_through_both_parsers(body):
    text = dump_yaml(body)
    assert _same(parse_own_yaml(text), parse_yaml(text))


@pytest.mark.parametrize(
    "value, message",
    [
        ({1, 2}, "tag '!!set'"),
        (b"bytes", "tag '!!binary'"),
        (_nested(70), "nested deeper than 64 levels"),
    ],
    ids=["set", "bytes", "deep"],
)
def test_what_parse_yaml_refuses_the_read_back_refuses_with_the_same_words(value, message):
    text = yaml.dump({"v": value}, Dumper=yaml.SafeDumper)
    for parse in (parse_yaml, parse_own_yaml):
        with pytest.raises(RefusedYaml, match=message):
            parse(text)
