"""Relations of the underdamped oscillator used across the vibration package.

For J·θ̈ + C·θ̇ + K·θ = 0 with ωn = √(K/J) and ζ = C/(2·√(K·J)), the free response
oscillates at ωd = ωn·√(1 − ζ²), and successive peaks one period apart shrink by the
logarithmic decrement δ = 2π·ζ/√(1 − ζ²), so ζ = δ/√(4π² + δ²) (paper Eq. 1).
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
from numpy.typing import NDArray

__all__ = ["ZETA_ROOT_FLOOR", "damped_omega", "zeta_from_decrement"]

FloatArray = NDArray[np.float64]

ZETA_ROOT_FLOOR = 1e-12
"""Floor on 1 − ζ² in :func:`damped_omega` (dimensionless).

At ζ → 1 the oscillation stops (ωd → 0), and a fit probing ζ near 1 would divide by
zero in the half period π/ωd and in ∂ωd/∂ζ = −ωn·ζ/√(1 − ζ²). The floor keeps
ωd ≥ 1e-6·ωn: a period a million natural periods long, which no clip can tell from no
oscillation at all, so the model's values are unchanged where they are measurable while
its derivatives stay finite.
"""


@overload
def zeta_from_decrement(delta: float) -> float: ...


@overload
def zeta_from_decrement(delta: FloatArray) -> FloatArray: ...


def zeta_from_decrement(delta: float | FloatArray) -> float | FloatArray:
    """Damping ratio of a viscous decay from its logarithmic decrement (paper Eq. 1).

    ζ = δ/√(4π² + δ²), the inverse of δ = 2π·ζ/√(1 − ζ²).

    Args:
        delta: Logarithmic decrement δ = ln(θ_k/θ_{k+1}) over one full period
            (dimensionless), a scalar or an array of any shape.

    Returns:
        ζ, the same shape as ``delta`` (a float for a float).
    """
    if isinstance(delta, np.ndarray):
        return delta / np.sqrt(4 * np.pi**2 + delta**2)
    return delta / math.sqrt(4 * math.pi**2 + delta**2)


def damped_omega(omega_n: float, zeta: float) -> float:
    """Damped angular frequency ωd = ωn·√(1 − ζ²) of an underdamped oscillator.

    1 − ζ² is floored at :data:`ZETA_ROOT_FLOOR`, so ωd stays positive as ζ → 1
    (and for ζ ≥ 1, where there is no oscillation to speak of).

    Args:
        omega_n: Natural frequency ωn in [rad/s].
        zeta: Damping ratio ζ (dimensionless).

    Returns:
        ωd in [rad/s].
    """
    return omega_n * math.sqrt(max(1.0 - zeta * zeta, ZETA_ROOT_FLOOR))
