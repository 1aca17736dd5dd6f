"""The floor's push on each foot in one simulation step: force, centre of pressure, ZMP.

Every contact of the export is a foot box on the floor plane (z = 0), so a foot's centre
of pressure is the normal-force-weighted mean of its contact points, and the ZMP the
same over both feet (tangential forces at z = 0 have no moment about a floor point).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.simulate.model import SimModel

if TYPE_CHECKING:
    import mujoco

__all__ = ["FOOT_COLUMNS", "foot_forces"]

F64 = NDArray[np.float64]

#: Per foot: world force [N] and centre of pressure [m] (NaN while unloaded).
FOOT_COLUMNS = ("fx_N", "fy_N", "fz_N", "cop_x_m", "cop_y_m")


def _contact_forces(m: mujoco.MjModel, d: mujoco.MjData) -> tuple[F64, F64, NDArray[np.int64]]:
    """World force on geom 2 [N], position [m] and geom pair of each active contact."""
    import mujoco

    n = d.ncon
    if n == 0:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64)
    con = d.contact
    adr = np.asarray(con.efc_address[:n])
    live = adr >= 0
    local = np.zeros((n, 3))
    if m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC:
        # an elliptic cone's rows are the force in the contact frame (normal, t1, t2)
        a = adr[live]
        local[live] = np.column_stack([d.efc_force[a], d.efc_force[a + 1], d.efc_force[a + 2]])
    else:
        out6 = np.zeros(6)
        for i in np.flatnonzero(live):
            mujoco.mj_contactForce(m, d, int(i), out6)
            local[i] = out6[:3]
    frame = np.asarray(con.frame[:n]).reshape(n, 3, 3)
    world = np.einsum("nij,ni->nj", frame, local)
    return world, np.asarray(con.pos[:n]), np.asarray(con.geom[:n], dtype=np.int64)


def foot_forces(sim: SimModel, d: mujoco.MjData) -> tuple[F64, F64]:
    """Each foot's floor force and centre of pressure, and the ZMP.

    Args:
        sim: The simulation model.
        d: The data after a step.

    Returns:
        (feet, zmp): feet (2, 5) rows ``r``, ``l`` with :data:`FOOT_COLUMNS`; zmp (2,)
        [m] (NaN with no foot loaded).
    """
    world, pos, geom = _contact_forces(sim.model, d)
    feet = np.full((2, 5), np.nan)
    total_f = 0.0
    total_p = np.zeros(2)
    for row, side in enumerate(("r", "l")):
        ids = sim.foot_geoms[side]
        on2 = np.isin(geom[:, 1], ids)
        on1 = np.isin(geom[:, 0], ids)
        f = world[on2].sum(axis=0) - world[on1].sum(axis=0)  # the floor's force on the foot
        fz_each = np.concatenate([world[on2, 2], -world[on1, 2]])
        p_each = np.concatenate([pos[on2, :2], pos[on1, :2]])
        feet[row, :3] = f if (on1.any() or on2.any()) else 0.0
        if fz_each.sum() > 0:
            feet[row, 3:] = fz_each @ p_each / fz_each.sum()
            total_f += float(fz_each.sum())
            total_p += fz_each @ p_each
    zmp = total_p / total_f if total_f > 0 else np.full(2, np.nan)
    return feet, zmp
