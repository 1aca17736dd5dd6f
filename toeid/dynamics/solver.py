"""Floating-base inverse dynamics with phase-dependent contacts (paper §5.1, Eqs. 10–11).

For each sample, Pinocchio's RNEA gives ``b = M(q)q̈ + V(q, q̇) + G(q)``. The generalized
force is ``Q = B·τ + Σ Jcᵀ·S·λ + τ_passive``; the passive toe rows carry the known
``−K(q − q0) − C·q̇`` and move to the right-hand side, so the unknowns are
``X = [τ; λ]`` and ``A·X = b − τ_passive`` (Eq. 11). Rows of ``A`` that no unknown
touches (a swinging toe) are checked, not solved: their residual says how well the
swing-toe angle satisfies the multibody equations (Eq. 9 is exact in the sagittal plane).

- square ``A`` (single support): direct solve;
- more unknowns than equations (double support): ``ds_split``
  ``pinv`` — minimum-norm ``X = A⁺·b`` (the paper), or one of
  :data:`toeid.dynamics.splits.SPLITS` (``zmp``, ``qp``);
- fewer unknowns than equations: least squares, the residual is reported.

Pinocchio runs once per sample (RNEA, joint Jacobians, frame placements); the linear
algebra runs on stacks of samples that share a contact state. One sample is the
``N = 1`` case (:func:`solve_sample`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toeid.dynamics.contacts import ContactPatch, wrench_basis
from toeid.dynamics.model import ContactModel
from toeid.dynamics.splits import SPLITS, ContactGroup, DsSystem
from toeid.dynamics.wrench import ZERO_ROW, patch_violations, resultant, zmp_of
from toeid.errors import ModelError

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["SampleSolution", "Solution", "solve", "solve_sample"]

F64 = NDArray[np.float64]
Flags = NDArray[np.bool_]


class Solution(NamedTuple):
    """Eq. 11 over N samples.

    Attributes:
        tau: Actuated torques (N, n_act) [N·m], in ``ContactModel.actuated`` order.
        tau_passive: Passive torques (N, n_p) [N·m], in ``ContactModel.passive`` order.
        wrenches: Patch name → (N, 6) world-axes wrench [Fx, Fy, Fz, Mx, My, Mz] at its
            frame origin [N, N·m] (zero off contact).
        origins: Patch name → (N, 3) frame origin [m] (NaN off contact).
        zmp: (N, 2) ZMP of the solved ground reactions [m] (NaN when unloaded).
        residual: (N,) largest absolute equation residual [N or N·m] (unsolved passive
            rows, or an overdetermined phase).
        pull: (N,) a normal force pulls on the ground.
        cop_outside: (N,) a centre of pressure lies outside its contact.
        friction: (N,) a contact force lies outside the friction cone.
        method: (N,) ``solve``, ``pinv``, ``zmp``, ``qp``, ``lstsq`` or ``pinv (qp failed)``.
        foot_wrench: Side → (N, 6): the foot's resultant ground force [Fx, Fy, Fz] [N],
            its centre of pressure [x, y] [m] (NaN unloaded) and the free moment Mz
            about it [N·m].
    """

    tau: F64
    tau_passive: F64
    wrenches: dict[str, F64]
    origins: dict[str, F64]
    zmp: F64
    residual: F64
    pull: Flags
    cop_outside: Flags
    friction: Flags
    method: NDArray[np.str_]
    foot_wrench: dict[str, F64]

    @property
    def infeasible(self) -> Flags:
        """(N,) samples where some contact pulls, tips or slips."""
        return self.pull | self.cop_outside | self.friction

    @property
    def patch_wrench(self) -> dict[str, F64]:
        """Patch name → (N, 6) world-axes wrench at its frame (same as ``wrenches``)."""
        return self.wrenches


class SampleSolution(NamedTuple):
    """Eq. 11 at one sample (the fields of :class:`Solution` at one index).

    ``wrenches`` holds only the patches in contact.
    """

    tau: F64
    tau_passive: F64
    wrenches: dict[str, F64]
    zmp: F64
    residual: float
    pull: bool
    cop_outside: bool
    friction: bool
    method: str

    @property
    def feasible(self) -> bool:
        """True when no contact pulls, slips or tips."""
        return not (self.pull or self.cop_outside or self.friction)


def solve_sample(
    model: ContactModel,
    q: F64,
    v: F64,
    a: F64,
    contact: Mapping[str, str],
) -> SampleSolution:
    """Solve Eq. 11 at one sample (:func:`solve` with N = 1).

    Args:
        model: The prepared model.
        q: Configuration (nq,), Pinocchio order.
        v: Velocity (nv,).
        a: Acceleration (nv,).
        contact: Side → contact label (``sole``, ``toe``, ``heel``, ``tip``, ``swing``).

    Returns:
        The torques, the wrenches of the patches in contact, the ZMP and the flags.
    """
    sol = solve(model, q[None], v[None], a[None], {s: [lab] for s, lab in contact.items()})
    active = {
        p.name for s, lab in contact.items() if s in model.feet for p in model.feet[s].patches(lab)
    }
    return SampleSolution(
        sol.tau[0],
        sol.tau_passive[0],
        {name: w[0] for name, w in sol.wrenches.items() if name in active},
        sol.zmp[0],
        float(sol.residual[0]),
        bool(sol.pull[0]),
        bool(sol.cop_outside[0]),
        bool(sol.friction[0]),
        str(sol.method[0]),
    )


def solve(
    model: ContactModel,
    q: F64,
    v: F64,
    a: F64,
    contact: Mapping[str, ArrayLike],
) -> Solution:
    """Solve Eq. 11 on N samples.

    Samples with the same contact state share one vectorised solve; the ``qp`` split
    runs one QP per double-support sample.

    Args:
        model: The prepared model.
        q: Configurations (N, nq).
        v: Velocities (N, nv).
        a: Accelerations (N, nv).
        contact: Side → (N,) contact labels.

    Returns:
        Arrays over the samples.

    Raises:
        ModelError: A label the feet have no model for, or a side without a foot model.
    """
    n = len(q)
    for side, labels in contact.items():
        if side not in model.feet and (np.asarray(labels) != "swing").any():
            raise ModelError(f"no contact model for side {side!r}; have {sorted(model.feet)}")
    sides = [s for s in model.feet if s in contact]
    table = np.stack([np.asarray(contact[s]).astype(str) for s in sides], axis=1)
    if n == 1:  # one sample: one state (np.unique over string rows costs ~1 ms)
        keys, inverse = table, np.zeros(1, dtype=np.intp)
    else:
        keys, inverse = np.unique(table, axis=0, return_inverse=True)
        inverse = np.asarray(inverse).reshape(-1)
    states = [
        [(p, s) for s, label in zip(sides, key, strict=True) for p in model.feet[s].patches(label)]
        for key in keys.tolist()
    ]
    b, frames = _kinematics(model, q, v, a, [{p.name for p, _ in st} for st in states], inverse)
    tau_p = model.passive_torque(q, v)
    rhs = b
    rhs[:, model.passive_v] -= tau_p
    names = [p.name for p in model.patches()]
    out = Solution(
        tau=np.zeros((n, len(model.actuated))),
        tau_passive=tau_p,
        wrenches={name: np.zeros((n, 6)) for name in names},
        origins={name: np.full((n, 3), np.nan) for name in names},
        zmp=np.full((n, 2), np.nan),
        residual=np.zeros(n),
        pull=np.zeros(n, dtype=bool),
        cop_outside=np.zeros(n, dtype=bool),
        friction=np.zeros(n, dtype=bool),
        method=np.empty(n, dtype="<U20"),
        foot_wrench={side: np.zeros((n, 6)) for side in model.feet},  # [F, M about 0]
    )
    for g, (key, state) in enumerate(zip(keys.tolist(), states, strict=True)):
        idx = np.flatnonzero(inverse == g)
        group = _group(model, idx, dict(zip(sides, key, strict=True)), state, frames)
        _solve_group(model, group, rhs[idx], out)
    for side, fm in out.foot_wrench.items():
        out.foot_wrench[side] = _centre_of_pressure(model, fm[:, :3], fm[:, 3:])
    return out


def _centre_of_pressure(model: ContactModel, force: F64, moment: F64) -> F64:
    """(N, 6) a foot's resultant force, centre of pressure and free moment about it."""
    cop = zmp_of(force, moment, model.ground_height, model.force_tol)
    free = moment[:, 2] - (cop[:, 0] * force[:, 1] - cop[:, 1] * force[:, 0])
    return np.column_stack((force, cop, np.where(np.isfinite(cop[:, 0]), free, 0.0)))


