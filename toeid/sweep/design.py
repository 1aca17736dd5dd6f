"""The design file (schema ``toeid/sweep/1``) of ``toeid sweep`` and ``toeid optimize``.

A design names the base files and the axes to vary::

    schema: toeid/sweep/1
    robot: ../data/robots/surena3_like.yaml   # optional, default the shipped robot
    gait: ../data/gaits/paper_experiment.yaml # optional, default the paper's walk
    toe: toe.yaml                             # optional, default the robot file's K, C
    transmission: transmission.yaml           # optional, default none
    options: {ds_split: pinv, friction: 0.6, dt: 0.005}
    uncertainty: 32                           # optional: toeid optimize's paired draws
    axes:
      stiffness: log:0.2:200:10               # K [N·m/rad]
      damping: log:0.0001:0.1:10              # C [N·m·s/rad]
      toe_length: 0.05:0.10:3                 # toe axis to sole tip [m]
      heel_off_deg: 5:20:4                    # any gait-file key of Table I
      cycle_time: 1.2,1.6,2.0

Paths are relative to the design file. The sweep is the full grid of the axes (the
last axis varies fastest); ``toeid optimize`` searches the box they span. Sweeping
``cycle_time`` alone scales the gait's other times (``double_support_time``,
``swing_peak_time``, ``heel_rotation_end``, ``toe_rotation_start``) with it, so the
walk keeps its shape (the paper's T_d = 0.4·T_c); an axis on one of those times
overrides its scaling. A ``toe_length`` axis stretches the robot's toe link (contact
points, mass, inertia: :func:`toeid.robot.with_toe_length`); its values must lie in
(0, L_ab + L_af] of the robot file's foot.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, overload

from toeid.errors import ParameterError
from toeid.io import load_yaml
from toeid.sweep.axes import GAIT_AXES, TOE_AXES, Axis, parse_axis_values

if TYPE_CHECKING:
    from toeid.gait import GaitParams

__all__ = [
    "DEFAULT_MAX_POINTS",
    "DESIGN_SCHEMA",
    "DS_SPLITS",
    "Design",
    "gait_at",
    "read_design",
]

DESIGN_SCHEMA = "toeid/sweep/1"

#: Largest grid run without ``force`` (``max_points``).
DEFAULT_MAX_POINTS = 100_000

#: Double-support splits (see ``toeid predict --ds-split``).
DS_SPLITS = ("pinv", "zmp", "qp")

#: Gait times that follow ``cycle_time`` when it is swept alone.
SCALED_WITH_CYCLE = (
    "double_support_time",
    "swing_peak_time",
    "heel_rotation_end",
    "toe_rotation_start",
)

_TOP_KEYS = ("schema", "robot", "gait", "toe", "transmission", "options", "axes", "uncertainty")
_OPTION_KEYS = ("ds_split", "friction", "dt")


@dataclass(frozen=True)
class Design:
    """A validated design.

    Attributes:
        path: The design file.
        axes: The swept axes, in file order.
        robot: Robot file (``None``: the shipped robot).
        gait: Gait file (``None``: the shipped paper walk).
        toe: Base ``toe.yaml`` (``None``: the robot file's K and C).
        transmission: ``transmission.yaml`` (``None``: multibody torques only).
        ds_split: Double-support split (``pinv``, ``zmp`` or ``qp``).
        friction: Friction coefficient μ of the contact checks.
        dt: Planner step [s] (``None``: the gait file's).
        uncertainty: Parameter draws N (≥ 2) for ``toeid optimize``'s saving against the
            identified toe (``None``: none; :mod:`toeid.sweep.saving`).
    """

    path: Path
    axes: tuple[Axis, ...]
    robot: Path | None = None
    gait: Path | None = None
    toe: Path | None = None
    transmission: Path | None = None
    ds_split: str = "pinv"
    friction: float = 0.6
    dt: float | None = None
    uncertainty: int | None = None

    def __post_init__(self) -> None:
        if not self.axes:
            raise ParameterError(f"{self.path}:axes: no axis; add at least one", key="axes")
        if self.ds_split not in DS_SPLITS:
            raise ParameterError(
                f"{self.path}:options.ds_split: {self.ds_split!r} is not one of "
                f"{', '.join(DS_SPLITS)}",
                key="options.ds_split",
            )
        if not (math.isfinite(self.friction) and self.friction > 0):
            raise ParameterError(
                f"{self.path}:options.friction: must be > 0, got {self.friction}",
                key="options.friction",
            )
        if self.dt is not None and not (math.isfinite(self.dt) and self.dt > 0):
            raise ParameterError(
                f"{self.path}:options.dt: must be > 0 s, got {self.dt}", key="options.dt"
            )

    @property
    def names(self) -> tuple[str, ...]:
        """Axis names in file order."""
        return tuple(a.name for a in self.axes)

    @property
    def n_points(self) -> int:
        """Number of grid points."""
        return math.prod(len(a.values) for a in self.axes)

    def points(self) -> list[tuple[float, ...]]:
        """The grid, one tuple of axis values per point (last axis fastest)."""
        return list(itertools.product(*(a.values for a in self.axes)))

    def inputs(self) -> list[Path]:
        """The files the design reads (for provenance and output checks)."""
        return [p for p in (self.path, self.robot, self.gait, self.toe, self.transmission) if p]


def gait_at(base: GaitParams, values: dict[str, float]) -> GaitParams:
    """The base gait with some Table I keys replaced.

    A ``cycle_time`` value given without the times in :data:`SCALED_WITH_CYCLE` scales
    them by the same factor (the walk keeps its shape).

    Args:
        base: The gait file's parameters.
        values: Gait key → value (degrees for ``*_deg`` keys, else SI).

    Returns:
        The gait.

    Raises:
        ParameterError: The combination is not a valid gait (e.g. T_d ≥ T_c).
    """
    change: dict[str, Any] = {k: float(v) for k, v in values.items() if k in GAIT_AXES}
    if "cycle_time" in change:
        ratio = change["cycle_time"] / base.cycle_time
        for key in SCALED_WITH_CYCLE:
            change.setdefault(key, getattr(base, key) * ratio)
    if not change:
        return base
    return dataclasses.replace(base, **change)


def read_design(
    path: str | os.PathLike[str],
    *,
    max_points: int = DEFAULT_MAX_POINTS,
    force: bool = False,
) -> Design:
    """Read and validate a design file.

    Every value of every gait axis is checked against the base gait (alone, the other
    axes at their base values), so a value no walk can have is refused here rather than
    turning every point into an error row.

    Args:
        path: The design file.
        max_points: Largest grid accepted without ``force``.
        force: Accept a grid larger than ``max_points``.

    Returns:
        The design.

    Raises:
        ParameterError: Wrong schema, unknown key or axis, bad values, missing files, or
            a grid over ``max_points``; the message names ``file:key``.
    """
    p = Path(path)
    data = load_yaml(p)
    found = data.get("schema")
    if found != DESIGN_SCHEMA:
        what = "missing" if found is None else f"{found!r} is not supported"
        raise ParameterError(
            f"{p}:schema: {what}; a design file starts with 'schema: {DESIGN_SCHEMA}'",
            path=str(p),
            key="schema",
        )
    for key in data:
        if key not in _TOP_KEYS:
            raise ParameterError(
                f"{p}:{key}: unknown key; a design has {', '.join(_TOP_KEYS)}",
                path=str(p),
                key=str(key),
            )
    files = {k: _file(p, data, k) for k in ("robot", "gait", "toe", "transmission")}
    options = data.get("options") or {}
    if not isinstance(options, dict):
        raise ParameterError(f"{p}:options: expected a mapping", path=str(p), key="options")
    for key in options:
        if key not in _OPTION_KEYS:
            raise ParameterError(
                f"{p}:options.{key}: unknown option; options are {', '.join(_OPTION_KEYS)}",
                path=str(p),
                key=f"options.{key}",
            )
    raw_axes = data.get("axes")
    if not isinstance(raw_axes, dict) or not raw_axes:
        raise ParameterError(
            f"{p}:axes: expected a mapping of axis → values (e.g. stiffness: log:0.2:200:10)",
            path=str(p),
            key="axes",
        )
    axes = []
    for name, spec in raw_axes.items():
        try:
            axes.append(parse_axis_values(spec, name=str(name), where=f"{p}:axes.{name}"))
        except ParameterError as err:
            raise ParameterError(str(err), path=str(p), key=f"axes.{name}") from None
    design = Design(
        path=p,
        axes=tuple(axes),
        ds_split=str(options.get("ds_split", "pinv")),
        friction=_number(p, options, "friction", 0.6),
        dt=_number(p, options, "dt", None),
        uncertainty=_draws(p, data.get("uncertainty")),
        **files,
    )
    n = design.n_points
    if n > max_points and not force:
        sizes = " × ".join(str(len(a.values)) for a in axes)
        raise ParameterError(
            f"{p}:axes: the grid has {n:,} points ({sizes}), over max_points={max_points}; "
            "use fewer values, raise max_points or pass force=True",
            path=str(p),
            key="axes",
        )
    _check_gait_values(design)
    _check_toe_lengths(design)
    return design


def _draws(design: Path, value: object) -> int | None:
    """The ``uncertainty`` key: a number of draws N >= 2, or absent."""
    if value is None:
        return None
    from toeid.dynamics.options import MAX_DRAWS

    if isinstance(value, bool) or not isinstance(value, int) or not 2 <= value <= MAX_DRAWS:
        raise ParameterError(
            f"{design}:uncertainty: expected a number of draws >= 2 (one draw has no "
            f"spread) and <= {MAX_DRAWS:,} (each draw is two whole walks), got {value!r}",
            path=str(design),
            key="uncertainty",
        )
    return value


def _file(design: Path, data: Mapping[str, object], key: str) -> Path | None:
    value = data.get(key)
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise ParameterError(
            f"{design}:{key}: expected a file path, got {value!r}", path=str(design), key=key
        )
    target = Path(value).expanduser()
    if not target.is_absolute():
        target = design.parent / target
    if not target.is_file():
        raise ParameterError(
            f"{design}:{key}: {target} not found (paths are relative to the design file)",
            path=str(design),
            key=key,
        )
    return target


@overload
def _number(design: Path, options: Mapping[str, object], key: str, default: float) -> float: ...
@overload
def _number(
    design: Path, options: Mapping[str, object], key: str, default: None
) -> float | None: ...
def _number(
    design: Path, options: Mapping[str, object], key: str, default: float | None
) -> float | None:
    """A number option; ``null`` is only allowed where the default is ``None``."""
    value = options.get(key, default)
    if value is None and default is None:
        return None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    raise ParameterError(
        f"{design}:options.{key}: expected a number, got {value!r}",
        path=str(design),
        key=f"options.{key}",
    )


def _check_gait_values(design: Design) -> None:
    """Refuse gait-axis values that no walk can have (each alone on the base gait)."""
    gait_axes = [a for a in design.axes if a.name in GAIT_AXES]
    if not gait_axes and design.dt is None:
        return
    from toeid.gait import read_gait_file

    base = read_gait_file(design.gait)
    if design.dt is not None:
        try:
            base = dataclasses.replace(base, dt=design.dt)
        except ParameterError as err:
            raise ParameterError(
                f"{design.path}:options.dt: {err}", path=str(design.path), key="options.dt"
            ) from None
    for axis in gait_axes:
        for value in axis.values:
            try:
                gait_at(base, {axis.name: value})
            except ParameterError as err:
                key = f" ({err.key})" if err.key and err.key != axis.name else ""
                raise ParameterError(
                    f"{design.path}:axes.{axis.name}: {value:g} {axis.unit} gives no valid "
                    f"gait{key}: {err}",
                    path=str(design.path),
                    key=f"axes.{axis.name}",
                ) from None


def _check_toe_lengths(design: Design) -> None:
    """Refuse toe lengths the robot file's foot cannot carry (see ``max_toe_length``)."""
    axis = next((a for a in design.axes if a.name == "toe_length"), None)
    if axis is None:
        return
    from toeid.robot import DEFAULT_ROBOT, max_toe_length, read_robot_file

    robot_file = design.robot or DEFAULT_ROBOT
    try:
        foot = read_robot_file(robot_file).foot
    except ParameterError as err:
        raise ParameterError(
            f"{design.path}:robot: {err}", path=str(design.path), key="robot"
        ) from None
    longest = max_toe_length(foot)
    too_long = [v for v in axis.values if v > longest]
    if too_long:
        raise ParameterError(
            f"{design.path}:axes.toe_length: {max(too_long):g} m is longer than the foot "
            f"allows: at most the sole behind the toe axis, L_ab + L_af = "
            f"{foot.ankle_to_heel:g} + {foot.ankle_to_toe_joint:g} = {longest:g} m "
            f"({robot_file})",
            path=str(design.path),
            key="axes.toe_length",
        )


#: Axes a design can name (for messages and the README).
KNOWN_AXES = (*TOE_AXES, *GAIT_AXES)
