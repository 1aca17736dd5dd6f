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

from toeid.dynamics.contacts import ContactPatch, FootContacts, wrench_basis
from toeid.errors import ModelError, ParameterError

__all__ = [
    "DS_SPLITS",
    "ContactDynamics",
    "PassiveJoint",
    "SampleSolution",
]

DsSplit = Literal["pinv", "zmp", "qp"]
DS_SPLITS: tuple[str, ...] = ("pinv", "zmp", "qp")

_ZERO_ROW = 1e-12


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


class _Active(NamedTuple):
    patch: ContactPatch
    frame_id: int
    rotation: NDArray[np.float64]
    origin: NDArray[np.float64]
    basis: NDArray[np.float64]
    side: str


def _skew(p: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """3-vector cross product (``np.cross`` costs ~40 µs per call at this size)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _ground_axes(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """Columns x, y, z of the ground frame under a patch: z up, x along the patch's x."""
    cx, cy = float(rotation[0, 0]), float(rotation[1, 0])
    norm = (cx * cx + cy * cy) ** 0.5
    if norm < 1e-9:
        cx, cy, norm = 1.0, 0.0, 1.0
    cx, cy = cx / norm, cy / norm
    return np.array([[cx, -cy, 0.0], [cy, cx, 0.0], [0.0, 0.0, 1.0]])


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

    def _active(self, contact: Mapping[str, str]) -> list[_Active]:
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
                    _Active(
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
        tau_p = np.array(
            [
                p.torque(q[iq], v[iv])
                for p, iq, iv in zip(self.passive, self.passive_q, self.passive_v, strict=True)
            ],
            dtype=float,
        )
        rhs = b.copy()
        if len(self.passive):
            rhs[self.passive_v] -= tau_p
        active = self._active(contact)
        if active:
            ac = np.hstack(
                [
                    np.array(
                        pin.getFrameJacobian(model, data, c.frame_id, pin.LOCAL_WORLD_ALIGNED)
                    ).T
                    @ c.basis
                    for c in active
                ]
            )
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
        active: list[_Active],
        contact: Mapping[str, str],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], float, str]:
        n_act = len(self.actuated)
        full = np.hstack((self._base_a, ac))
        used = np.abs(full).max(axis=1) > _ZERO_ROW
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
                split = self._split_zmp if self.ds_split == "zmp" else self._split_qp
                unact = ~self._is_act & used
                lam = split(ac[unact], rhs[unact], ac, rhs, active, lam0, contact)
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
        try:
            gram = a_mat @ a_mat.T
            y = np.linalg.solve(gram, b_vec)
            x = a_mat.T @ y
            if np.abs(a_mat @ x - b_vec).max() <= 1e-9 * max(1.0, np.abs(b_vec).max()):
                return np.asarray(x)
        except np.linalg.LinAlgError:
            pass
        return np.asarray(np.linalg.pinv(a_mat) @ b_vec)

    def _foot_rows(
        self, active: list[_Active], side: str, point: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """6 × nλ map from λ to one foot's resultant wrench about a world point."""
        cols = []
        for c in active:
            sf, sm = c.basis[:3], c.basis[3:]
            if c.side == side:
                cols.append(np.vstack((sf, sm + _skew(c.origin - point) @ sf)))
            else:
                cols.append(np.zeros((6, c.patch.dim)))
        return np.hstack(cols)

    def _totals(
        self, active: list[_Active], lam: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        force = np.zeros(3)
        moment = np.zeros(3)
        k = 0
        for c in active:
            w = c.basis @ lam[k : k + c.patch.dim]
            force += w[:3]
            moment += w[3:] + _cross(c.origin, w[:3])
            k += c.patch.dim
        return force, moment

    def _centre(self, c: _Active, label: str) -> NDArray[np.float64]:
        x, y = self.feet[c.side].centre(label)
        p = np.asarray(c.origin + c.rotation @ np.array([x, y, 0.0]), dtype=float)
        p[2] = self.ground_height
        return p

    def _split_zmp(
        self,
        a_u: NDArray[np.float64],
        b_u: NDArray[np.float64],
        ac: NDArray[np.float64],
        rhs: NDArray[np.float64],
        active: list[_Active],
        lam0: NDArray[np.float64],
        contact: Mapping[str, str],
    ) -> NDArray[np.float64] | None:
        force, moment = self._totals(active, lam0)
        if force[2] <= self.force_tol:
            return lam0
        h = self.ground_height
        zmp = np.array(
            [(h * force[0] - moment[1]) / force[2], (moment[0] + h * force[1]) / force[2], h]
        )
        tau_n = (moment - _cross(zmp, force))[2]
        primary: dict[str, _Active] = {}
        for c in active:
            primary.setdefault(c.side, c)
        sides = sorted(primary)
        c_a = self._centre(primary[sides[0]], contact[sides[0]])
        c_b = self._centre(primary[sides[1]], contact[sides[1]])
        d = c_b - c_a
        t_raw = float((zmp - c_a) @ d) / max(float(d @ d), 1e-12)
        t = min(max(t_raw, 0.0), 1.0)
        offset = zmp - (c_a + t * d)  # shares·(centre + offset) sum to the ZMP
        shares = {sides[0]: 1.0 - t, sides[1]: t}
        rows, target = [], []
        for side in sides:
            c = primary[side]
            want = self._centre(c, contact[side]) + offset
            if c.patch.kind == "line":
                axis = c.rotation[:, 1].copy()
                axis[2] = 0.0
                axis /= max(float(np.linalg.norm(axis)), 1e-12)
                want = c.origin + axis * float((want - c.origin) @ axis)
                want[2] = h
            rows.append(self._foot_rows(active, side, want))
            share = shares[side]
            target.append(np.concatenate((share * force, [0.0, 0.0, share * tau_n])))
        g_mat, g_vec = np.vstack(rows), np.concatenate(target)
        # Least squares on the split, exact on the dynamics: λ = λ0 + N·z.
        _, s, vt = np.linalg.svd(a_u)
        rank = int((s > 1e-10 * s.max()).sum())
        null = vt[rank:].T
        if null.shape[1] == 0:
            return lam0
        z = np.linalg.lstsq(g_mat @ null, g_vec - g_mat @ lam0, rcond=None)[0]
        return np.asarray(lam0 + null @ z)

    def _inequalities(
        self, active: list[_Active]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        mu = self.friction / np.sqrt(2.0)
        blocks = []
        n_lam = sum(c.patch.dim for c in active)
        k = 0
        for c in active:
            gax = _ground_axes(c.rotation)
            sf = gax.T @ c.basis[:3]
            sm = gax.T @ c.basis[3:]
            fx, fy, fz = sf
            mx, my = sm[0], sm[1]
            rows = [-fz]
            if c.patch.kind != "point":
                rows += [fx - mu * fz, -fx - mu * fz, fy - mu * fz, -fy - mu * fz]
            (x0, x1), (y0, y1) = c.patch.x_range, c.patch.y_range
            if c.patch.kind == "surface":
                rows += [-my - x1 * fz, my + x0 * fz, mx - y1 * fz, -mx + y0 * fz]
            elif c.patch.kind == "line":
                rows += [mx - y1 * fz, -mx + y0 * fz]
            block = np.zeros((len(rows), n_lam))
            block[:, k : k + c.patch.dim] = np.array(rows)
            blocks.append(block)
            k += c.patch.dim
        g_mat = np.vstack(blocks)
        return g_mat, np.zeros(len(g_mat))

    def _split_qp(
        self,
        a_u: NDArray[np.float64],
        b_u: NDArray[np.float64],
        ac: NDArray[np.float64],
        rhs: NDArray[np.float64],
        active: list[_Active],
        lam0: NDArray[np.float64],
        contact: Mapping[str, str],
    ) -> NDArray[np.float64] | None:
        from qpsolvers import solve_qp

        a_act = ac[self.act_v]
        b_act = rhs[self.act_v]
        n_lam = a_act.shape[1]
        p_mat = 2.0 * (a_act.T @ a_act + np.eye(n_lam))
        q_vec = -2.0 * a_act.T @ b_act
        g_mat, h_vec = self._inequalities(active)
        try:
            lam = solve_qp(p_mat, q_vec, g_mat, h_vec, a_u, b_u, solver="quadprog")
        except ValueError:  # quadprog reports an infeasible problem as ValueError
            return None
        return None if lam is None else np.asarray(lam, dtype=float)

    # -- checks ---------------------------------------------------------------------------

    def _check(
        self, active: list[_Active], wrenches: Mapping[str, NDArray[np.float64]]
    ) -> tuple[bool, bool, bool]:
        pull = cop = fric = False
        for c in active:
            w = wrenches[c.patch.name]
            gax = _ground_axes(c.rotation)
            f = gax.T @ w[:3]
            m = gax.T @ w[3:]
            fz = f[2]
            if fz < -self.force_tol:
                pull = True
            if c.patch.kind == "point":
                continue
            if np.hypot(f[0], f[1]) > self.friction * max(fz, 0.0) + self.force_tol:
                fric = True
            tol = self.cop_tol * abs(fz) + 1e-3 * self.force_tol
            (x0, x1), (y0, y1) = c.patch.x_range, c.patch.y_range
            fzp = max(fz, 0.0)
            if m[0] > y1 * fzp + tol or -m[0] > -y0 * fzp + tol:
                cop = True
            if c.patch.kind == "surface" and (-m[1] > x1 * fzp + tol or m[1] > -x0 * fzp + tol):
                cop = True
        return pull, cop, fric

    def _zmp(
        self, active: list[_Active], wrenches: Mapping[str, NDArray[np.float64]]
    ) -> NDArray[np.float64]:
        force = np.zeros(3)
        moment = np.zeros(3)
        for c in active:
            w = wrenches[c.patch.name]
            force += w[:3]
            moment += w[3:] + _cross(c.origin, w[:3])
        if force[2] <= self.force_tol:
            return np.array([np.nan, np.nan])
        h = self.ground_height
        return np.array(
            [(h * force[0] - moment[1]) / force[2], (moment[0] + h * force[1]) / force[2]]
        )

    # -- whole trajectories ---------------------------------------------------------------

    def solve_batch(
        self,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        a: NDArray[np.float64],
        contact: Mapping[str, NDArray[np.str_]],
    ) -> BatchSolution:
        """Solve Eq. 11 on many samples; same results as :meth:`solve` per sample.

        Samples with the same contact state share one vectorised solve (direct in single
        support, minimum norm in double support); the ``zmp`` and ``qp`` splits run per
        double-support sample.

        Args:
            q: Configurations (N, nq).
            v: Velocities (N, nv).
            a: Accelerations (N, nv).
            contact: Side → (N,) contact labels.

        Returns:
            Arrays over the samples.
        """
        pin = self.pin
        model, data = self.model, self.data
        n, nv, n_act = len(q), model.nv, len(self.actuated)
        sides = [s for s in self.feet if s in contact]
        for side in contact:
            if side not in self.feet and (np.asarray(contact[side]) != "swing").any():
                raise ModelError(f"no contact model for side {side!r}; have {sorted(self.feet)}")
        labels = np.stack([np.asarray(contact[s]).astype(str) for s in sides], axis=1)
        keys, inverse = np.unique(labels, axis=0, return_inverse=True)
        inverse = np.asarray(inverse).reshape(-1)
        groups = []
        for key in keys:
            pats = [
                (patch, side)
                for side, label in zip(sides, key, strict=True)
                for patch in self.feet[side].patches(str(label))
            ]
            groups.append(pats)
        group_frames = [sorted({self._frame_ids[p.name] for p, _ in pats}) for pats in groups]
        all_frames = sorted({f for fr in group_frames for f in fr})
        col = {f: k for k, f in enumerate(all_frames)}
        jac = np.zeros((len(all_frames), n, 6, nv))
        rot = np.zeros((len(all_frames), n, 3, 3))
        org = np.zeros((len(all_frames), n, 3))
        b = np.empty((n, nv))
        lwa = pin.LOCAL_WORLD_ALIGNED
        for i in range(n):
            b[i] = pin.rnea(model, data, q[i], v[i], a[i])
            frames = group_frames[inverse[i]]
            if frames:
                pin.computeJointJacobians(model, data, q[i])
                pin.updateFramePlacements(model, data)
                for f in frames:
                    k = col[f]
                    jac[k, i] = pin.getFrameJacobian(model, data, f, lwa)
                    placement = data.oMf[f]
                    rot[k, i] = placement.rotation
                    org[k, i] = placement.translation
        tau_p = np.zeros((n, len(self.passive)))
        for k, p in enumerate(self.passive):
            tau_p[:, k] = p.torque(q[:, self.passive_q[k]], v[:, self.passive_v[k]])
        rhs = b.copy()
        if len(self.passive):
            rhs[:, self.passive_v] -= tau_p
        patch_names = sorted(
            {p.name for foot in self.feet.values() for ps in foot.states.values() for p in ps}
        )
        out = BatchSolution(
            tau=np.zeros((n, n_act)),
            tau_passive=tau_p,
            wrenches={name: np.zeros((n, 6)) for name in patch_names},
            origins={name: np.full((n, 3), np.nan) for name in patch_names},
            zmp=np.full((n, 2), np.nan),
            residual=np.zeros(n),
            pull=np.zeros(n, dtype=bool),
            cop_outside=np.zeros(n, dtype=bool),
            friction=np.zeros(n, dtype=bool),
            method=np.empty(n, dtype="<U20"),
        )
        for g, pats in enumerate(groups):
            idx = np.flatnonzero(inverse == g)
            self._solve_group(idx, pats, jac, rot, org, col, rhs, q, v, a, labels, sides, out)
        return out

    def _solve_group(
        self,
        idx: NDArray[np.intp],
        pats: list[tuple[ContactPatch, str]],
        jac: NDArray[np.float64],
        rot: NDArray[np.float64],
        org: NDArray[np.float64],
        col: dict[int, int],
        rhs_all: NDArray[np.float64],
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        a: NDArray[np.float64],
        labels: NDArray[np.str_],
        sides: list[str],
        out: BatchSolution,
    ) -> None:
        m, nv, n_act = len(idx), self.model.nv, len(self.actuated)
        bases, blocks = [], []
        for patch, _ in pats:
            k = col[self._frame_ids[patch.name]]
            r = rot[k, idx]
            if patch.kind == "surface":
                basis = np.broadcast_to(np.eye(6), (m, 6, 6))
            elif patch.kind == "line":
                basis = np.zeros((m, 6, 5))
                basis[:, :3, :3] = np.eye(3)
                basis[:, 3:, 3] = r[:, :, 0]
                basis[:, 3:, 4] = r[:, :, 2]
            else:
                basis = np.zeros((m, 6, 1))
                basis[:, 2, 0] = 1.0
            bases.append(basis)
            blocks.append(np.einsum("mkv,mkd->mvd", jac[k, idx], basis))
        ac = np.concatenate(blocks, axis=2) if blocks else np.zeros((m, nv, 0))
        full = np.concatenate((np.broadcast_to(self._base_a, (m, nv, n_act)), ac), axis=2)
        rhs = rhs_all[idx]
        used = np.abs(full).max(axis=(0, 2)) > _ZERO_ROW
        a_mat, b_vec = full[:, used, :], rhs[:, used]
        skipped = np.abs(rhs[:, ~used]).max(axis=1) if (~used).any() else np.zeros(m)
        n_rows, n_x = a_mat.shape[1], a_mat.shape[2]
        loaded = {side for _, side in pats}
        method = "solve"
        if n_x == n_rows:
            try:
                x = np.linalg.solve(a_mat, b_vec[..., None])[..., 0]
            except np.linalg.LinAlgError:
                x = np.stack(
                    [
                        np.linalg.lstsq(am, bv, rcond=None)[0]
                        for am, bv in zip(a_mat, b_vec, strict=True)
                    ]
                )
                method = "lstsq"
        elif n_x < n_rows:
            x = np.stack(
                [
                    np.linalg.lstsq(am, bv, rcond=None)[0]
                    for am, bv in zip(a_mat, b_vec, strict=True)
                ]
            )
            method = "lstsq"
        else:
            method = "pinv"
            try:
                gram = a_mat @ np.swapaxes(a_mat, 1, 2)
                y = np.linalg.solve(gram, b_vec[..., None])
                x = (np.swapaxes(a_mat, 1, 2) @ y)[..., 0]
            except np.linalg.LinAlgError:
                x = np.stack([np.linalg.pinv(am) @ bv for am, bv in zip(a_mat, b_vec, strict=True)])
            err = np.abs(np.einsum("mrx,mx->mr", a_mat, x) - b_vec).max(axis=1)
            bad = err > 1e-9 * np.maximum(1.0, np.abs(b_vec).max(axis=1))
            for j in np.flatnonzero(bad):
                x[j] = np.linalg.pinv(a_mat[j]) @ b_vec[j]
            if self.ds_split == "qp" and len(loaded) > 1:
                unact = ~self._is_act & used
                methods = np.full(m, "qp", dtype="<U20")
                for jj, i in enumerate(idx.tolist()):
                    active = [
                        _Active(
                            patch,
                            self._frame_ids[patch.name],
                            rot[col[self._frame_ids[patch.name]], i],
                            org[col[self._frame_ids[patch.name]], i],
                            basis[jj],
                            side,
                        )
                        for (patch, side), basis in zip(pats, bases, strict=True)
                    ]
                    contact = {s: str(labels[i, k]) for k, s in enumerate(sides)}
                    lam_j = self._split_qp(
                        ac[jj][unact],
                        rhs[jj][unact],
                        ac[jj],
                        rhs[jj],
                        active,
                        x[jj, n_act:],
                        contact,
                    )
                    if lam_j is None:
                        methods[jj] = "pinv (qp failed)"
                        continue
                    tau_j = rhs[jj][self.act_v] - ac[jj][self.act_v] @ lam_j
                    x[jj] = np.concatenate((tau_j, lam_j))
                method = methods  # type: ignore[assignment]
            if self.ds_split == "zmp" and len(loaded) > 1:
                unact = ~self._is_act & used
                lam = self._split_zmp_batch(
                    x[:, n_act:], ac[:, unact, :], pats, bases, col, rot, org, idx, labels, sides
                )
                tau = rhs[:, self.act_v] - np.einsum("mvx,mx->mv", ac[:, self.act_v, :], lam)
                x = np.concatenate((tau, lam), axis=1)
                method = "zmp"
        res = np.abs(np.einsum("mrx,mx->mr", a_mat, x) - b_vec).max(axis=1, initial=0.0)
        out.residual[idx] = np.maximum(skipped, res)
        out.tau[idx] = x[:, :n_act]
        out.method[idx] = method
        lam = x[:, n_act:]
        force = np.zeros((m, 3))
        moment = np.zeros((m, 3))
        pull = np.zeros(m, dtype=bool)
        cop = np.zeros(m, dtype=bool)
        fric = np.zeros(m, dtype=bool)
        k0 = 0
        for (patch, _), basis in zip(pats, bases, strict=True):
            k = col[self._frame_ids[patch.name]]
            w = np.einsum("mkd,md->mk", basis, lam[:, k0 : k0 + patch.dim])
            k0 += patch.dim
            o = org[k, idx]
            out.wrenches[patch.name][idx] = w
            out.origins[patch.name][idx] = o
            force += w[:, :3]
            moment += w[:, 3:] + np.cross(o, w[:, :3])
            p_, c_, f_ = self._check_batch(patch, rot[k, idx], w)
            pull |= p_
            cop |= c_
            fric |= f_
        out.pull[idx], out.cop_outside[idx], out.friction[idx] = pull, cop, fric
        h = self.ground_height
        fz = force[:, 2]
        ok = fz > self.force_tol
        zx = np.where(ok, (h * force[:, 0] - moment[:, 1]) / np.where(ok, fz, 1.0), np.nan)
        zy = np.where(ok, (moment[:, 0] + h * force[:, 1]) / np.where(ok, fz, 1.0), np.nan)
        out.zmp[idx] = np.column_stack((zx, zy))

    def _split_zmp_batch(
        self,
        lam0: NDArray[np.float64],
        a_u: NDArray[np.float64],
        pats: list[tuple[ContactPatch, str]],
        bases: list[NDArray[np.float64]],
        col: dict[int, int],
        rot: NDArray[np.float64],
        org: NDArray[np.float64],
        idx: NDArray[np.intp],
        labels: NDArray[np.str_],
        sides: list[str],
    ) -> NDArray[np.float64]:
        """Vectorised :meth:`_split_zmp` over the samples of one contact state."""
        m = lam0.shape[0]
        h = self.ground_height
        origins = [org[col[self._frame_ids[p.name]], idx] for p, _ in pats]
        rots = [rot[col[self._frame_ids[p.name]], idx] for p, _ in pats]
        force = np.zeros((m, 3))
        moment = np.zeros((m, 3))
        k0 = 0
        for (patch, _), basis, o in zip(pats, bases, origins, strict=True):
            w = np.einsum("mkd,md->mk", basis, lam0[:, k0 : k0 + patch.dim])
            force += w[:, :3]
            moment += w[:, 3:] + np.cross(o, w[:, :3])
            k0 += patch.dim
        loaded = force[:, 2] > self.force_tol
        fz = np.where(loaded, force[:, 2], 1.0)
        zmp = np.column_stack(
            (
                (h * force[:, 0] - moment[:, 1]) / fz,
                (moment[:, 0] + h * force[:, 1]) / fz,
                np.full(m, h),
            )
        )
        tau_n = (moment - np.cross(zmp, force))[:, 2]
        label = {s: str(labels[idx[0], k]) for k, s in enumerate(sides)}
        first: dict[str, int] = {}
        for k, (_, side) in enumerate(pats):
            first.setdefault(side, k)
        order = sorted(first)
        centres = []
        for side in order:
            k = first[side]
            cx, cy = self.feet[side].centre(label[side])
            c = origins[k] + np.einsum("mij,j->mi", rots[k], np.array([cx, cy, 0.0]))
            c[:, 2] = h
            centres.append(c)
        d = centres[1] - centres[0]
        t = np.clip(
            np.einsum("mi,mi->m", zmp - centres[0], d)
            / np.maximum(np.einsum("mi,mi->m", d, d), 1e-12),
            0.0,
            1.0,
        )
        offset = zmp - (centres[0] + t[:, None] * d)
        shares = {order[0]: 1.0 - t, order[1]: t}
        rows, target = [], []
        for side, centre in zip(order, centres, strict=True):
            k = first[side]
            want = centre + offset
            if pats[k][0].kind == "line":
                axis = rots[k][:, :, 1].copy()
                axis[:, 2] = 0.0
                axis /= np.maximum(np.linalg.norm(axis, axis=1), 1e-12)[:, None]
                along = np.einsum("mi,mi->m", want - origins[k], axis)
                want = origins[k] + axis * along[:, None]
                want[:, 2] = h
            blocks = []
            for (patch, s), basis, o in zip(pats, bases, origins, strict=True):
                if s != side:
                    blocks.append(np.zeros((m, 6, patch.dim)))
                    continue
                sf, sm = basis[:, :3, :], basis[:, 3:, :]
                arm = np.cross((o - want)[:, None, :], np.swapaxes(sf, 1, 2))
                blocks.append(np.concatenate((sf, sm + np.swapaxes(arm, 1, 2)), axis=1))
            rows.append(np.concatenate(blocks, axis=2))
            share = shares[side][:, None]
            target.append(np.column_stack((share * force, np.zeros((m, 2)), share[:, 0] * tau_n)))
        g_mat = np.concatenate(rows, axis=1)
        g_vec = np.concatenate(target, axis=1)
        _, sv, vt = np.linalg.svd(a_u)
        rank = int((sv[0] > 1e-10 * sv[0].max()).sum())
        null = np.swapaxes(vt[:, rank:, :], 1, 2)
        gn = g_mat @ null
        z = np.einsum(
            "mkr,mr->mk", np.linalg.pinv(gn), g_vec - np.einsum("mrx,mx->mr", g_mat, lam0)
        )
        lam = lam0 + np.einsum("mxk,mk->mx", null, z)
        return np.where(loaded[:, None], lam, lam0)

    def _check_batch(
        self, patch: ContactPatch, rot: NDArray[np.float64], w: NDArray[np.float64]
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]]:
        """Vectorised :meth:`_check` for one patch over samples."""
        cx, cy = rot[:, 0, 0], rot[:, 1, 0]
        norm = np.hypot(cx, cy)
        flat = norm < 1e-9
        cx = np.where(flat, 1.0, cx / np.where(flat, 1.0, norm))
        cy = np.where(flat, 0.0, cy / np.where(flat, 1.0, norm))
        f = np.column_stack((cx * w[:, 0] + cy * w[:, 1], -cy * w[:, 0] + cx * w[:, 1], w[:, 2]))
        mo = np.column_stack((cx * w[:, 3] + cy * w[:, 4], -cy * w[:, 3] + cx * w[:, 4]))
        fz = f[:, 2]
        pull = fz < -self.force_tol
        m = len(w)
        if patch.kind == "point":
            return pull, np.zeros(m, dtype=bool), np.zeros(m, dtype=bool)
        fric = np.hypot(f[:, 0], f[:, 1]) > self.friction * np.maximum(fz, 0.0) + self.force_tol
        tol = self.cop_tol * np.abs(fz) + 1e-3 * self.force_tol
        (x0, x1), (y0, y1) = patch.x_range, patch.y_range
        fzp = np.maximum(fz, 0.0)
        cop = (mo[:, 0] > y1 * fzp + tol) | (-mo[:, 0] > -y0 * fzp + tol)
        if patch.kind == "surface":
            cop |= (-mo[:, 1] > x1 * fzp + tol) | (mo[:, 1] > -x0 * fzp + tol)
        return pull, cop, fric


class BatchSolution(NamedTuple):
    """Eq. 11 over many samples (see :meth:`ContactDynamics.solve_batch`).

    Attributes:
        tau: Actuated torques (N, n_act) [N·m].
        tau_passive: Passive torques (N, n_p) [N·m].
        wrenches: Patch name → (N, 6) world-axes wrench at its frame (zero off contact).
        origins: Patch name → (N, 3) frame origin [m] (NaN off contact).
        zmp: (N, 2) ZMP of the solved reactions [m].
        residual: (N,) largest equation residual.
        pull, cop_outside, friction: (N,) flags.
        method: (N,) how each sample was solved.
    """

    tau: NDArray[np.float64]
    tau_passive: NDArray[np.float64]
    wrenches: dict[str, NDArray[np.float64]]
    origins: dict[str, NDArray[np.float64]]
    zmp: NDArray[np.float64]
    residual: NDArray[np.float64]
    pull: NDArray[np.bool_]
    cop_outside: NDArray[np.bool_]
    friction: NDArray[np.bool_]
    method: NDArray[np.str_]