def _kinematics(
    model: ContactModel,
    q: F64,
    v: F64,
    a: F64,
    state_patches: list[set[str]],
    state_of: NDArray[np.intp],
) -> tuple[F64, dict[str, tuple[F64, F64, F64]]]:
    """RNEA per sample, and frame Jacobian, rotation, origin of the patches in contact.

    Patches on the same frame (a point contact and its normal-force-only twin) share
    one set of arrays, computed once per sample.
    """
    import pinocchio as pin

    pm, data = model.model, model.model.createData()
    n, nv = len(q), pm.nv
    wanted = sorted(set().union(*state_patches))
    by_frame: dict[int, tuple[F64, F64, F64]] = {}
    frames = {}
    for name in wanted:
        fid = model.frame_ids[name]
        if fid not in by_frame:
            by_frame[fid] = (np.zeros((n, 6, nv)), np.zeros((n, 3, 3)), np.zeros((n, 3)))
        frames[name] = by_frame[fid]
    ids = [
        [(fid, by_frame[fid]) for fid in sorted({model.frame_ids[name] for name in s})]
        for s in state_patches
    ]
    b = _rnea(pm, data, q, v, a)
    lwa = pin.LOCAL_WORLD_ALIGNED
    for i in range(n):
        here = ids[state_of[i]]
        if here:
            pin.computeJointJacobians(pm, data, q[i])
            for fid, (jac, rot, org) in here:
                jac[i] = pin.getFrameJacobian(pm, data, fid, lwa)
                # only the frames in contact: updateFramePlacements would place all 51
                placement = pin.updateFramePlacement(pm, data, fid)
                rot[i] = placement.rotation
                org[i] = placement.translation
    return b, frames


