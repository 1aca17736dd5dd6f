"""Axis values of a design sweep: ``a,b,c``, ``start:stop:n`` or ``log:start:stop:n``.

This is the one parser of sweep values in toeid. It checks everything that can be checked
on one axis alone: the syntax, empty ranges, NaN and infinities, log ranges that touch
zero, the count, repeated values, and the axis' own domain (K > 0, C ≥ 0, toe length > 0).
Whether a gait value is admissible with the rest of the gait, and a toe length with the
robot's foot, is checked by :mod:`toeid.sweep.design`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from toeid.errors import ParameterError

__all__ = [
    "GAIT_AXES",
    "MAX_AXIS_VALUES",
    "TOE_AXES",
    "Axis",
    "axis_unit",
    "parse_axis_values",
]

#: Most values one axis may hold (a grid is limited as a whole by ``max_points``).
MAX_AXIS_VALUES = 10_000

#: Toe axes and their units: K, C (paper Eq. 9) and the toe link's length, toe axis to
#: the sole tip (:func:`toeid.robot.with_toe_length`).
TOE_AXES: dict[str, str] = {"stiffness": "N·m/rad", "damping": "N·m·s/rad", "toe_length": "m"}

#: Gait-file keys that can be swept, and their units (Table I of the paper).
GAIT_AXES: dict[str, str] = {
    "stride_length": "m",
    "cycle_time": "s",
    "double_support_time": "s",
    "swing_peak_time": "s",
    "heel_rotation_end": "s",
    "toe_rotation_start": "s",
    "ankle_lift": "m",
    "swing_pitch_deg": "deg",
    "heel_off_deg": "deg",
    "heel_strike_deg": "deg",
    "pelvis_behind_at_ss_start": "m",
    "pelvis_ahead_at_ss_end": "m",
    "pelvis_sway_max": "m",
    "pelvis_sway_ds": "m",
    "pelvis_height_max": "m",
    "pelvis_height_min": "m",
}

_FORMS = "a,b,c or start:stop:n or log:start:stop:n"


def axis_unit(name: str) -> str:
    """Unit of an axis (``N·m/rad`` for ``stiffness``, ``deg`` for ``heel_off_deg``…)."""
    return TOE_AXES.get(name) or GAIT_AXES[name]


@dataclass(frozen=True)
class Axis:
    """One swept quantity.

    Attributes:
        name: ``stiffness``, ``damping``, ``toe_length`` or a gait-file key (see
            :data:`GAIT_AXES`).
        values: The values, in the order given, in the axis' unit (:func:`axis_unit`).
        log: Whether the values were given as a log range (the optimiser then searches
            the logarithm; K and C are always searched in log).
    """

    name: str
    values: tuple[float, ...]
    log: bool = False

    def __post_init__(self) -> None:
        if self.name not in TOE_AXES and self.name not in GAIT_AXES:
            raise ParameterError(f"unknown axis {self.name!r}", key=self.name)
        if not self.values:
            raise ParameterError(f"axis {self.name!r} has no value", key=self.name)

    @property
    def unit(self) -> str:
        """The axis' unit."""
        return axis_unit(self.name)

    @property
    def bounds(self) -> tuple[float, float]:
        """Smallest and largest value (the optimiser's search interval)."""
        return (min(self.values), max(self.values))


