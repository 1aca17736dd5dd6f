"""Floating-base inverse dynamics with phase-dependent contacts (paper §5.1, Eqs. 10–11).

For each sample, Pinocchio's RNEA gives ``b = M(q)q̈ + V(q, q̇) + G(q)``. The generalized
force is ``Q = B·τ + Σ Jcᵀ·S·λ + τ_passive``; the passive toe rows carry the known
``−K(q − q0) − C·q̇`` and move to the right-hand side, so the unknowns are
``X = [τ; λ]`` and ``A·X = b − τ_passive`` (Eq. 11). Rows of ``A`` that no unknown
touches (a swinging toe) are checked, not solved: their residual says how well the
swing-toe angle satisfies the multibody equations (Eq. 9 is exact in the sagittal plane).

- square ``A`` (single support): direct solve;
- more unknowns than equations (double support): ``ds_split``
  ``pinv`` — minimum-norm ``X = A⁺·b`` (the paper),
  ``zmp`` — each foot takes the share of the load given by the ZMP's position between
  the feet, its centre of pressure offset like the ZMP's (CAST's SURENA V split),
  ``qp`` — the paper's norm ``‖[τ; λ]‖²`` minimised subject to unilateral normal
  force, friction pyramid and centre of pressure inside each contact;
- fewer unknowns than equations: least squares, the residual is reported.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics import batch, splits
from toeid.dynamics._geometry import ZERO_ROW, Active, cross3
from toeid.dynamics.batch import BatchSolution
from toeid.dynamics.contacts import FootContacts, wrench_basis
from toeid.errors import ModelError, ParameterError

__all__ = [
    "DS_SPLITS",
    "ContactDynamics",
    "PassiveJoint",
    "SampleSolution",
]

DsSplit = Literal["pinv", "zmp", "qp"]
DS_SPLITS: tuple[str, ...] = ("pinv", "zmp", "qp")


@dataclass(frozen=True)
class PassiveJoint:
    """A passive spring–damper joint (the toe): τ = −K·(q − q0) − C·q̇.

    Attributes:
        name: Joint name in the model.
        stiffness: K in [N·m/rad].
        damping: C in [N·m·s/rad].
        rest_angle: q0 in [rad].
    """

    name: str
    stiffness: float
    damping: float
    rest_angle: float = 0.0

    def torque(self, q: Any, qd: Any) -> Any:
        """Spring–damper torque in [N·m] for angle [rad] and rate [rad/s]."""
        return -self.stiffness * (np.asarray(q) - self.rest_angle) - self.damping * np.asarray(qd)


class SampleSolution(NamedTuple):
    """Solution of Eq. 11 at one sample.

    Attributes:
        tau: Actuated joint torques in [N·m], in ``ContactDynamics.actuated`` order.
        tau_passive: Passive joint torques in [N·m], in ``ContactDynamics.passive`` order.
        wrenches: Patch name → world-axes wrench [Fx, Fy, Fz, Mx, My, Mz] at its frame
            origin in [N, N·m], for the patches in contact.
        zmp: ZMP of the solved ground reactions on the ground plane, [x, y] in [m]
            (NaN when no vertical load).
        residual: Largest absolute residual of the equations in [N or N·m]
            (unsolved passive rows, or an overdetermined phase).
        pull: A normal force pulls on the ground.
        cop_outside: A centre of pressure lies outside its contact.
        friction: A contact force lies outside the friction cone.
        method: ``solve``, ``pinv``, ``zmp``, ``qp``, ``lstsq`` or ``pinv (qp failed)``.
    """

    tau: NDArray[np.float64]
    tau_passive: NDArray[np.float64]
    wrenches: dict[str, NDArray[np.float64]]
    zmp: NDArray[np.float64]
    residual: float
    pull: bool
    cop_outside: bool
    friction: bool
    method: str

    @property
    def feasible(self) -> bool:
        """True when no contact pulls, slips or tips."""
        return not (self.pull or self.cop_outside or self.friction)


class ContactDynamics:
    """A robot model prepared for Eq. 11 with the contact models of Table II.

    Args:
        model: Pinocchio model with a free-flyer root.
        actuated: Names of the actuated joints (the columns of B), in output order.
        passive: The passive spring–damper joints (toes); may be empty.
        feet: Side (``r``/``l``) → its contact models.
        ds_split: ``pinv``, ``zmp`` or ``qp`` (see the module docstring).
        friction: Friction coefficient μ used by the ``qp`` split (as the inner
            pyramid μ/√2) and by the friction-cone check.
        ground_height: Height of the ground plane in [m].

    Raises:
        ModelError: A joint or frame is missing from the model, or the root is fixed.
        ParameterError: Unknown ``ds_split`` or a non-positive friction coefficient.
    """

    def __init__(
        self,
        model: Any,
        *,
        actuated: Sequence[str],
        passive: Sequence[PassiveJoint] = (),
        feet: Mapping[str, FootContacts],
        ds_split: str = "pinv",
        friction: float = 0.6,
        ground_height: float = 0.0,
    ) -> None:
        import pinocchio as pin

        if ds_split not in DS_SPLITS:
            raise ParameterError(
                f"ds_split {ds_split!r} is not one of {', '.join(DS_SPLITS)}", key="ds_split"
            )
        if not friction > 0:
            raise ParameterError(f"friction must be > 0, got {friction}", key="friction")
        if model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ModelError("the model needs a free-flyer root joint (load with a floating base)")
        self.pin = pin
        self.model = model
        self.data = model.createData()
        self.actuated = tuple(actuated)
        self.passive = tuple(passive)
        self.feet = dict(feet)
        self.ds_split = ds_split
        self.friction = float(friction)
        self.ground_height = float(ground_height)
        self.weight = float(pin.computeTotalMass(model)) * float(
            np.linalg.norm(model.gravity.linear)
        )
        self.force_tol = 1e-6 * max(self.weight, 1.0)
        self.cop_tol = 1e-6
        self.act_v = np.array([self._v_index(n) for n in self.actuated], dtype=int)
        self.passive_v = np.array([self._v_index(p.name) for p in self.passive], dtype=int)
        self.passive_q = np.array([self._q_index(p.name) for p in self.passive], dtype=int)
        self._passive_k = np.array([p.stiffness for p in self.passive], dtype=float)
        self._passive_c = np.array([p.damping for p in self.passive], dtype=float)
        self._passive_q0 = np.array([p.rest_angle for p in self.passive], dtype=float)
        self._frame_ids: dict[str, int] = {}
        for foot in self.feet.values():
            for patches in foot.states.values():
                for patch in patches:
                    if not model.existFrame(patch.frame):
                        raise ModelError(
                            f"contact {patch.name}: frame {patch.frame!r} is not in the model"
                        )
                    self._frame_ids[patch.name] = model.getFrameId(patch.frame)
        nv = model.nv
        self._base_a = np.zeros((nv, len(self.actuated)))
        self._base_a[self.act_v, np.arange(len(self.actuated))] = 1.0
        self._is_act = np.zeros(nv, dtype=bool)
        self._is_act[self.act_v] = True

    def _v_index(self, name: str) -> int:
        if not self.model.existJointName(name):
            raise ModelError(f"joint {name!r} is not in the model; has {self.joint_names()}")
        return int(self.model.joints[self.model.getJointId(name)].idx_v)

    def _q_index(self, name: str) -> int:
        return int(self.model.joints[self.model.getJointId(name)].idx_q)

    def joint_names(self) -> str:
        """Comma-separated joint names of the model (without the root)."""
        return ", ".join(list(self.model.names)[2:])

    def with_passive(self, passive: Sequence[PassiveJoint]) -> ContactDynamics:
        """The same model with other spring–damper parameters (for K–C sweeps)."""
        return ContactDynamics(
            self.model,
            actuated=self.actuated,
            passive=passive,
            feet=self.feet,
            ds_split=self.ds_split,
            friction=self.friction,
            ground_height=self.ground_height,
        )

    def _active(self, contact: Mapping[str, str]) -> list[Active]:
        out = []
        for side, label in contact.items():
            foot = self.feet.get(side)
            if foot is None:
                if label == "swing":
                    continue
                raise ModelError(f"no contact model for side {side!r}; have {sorted(self.feet)}")
            for patch in foot.patches(label):
                fid = self._frame_ids[patch.name]
                placement = self.data.oMf[fid]
                rot = np.array(placement.rotation)
                out.append(
                    Active(
                        patch,
                        fid,
                        rot,
                        np.array(placement.translation),
                        wrench_basis(patch.kind, rot),
                        side,
                    )
                )
        return out

    def solve(
        self,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        a: NDArray[np.float64],
        contact: Mapping[str, str],
    ) -> SampleSolution:
        """Solve Eq. 11 at one sample.

        Args:
            q: Configuration (nq,), Pinocchio order.
            v: Velocity (nv,).
            a: Acceleration (nv,).
            contact: Side → contact label (``sole``, ``toe``, ``heel``, ``tip``, ``swing``).

        Returns:
            The torques, contact wrenches, ZMP and feasibility flags.
        """
        pin = self.pin
        model, data = self.model, self.data
        b = np.array(pin.rnea(model, data, q, v, a))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        # τ_p = −K·(q − q0) − C·q̇ of every passive joint (PassiveJoint.torque, vectorised)
        tau_p = -self._passive_k * (q[self.passive_q] - self._passive_q0) - (
            self._passive_c * v[self.passive_v]
        )
        rhs = b
        if len(self.passive):
            rhs[self.passive_v] -= tau_p
        active = self._active(contact)
        if active:
            blocks = []
            for c in active:
                jac_t = pin.getFrameJacobian(model, data, c.frame_id, pin.LOCAL_WORLD_ALIGNED).T
                if c.patch.kind == "surface":
                    blocks.append(jac_t)
                elif c.patch.kind == "point":
                    blocks.append(jac_t[:, 2:3])
                else:
                    blocks.append(jac_t @ c.basis)
            ac = np.hstack(blocks)
        else:
            ac = np.zeros((model.nv, 0))
        lam, tau, residual, method = self._distribute(ac, rhs, active, contact)
        wrenches: dict[str, NDArray[np.float64]] = {}
        k = 0
        for c in active:
            wrenches[c.patch.name] = c.basis @ lam[k : k + c.patch.dim]
            k += c.patch.dim
        pull, cop, fric = self._check(active, wrenches)
        return SampleSolution(
            tau, tau_p, wrenches, self._zmp(active, wrenches), residual, pull, cop, fric, method
        )

    # -- distribution ---------------------------------------------------------------------

    def _distribute(
        self,
        ac: NDArray[np.float64],
        rhs: NDArray[np.float64],
        active: list[Active],
        contact: Mapping[str, str],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], float, str]:
        n_act = len(self.actuated)
        full = np.hstack((self._base_a, ac))
        used = np.abs(full).max(axis=1) > ZERO_ROW
        a_mat, b_vec = full[used], rhs[used]
        skipped = np.abs(rhs[~used]).max() if (~used).any() else 0.0
        n_rows, n_x = a_mat.shape
        method = "solve"
        if n_x == n_rows:
            try:
                x = np.linalg.solve(a_mat, b_vec)
            except np.linalg.LinAlgError:
                x = np.linalg.lstsq(a_mat, b_vec, rcond=None)[0]
                method = "lstsq"
        elif n_x < n_rows:
            x = np.linalg.lstsq(a_mat, b_vec, rcond=None)[0]
            method = "lstsq"
        else:
            x = self._min_norm(a_mat, b_vec)
            method = "pinv"
            loaded = {c.side for c in active}
            if self.ds_split != "pinv" and len(loaded) > 1:
                lam0 = x[n_act:]
                split = splits.split_zmp if self.ds_split == "zmp" else splits.split_qp
                unact = ~self._is_act & used
                lam = split(self, ac[unact], rhs[unact], ac, rhs, active, lam0, contact)
                if lam is None:
                    method = "pinv (qp failed)"
                else:
                    tau = rhs[self.act_v] - ac[self.act_v] @ lam
                    x = np.concatenate((tau, lam))
                    method = self.ds_split
        residual = max(float(skipped), float(np.abs(a_mat @ x - b_vec).max(initial=0.0)))
        return x[n_act:], x[:n_act], residual, method

    @staticmethod
    def _min_norm(a_mat: NDArray[np.float64], b_vec: NDArray[np.float64]) -> NDArray[np.float64]:
        """Minimum-norm solution A⁺·b of an underdetermined system (Eq. 11, k = 0)."""
        from scipy.linalg.lapack import dposv

        # A·Aᵀ is symmetric positive definite when A has full row rank: one Cholesky
        # solve (LAPACK dposv, a few µs, less call overhead than numpy's general solve);
        # a rank-deficient A falls back to the SVD pseudo-inverse.
        _, y, info = dposv(a_mat @ a_mat.T, b_vec)
        if info == 0:
            x = a_mat.T @ y
            if np.abs(a_mat @ x - b_vec).max() <= 1e-9 * max(1.0, np.abs(b_vec).max()):
                return np.asarray(x)
        return np.asarray(np.linalg.pinv(a_mat) @ b_vec)

    def _check(
        self, active: list[Active], wrenches: Mapping[str, NDArray[np.float64]]
    ) -> tuple[bool, bool, bool]:
        pull = cop = fric = False
        ftol = self.force_tol
        for c in active:
            fx, fy, fz, mx, my, _ = wrenches[c.patch.name].tolist()
            if fz < -ftol:
                pull = True
            if c.patch.kind == "point":
                continue
            # Forces and moments in the ground frame under the patch (z up, x along it).
            ux, uy = float(c.rotation[0, 0]), float(c.rotation[1, 0])
            norm = (ux * ux + uy * uy) ** 0.5
            ux, uy = (ux / norm, uy / norm) if norm > 1e-9 else (1.0, 0.0)
            gfx, gfy = ux * fx + uy * fy, -uy * fx + ux * fy
            gmx, gmy = ux * mx + uy * my, -uy * mx + ux * my
            fzp = max(fz, 0.0)
            if (gfx * gfx + gfy * gfy) ** 0.5 > self.friction * fzp + ftol:
                fric = True
            tol = self.cop_tol * abs(fz) + 1e-3 * ftol
            (x0, x1), (y0, y1) = c.patch.x_range, c.patch.y_range
            if gmx > y1 * fzp + tol or -gmx > -y0 * fzp + tol:
                cop = True
            if c.patch.kind == "surface" and (-gmy > x1 * fzp + tol or gmy > -x0 * fzp + tol):
                cop = True
        return pull, cop, fric

    def _zmp(
        self, active: list[Active], wrenches: Mapping[str, NDArray[np.float64]]
    ) -> NDArray[np.float64]:
        force = np.zeros(3)
        moment = np.zeros(3)
        for c in active:
            w = wrenches[c.patch.name]
            force += w[:3]
            moment += w[3:] + cross3(c.origin, w[:3])
        if force[2] <= self.force_tol:
            return np.array([np.nan, np.nan])
        h = self.ground_height
        return np.array(
            [(h * force[0] - moment[1]) / force[2], (moment[0] + h * force[1]) / force[2]]
        )

    def solve_batch(
        self,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        a: NDArray[np.float64],
        contact: Mapping[str, NDArray[np.str_]],
    ) -> BatchSolution:
        """Solve Eq. 11 on many samples (see :func:`toeid.dynamics.batch.solve_batch`).

        Args:
            q: Configurations (N, nq).
            v: Velocities (N, nv).
            a: Accelerations (N, nv).
            contact: Side → (N,) contact labels.

        Returns:
            Arrays over the samples, equal to :meth:`solve` sample by sample.
        """
        return batch.solve_batch(self, q, v, a, contact)
