"""Column names of bench logs: which quantity a header names (time, angle, current…).

Units come from :mod:`toeid.io.columns`, the project's one unit table (``Time (sec)``,
``Current [mA]``, ``joint_deg``, ``t/ms``); this module only knows the words benches use
for each quantity (``theta``, ``encoder``, ``iq``, ``Strom``…).
"""

from __future__ import annotations

from toeid.io.columns import split_name

__all__ = ["classify_column", "is_index_column"]

# The io unit table's quantities under the names bench options use.
_QUANTITY = {
    "time": "time",
    "angle": "angle",
    "angular_velocity": "velocity",
    "current": "current",
}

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


def classify_column(name: str) -> tuple[str | None, str | None]:
    """The quantity and unit a column name stands for.

    Args:
        name: A header cell, e.g. ``"Current (units)"`` or ``"joint_deg"``.

    Returns:
        (quantity, unit): quantity one of ``time``, ``angle``, ``velocity``, ``current``,
        ``trial`` or ``None``; unit a symbol of :data:`toeid.io.columns.UNITS` or ``None``
        when the name has none (or one of no bench quantity).
    """
    col = split_name(name)
    kind = _QUANTITY.get(col.unit.quantity) if col.unit else None
    unit = (kind, col.unit.symbol) if kind and col.unit else None
    for quantity, words in _NAMES.items():
        if col.base in words:
            if unit is not None and unit[0] != quantity:
                # "pos (rad/s)" is a velocity; "speed (rad/s)" agrees. Trust the unit.
                if quantity in ("angle", "velocity") and unit[0] in ("angle", "velocity"):
                    return unit
                return quantity, None
            return quantity, unit[1] if unit else None
    if unit is not None and unit[0] in ("time", "current") and col.base in ("", "value"):
        return unit  # a bare unit as the name, e.g. "(ms)"
    return None, None


def is_index_column(name: str) -> bool:
    """Whether a header names a row-index column (``Unnamed: 0``, ``index``, empty)."""
    low = name.strip().lower()
    return low == "" or low.startswith("unnamed:") or low in ("index", "idx", "row", "sample")
