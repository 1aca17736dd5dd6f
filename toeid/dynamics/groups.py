"""Joint groups: a leg joint of both legs together (``r_knee`` and ``l_knee`` → ``knee``).

The energies and peaks the prediction's uncertainty and the sweep's rows report per
group are sums and maxima over a group's joints.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from toeid.dynamics.energy import PHASES

__all__ = ["group_energies", "joint_group", "joint_groups"]


def joint_group(joint: str) -> str:
    """A joint's group, both legs together: ``r_knee`` and ``l_knee`` → ``knee``."""
    return joint[2:] if joint[:2] in ("r_", "l_") else joint


def joint_groups(joints: Sequence[str]) -> list[str]:
    """The groups of ``joints``, in the order they first appear."""
    return list(dict.fromkeys(joint_group(j) for j in joints))


def group_energies(
    joints: Sequence[str],
    table: Mapping[str, Mapping[str, Any]],
    phases: Mapping[str, Mapping[str, float]],
) -> dict[str, tuple[float, dict[str, float]]]:
    """Each group's energy and its energy per phase [J]: sums over the group's joints.

    Args:
        joints: The prediction's joints, in order.
        table: Its :meth:`~toeid.dynamics.prediction.Prediction.joint_table`.
        phases: Its :meth:`~toeid.dynamics.prediction.Prediction.phase_energy`.

    Returns:
        Group → (energy, phase → energy), groups in the order they first appear.
    """
    out = {}
    for g in joint_groups(joints):
        members = [j for j in joints if joint_group(j) == g]
        per_phase = {ph: math.fsum(phases[j][ph] for j in members) for ph in PHASES}
        out[g] = (math.fsum(table[j]["energy"] for j in members), per_phase)
    return out
