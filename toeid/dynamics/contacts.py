"""Contact models of the paper's Table II: what each foot can push on the ground with.

A foot touches the ground through one or more *patches*, each attached to a Pinocchio
frame that lies on the contact plane:

- ``surface``: a flat rectangle carrying a full 6-D wrench (sole flat, toe link in
  heel-off);
- ``line``: an edge (heel at heel strike, sole tip of a rigid foot) carrying a 5-D
  wrench, no moment about the line (the frame's local y axis);
- ``point``: a normal force only (the flat toe link beside a flat sole, Table II Fz).

Wrenches are expressed at the frame origin in world axes (Pinocchio's
``LOCAL_WORLD_ALIGNED``), so ``J(q)ᵀ·S·λ`` is their generalized force.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ModelError

__all__ = [
    "CONTACT_LABELS",
    "ContactPatch",
    "FootContacts",
    "wrench_basis",
]

#: Labels a gait uses per foot and sample.
CONTACT_LABELS = ("sole", "toe", "heel", "tip", "swing")

PatchKind = Literal["surface", "line", "point"]

_DIM = {"surface": 6, "line": 5, "point": 1}


@dataclass(frozen=True)
class ContactPatch:
    """One contact between a foot and the ground.

    Attributes:
        name: Unique name, e.g. ``r_sole``.
        frame: Pinocchio frame on the contact plane (the wrench's reference point).
        kind: ``surface`` (6-D), ``line`` (5-D) or ``point`` (1-D normal force).
        x_range: Extent along the frame's local x axis, (min, max) in [m]; a line
            and a point have (0, 0).
        y_range: Extent along the frame's local y axis, (min, max) in [m]; a point
            has (0, 0).
    """

    name: str
    frame: str
    kind: PatchKind
    x_range: tuple[float, float] = (0.0, 0.0)
    y_range: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if self.kind not in _DIM:
            raise ModelError(f"contact {self.name}: kind {self.kind!r} is not one of {_DIM}")
        for label, (lo, hi) in (("x_range", self.x_range), ("y_range", self.y_range)):
            if lo > hi:
                raise ModelError(f"contact {self.name}: {label} {lo} > {hi}; swap the bounds")

    @property
    def dim(self) -> int:
        """Number of unknown wrench components (6, 5 or 1)."""
        return _DIM[self.kind]


@dataclass(frozen=True)
class FootContacts:
    """The patches a foot uses in each contact state (one row of Table II per foot).

    Attributes:
        side: ``r`` or ``l``.
        states: Contact label (``sole``, ``toe``, ``heel``, ``tip``) → its patches;
            the first patch is the primary one. ``swing`` needs no entry.
        centres: Contact label → centre (x, y) of the foot's whole support area in the
            primary patch's frame [m], used by the ZMP split; default: the centre of
            the primary patch.
    """

    side: str
    states: Mapping[str, tuple[ContactPatch, ...]] = field(default_factory=dict)
    centres: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def centre(self, label: str) -> tuple[float, float]:
        """Centre of the support area for a label, in the primary patch frame [m]."""
        if label in self.centres:
            return self.centres[label]
        patch = self.patches(label)[0]
        return 0.5 * sum(patch.x_range), 0.5 * sum(patch.y_range)

    def patches(self, label: str) -> tuple[ContactPatch, ...]:
        """Patches in contact for a label.

        Args:
            label: One of :data:`CONTACT_LABELS`.

        Returns:
            The patches, empty in swing.

        Raises:
            ModelError: The foot has no model for this label (e.g. ``toe`` on a rigid foot).
        """
        if label == "swing":
            return ()
        try:
            return self.states[label]
        except KeyError:
            known = ", ".join(["swing", *self.states])
            raise ModelError(
                f"foot {self.side!r} has no contact model for {label!r} (has: {known}); "
                "a rigid foot has no toe link, use a gait planned for this foot"
            ) from None


def wrench_basis(kind: PatchKind, rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """Basis S (N, 6, k) mapping a patch's unknowns λ to its world-axes wrench [F; M].

    Args:
        kind: Patch kind.
        rotation: The patch frame's orientation in the world, (N, 3, 3).

    Returns:
        ``S`` with ``[F; M] = S·λ`` per sample: identity for a surface; forces plus the
        moments about the frame's local x and z for a line (none about the line, local
        y); the world vertical force for a point.
    """
    n = len(rotation)
    if kind == "surface":
        return np.broadcast_to(np.eye(6), (n, 6, 6))
    if kind == "line":
        basis = np.zeros((n, 6, 5))
        basis[:, :3, :3] = np.eye(3)
        basis[:, 3:, 3] = rotation[:, :, 0]
        basis[:, 3:, 4] = rotation[:, :, 2]
        return basis
    basis = np.zeros((n, 6, 1))
    basis[:, 2, 0] = 1.0
    return basis
