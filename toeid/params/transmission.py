"""``transmission.yaml`` (schema ``toeid/transmission/1``): per-joint drive models.

Each joint's transmission follows the paper's Eq. 12, I = J·θ̈ + C·θ̇ + B·sgn(θ̇)
and τ = Ki·I. Written by ``toeid bench-fit``, read by ``toeid predict``.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from toeid.errors import ParameterError
from toeid.io.paramfile import read_param_file

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "TRANSMISSION_SCHEMA",
    "JointTransmission",
    "TransmissionFile",
    "check_joint_name",
    "read_transmission_file",
]

TRANSMISSION_SCHEMA = "toeid/transmission/1"
_JOINT_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def check_joint_name(name: str) -> None:
    """Refuse a joint name that is not an identifier ``[A-Za-z_][A-Za-z0-9_]*``.

    Joint names become YAML keys and CSV column prefixes (``<joint>_A``), so they must
    be plain identifiers like ``knee`` or ``r_hip_yaw``.

    Raises:
        ParameterError: ``name`` is empty or holds other characters.
    """
    if not _JOINT_NAME.fullmatch(name):
        shown = repr(name) if len(name) <= 40 else repr(name[:40]) + "…"
        raise ParameterError(
            f"joint name {shown} is not an identifier; use letters, digits and '_', "
            "not starting with a digit (e.g. knee, r_hip_yaw)"
        )


@dataclass(frozen=True)
class TransmissionUnits:
    """Units of a joint entry; ``current`` is ``A`` unless the log was in raw driver units.

    Attributes:
        current: ``A`` or ``raw``.
        torque_constant: Unit of Ki, e.g. ``N·m/A``.
        inertia: Unit of J, e.g. ``A·s²/rad``.
        viscous: Unit of C, e.g. ``A·s/rad``.
        coulomb: Unit of B, e.g. ``A``.
    """

    current: Literal["A", "raw"] = "A"
    torque_constant: str = "N·m/A"
    inertia: str = "A·s²/rad"
    viscous: str = "A·s/rad"
    coulomb: str = "A"


@dataclass(frozen=True)
class JointTransmission:
    """One joint's identified transmission (Eq. 12).

    Attributes:
        torque_constant: Ki in [N·m per current unit].
        inertia: J in [current unit·s²/rad].
        viscous: C in [current unit·s/rad].
        coulomb: B in [current unit] (symmetric, or the mean of B+ and B−).
        coulomb_positive: B+ for θ̇ > 0 when fitted asymmetrically.
        coulomb_negative: B− for θ̇ < 0 when fitted asymmetrically (a magnitude).
        offset: Constant current offset when fitted, in [current unit].
        units: Units of the numbers above.
        trials: Per-trial fits.
        spread: Across-trial statistics (mean, sd, consistency %).
        fit: Pooled-fit diagnostics (covariance sd, condition number, NRMSE, ...).
        sensitivity: How J, C, B move with filter cutoff and dead zone.
        warnings: Warnings raised during the fit.
    """

    torque_constant: float
    inertia: float
    viscous: float
    coulomb: float
    coulomb_positive: float | None = None
    coulomb_negative: float | None = None
    offset: float | None = None
    units: TransmissionUnits = field(default_factory=TransmissionUnits)
    trials: list[dict[str, Any]] = field(default_factory=list)
    spread: dict[str, Any] = field(default_factory=dict)
    fit: dict[str, Any] = field(default_factory=dict)
    sensitivity: list[dict[str, Any]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.torque_constant > 0:
            raise ParameterError(
                f"Ki must be > 0 [N·m per current unit], got {self.torque_constant}",
                key="torque_constant",
            )
        # Eq. 12's J, C and B are an inertia and two friction magnitudes: never negative.
        for name, symbol in (("inertia", "J"), ("viscous", "C"), ("coulomb", "B")):
            value = getattr(self, name)
            if not value >= 0:
                raise ParameterError(
                    f"{symbol} must be >= 0 (a negative {name} is not physical), got {value}; "
                    "refit the joint",
                    key=name,
                )
        # τ = Ki·I must be a number for every term: Ki = 1e308 makes Ki·C overflow to inf.
        for name in ("inertia", "viscous", "coulomb", "coulomb_positive", "coulomb_negative"):
            value = getattr(self, name)
            if value is None:
                continue
            if not math.isfinite(value) or not math.isfinite(self.torque_constant * value):
                raise ParameterError(
                    f"Ki·{name} = {self.torque_constant:g} × {value:g} is not a finite torque "
                    "model; check the torque constant Ki (N·m per current unit, e.g. 5.9)",
                    key="torque_constant",
                )
        if self.offset is not None and not math.isfinite(self.torque_constant * self.offset):
            raise ParameterError(
                f"Ki·offset = {self.torque_constant:g} × {self.offset:g} is not finite; "
                "check the torque constant Ki",
                key="torque_constant",
            )
        if (self.coulomb_positive is None) != (self.coulomb_negative is None):
            missing = "coulomb_negative" if self.coulomb_negative is None else "coulomb_positive"
            raise ParameterError(
                "asymmetric Coulomb friction needs both coulomb_positive and coulomb_negative",
                key=missing,
            )
        _check_asymmetric(self)
        _check_stated_spread(self)
        if self.units.current != "A" and self.units.torque_constant == "N·m/A":
            raise ParameterError(
                f"current is in '{self.units.current}' units but torque_constant is in N·m/A; "
                "give Ki per raw current unit and set units.torque_constant accordingly",
                key="units.torque_constant",
            )

    def current(self, qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]:
        """Model current I = J·θ̈ + C·θ̇ + B·sgn(θ̇) (+ offset) for arrays of rate and acceleration.

        Args:
            qd: Joint velocity in [rad/s].
            qdd: Joint acceleration in [rad/s²].

        Returns:
            Current in the file's current unit, same shape as ``qd``.
        """
        import numpy as np

        qd = np.asarray(qd, dtype=float)
        sign = np.sign(qd)
        if self.coulomb_positive is not None and self.coulomb_negative is not None:
            friction = np.where(qd > 0, self.coulomb_positive, 0.0) - np.where(
                qd < 0, self.coulomb_negative, 0.0
            )
        else:
            friction = self.coulomb * sign
        out = self.inertia * np.asarray(qdd) + self.viscous * qd + friction + (self.offset or 0.0)
        return np.asarray(out, dtype=float)

    def torque(self, qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]:
        """Transmission torque τ_tr = Ki·I in [N·m] (Eq. 12)."""
        return self.torque_constant * self.current(qd, qdd)


def _check_asymmetric(entry: JointTransmission) -> None:
    """B+ and B− are friction magnitudes, and ``coulomb`` is their mean (as written)."""
    if entry.coulomb_positive is None or entry.coulomb_negative is None:
        return
    for name in ("coulomb_positive", "coulomb_negative"):
        value = getattr(entry, name)
        if not value >= 0:
            raise ParameterError(
                f"must be >= 0 (a friction magnitude; the model subtracts B− for θ̇ < 0), "
                f"got {value}",
                key=name,
            )
    mean = 0.5 * (entry.coulomb_positive + entry.coulomb_negative)
    if not math.isclose(entry.coulomb, mean, rel_tol=1e-3, abs_tol=1e-12):
        raise ParameterError(
            f"coulomb {entry.coulomb:g} disagrees with the mean of coulomb_positive "
            f"{entry.coulomb_positive:g} and coulomb_negative {entry.coulomb_negative:g} "
            f"= {mean:g}; the prediction uses B+ and B−: edit those, or set coulomb to {mean:g}",
            key="coulomb",
        )


#: Parameters of a trial entry and of the pooled fit's stated sd (``toeid predict
#: --uncertainty`` draws J, C, B from them).
_SPREAD_KEYS = ("inertia", "viscous", "coulomb", "coulomb_positive", "coulomb_negative", "offset")


def _stated_number(value: object, key: str, *, scale: float) -> float | None:
    """A stated estimate: ``None`` (not identified), or a number that stays finite squared.

    ``scale`` is Ki: the draws form the covariance of Ki·value.
    """
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(f"expected a number or null, got {str(value)[:80]!r}", key=key)
    if not math.isfinite(value * value * scale * scale):
        raise ParameterError(
            f"expected a finite number of a sensible size, got {value:g}; refit the joint",
            key=key,
        )
    return float(value)


def _check_stated_spread(entry: JointTransmission) -> None:
    """The per-trial estimates and the pooled fit's sd and correlations the draws use."""
    ki = entry.torque_constant
    for i, trial in enumerate(entry.trials):  # each a mapping (the loader checks)
        for name in _SPREAD_KEYS:
            _stated_number(trial.get(name), f"trials[{i}].{name}", scale=ki)
    for key, number in _stated_mapping(entry.fit, "pooled_covariance_sd", scale=ki):
        if number < 0:
            raise ParameterError(f"a standard deviation must be >= 0, got {number}", key=key)
    for key, number in _stated_mapping(entry.fit, "estimate_correlation", scale=1.0):
        if not -1.0 <= number <= 1.0:
            raise ParameterError(
                f"must lie in [-1, 1] (a correlation coefficient), got {number}", key=key
            )


