"""A robot prepared for Eq. 11: joints, passive toes and Table II contacts, built once."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.contacts import ContactPatch, FootContacts
from toeid.errors import ModelError, ParameterError
from toeid.robot.params import ToeSpring

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["DS_SPLITS", "ContactModel"]

#: Double-support splits (see :mod:`toeid.dynamics.solver`).
DS_SPLITS: tuple[str, ...] = ("pinv", "zmp", "qp")

F64 = NDArray[np.float64]
I64 = NDArray[np.intp]


@dataclass(frozen=True, eq=False)
class ContactModel:
    """A robot model prepared for Eq. 11 with the contact models of Table II.

    Build it with :meth:`build`; the solvers in :mod:`toeid.dynamics.solver` read it and
    never change it.

    Attributes:
        model: Pinocchio model with a free-flyer root.
        actuated: Names of the actuated joints (the columns of B), in output order.
        passive: Passive joint name → its spring–damper (toes); may be empty.
        feet: Side (``r``/``l``) → its contact models.
        ds_split: ``pinv``, ``zmp`` or ``qp``.
        friction: Friction coefficient μ of the ``qp`` split (as the inner pyramid μ/√2)
            and of the friction-cone check.
        ground_height: Height of the ground plane [m].
        weight: Robot weight m·g [N].
        force_tol: Force tolerance of the checks [N] (1e-6 of the weight).
        cop_tol: Relative tolerance of the centre-of-pressure checks.
        act_v: Velocity index of each actuated joint (n_act,).
        passive_q: Configuration index of each passive joint (n_p,).
        passive_v: Velocity index of each passive joint (n_p,).
        frame_ids: Patch name → Pinocchio frame id.
        actuated_rows: (nv,) True on the actuated joints' rows.
    """

    model: pin.Model
    actuated: tuple[str, ...]
    passive: Mapping[str, ToeSpring]
    feet: Mapping[str, FootContacts]
    ds_split: str = "pinv"
    friction: float = 0.6
    ground_height: float = 0.0
    weight: float = field(init=False)
    force_tol: float = field(init=False)
    cop_tol: float = field(init=False, default=1e-6)
    act_v: I64 = field(init=False)
    passive_q: I64 = field(init=False)
    passive_v: I64 = field(init=False)
    frame_ids: Mapping[str, int] = field(init=False)
    actuated_rows: NDArray[np.bool_] = field(init=False)

    def __post_init__(self) -> None:
        import pinocchio as pin

        if self.ds_split not in DS_SPLITS:
            raise ParameterError(
                f"ds_split {self.ds_split!r} is not one of {', '.join(DS_SPLITS)}",
                key="ds_split",
            )
        if not self.friction > 0:
            raise ParameterError(f"friction must be > 0, got {self.friction}", key="friction")
        model = self.model
        if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ModelError("the model needs a free-flyer root joint (load with a floating base)")
        weight = float(pin.computeTotalMass(model)) * float(np.linalg.norm(model.gravity.linear))
        frame_ids: dict[str, int] = {}
        for patch in self.patches():
            if not model.existFrame(patch.frame):
                raise ModelError(f"contact {patch.name}: frame {patch.frame!r} is not in the model")
            frame_ids[patch.name] = int(model.getFrameId(patch.frame))
        act_v = np.array([self._index(n, "idx_v") for n in self.actuated], dtype=np.intp)
        rows = np.zeros(model.nv, dtype=bool)
        rows[act_v] = True
        set_ = object.__setattr__
        set_(self, "weight", weight)
        set_(self, "force_tol", 1e-6 * max(weight, 1.0))
        set_(self, "act_v", act_v)
        set_(self, "passive_q", np.array([self._index(n, "idx_q") for n in self.passive], int))
        set_(self, "passive_v", np.array([self._index(n, "idx_v") for n in self.passive], int))
        set_(self, "frame_ids", frame_ids)
        set_(self, "actuated_rows", rows)

    @classmethod
    def build(
        cls,
        model: pin.Model,
        *,
        actuated: Sequence[str],
        passive: Mapping[str, ToeSpring] | None = None,
        feet: Mapping[str, FootContacts],
        ds_split: str = "pinv",
        friction: float = 0.6,
        ground_height: float = 0.0,
    ) -> ContactModel:
        """Prepare a model (the keyword form of the constructor).

        Args:
            model: Pinocchio model with a free-flyer root.
            actuated: Actuated joint names, in output order.
            passive: Passive joint name → spring–damper.
            feet: Side → contact models.
            ds_split: ``pinv``, ``zmp`` or ``qp``.
            friction: Friction coefficient μ.
            ground_height: Ground plane height [m].

        Returns:
            The prepared model.

        Raises:
            ModelError: A joint or frame is missing from the model, or the root is fixed.
            ParameterError: Unknown ``ds_split`` or a non-positive friction coefficient.
        """
        return cls(
            model,
            tuple(actuated),
            dict(passive or {}),
            dict(feet),
            ds_split,
            float(friction),
            float(ground_height),
        )

    def _index(self, name: str, which: str) -> int:
        if not self.model.existJointName(name):
            names = ", ".join(list(self.model.names)[2:])
            raise ModelError(f"joint {name!r} is not in the model; has {names}")
        return int(getattr(self.model.joints[self.model.getJointId(name)], which))

    def patches(self) -> list[ContactPatch]:
        """Every contact patch of every foot, each once, in name order."""
        seen = {p.name: p for foot in self.feet.values() for ps in foot.states.values() for p in ps}
        return [seen[name] for name in sorted(seen)]

    def with_passive(self, passive: Mapping[str, ToeSpring]) -> ContactModel:
        """The same model with other spring–damper parameters (for K–C sweeps)."""
        return replace(self, passive=dict(passive))

    def passive_torque(self, q: F64, v: F64) -> F64:
        """Spring–damper torques τ = −K·(q − q0) − C·q̇ of the passive joints (N, n_p) [N·m].

        Args:
            q: Configurations (N, nq).
            v: Velocities (N, nv).
        """
        springs = list(self.passive.values())
        k = np.array([s.stiffness for s in springs], dtype=float)
        c = np.array([s.damping for s in springs], dtype=float)
        q0 = np.array([s.rest_angle for s in springs], dtype=float)
        return np.asarray(-k * (q[:, self.passive_q] - q0) - c * v[:, self.passive_v])
