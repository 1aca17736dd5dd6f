"""``toe.yaml`` (schema ``toeid/toe/1``): a passive toe joint's spring and damper.

Written by ``toeid video``, read by ``toeid gait`` and ``toeid predict``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

from toeid.errors import ParameterError
from toeid.io.paramfile import read_param_file

__all__ = ["TOE_SCHEMA", "ToeFile", "ToeJointParams", "read_toe_file"]

TOE_SCHEMA = "toeid/toe/1"


def _positive(name: str, value: float) -> None:
    if not value > 0:
        raise ParameterError(f"must be > 0, got {value}", key=name)


def _non_negative(name: str, value: float | None) -> None:
    if value is not None and not value >= 0:
        raise ParameterError(f"must be >= 0, got {value}", key=name)


def _check_damping_model(block: dict[str, Any]) -> None:
    """Coefficients of an amplitude-dependent damping model are finite and ≥ 0."""
    coefficients = block.get("coefficients", {})
    if not isinstance(coefficients, dict):
        raise ParameterError("must be a mapping of terms", key="damping_model.coefficients")
    for term, values in coefficients.items():
        if not isinstance(values, dict):
            raise ParameterError("must be a mapping", key=f"damping_model.coefficients.{term}")
        for name, value in values.items():
            key = f"damping_model.coefficients.{term}.{name}"
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise ParameterError(f"expected a number, got {str(value)[:80]!r}", key=key)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"must be a finite number >= 0, got {value}", key=key)


@dataclass(frozen=True)
class ToeJointParams:
    """A passive toe joint identified from free vibration (paper §2, Eq. 1).

    Attributes:
        stiffness: K in [N·m/rad].
        damping: C in [N·m·s/rad].
        inertia: J, the toe link's moment of inertia about the joint, in [kg·m²].
        natural_frequency: ωn in [rad/s].
        damping_ratio: ζ, dimensionless.
        r_squared: Coefficient of determination of the decay fit.
        stiffness_sd: Standard uncertainty of K in [N·m/rad].
        damping_sd: Standard uncertainty of C in [N·m·s/rad].
        inertia_sd: Standard uncertainty of J in [kg·m²] (as given by the user).
        natural_frequency_sd: Standard uncertainty of ωn in [rad/s].
        damping_ratio_sd: Standard uncertainty of ζ.
        rest_angle: Equilibrium angle of the toe in the clip's frame, in [rad].
        method: Identification method of the headline values (e.g. ``nls``).
        cramer_rao: Cramér–Rao bounds and the noise they assume.
        log_decrement: The paper's Eq. 1 block (n, T, δ, ωn, ζ).
        damping_model: The damping diagnosis: ``verdict``, and (files written since the
            amplitude-dependent model) ``model`` (terms chosen by BIC), ``coefficients``
            (viscous ``damping_ratio``; Coulomb ``friction_over_stiffness`` [signal unit];
            quadratic ``drag`` [1/signal unit] and ``drag_torque_coefficient``
            [N·m·s²/rad²]), ``units``, ``amplitude_range``, ``equivalent_damping_ratio``
            (ζ at several amplitudes) and ``statement``. Older files hold only the
            verdict and the ΔA-on-A regression; both read alike.
        cycles: Per-cycle amplitude and frequency.
        warnings: Warnings raised during identification.
        coulomb_friction: Dry-friction torque F in [N·m] when the decay is amplitude-dependent
            (then ``damping`` is the viscous part of a viscous + Coulomb fit).
        coulomb_friction_sd: Standard uncertainty of F in [N·m].
        stiffness_damping_correlation: Correlation coefficient of the K and C estimates,
            which ``toeid video`` propagates from the same covariance of (J, ζ, ωn) as
            their sd (:func:`toeid.vibration.uncertainty.stiffness_damping_correlation`;
            ``None``: not stated, and ``toeid predict --uncertainty`` then draws them
            independently).
        fit: The decay fit behind the values: segment, signal unit, residual noise.
    """

    stiffness: float
    damping: float
    inertia: float
    natural_frequency: float
    damping_ratio: float
    r_squared: float | None = None
    stiffness_sd: float | None = None
    damping_sd: float | None = None
    inertia_sd: float | None = None
    natural_frequency_sd: float | None = None
    damping_ratio_sd: float | None = None
    rest_angle: float | None = None
    method: str = "nls"
    cramer_rao: dict[str, Any] = field(default_factory=dict)
    log_decrement: dict[str, Any] = field(default_factory=dict)
    damping_model: dict[str, Any] = field(default_factory=dict)
    cycles: list[dict[str, Any]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    coulomb_friction: float | None = None
    coulomb_friction_sd: float | None = None
    stiffness_damping_correlation: float | None = None
    fit: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _positive("stiffness", self.stiffness)
        _positive("inertia", self.inertia)
        _positive("natural_frequency", self.natural_frequency)
        _non_negative("damping", self.damping)
        _non_negative("damping_ratio", self.damping_ratio)
        for name in (
            "stiffness_sd",
            "damping_sd",
            "inertia_sd",
            "natural_frequency_sd",
            "damping_ratio_sd",
            "coulomb_friction",
            "coulomb_friction_sd",
        ):
            _non_negative(name, getattr(self, name))
        if self.r_squared is not None and not self.r_squared <= 1:
            raise ParameterError(
                f"must be <= 1 (a coefficient of determination), got {self.r_squared}",
                key="r_squared",
            )
        _check_damping_model(self.damping_model)
        rho = self.stiffness_damping_correlation
        if rho is not None and not -1.0 <= rho <= 1.0:
            raise ParameterError(
                f"must lie in [-1, 1] (a correlation coefficient), got {rho}",
                key="stiffness_damping_correlation",
            )
        expected = self.inertia * self.natural_frequency**2
        if not math.isclose(self.stiffness, expected, rel_tol=0.02):
            raise ParameterError(
                f"stiffness {self.stiffness:.6g} disagrees with inertia·natural_frequency² "
                f"= {expected:.6g} (K = J·ωn²); fix one of the three",
                key="stiffness",
            )
        # within 25 %: C written to one significant figure (the paper's 0.0004 for
        # 0.000416) passes, a slipped exponent does not
        expected = 2 * self.damping_ratio * self.inertia * self.natural_frequency
        if not math.isclose(self.damping, expected, rel_tol=0.25, abs_tol=1e-12):
            raise ParameterError(
                f"damping {self.damping:.6g} disagrees with 2·damping_ratio·inertia·"
                f"natural_frequency = {expected:.6g} (C = 2ζ·J·ωn); fix one of them",
                key="damping",
            )


@dataclass(frozen=True)
class ToeFile:
    """Content of a ``toe.yaml`` file.

    Attributes:
        toe_joint: The identified joint.
        provenance: Input file, its SHA-256, frame count, time base, toeid version.
    """

    toe_joint: ToeJointParams
    provenance: dict[str, Any] = field(default_factory=dict)


def read_toe_file(path: str | os.PathLike[str]) -> ToeFile:
    """Read and validate a ``toe.yaml`` file.

    Args:
        path: The file.

    Returns:
        The validated content.

    Raises:
        ParameterError: Wrong schema, unknown or missing key, wrong type or value.
    """
    return read_param_file(path, ToeFile, schema=TOE_SCHEMA)
