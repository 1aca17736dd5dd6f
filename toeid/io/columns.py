"""Column names and their units: the one unit table for every table toeid reads.

A column name carries its unit in one of these ways (case and spaces do not matter):

- in brackets: ``angle [deg]``, ``Time (ms)``, ``current {mA}``;
- after a slash, as ISO 80000-1 writes a quantity over its unit: ``t/ms``, ``angle / deg``;
- as a suffix after ``_``, ``-``, ``.`` or a space: ``angle_deg``, ``t_s``, ``r_knee_Nm``,
  ``base_vx_m_s`` (underscores may stand for ``/``: ``rad_s`` is rad/s).

The name splits into a *base* (lower case, runs of spaces and ``-`` as ``_``) and a
:class:`Unit`; the unit scales the column's values to SI (:data:`UNITS` lists every
spelling). A bracketed word that is not a unit is kept as ``unit_text`` so a reader can
name it in its error.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Literal

from toeid.errors import DataError

__all__ = [
    "UNITS",
    "AngleUnit",
    "ColumnName",
    "CurrentUnit",
    "TimeUnit",
    "Unit",
    "find_column",
    "parse_unit",
    "split_name",
    "unit_scale",
    "units_of",
]


@dataclass(frozen=True)
class Unit:
    """A unit a column may be in.

    Attributes:
        symbol: Canonical symbol (``ms``, ``deg``, ``N·m``).
        quantity: What it measures: ``time``, ``angle``, ``angular_velocity``,
            ``angular_acceleration``, ``current``, ``torque``, ``length``, ``velocity``,
            ``acceleration`` or ``pixel``.
        scale: Factor to SI (``ms`` → 1e-3); ``None`` when it needs a calibration (encoder
            counts need the counts per revolution).
    """

    symbol: str
    quantity: str
    scale: float | None


_DEG = math.pi / 180.0
# Canonical unit → (quantity, scale to SI, spellings besides the symbol). Spellings are
# compared in lower case with spaces removed.
_TABLE: dict[str, tuple[str, float | None, tuple[str, ...]]] = {
    "s": ("time", 1.0, ("sec", "secs", "second", "seconds")),
    "ms": ("time", 1e-3, ("msec", "millis", "millisecond", "milliseconds")),
    "us": ("time", 1e-6, ("µs", "μs", "usec", "micros", "microsecond", "microseconds")),
    "rad": ("angle", 1.0, ("radian", "radians")),
    "deg": ("angle", _DEG, ("°", "degree", "degrees")),
    "counts": ("angle", None, ("count", "cnt", "ticks", "enc")),
    "rad/s": ("angular_velocity", 1.0, ("rad/sec", "rads", "rad_s")),
    "deg/s": ("angular_velocity", _DEG, ("deg/sec", "°/s", "deg_s")),
    "rpm": ("angular_velocity", 2.0 * math.pi / 60.0, ()),
    "rad/s²": ("angular_acceleration", 1.0, ("rad/s2", "rad/s^2", "rad_s2")),
    "A": ("current", 1.0, ("amp", "amps", "ampere", "amperes")),
    "mA": ("current", 1e-3, ("milliamp", "milliamps")),
    # Driver units: toeid keeps them (the fit's torque constant is then per unit).
    "raw": ("current", 1.0, ("units", "digits")),
    "N·m": ("torque", 1.0, ("nm", "n.m", "n*m", "n-m", "newton_metre", "newton_meter")),
    "mN·m": ("torque", 1e-3, ("mnm", "mn.m", "mn·m")),
    "m": ("length", 1.0, ("metre", "metres", "meter", "meters")),
    "mm": ("length", 1e-3, ()),
    "cm": ("length", 1e-2, ()),
    "m/s": ("velocity", 1.0, ("m_s",)),
    "m/s²": ("acceleration", 1.0, ("m/s2", "m/s^2", "m_s2")),
    "px": ("pixel", 1.0, ("pix", "pixel", "pixels")),
}

#: Every accepted spelling (lower case, no spaces) → its unit.
UNITS: dict[str, Unit] = {
    spelling.lower(): Unit(symbol, quantity, scale)
    for symbol, (quantity, scale, spellings) in _TABLE.items()
    for spelling in (symbol, *spellings)
}

TimeUnit = Literal["s", "ms", "us"]
"""The ``time`` units of the table, as a type (the tests check the two agree)."""
AngleUnit = Literal["rad", "deg", "counts"]
"""The ``angle`` units of the table, as a type."""
CurrentUnit = Literal["A", "mA", "raw"]
"""The ``current`` units of the table, as a type."""

_BRACKETS = re.compile(r"^(.*?)\s*[\(\[\{]\s*([^\)\]\}]*?)\s*[\)\]\}]\s*$")
_SEPARATORS = re.compile(r"[\s_\-./]")


def parse_unit(word: str) -> Unit | None:
    """The unit a word spells (``"Sec"``, ``"mA"``, ``"rad/s"``, ``"N m"``), or None."""
    return UNITS.get(re.sub(r"\s+", "", word).lower())


def unit_scale(quantity: str, symbol: str) -> float:
    """Factor to SI of a unit given by its canonical symbol.

    Args:
        quantity: What it measures (``time``).
        symbol: Its symbol (``ms``).

    Returns:
        The factor.

    Raises:
        KeyError: Not a unit of that quantity with a fixed scale.
    """
    unit = UNITS[symbol.lower()]
    if unit.quantity != quantity or unit.scale is None:
        raise KeyError(symbol)
    return unit.scale


@dataclass(frozen=True)
class ColumnName:
    """A column name split into what it names and its unit.

    Attributes:
        name: The name as written.
        base: What it names, lower case (``"Motor Current (mA)"`` → ``motor_current``).
        unit: Its unit, or None when it has none or an unknown one.
        unit_text: The unit as written when it was bracketed or after a slash but is not
            a known unit (``"kA"``), else None.
    """

    name: str
    base: str
    unit: Unit | None
    unit_text: str | None = None


def _base(text: str) -> str:
    return re.sub(r"[\s\-]+", "_", text.strip().lower()).strip("_")


def split_name(name: str) -> ColumnName:
    """Split a column name into base and unit (see the module docstring).

    Args:
        name: A header cell, e.g. ``"Current (mA)"``, ``"t/ms"``, ``"joint_deg"``.

    Returns:
        The split name; ``"(ms)"`` has an empty base.
    """
    text = name.strip()
    m = _BRACKETS.match(text)
    if m:
        unit = parse_unit(m.group(2))
        return ColumnName(name, _base(m.group(1)), unit, None if unit else m.group(2))
    # The longest tail after a separator that spells a unit: "vel_rad/s" is rad/s,
    # "base_vx_m_s" is m/s, "t/ms" is ms.
    for k, char in enumerate(text):
        if k and _SEPARATORS.match(char):
            unit = parse_unit(text[k + 1 :])
            if unit is not None and text[:k].strip(" _-./"):
                return ColumnName(name, _base(text[:k]), unit)
    return ColumnName(name, _base(text), None)


def find_column(
    names: Sequence[str], bases: Iterable[str], quantities: Iterable[str], *, where: str
) -> tuple[int, Unit] | None:
    """The one column whose base is one of ``bases`` and whose unit measures a quantity.

    Args:
        names: The header cells.
        bases: Accepted bases, lower case (``("t", "time")``).
        quantities: Accepted quantities of its unit (``("torque", "current")``).
        where: The file, for messages.

    Returns:
        Its index and unit, or None when no column matches.

    Raises:
        DataError: Two columns match, or a column of that base has a bracketed unit
            toeid does not know (the message names the column, the unit and the
            accepted units).
    """
    wanted = {b.lower() for b in bases}
    kinds = tuple(quantities)
    hits: list[tuple[int, Unit]] = []
    for k, name in enumerate(names):
        col = split_name(name)
        if col.base not in wanted:
            continue
        if col.unit is None and col.unit_text is not None:
            accepted = [u for q in kinds for u in units_of(q)]
            raise DataError(
                f"{where}: column {name!r}: {col.unit_text!r} is not a unit toeid knows "
                f"here; name it in one of {', '.join(accepted)}"
            )
        if col.unit is not None and col.unit.quantity in kinds:
            hits.append((k, col.unit))
    if len(hits) > 1:
        listed = " and ".join(repr(names[k]) for k, _ in hits)
        raise DataError(f"{where}: columns {listed} name the same thing; keep one of them")
    return hits[0] if hits else None


def units_of(quantity: str) -> list[str]:
    """Canonical symbols of the units of a quantity (for messages)."""
    return [s for s, (q, _, _) in _TABLE.items() if q == quantity]
