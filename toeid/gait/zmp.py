"""Zero-moment point: Eq. 8 from the links' motion.

Eq. 8 (paper, after Kajita) sums over the robot's links, toe links included:

    X_zmp = (Σ m_i·x_i·(z̈_i + g) − Σ m_i·z_i·ẍ_i − Σ L̇_y,i) / Σ m_i·(z̈_i + g)
    Y_zmp = (Σ m_i·y_i·(z̈_i + g) − Σ m_i·z_i·ÿ_i + Σ L̇_x,i) / Σ m_i·(z̈_i + g)

with (x_i, y_i, z_i) the COM of link i, its classical acceleration, and L̇_i the rate
of its angular momentum about its COM, ``R·(Ī·ω̇ + ω × Ī·ω)`` in world axes (the paper
writes Ī·q̈ for the planar case; its sign on the x term depends on how q_x is counted,
here it follows from the moment balance about +x). The ground is z = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.robot import Robot

if TYPE_CHECKING:
    from toeid.gait.batch import BatchKinematics

__all__ = ["LinkMotion", "link_motion", "zmp_eq8"]

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class LinkMotion:
    """Per-link quantities along a trajectory (Pinocchio bodies, root body included).

    Attributes:
        mass: (B,) [kg].
        com: (N, B, 3) COM in the world [m].
        com_acc: (N, B, 3) classical COM acceleration [m/s²].
        spin_rate: (N, B, 3) rate of angular momentum about the COM, world axes [N·m].
    """

    mass: F64
    com: F64
    com_acc: F64
    spin_rate: F64


def link_motion(
    robot: Robot,
    q: F64,
    v: F64,
    a: F64,
    *,
    method: str = "auto",
    poses: BatchKinematics | None = None,
) -> LinkMotion:
    """COM positions, accelerations and angular-momentum rates of every link.

    Args:
        robot: The robot.
        q: Configurations (N, nq).
        v: Velocities (N, nv).
        a: Accelerations (N, nv).
        method: ``"batch"`` (vectorised recursion, :mod:`toeid.gait.batch`),
            ``"pinocchio"`` (per-sample ``forwardKinematics``) or ``"auto"`` (batch
            when the model allows it).
        poses: Joint poses already computed for ``q`` (:func:`toeid.gait.batch.batch_kinematics`),
            reused by the batch method.

    Returns:
        The per-link motion.
    """
    import pinocchio as pin

    from toeid.gait.batch import batch_kinematics, cross_rows, supports_batch

    model = robot.model
    nb = model.njoints
    mass = np.array([model.inertias[j].mass for j in range(1, nb)])
    lever = np.array([model.inertias[j].lever for j in range(1, nb)])
    inertia = np.array([model.inertias[j].inertia for j in range(1, nb)])
    if method == "batch" or (method == "auto" and supports_batch(model)):
        kin = batch_kinematics(model, q, v, a, poses=poses)
        # sample-major copies: the arithmetic below then runs as it always has
        rot = np.ascontiguousarray(kin.rot)[:, 1:]
        w, wd = np.ascontiguousarray(kin.omega)[:, 1:], np.ascontiguousarray(kin.alpha)[:, 1:]
        r = (rot @ lever[None, :, :, None])[..., 0]
        com = np.ascontiguousarray(kin.pos)[:, 1:] + r
        acc = np.ascontiguousarray(kin.acc)[:, 1:]
        com_acc = acc + cross_rows(wd, r) + cross_rows(w, cross_rows(w, r))
        # Euler's equation in body axes, rotated back: R·(Ī·ω̇_b + ω_b × Ī·ω_b)
        rt = np.swapaxes(rot, -1, -2)
        w_b = (rt @ w[..., None])[..., 0]
        wd_b = (rt @ wd[..., None])[..., 0]
        iw = (inertia[None] @ w_b[..., None])[..., 0]
        spin_b = (inertia[None] @ wd_b[..., None])[..., 0] + cross_rows(w_b, iw)
        spin = (rot @ spin_b[..., None])[..., 0]
        return LinkMotion(mass=mass, com=com, com_acc=com_acc, spin_rate=spin)
    data = model.createData()
    n = q.shape[0]
    rot = np.empty((n, nb, 3, 3))
    pos = np.empty((n, nb, 3))
    vel = np.empty((n, nb, 6))
    acc = np.empty((n, nb, 6))
    for i in range(n):
        pin.forwardKinematics(model, data, q[i], v[i], a[i])
        rot[i] = [m.rotation for m in data.oMi]
        pos[i] = [m.translation for m in data.oMi]
        vel[i] = [x.vector for x in data.v]
        acc[i] = [x.vector for x in data.a]
    # body 0 is the universe: no inertia
    sl = slice(1, nb)
    rot, pos, vel, acc = rot[:, sl], pos[:, sl], vel[:, sl], acc[:, sl]
    v_lin, w = vel[..., :3], vel[..., 3:]
    a_lin, wd = acc[..., :3], acc[..., 3:]
    c = np.broadcast_to(lever, w.shape)
    v_c = v_lin + np.cross(w, c)
    acc_local = a_lin + np.cross(wd, c) + np.cross(w, v_c)
    com = pos + np.einsum("nbij,bj->nbi", rot, lever)
    com_acc = np.einsum("nbij,nbj->nbi", rot, acc_local)
    iw = np.einsum("bij,nbj->nbi", inertia, w)
    spin_local = np.einsum("bij,nbj->nbi", inertia, wd) + np.cross(w, iw)
    spin = np.einsum("nbij,nbj->nbi", rot, spin_local)
    return LinkMotion(mass=mass, com=com, com_acc=com_acc, spin_rate=spin)


def zmp_eq8(links: LinkMotion, gravity: float) -> F64:
    """ZMP by Eq. 8 from per-link motion.

    Args:
        links: Per-link motion.
        gravity: g [m/s²].

    Returns:
        (N, 2) ZMP on the ground [m].
    """
    m = links.mass[None, :]
    x, y, z = (links.com[..., k] for k in range(3))
    ax, ay, az = (links.com_acc[..., k] for k in range(3))
    fz = np.sum(m * (az + gravity), axis=1)
    num_x = np.sum(m * x * (az + gravity) - m * z * ax, axis=1) - links.spin_rate[..., 1].sum(1)
    num_y = np.sum(m * y * (az + gravity) - m * z * ay, axis=1) + links.spin_rate[..., 0].sum(1)
    return np.stack([num_x / fz, num_y / fz], axis=1)
