"""Eq. 11 over a whole trajectory: one vectorised solve per contact state.

Pinocchio runs once per sample (RNEA, joint Jacobians, frame placements); the linear
algebra then runs on stacks of samples that share a contact state, with the same
results as :meth:`toeid.dynamics.inverse.ContactDynamics.solve` sample by sample.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics._geometry import ZERO_ROW, Active
from toeid.dynamics.contacts import ContactPatch
from toeid.dynamics.splits import split_qp, split_zmp_batch
from toeid.errors import ModelError

if TYPE_CHECKING:
    from toeid.dynamics.inverse import ContactDynamics

__all__ = ["BatchSolution", "solve_batch"]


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


def solve_batch(
    dyn: ContactDynamics,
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
        dyn: The prepared model.
        q: Configurations (N, nq).
        v: Velocities (N, nv).
        a: Accelerations (N, nv).
        contact: Side → (N,) contact labels.

    Returns:
        Arrays over the samples.
    """
    pin = dyn.pin
    model, data = dyn.model, dyn.data
    n, nv, n_act = len(q), model.nv, len(dyn.actuated)
    sides = [s for s in dyn.feet if s in contact]
    for side in contact:
        if side not in dyn.feet and (np.asarray(contact[side]) != "swing").any():
            raise ModelError(f"no contact model for side {side!r}; have {sorted(dyn.feet)}")
    labels = np.stack([np.asarray(contact[s]).astype(str) for s in sides], axis=1)
    keys, inverse = np.unique(labels, axis=0, return_inverse=True)
    inverse = np.asarray(inverse).reshape(-1)
    groups = []
    for key in keys:
        pats = [
            (patch, side)
            for side, label in zip(sides, key, strict=True)
            for patch in dyn.feet[side].patches(str(label))
        ]
        groups.append(pats)
    group_frames = [sorted({dyn._frame_ids[p.name] for p, _ in pats}) for pats in groups]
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
    tau_p = np.zeros((n, len(dyn.passive)))
    for k, p in enumerate(dyn.passive):
        tau_p[:, k] = p.torque(q[:, dyn.passive_q[k]], v[:, dyn.passive_v[k]])
    rhs = b.copy()
    if len(dyn.passive):
        rhs[:, dyn.passive_v] -= tau_p
    patch_names = sorted(
        {p.name for foot in dyn.feet.values() for ps in foot.states.values() for p in ps}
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
        _solve_group(dyn, idx, pats, jac, rot, org, col, rhs, q, v, a, labels, sides, out)
    return out


def _solve_group(
    dyn: ContactDynamics,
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
    m, nv, n_act = len(idx), dyn.model.nv, len(dyn.actuated)
    bases, blocks = [], []
    for patch, _ in pats:
        k = col[dyn._frame_ids[patch.name]]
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
    full = np.concatenate((np.broadcast_to(dyn._base_a, (m, nv, n_act)), ac), axis=2)
    rhs = rhs_all[idx]
    used = np.abs(full).max(axis=(0, 2)) > ZERO_ROW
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
            [np.linalg.lstsq(am, bv, rcond=None)[0] for am, bv in zip(a_mat, b_vec, strict=True)]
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
        if dyn.ds_split == "qp" and len(loaded) > 1:
            unact = ~dyn._is_act & used
            methods = np.full(m, "qp", dtype="<U20")
            for jj, i in enumerate(idx.tolist()):
                active = [
                    Active(
                        patch,
                        dyn._frame_ids[patch.name],
                        rot[col[dyn._frame_ids[patch.name]], i],
                        org[col[dyn._frame_ids[patch.name]], i],
                        basis[jj],
                        side,
                    )
                    for (patch, side), basis in zip(pats, bases, strict=True)
                ]
                contact = {s: str(labels[i, k]) for k, s in enumerate(sides)}
                lam_j = split_qp(
                    dyn,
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
                tau_j = rhs[jj][dyn.act_v] - ac[jj][dyn.act_v] @ lam_j
                x[jj] = np.concatenate((tau_j, lam_j))
            method = methods  # type: ignore[assignment]
        if dyn.ds_split == "zmp" and len(loaded) > 1:
            unact = ~dyn._is_act & used
            lam = split_zmp_batch(
                dyn, x[:, n_act:], ac[:, unact, :], pats, bases, col, rot, org, idx, labels, sides
            )
            tau = rhs[:, dyn.act_v] - np.einsum("mvx,mx->mv", ac[:, dyn.act_v, :], lam)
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
        k = col[dyn._frame_ids[patch.name]]
        w = np.einsum("mkd,md->mk", basis, lam[:, k0 : k0 + patch.dim])
        k0 += patch.dim
        o = org[k, idx]
        out.wrenches[patch.name][idx] = w
        out.origins[patch.name][idx] = o
        force += w[:, :3]
        moment += w[:, 3:] + np.cross(o, w[:, :3])
        p_, c_, f_ = _check_batch(dyn, patch, rot[k, idx], w)
        pull |= p_
        cop |= c_
        fric |= f_
    out.pull[idx], out.cop_outside[idx], out.friction[idx] = pull, cop, fric
    h = dyn.ground_height
    fz = force[:, 2]
    ok = fz > dyn.force_tol
    zx = np.where(ok, (h * force[:, 0] - moment[:, 1]) / np.where(ok, fz, 1.0), np.nan)
    zy = np.where(ok, (moment[:, 0] + h * force[:, 1]) / np.where(ok, fz, 1.0), np.nan)
    out.zmp[idx] = np.column_stack((zx, zy))


def _check_batch(
    dyn: ContactDynamics, patch: ContactPatch, rot: NDArray[np.float64], w: NDArray[np.float64]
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
    pull = fz < -dyn.force_tol
    m = len(w)
    if patch.kind == "point":
        return pull, np.zeros(m, dtype=bool), np.zeros(m, dtype=bool)
    fric = np.hypot(f[:, 0], f[:, 1]) > dyn.friction * np.maximum(fz, 0.0) + dyn.force_tol
    tol = dyn.cop_tol * np.abs(fz) + 1e-3 * dyn.force_tol
    (x0, x1), (y0, y1) = patch.x_range, patch.y_range
    fzp = np.maximum(fz, 0.0)
    cop = (mo[:, 0] > y1 * fzp + tol) | (-mo[:, 0] > -y0 * fzp + tol)
    if patch.kind == "surface":
        cop |= (-mo[:, 1] > x1 * fzp + tol) | (mo[:, 1] > -x0 * fzp + tol)
    return pull, cop, fric
