"""Joint groups: a leg joint of both legs together (``r_knee`` and ``l_knee`` → ``knee``).

The energies and peaks the prediction's uncertainty and the sweep's rows report per
group are sums and maxima over a group's joints.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["joint_group", "joint_groups"]


def joint_group(joint: str) -> str:
    """A joint's group, both legs together: ``r_knee`` and ``l_knee`` → ``knee``."""
    return joint[2:] if joint[:2] in ("r_", "l_") else joint


def joint_groups(joints: Sequence[str]) -> list[str]:
    """The groups of ``joints``, in the order they first appear."""
    return list(dict.fromkeys(joint_group(j) for j in joints))