def _rnea(pm: pin.Model, data: pin.Data, q: F64, v: F64, a: F64) -> F64:
    """(N, nv) RNEA at every sample: one call over the batch where Pinocchio has it."""
    import pinocchio as pin

    n = len(q)
    if n > 1 and hasattr(pin, "rneaInParallel"):
        tau = np.zeros((pm.nv, n), order="F")
        pool = pin.ModelPool(pm, 1)
        cols = [np.asfortranarray(x.T) for x in (q, v, a)]
        pin.rneaInParallel(1, pool, *cols, tau)
        return np.ascontiguousarray(tau.T)
    b = np.empty((n, pm.nv))
    for i in range(n):
        b[i] = pin.rnea(pm, data, q[i], v[i], a[i])
    return b


def _group(
    model: ContactModel,
    idx: NDArray[np.intp],
    labels: dict[str, str],
    state: list[tuple[ContactPatch, str]],
    frames: dict[str, tuple[F64, F64, F64]],
) -> ContactGroup:
    rotation, origin, basis, blocks = [], [], [], []
    for patch, _ in state:
        jac, rot, org = (x[idx] for x in frames[patch.name])
        s = wrench_basis(patch.kind, rot)
        rotation.append(rot)
        origin.append(org)
        basis.append(s)
        blocks.append(np.einsum("mkv,mkd->mvd", jac, s))
    nv = model.model.nv
    ac = np.concatenate(blocks, axis=2) if blocks else np.zeros((len(idx), nv, 0))
    return ContactGroup(
        idx,
        labels,
        tuple(p for p, _ in state),
        tuple(s for _, s in state),
        tuple(rotation),
        tuple(origin),
        tuple(basis),
        ac,
    )