def parse_axis_values(spec: object, *, name: str, where: str = "") -> Axis:
    """Parse and validate one axis' values.

    Args:
        spec: ``"a,b,c"``, ``"start:stop:n"``, ``"log:start:stop:n"``, a number, or a list
            of numbers (as YAML gives them).
        name: The axis name (``stiffness``, ``damping``, ``toe_length`` or a gait key).
        where: Prefix naming the file and key for messages (``design.yaml:axes.stiffness``).

    Returns:
        The axis.

    Raises:
        ParameterError: Unknown axis, unparsable or empty values, NaN/inf, a log range with
            a bound ≤ 0, a count outside [1, 10,000], a repeated value, or a value outside
            the axis' domain (K > 0, C ≥ 0, toe length > 0).
    """
    label = where or name
    if name not in TOE_AXES and name not in GAIT_AXES:
        known = ", ".join([*TOE_AXES, *GAIT_AXES])
        raise ParameterError(f"{label}: unknown axis {name!r}; known axes: {known}", key=name)

    def fail(why: str) -> ParameterError:
        return ParameterError(f"{label}: {spec!r}: {why}", key=name)

    log = False
    if isinstance(spec, bool):
        raise fail(f"not a number; give {_FORMS}")
    if isinstance(spec, (int, float)):
        values = [float(spec)]
    elif isinstance(spec, Sequence) and not isinstance(spec, str):
        values = []
        for item in spec:
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise fail(f"list item {item!r} is not a number")
            values.append(float(item))
    elif isinstance(spec, str):
        values, log = _parse_text(spec.strip(), fail)
    else:
        raise fail(f"give {_FORMS}")
    if not values:
        raise fail(f"empty; give {_FORMS}")
    bad = [v for v in values if not math.isfinite(v)]
    if bad:
        raise fail(f"{bad[0]} is not a finite number")
    if len(values) > MAX_AXIS_VALUES:
        raise fail(f"{len(values)} values; one axis takes at most {MAX_AXIS_VALUES}")
    seen: set[float] = set()
    for v in values:
        if v in seen:
            raise fail(f"the value {v:g} appears twice; list each value once")
        seen.add(v)
    if name == "stiffness" and min(values) <= 0:
        raise fail(f"toe stiffness K must be > 0 N·m/rad, got {min(values):g}")
    if name == "damping" and min(values) < 0:
        raise fail(f"toe damping C must be >= 0 N·m·s/rad, got {min(values):g}")
    if name == "toe_length" and min(values) <= 0:
        raise fail(f"the toe length must be > 0 m, got {min(values):g}")
    return Axis(name, tuple(values), log)


def _parse_text(text: str, fail: Callable[[str], ParameterError]) -> tuple[list[float], bool]:
    """Values and whether they were a log range, from the text forms."""
    if not text:
        raise fail(f"empty; give {_FORMS}")
    if ":" not in text:
        items = [s.strip() for s in text.split(",")]
        if any(not s for s in items):
            raise fail(f"an empty item between commas; give {_FORMS}")
        try:
            return [float(s) for s in items], False
        except ValueError:
            raise fail(f"not a list of numbers; give {_FORMS}") from None
    parts = [s.strip() for s in text.split(":")]
    log = parts[0].lower() == "log"
    if log:
        parts = parts[1:]
    if len(parts) != 3:
        raise fail(f"a range has three fields; give {_FORMS}")
    try:
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        raise fail(f"start and stop must be numbers; give {_FORMS}") from None
    try:
        count = int(parts[2])
    except ValueError:
        raise fail(f"the count n must be a whole number, got {parts[2]!r}") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise fail("start and stop must be finite numbers")
    if count < 1:
        raise fail(f"empty range: the count n must be >= 1, got {count}")
    if count > MAX_AXIS_VALUES:
        raise fail(f"{count} values; one axis takes at most {MAX_AXIS_VALUES}")
    if count > 1 and start == stop:
        raise fail(f"start equals stop, so the {count} values would all be {start:g}")
    if count == 1 and start != stop:
        raise fail(
            f"n = 1 keeps {start:g} alone and drops the stop {stop:g}; give n >= 2 for a "
            f"range, or the one value {start:g}"
        )
    if log:
        if start <= 0 or stop <= 0:
            raise fail(
                f"a log range needs start and stop > 0, got {start:g} and {stop:g}; "
                "use start:stop:n for a linear range"
            )
        values = np.geomspace(start, stop, count)
        values[0], values[-1] = start, stop  # exact ends, as written
    else:
        values = np.linspace(start, stop, count)
    return [float(v) for v in values], log
