"""Two references for the ZMP of Eq. 8, each computed another way than the library's.

The planner's ZMP (:func:`toeid.gait.zmp.zmp_eq8`, a sum over the links) is checked
against the centre of pressure of the total ground wrench as Pinocchio computes it:
from the rate of centroidal momentum, and from the floating base's rows of RNEA. Both
are written out here on purpose, one sample at a time, so that they share no code with
what they check (not even ``toeid.dynamics.wrench.zmp_of``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from toeid.robot import Robot

F64 = NDArray[np.float64]


def zmp_centroidal(robot: Robot, q: F64, v: F64, a: F64) -> F64:
    """ZMP from Pinocchio's centroidal momentum rate (a reference for Eq. 8).

    Returns:
        (N, 2) [m].
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    g = float(np.linalg.norm(model.gravity.linear))
    mass = float(sum(model.inertias[j].mass for j in range(1, model.njoints)))
    out = np.empty((q.shape[0], 2))
    for i in range(q.shape[0]):
        dh = pin.computeCentroidalMomentumTimeVariation(model, data, q[i], v[i], a[i])
        c = np.asarray(data.com[0])
        f = np.asarray(dh.linear) + mass * np.array([0.0, 0.0, g])
        n = np.asarray(dh.angular) + np.cross(c, f)  # about the world origin
        out[i] = (-n[1] / f[2], n[0] / f[2])
    return out


def zmp_rnea(robot: Robot, q: F64, v: F64, a: F64) -> F64:
    """ZMP as the centre of pressure of the base rows of RNEA (the contact wrench).

    Returns:
        (N, 2) [m].
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    out = np.empty((q.shape[0], 2))
    for i in range(q.shape[0]):
        tau = pin.rnea(model, data, q[i], v[i], a[i])
        rot = pin.Quaternion(q[i, 3:7]).toRotationMatrix()  # (x, y, z, w) as in q
        f = rot @ tau[0:3]
        n = rot @ tau[3:6] + np.cross(q[i, 0:3], f)
        out[i] = (-n[1] / f[2], n[0] / f[2])
    return out
