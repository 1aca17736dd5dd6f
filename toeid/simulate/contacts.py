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
        local[live] = d.efc_force[adr[live, None] + np.arange(3)]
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
    # the floor's push on the foot: the contact force acts on geom 2, so a foot that is
    # geom 1 gets its opposite
    foot2 = sim.foot_of_geom[geom[:, 1]]
    row = np.where(foot2 >= 0, foot2, sim.foot_of_geom[geom[:, 0]])
    push = world * np.where(foot2 >= 0, 1.0, -1.0)[:, None]
    for r in range(2):
        on = row == r
        feet[r, :3] = push[on].sum(axis=0)
        fz = push[on, 2]
        if fz.sum() > 0:
            feet[r, 3:] = fz @ pos[on, :2] / fz.sum()
    loaded = np.isfinite(feet[:, 3])
    total = feet[loaded, 2].sum()
    zmp = feet[loaded, 2] @ feet[loaded, 3:] / total if total > 0 else np.full(2, np.nan)
    return feet, zmp