def _stated_mapping(
    fit: Mapping[str, Any], name: str, *, scale: float
) -> Iterator[tuple[str, float]]:
    """The dotted key and number of each entry of the mapping ``fit.<name>`` (if given)."""
    values = fit.get(name)
    if values is None:
        return
    if not isinstance(values, dict):
        raise ParameterError("expected a mapping", key=f"fit.{name}")
    for entry, value in values.items():
        key = f"fit.{name}.{entry}"
        number = _stated_number(value, key, scale=scale)
        if number is not None:
            yield key, number


@dataclass(frozen=True)
class TransmissionFile:
    """Content of a ``transmission.yaml`` file.

    Attributes:
        joints: Joint name → its transmission.
        provenance: Input files with SHA-256, options, toeid version.
    """

    joints: dict[str, JointTransmission]
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.joints:
            raise ParameterError(
                "no joint entries; give one per joint (toeid bench-fit writes one from its "
                "bench logs)",
                key="joints",
            )
        for name in self.joints:
            try:
                check_joint_name(name)
            except ParameterError as err:
                raise ParameterError(str(err), key="joints") from err


def read_transmission_file(path: str | os.PathLike[str]) -> TransmissionFile:
    """Read and validate a ``transmission.yaml`` file.

    Args:
        path: The file.

    Returns:
        The validated content.

    Raises:
        ParameterError: Wrong schema, unknown or missing key, wrong type or value.
    """
    return read_param_file(path, TransmissionFile, schema=TRANSMISSION_SCHEMA)
