"""Double-support force splits beyond the paper's pseudo-inverse: ZMP ratio and QP.

- ``zmp``: each foot takes the share of the load given by the ZMP's position on the
  segment between the feet's support centres, and its centre of pressure is offset from
  its centre like the ZMP from that segment (so the shares sum back to the ZMP; CAST's
  SURENA V split). The dynamics stay exact; the split is met in least squares in their
  null space.
- ``qp``: the paper's norm ‖[τ; λ]‖² minimised (quadprog) subject to a unilateral normal
  force, the friction pyramid μ/√2 and each centre of pressure inside its contact; equal
  to the pseudo-inverse wherever that is feasible.

A split is a :class:`Split`: it gets the prepared model, the samples of one contact
state (:class:`ContactGroup`) and their Eq. 11 system (:class:`DsSystem`), and returns
the contact unknowns λ of every sample with a mask of the samples it solved.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.contacts import ContactPatch
from toeid.dynamics.model import ContactModel
from toeid.dynamics.wrench import cross, ground_axes, resultant, zmp_of

__all__ = ["SPLITS", "ContactGroup", "DsSystem", "Split", "split_qp", "split_zmp"]

F64 = NDArray[np.float64]
Flags = NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class ContactGroup:
    """The samples that share one contact state, with their patches' frames.

    Attributes:
        idx: Sample indices (m,) into the trajectory.
        labels: Side → contact label of this state.
        patches: Patches in contact, primary patch of each foot first.
        sides: Side of each patch.
        rotation: Per patch, frame orientations (m, 3, 3).
        origin: Per patch, frame origins (m, 3) [m].
        basis: Per patch, wrench basis S (m, 6, k) (:func:`~toeid.dynamics.contacts.wrench_basis`).
        ac: Jcᵀ·S of all patches side by side (m, nv, nλ).
    """

    idx: NDArray[np.intp]
    labels: dict[str, str]
    patches: tuple[ContactPatch, ...]
    sides: tuple[str, ...]
    rotation: tuple[F64, ...]
    origin: tuple[F64, ...]
    basis: tuple[F64, ...]
    ac: F64

    def wrenches(self, lam: F64) -> list[F64]:
        """Per patch, world-axes wrenches (m, 6) from the unknowns λ (m, nλ)."""
        out, k = [], 0
        for patch, basis in zip(self.patches, self.basis, strict=True):
            out.append(np.einsum("mkd,md->mk", basis, lam[:, k : k + patch.dim]))
            k += patch.dim
        return out

    def foot_map(self, side: str, point: F64) -> F64:
        """(m, 6, nλ) map from λ to one foot's resultant wrench about a point (m, 3)."""
        blocks = []
        for patch, s, basis, origin in zip(
            self.patches, self.sides, self.basis, self.origin, strict=True
        ):
            if s != side:
                blocks.append(np.zeros((len(self.idx), 6, patch.dim)))
                continue
            sf, sm = basis[:, :3, :], basis[:, 3:, :]
            arm = cross((origin - point)[:, None, :], np.swapaxes(sf, 1, 2))
            blocks.append(np.concatenate((sf, sm + np.swapaxes(arm, 1, 2)), axis=1))
        return np.concatenate(blocks, axis=2)


class DsSystem(NamedTuple):
    """Eq. 11 of a double-support group, split into actuated and unactuated rows.

    Attributes:
        a_act: Jcᵀ·S rows of the actuated joints (m, n_act, nλ); τ = b_act − a_act·λ.
        b_act: Their right-hand side b − τ_passive (m, n_act).
        a_u: Jcᵀ·S rows of the unactuated equations (base, loaded toes) (m, r, nλ).
        b_u: Their right-hand side (m, r); λ must satisfy a_u·λ = b_u.
        lam0: The minimum-norm contact unknowns (m, nλ).
    """

    a_act: F64
    b_act: F64
    a_u: F64
    b_u: F64
    lam0: F64


class Split(Protocol):
    """A double-support split: contact unknowns λ (m, nλ) and the samples it solved (m,)."""

    def __call__(
        self, model: ContactModel, group: ContactGroup, system: DsSystem
    ) -> tuple[F64, Flags]:
        """λ (m, nλ) of the group's samples, and True where the split solved the sample."""
        ...


def _centre(model: ContactModel, group: ContactGroup, k: int) -> F64:
    """Ground point (m, 3) under the support centre of patch k's foot."""
    side = group.sides[k]
    cx, cy = model.feet[side].centre(group.labels[side])
    point = group.origin[k] + np.einsum("mij,j->mi", group.rotation[k], np.array([cx, cy, 0.0]))
    point[:, 2] = model.ground_height
    return np.asarray(point)