def _linear_solve(a_mat: F64, b_vec: F64) -> tuple[F64, str]:
    """Solve stacked systems A·x = b: direct, least squares, or minimum norm (A⁺·b)."""
    n_rows, n_x = a_mat.shape[1], a_mat.shape[2]
    if n_x == n_rows:
        try:
            return np.asarray(np.linalg.solve(a_mat, b_vec[..., None])[..., 0], float), "solve"
        except np.linalg.LinAlgError:
            pass
    if n_x <= n_rows:
        rows = [np.linalg.lstsq(am, bv, rcond=None)[0] for am, bv in zip(a_mat, b_vec, strict=True)]
        return np.stack(rows), "lstsq"
    # A·Aᵀ is positive definite when A has full row rank: one Cholesky-like solve per
    # sample; a rank-deficient sample falls back to the SVD pseudo-inverse.
    a_t = np.swapaxes(a_mat, 1, 2)
    try:
        x = (a_t @ np.linalg.solve(a_mat @ a_t, b_vec[..., None]))[..., 0]
    except np.linalg.LinAlgError:
        x = np.stack([np.linalg.pinv(am) @ bv for am, bv in zip(a_mat, b_vec, strict=True)])
    err = np.abs(np.einsum("mrx,mx->mr", a_mat, x) - b_vec).max(axis=1)
    for j in np.flatnonzero(err > 1e-9 * np.maximum(1.0, np.abs(b_vec).max(axis=1))):
        x[j] = np.linalg.pinv(a_mat[j]) @ b_vec[j]
    return x, "pinv"


def _solve_group(model: ContactModel, group: ContactGroup, rhs: F64, out: Solution) -> None:
    """Solve one contact state's samples and store them in ``out``."""
    idx, ac = group.idx, group.ac
    m, nv, n_act = len(idx), model.model.nv, len(model.actuated)
    selection = np.zeros((nv, n_act))
    selection[model.act_v, np.arange(n_act)] = 1.0
    full = np.concatenate((np.broadcast_to(selection, (m, nv, n_act)), ac), axis=2)
    used = np.abs(full).max(axis=(0, 2)) > ZERO_ROW
    a_mat, b_vec = full[:, used, :], rhs[:, used]
    skipped = np.abs(rhs[:, ~used]).max(axis=1) if (~used).any() else np.zeros(m)
    x, how = _linear_solve(a_mat, b_vec)
    method = np.full(m, how, dtype="<U20")
    if how == "pinv" and model.ds_split in SPLITS and len(set(group.sides)) > 1:
        unact = ~model.actuated_rows & used
        system = DsSystem(
            ac[:, model.act_v], rhs[:, model.act_v], ac[:, unact], rhs[:, unact], x[:, n_act:]
        )
        lam, ok = SPLITS[model.ds_split](model, group, system)
        tau = system.b_act - np.einsum("mvx,mx->mv", system.a_act, lam)
        x = np.where(ok[:, None], np.concatenate((tau, lam), axis=1), x)
        method = np.where(ok, model.ds_split, "pinv (qp failed)")
    res = np.abs(np.einsum("mrx,mx->mr", a_mat, x) - b_vec).max(axis=1, initial=0.0)
    out.residual[idx] = np.maximum(skipped, res)
    out.tau[idx] = x[:, :n_act]
    out.method[idx] = method
    wrenches = group.wrenches(x[:, n_act:])
    pull = np.zeros(m, dtype=bool)
    cop = np.zeros(m, dtype=bool)
    slip = np.zeros(m, dtype=bool)
    for patch, rot, org, w in zip(
        group.patches, group.rotation, group.origin, wrenches, strict=True
    ):
        out.wrenches[patch.name][idx] = w
        out.origins[patch.name][idx] = org
        p_, c_, f_ = patch_violations(
            patch,
            rot,
            w,
            friction=model.friction,
            force_tol=model.force_tol,
            cop_tol=model.cop_tol,
        )
        pull |= p_
        cop |= c_
        slip |= f_
    out.pull[idx], out.cop_outside[idx], out.friction[idx] = pull, cop, slip
    total = np.zeros((m, 6))
    for side in set(group.sides):
        mine = [k for k, s in enumerate(group.sides) if s == side]
        f, mo = resultant([group.origin[k] for k in mine], [wrenches[k] for k in mine], m)
        out.foot_wrench[side][idx] = np.hstack((f, mo))
        total += out.foot_wrench[side][idx]
    out.zmp[idx] = zmp_of(total[:, :3], total[:, 3:], model.ground_height, model.force_tol)
