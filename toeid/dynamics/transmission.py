"""Transmission torques (paper §5.2, Eq. 12) mapped onto a robot's joints.

``transmission.yaml`` names joints either exactly (``r_knee``) or generically
(``knee``, which then applies to ``r_knee`` and ``l_knee``); an exact entry wins.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError
from toeid.params.transmission import JointTransmission, TransmissionFile

__all__ = ["map_transmission", "transmission_torques"]

logger = logging.getLogger(__name__)


def _norm_unit(unit: str) -> str:
    u = unit.replace(" ", "").replace("*", "·").replace(".", "·").replace("^2", "²")
    return u.replace("Nm", "N·m")


def _per_radian(joint: str, tr: JointTransmission, path: str) -> JointTransmission:
    """Check the units of an entry; convert per-degree J and C to per radian."""
    cur = tr.units.current
    expect = {
        "torque_constant": f"N·m/{cur}",
        "inertia": f"{cur}·s²/rad",
        "viscous": f"{cur}·s/rad",
        "coulomb": f"{cur}",
    }
    scale = {"inertia": 1.0, "viscous": 1.0}
    for key, want in expect.items():
        got = _norm_unit(getattr(tr.units, key))
        if got == want:
            continue
        if key in scale and got == want.replace("/rad", "/deg"):
            scale[key] = 180.0 / math.pi
            continue
        raise ParameterError(
            f"{path}:joints.{joint}.units.{key}: '{getattr(tr.units, key)}' does not match the "
            f"current unit '{cur}'; expected '{want}' (or per deg for inertia/viscous)",
            path=path,
            key=f"joints.{joint}.units.{key}",
        )
    if scale["inertia"] == 1.0 and scale["viscous"] == 1.0:
        return tr
    units = dataclasses.replace(tr.units, inertia=expect["inertia"], viscous=expect["viscous"])
    return dataclasses.replace(
        tr,
        inertia=tr.inertia * scale["inertia"],
        viscous=tr.viscous * scale["viscous"],
        units=units,
    )


def map_transmission(
    tfile: TransmissionFile | None,
    actuated: Sequence[str],
    *,
    passive: Sequence[str] = (),
    path: str = "transmission.yaml",
) -> dict[str, JointTransmission | None]:
    """Assign each actuated joint its transmission entry.

    Args:
        tfile: The parsed ``transmission.yaml``, or ``None`` for no transmission model.
        actuated: The robot's actuated joint names.
        passive: The robot's passive joint names (they take no transmission).
        path: File name for messages.

    Returns:
        Actuated joint → its entry (units per radian), or ``None`` when the file has
        none (a warning is logged; its transmission torque is zero).

    Raises:
        ParameterError: An entry names no joint of the robot, or a passive one, or its
            units do not match.
    """
    if tfile is None:
        return dict.fromkeys(actuated)
    entries = {name: _per_radian(name, tr, path) for name, tr in tfile.joints.items()}
    for name in entries:
        if name in actuated or any(j.endswith(f"_{name}") for j in actuated):
            continue
        if name in passive or any(j.endswith(f"_{name}") for j in passive):
            raise ParameterError(
                f"{path}:joints.{name}: is a passive joint of the robot; a transmission applies "
                f"only to actuated joints: {', '.join(actuated)}",
                path=path,
                key=f"joints.{name}",
            )
        raise ParameterError(
            f"{path}:joints.{name}: the robot has no such joint; its joints are "
            f"{', '.join(actuated)} (or the generic names without r_/l_); rename the entry, "
            "or fit it again under that name (the joint option of bench-fit)",
            path=path,
            key=f"joints.{name}",
        )
    out: dict[str, JointTransmission | None] = {}
    for joint in actuated:
        entry = entries.get(joint)
        if entry is None:
            generic = joint.split("_", 1)[1] if "_" in joint else joint
            entry = entries.get(generic)
        out[joint] = entry
    absent = [j for j, e in out.items() if e is None]
    if absent:
        logger.warning(
            "%s has no entry for %s; their transmission torque is taken as zero",
            path,
            ", ".join(absent),
        )
    return out


def transmission_torques(
    mapping: dict[str, JointTransmission | None],
    joints: Sequence[str],
    qd: NDArray[np.float64],
    qdd: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Eq. 12 torques τ_tr = Ki·(J·θ̈ + C·θ̇ + B·sgn θ̇) per joint and sample.

    Args:
        mapping: From :func:`map_transmission`.
        joints: Column order.
        qd: Joint rates (N, n) [rad/s].
        qdd: Joint accelerations (N, n) [rad/s²].

    Returns:
        (N, n) torques in [N·m]; zero for joints without an entry.
    """
    out = np.zeros_like(qd)
    for k, joint in enumerate(joints):
        entry = mapping.get(joint)
        if entry is not None:
            out[:, k] = np.asarray(entry.torque(qd[:, k], qdd[:, k]), dtype=float)
    return out