def split_zmp(model: ContactModel, group: ContactGroup, system: DsSystem) -> tuple[F64, Flags]:
    """Contact unknowns of the ZMP-ratio split (see the module docstring).

    Uses the minimum-norm λ (for the ZMP and the total wrench) and the unactuated rows
    (the dynamics the split must keep exact).

    Returns:
        λ (``lam0`` where the feet carry no vertical load), and all True.
    """
    lam0, a_u = system.lam0, system.a_u
    m = len(lam0)
    h = model.ground_height
    force, moment = resultant(list(group.origin), group.wrenches(lam0), m)
    loaded = force[:, 2] > model.force_tol
    zmp = np.column_stack((np.nan_to_num(zmp_of(force, moment, h, model.force_tol)), np.full(m, h)))
    tau_n = (moment - cross(zmp, force))[:, 2]
    first: dict[str, int] = {}
    for k, side in enumerate(group.sides):
        first.setdefault(side, k)
    order = sorted(first)
    centres = [_centre(model, group, first[s]) for s in order]
    d = centres[1] - centres[0]
    along = np.einsum("mi,mi->m", zmp - centres[0], d)
    t = np.clip(along / np.maximum(np.einsum("mi,mi->m", d, d), 1e-12), 0.0, 1.0)
    offset = zmp - (centres[0] + t[:, None] * d)  # shares·(centre + offset) sum to the ZMP
    shares = {order[0]: 1.0 - t, order[1]: t}
    rows, target = [], []
    for side, centre in zip(order, centres, strict=True):
        k = first[side]
        want = centre + offset
        if group.patches[k].kind == "line":
            # a line carries no moment about itself: its CoP lies on the line's vertical
            # projection. That is the frame's y axis made flat, not ground_axes' y
            # (z × flat x): the two differ by a few degrees once the foot both rolls
            # and pitches, and agree only while the line is level.
            axis = group.rotation[k][:, :, 1].copy()
            axis[:, 2] = 0.0
            axis /= np.maximum(np.linalg.norm(axis, axis=1), 1e-12)[:, None]
            s = np.einsum("mi,mi->m", want - group.origin[k], axis)
            want = group.origin[k] + axis * s[:, None]
            want[:, 2] = h
        rows.append(group.foot_map(side, want))
        share = shares[side][:, None]
        target.append(np.column_stack((share * force, np.zeros((m, 2)), share[:, 0] * tau_n)))
    g_mat = np.concatenate(rows, axis=1)
    g_vec = np.concatenate(target, axis=1)
    # Least squares on the split, exact on the dynamics: λ = λ0 + N·z.
    _, sv, vt = np.linalg.svd(a_u)
    rank = int((sv[0] > 1e-10 * sv[0].max()).sum())
    null = np.swapaxes(vt[:, rank:, :], 1, 2)
    z = np.einsum(
        "mkr,mr->mk", np.linalg.pinv(g_mat @ null), g_vec - np.einsum("mrx,mx->mr", g_mat, lam0)
    )
    lam = lam0 + np.einsum("mxk,mk->mx", null, z)
    return np.where(loaded[:, None], lam, lam0), np.ones(m, dtype=bool)


def _inequalities(model: ContactModel, group: ContactGroup) -> F64:
    """G (m, rows, nλ) with G·λ ≤ 0: unilateral, friction pyramid μ/√2, CoP inside."""
    mu = model.friction / np.sqrt(2.0)
    blocks = []
    n_lam = sum(p.dim for p in group.patches)
    m = len(group.idx)
    k = 0
    for patch, rot, basis in zip(group.patches, group.rotation, group.basis, strict=True):
        gax = ground_axes(rot)
        sf = np.einsum("mji,mjd->mid", gax, basis[:, :3])  # ground-frame force rows
        sm = np.einsum("mji,mjd->mid", gax, basis[:, 3:])
        fx, fy, fz = sf[:, 0], sf[:, 1], sf[:, 2]
        mx, my = sm[:, 0], sm[:, 1]
        rows = [-fz]
        if patch.kind != "point":
            rows += [fx - mu * fz, -fx - mu * fz, fy - mu * fz, -fy - mu * fz]
        (x0, x1), (y0, y1) = patch.x_range, patch.y_range
        if patch.kind == "surface":
            rows += [-my - x1 * fz, my + x0 * fz, mx - y1 * fz, -mx + y0 * fz]
        elif patch.kind == "line":
            rows += [mx - y1 * fz, -mx + y0 * fz]
        block = np.zeros((m, len(rows), n_lam))
        block[:, :, k : k + patch.dim] = np.stack(rows, axis=1)
        blocks.append(block)
        k += patch.dim
    return np.concatenate(blocks, axis=1)


def split_qp(model: ContactModel, group: ContactGroup, system: DsSystem) -> tuple[F64, Flags]:
    """Contact unknowns of the QP split (see the module docstring), one QP per sample.

    Uses the actuated rows (the τ part of the norm), the unactuated rows (equality
    constraints) and the patches' geometry (inequalities).

    Returns:
        λ, and False where the QP is infeasible (λ is then ``lam0``).
    """
    from qpsolvers import solve_qp

    a_act, b_act, a_u, b_u, lam0 = system
    g_mat = _inequalities(model, group)
    eye = np.eye(lam0.shape[1])
    lam = lam0.copy()
    ok = np.zeros(len(lam0), dtype=bool)
    for j in range(len(lam0)):
        p_mat = 2.0 * (a_act[j].T @ a_act[j] + eye)
        q_vec = -2.0 * a_act[j].T @ b_act[j]
        try:
            x = solve_qp(
                p_mat, q_vec, g_mat[j], np.zeros(len(g_mat[j])), a_u[j], b_u[j], solver="quadprog"
            )
        except ValueError:  # quadprog reports an infeasible problem as ValueError
            continue
        if x is not None:
            lam[j], ok[j] = x, True
    return lam, ok


#: The splits beyond ``pinv``, by name.
SPLITS: dict[str, Split] = {"zmp": split_zmp, "qp": split_qp}
