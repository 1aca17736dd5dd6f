"""Column names of bench logs: which quantity a header names, and in what unit.

Names carry units in many ways: ``Time (sec)``, ``Current [A]``, ``joint_deg``, ``t_ms``.
A header is split into a base word and a unit word; the base word names the quantity
(time, angle, velocity, current, trial) and the unit word its unit.
"""

from __future__ import annotations

import math
import re

__all__ = [
    "CURRENT_SCALE",
    "TIME_SCALE",
    "VELOCITY_SCALE",
    "classify_column",
    "is_index_column",
    "split_unit",
]

TIME_SCALE = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
CURRENT_SCALE = {"A": 1.0, "mA": 1e-3, "raw": 1.0}

# Unit words as they appear in column names, mapped to toeid's unit names.
_UNIT_WORDS: dict[str, tuple[str, str]] = {
    "s": ("time", "s"),
    "sec": ("time", "s"),
    "secs": ("time", "s"),
    "second": ("time", "s"),
    "seconds": ("time", "s"),
    "ms": ("time", "ms"),
    "msec": ("time", "ms"),
    "millis": ("time", "ms"),
    "us": ("time", "us"),
    "usec": ("time", "us"),
    "µs": ("time", "us"),
    "micros": ("time", "us"),
    "rad": ("angle", "rad"),
    "radian": ("angle", "rad"),
    "radians": ("angle", "rad"),
    "deg": ("angle", "deg"),
    "degree": ("angle", "deg"),
    "degrees": ("angle", "deg"),
    "counts": ("angle", "counts"),
    "count": ("angle", "counts"),
    "cnt": ("angle", "counts"),
    "ticks": ("angle", "counts"),
    "enc": ("angle", "counts"),
    "rad/s": ("velocity", "rad/s"),
    "rad/sec": ("velocity", "rad/s"),
    "rads": ("velocity", "rad/s"),
    "deg/s": ("velocity", "deg/s"),
    "deg/sec": ("velocity", "deg/s"),
    "rpm": ("velocity", "rpm"),
    "a": ("current", "A"),
    "amp": ("current", "A"),
    "amps": ("current", "A"),
    "ampere": ("current", "A"),
    "ma": ("current", "mA"),
    "milliamp": ("current", "mA"),
    "units": ("current", "raw"),
    "raw": ("current", "raw"),
    "digits": ("current", "raw"),
}
VELOCITY_SCALE = {"rad/s": 1.0, "deg/s": math.pi / 180.0, "rpm": 2.0 * math.pi / 60.0}

# Base words (unit removed, lower case) that name each quantity.
_NAMES: dict[str, tuple[str, ...]] = {
    "time": ("t", "time", "timestamp", "stamp", "times", "elapsed", "sec", "seconds", "zeit"),
    "angle": (
        *("theta", "angle", "pos", "position", "q", "joint", "joint_pos", "encoder", "enc"),
        "winkel",
    ),
    "velocity": (
        *("speed", "velocity", "vel", "omega", "qd", "dq", "theta_dot", "joint_vel"),
        "geschwindigkeit",
    ),
    "current": ("i", "current", "cur", "amps", "iq", "i_q", "motor_current", "curr", "strom"),
    "trial": ("trial", "run", "experiment", "trial_id"),
}


def split_unit(name: str) -> tuple[str, str | None]:
    """Split ``"Time (sec)"`` → ``("time", "sec")``, ``"joint_deg"`` → ``("joint", "deg")``."""
    text = name.strip().lower()
    m = re.match(r"^(.*?)\s*[\(\[\{]\s*([^\)\]\}]*)\s*[\)\]\}]\s*$", text)
    if m:
        return m.group(1).strip(" _-"), m.group(2).strip()
    m = re.match(r"^(.*?)[\s_\-\.]+([a-zµ/]+)$", text)
    if m and m.group(2) in _UNIT_WORDS:
        return m.group(1).strip(" _-"), m.group(2)
    return text, None


def classify_column(name: str) -> tuple[str | None, str | None]:
    """The quantity and unit a column name stands for.

    Args:
        name: A header cell, e.g. ``"Current (units)"`` or ``"joint_deg"``.

    Returns:
        (quantity, unit): quantity one of ``time``, ``angle``, ``velocity``, ``current``,
        ``trial`` or ``None``; unit a toeid unit name or ``None`` when the name has none.
    """
    base, unit_word = split_unit(name)
    unit = _UNIT_WORDS.get(unit_word) if unit_word else None
    for quantity, words in _NAMES.items():
        if base in words:
            if unit is not None and unit[0] != quantity:
                # "pos (rad/s)" is a velocity; "speed (rad/s)" agrees. Trust the unit.
                if quantity in ("angle", "velocity") and unit[0] in ("angle", "velocity"):
                    return unit[0], unit[1]
                return quantity, None
            return quantity, unit[1] if unit else None
    if base == "" and unit is not None:  # a bare unit as the name, e.g. "ms"
        return unit[0], unit[1]
    if unit is not None and unit[0] in ("time", "current") and base in ("", "value"):
        return unit[0], unit[1]
    return None, None


def is_index_column(name: str) -> bool:
    """Whether a header names a row-index column (``Unnamed: 0``, ``index``, empty)."""
    low = name.strip().lower()
    return low == "" or low.startswith("unnamed:") or low in ("index", "idx", "row", "sample")
