"""Whether the free run walked the plan, and the state at the moment it fell."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.simulate.options import FallCriteria

__all__ = ["Fall", "check_fall", "tilt"]

F64 = NDArray[np.float64]


def tilt(quat: F64, quat_ref: F64) -> float:
    """Angle between two orientations given as MuJoCo quaternions ``[w, x, y, z]`` [rad]."""
    dot = abs(float(np.dot(quat, quat_ref)))
    norms = float(np.linalg.norm(quat) * np.linalg.norm(quat_ref))
    return 2.0 * math.acos(min(1.0, dot / norms))


@dataclass(frozen=True)
class Fall:
    """The first step at which the free run met a fall criterion.

    Attributes:
        time: Time of the fall [s].
        reason: ``height``, ``tilt``, ``drift`` or ``diverged`` (non-finite state).
        base_height: Pelvis height then [m].
        planned_height: Its planned height then [m].
        tilt_deg: Pelvis orientation error then [deg].
        horizontal: Pelvis error in the floor plane then [m].
        lean: Which way the pelvis leaned: ``forward``, ``backward``, ``left``, ``right``.
        planned_contact: Side → the plan's contact label then (``sole``, ``toe``, …).
        loaded_feet: The feet the floor pushed on in the simulation then.
        phase: The plan's phase label then.
    """

    time: float
    reason: str
    base_height: float
    planned_height: float
    tilt_deg: float
    horizontal: float
    lean: str
    planned_contact: dict[str, str]
    loaded_feet: tuple[str, ...]
    phase: str

    def to_dict(self) -> dict[str, Any]:
        """Plain content for ``summary.yaml``."""
        return {
            "time_s": self.time,
            "reason": self.reason,
            "base_height_m": self.base_height,
            "planned_base_height_m": self.planned_height,
            "tilt_deg": self.tilt_deg,
            "horizontal_error_m": self.horizontal,
            "lean": self.lean,
            "planned_contact": self.planned_contact,
            "loaded_feet": list(self.loaded_feet),
            "phase": self.phase,
        }

    def summary(self) -> str:
        """One line."""
        feet = ", ".join(self.loaded_feet) or "none"
        plan = ", ".join(f"{s} {c}" for s, c in self.planned_contact.items())
        return (
            f"fell at t = {self.time:.3f} s ({self.reason}): pelvis {self.base_height:.3f} m "
            f"(planned {self.planned_height:.3f} m), tilt {self.tilt_deg:.1f}°, leaning "
            f"{self.lean}; feet loaded: {feet}; plan: {plan} ({self.phase})"
        )


def _lean(quat: F64) -> str:
    """The pelvis's lean direction from its z axis in the world."""
    w, x, y, z = quat
    zx = 2.0 * (x * z + w * y)
    zy = 2.0 * (y * z - w * x)
    if abs(zx) >= abs(zy):
        return "forward" if zx > 0 else "backward"
    return "left" if zy > 0 else "right"


def check_fall(
    qpos: F64, qpos_ref: F64, criteria: FallCriteria
) -> tuple[str, float, float, str] | None:
    """The criterion a state meets, or ``None`` while the robot is still walking.

    Args:
        qpos: Simulated ``qpos`` (nq,).
        qpos_ref: Planned ``qpos`` at the same time (nq,).
        criteria: The thresholds.

    Returns:
        (reason, tilt [deg], horizontal error [m], lean), or ``None``.
    """
    if not np.all(np.isfinite(qpos)):
        return ("diverged", math.nan, math.nan, "unknown")
    err_deg = math.degrees(tilt(qpos[3:7], qpos_ref[3:7]))
    horizontal = float(np.hypot(*(qpos[:2] - qpos_ref[:2])))
    lean = _lean(qpos[3:7])
    if qpos_ref[2] - qpos[2] > criteria.height_drop:
        return ("height", err_deg, horizontal, lean)
    if err_deg > criteria.tilt_deg:
        return ("tilt", err_deg, horizontal, lean)
    if horizontal > criteria.horizontal:
        return ("drift", err_deg, horizontal, lean)
    return None
