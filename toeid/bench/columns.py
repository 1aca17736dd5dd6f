"""Column names of bench logs: which quantity a header names (time, angle, current…).

Units come from :mod:`toeid.io.columns`, the project's one unit table (``Time (sec)``,
``Current [mA]``, ``joint_deg``, ``t/ms``); this module only knows the words benches use
for each quantity (``theta``, ``encoder``, ``iq``, ``Strom``…).
"""

from __future__ import annotations

from collections.abc import Sequence

from toeid.errors import DataError, ParameterError
from toeid.io.columns import split_name

__all__ = [
    "check_chosen_column",
    "check_unit_option",
    "classify_column",
    "is_index_column",
    "torque_symbol",
]

# The io unit table's quantities under the names bench options use.
_QUANTITY = {
    "time": "time",
    "angle": "angle",
    "angular_velocity": "velocity",
    "current": "current",
}

# The io unit table's quantities as a message names them.
_PHRASES = {
    "time": "a time",
    "angle": "an angle",
    "angular_velocity": "an angular velocity",
    "angular_acceleration": "an angular acceleration",
    "current": "a current",
    "torque": "a torque",
    "length": "a length",
    "velocity": "a linear velocity",
    "acceleration": "a linear acceleration",
    "pixel": "a position in pixels",
}
_OPTION_QUANTITY = {v: k for k, v in _QUANTITY.items()}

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


def torque_symbol(name: str) -> str | None:
    """The torque unit a column's name states (``tau_cmd (Nm)`` → ``N·m``), or None."""
    unit = split_name(name).unit
    return unit.symbol if unit is not None and unit.quantity == "torque" else None


def check_chosen_column(
    names: Sequence[str], index: int, quantity: str, wanted: str | int, *, where: str
) -> None:
    """Refuse a column chosen for a quantity whose name states a unit of another one.

    Args:
        names: The header cells.
        index: The chosen column.
        quantity: What it was chosen for: ``time``, ``angle``, ``velocity`` or ``current``.
        wanted: The option's value (name or index), for the message.
        where: The file, for messages.

    A current column may hold anything but a time, an angle or an angular velocity: a
    log of the commanded torque is fitted with Ki = 1 (:func:`torque_symbol`).

    Raises:
        DataError: ``--current-col 3`` names ``Speed (rad/sec)``, an angular velocity.
    """
    unit = split_name(names[index]).unit
    if unit is None or _QUANTITY.get(unit.quantity) == quantity:
        return
    if quantity == "current" and unit.quantity not in _QUANTITY:
        return  # e.g. a torque, fitted with Ki = 1 (the fit checks it)
    option = f"{quantity}={wanted!r}" if isinstance(wanted, str) else f"{quantity}={wanted}"
    raise DataError(
        f"{where}: {option} names {names[index]!r}, {_PHRASES[unit.quantity]} "
        f"({unit.symbol}), not {_PHRASES[_OPTION_QUANTITY[quantity]]}; choose the "
        f"{quantity} column; the columns are: " + ", ".join(repr(n) for n in names)
    )


def check_unit_option(
    name: str, stated: str | None, quantity: str, given: str | None, *, where: str
) -> None:
    """Refuse a unit option that contradicts the unit a column's name states.

    Args:
        name: The column's header cell.
        stated: The unit its name states (a symbol), or None when it states none.
        quantity: ``time``, ``angle`` or ``current``.
        given: The unit option, or None.
        where: The file, for messages.

    Raises:
        ParameterError: ``angle_unit='deg'`` on a column named ``Angle (rad)``.
    """
    if given is None or stated is None or given == stated:
        return
    raise ParameterError(
        f"{where}: {quantity}_unit='{given}' contradicts column {name!r}, whose name states "
        f"{stated}; drop {quantity}_unit to read it in {stated}, or correct the header if "
        f"the column is in {given}",
        key=f"{quantity}_unit",
    )
