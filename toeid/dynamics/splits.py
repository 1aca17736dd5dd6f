"""Double-support force splits beyond the paper's pseudo-inverse: ZMP ratio and QP.

- ``zmp``: each foot takes the share of the load given by the ZMP's position on the
  segment between the feet's support centres, and its centre of pressure is offset from
  its centre like the ZMP from that segment (so the shares sum back to the ZMP; CAST's
  SURENA V split). The dynamics stay exact; the split is met in least squares in their
  null space.
- ``qp``: the paper's norm ‖[τ; λ]‖² minimised (quadprog) subject to a unilateral normal
  force, the friction pyramid μ/√2 and each centre of pressure inside its contact; equal
  to the pseudo-inverse wherever that is feasible.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics._geometry import Active, cross3, ground_axes, skew
from toeid.dynamics.contacts import ContactPatch

if TYPE_CHECKING:
    from toeid.dynamics.inverse import ContactDynamics

__all__ = ["split_qp", "split_zmp", "split_zmp_batch"]


def _foot_rows(
    dyn: ContactDynamics, active: list[Active], side: str, point: NDArray[np.float64]
) -> NDArray[np.float64]:
    """6 × nλ map from λ to one foot's resultant wrench about a world point."""
    cols = []
    for c in active:
        sf, sm = c.basis[:3], c.basis[3:]
        if c.side == side:
            cols.append(np.vstack((sf, sm + skew(c.origin - point) @ sf)))
        else:
            cols.append(np.zeros((6, c.patch.dim)))
    return np.hstack(cols)


def _totals(
    dyn: ContactDynamics, active: list[Active], lam: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    force = np.zeros(3)
    moment = np.zeros(3)
    k = 0
    for c in active:
        w = c.basis @ lam[k : k + c.patch.dim]
        force += w[:3]
        moment += w[3:] + cross3(c.origin, w[:3])
        k += c.patch.dim
    return force, moment


def _centre(dyn: ContactDynamics, c: Active, label: str) -> NDArray[np.float64]:
    x, y = dyn.feet[c.side].centre(label)
    p = np.asarray(c.origin + c.rotation @ np.array([x, y, 0.0]), dtype=float)
    p[2] = dyn.ground_height
    return p


def split_zmp(
    dyn: ContactDynamics,
    a_u: NDArray[np.float64],
    b_u: NDArray[np.float64],
    ac: NDArray[np.float64],
    rhs: NDArray[np.float64],
    active: list[Active],
    lam0: NDArray[np.float64],
    contact: Mapping[str, str],
) -> NDArray[np.float64] | None:
    """Contact unknowns of the ZMP-ratio split (see the module docstring).

    Args:
        dyn: The prepared model.
        a_u: Rows of Jcᵀ·S of the unactuated equations (base, loaded passive toes).
        b_u: Their right-hand side.
        ac: All rows of Jcᵀ·S (nv × nλ).
        rhs: b − τ_passive (nv,).
        active: The patches in contact.
        lam0: The minimum-norm contact unknowns.
        contact: Side → contact label.

    Returns:
        λ, or ``lam0`` when the feet carry no vertical load.
    """
    force, moment = _totals(dyn, active, lam0)
    if force[2] <= dyn.force_tol:
        return lam0
    h = dyn.ground_height
    zmp = np.array(
        [(h * force[0] - moment[1]) / force[2], (moment[0] + h * force[1]) / force[2], h]
    )
    tau_n = (moment - cross3(zmp, force))[2]
    primary: dict[str, Active] = {}
    for c in active:
        primary.setdefault(c.side, c)
    sides = sorted(primary)
    c_a = _centre(dyn, primary[sides[0]], contact[sides[0]])
    c_b = _centre(dyn, primary[sides[1]], contact[sides[1]])
    d = c_b - c_a
    t_raw = float((zmp - c_a) @ d) / max(float(d @ d), 1e-12)
    t = min(max(t_raw, 0.0), 1.0)
    offset = zmp - (c_a + t * d)  # shares·(centre + offset) sum to the ZMP
    shares = {sides[0]: 1.0 - t, sides[1]: t}
    rows, target = [], []
    for side in sides:
        c = primary[side]
        want = _centre(dyn, c, contact[side]) + offset
        if c.patch.kind == "line":
            axis = c.rotation[:, 1].copy()
            axis[2] = 0.0
            axis /= max(float(np.linalg.norm(axis)), 1e-12)
            want = c.origin + axis * float((want - c.origin) @ axis)
            want[2] = h
        rows.append(_foot_rows(dyn, active, side, want))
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
    dyn: ContactDynamics, active: list[Active]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    mu = dyn.friction / np.sqrt(2.0)
    blocks = []
    n_lam = sum(c.patch.dim for c in active)
    k = 0
    for c in active:
        gax = ground_axes(c.rotation)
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


def split_qp(
    dyn: ContactDynamics,
    a_u: NDArray[np.float64],
    b_u: NDArray[np.float64],
    ac: NDArray[np.float64],
    rhs: NDArray[np.float64],
    active: list[Active],
    lam0: NDArray[np.float64],
    contact: Mapping[str, str],
) -> NDArray[np.float64] | None:
    """Contact unknowns of the QP split (see the module docstring).

    Args are those of :func:`split_zmp`.

    Returns:
        λ, or ``None`` when the QP is infeasible.
    """
    from qpsolvers import solve_qp

    a_act = ac[dyn.act_v]
    b_act = rhs[dyn.act_v]
    n_lam = a_act.shape[1]
    p_mat = 2.0 * (a_act.T @ a_act + np.eye(n_lam))
    q_vec = -2.0 * a_act.T @ b_act
    g_mat, h_vec = _inequalities(dyn, active)
    try:
        lam = solve_qp(p_mat, q_vec, g_mat, h_vec, a_u, b_u, solver="quadprog")
    except ValueError:  # quadprog reports an infeasible problem as ValueError
        return None
    return None if lam is None else np.asarray(lam, dtype=float)


# -- checks ---------------------------------------------------------------------------


def split_zmp_batch(
    dyn: ContactDynamics,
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
    """Vectorised :func:`split_zmp` over the samples of one contact state."""
    m = lam0.shape[0]
    h = dyn.ground_height
    origins = [org[col[dyn._frame_ids[p.name]], idx] for p, _ in pats]
    rots = [rot[col[dyn._frame_ids[p.name]], idx] for p, _ in pats]
    force = np.zeros((m, 3))
    moment = np.zeros((m, 3))
    k0 = 0
    for (patch, _), basis, o in zip(pats, bases, origins, strict=True):
        w = np.einsum("mkd,md->mk", basis, lam0[:, k0 : k0 + patch.dim])
        force += w[:, :3]
        moment += w[:, 3:] + np.cross(o, w[:, :3])
        k0 += patch.dim
    loaded = force[:, 2] > dyn.force_tol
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
        cx, cy = dyn.feet[side].centre(label[side])
        c = origins[k] + np.einsum("mij,j->mi", rots[k], np.array([cx, cy, 0.0]))
        c[:, 2] = h
        centres.append(c)
    d = centres[1] - centres[0]
    t = np.clip(
        np.einsum("mi,mi->m", zmp - centres[0], d) / np.maximum(np.einsum("mi,mi->m", d, d), 1e-12),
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
    z = np.einsum("mkr,mr->mk", np.linalg.pinv(gn), g_vec - np.einsum("mrx,mx->mr", g_mat, lam0))
    lam = lam0 + np.einsum("mxk,mk->mx", null, z)
    return np.where(loaded[:, None], lam, lam0)
