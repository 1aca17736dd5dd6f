"""``plan_walk``: planner + IK + toe angle + ZMP, and its result object."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from toeid.gait.params import GaitParams
from toeid.gait.plan import TaskPlan
from toeid.gait.support import StabilityReport, assess_stability, phase_labels
from toeid.gait.walk import foot_points, solve_walk
from toeid.gait.zmp import link_motion, zmp_eq8
from toeid.robot import SIDES, Robot

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["GaitResult", "plan_walk"]

logger = logging.getLogger(__name__)

F64 = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class GaitResult:
    """A planned walk with toe angles and ZMP stability.

    Conventions: Pinocchio order and units for ``q`` (free-flyer position [m] and
    quaternion x, y, z, w, then joint angles [rad] in ``joint_names`` order), ``v``
    and ``a`` (base linear and angular velocity in the base frame, then joint rates).
    The pelvis stays level, so base-frame and world-frame base rates coincide.
    Toe angles are URDF angles about +y (positive = toe tip down relative to the sole);
    Eq. 9's counter-clockwise toe angle is ``-(q_toe + β)`` (see toeid.gait.toe).

    Attributes:
        t: (N,) [s].
        q: (N, nq). v: (N, nv). a: (N, nv).
        joint_names: Pinocchio joint names (without the root), in q/v order after the base.
        phase: (N,) Table II label, trailing foot first (see toeid.gait.support).
        contact: "r"/"l" -> (N,) "sole" | "toe" | "tip" | "heel" | "swing".
        toe_state: "r"/"l" -> (N,) "ground" | "tip" | "free" (Eq. 9); empty for rigid feet.
        toe_events: "r"/"l" -> (time [s], what) of toe lift-offs and touch-downs.
        zmp: (N, 2) Eq. 8 ZMP [m].
        com: (N, 3) whole-body COM [m].
        stability: Support polygons, margin, unstable stretches.
        sole_pitch: "r"/"l" -> (N,) foot pitch β about +y [rad].
        ankle: "r"/"l" -> (N, 3) ankle centre [m].
        robot_name: The robot's name. rigid_feet: Whether the toes are locked.
        gait: The gait parameters.
        toe_params: K [N·m/rad], C [N·m·s/rad], rest angle [rad] used.
    """

    t: F64
    q: F64
    v: F64
    a: F64
    joint_names: tuple[str, ...]
    phase: NDArray[np.str_]
    contact: dict[str, NDArray[np.str_]]
    toe_state: dict[str, NDArray[np.str_]]
    toe_events: dict[str, tuple[tuple[float, str], ...]]
    zmp: F64
    com: F64
    stability: StabilityReport
    sole_pitch: dict[str, F64]
    ankle: dict[str, F64]
    robot_name: str
    rigid_feet: bool
    gait: GaitParams
    toe_params: dict[str, float] = field(default_factory=dict)
    max_speed: dict[str, float] = field(default_factory=dict)

    @property
    def margin(self) -> F64:
        """(N,) ZMP stability margin [m] (positive inside the support polygon)."""
        return self.stability.margin

    @property
    def stable(self) -> bool:
        """True when the ZMP never leaves the support polygon nor sits under a passive toe."""
        return not bool(self.stability.unstable.any())

    def to_frame(self) -> pd.DataFrame:
        """q, q̇, q̈ per sample as a pandas table (see ``joints.csv``)."""
        return self.joint_frame()

    def joint_frame(self) -> pd.DataFrame:
        """q, q̇, q̈ per sample: t_s, base_*, then <joint>_q_rad / _v_rad_s / _a_rad_s2."""
        import pandas as pd

        cols: dict[str, F64] = {"t_s": self.t}
        base = ["x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"]
        for k, name in enumerate(base):
            cols[f"base_{name}"] = self.q[:, k]
        for k, name in enumerate(
            ["vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s"]
        ):
            cols[f"base_{name}"] = self.v[:, k]
        for k, name in enumerate(
            ["ax_m_s2", "ay_m_s2", "az_m_s2", "dwx_rad_s2", "dwy_rad_s2", "dwz_rad_s2"]
        ):
            cols[f"base_{name}"] = self.a[:, k]
        for j, name in enumerate(self.joint_names):
            cols[f"{name}_q_rad"] = self.q[:, 7 + j]
            cols[f"{name}_v_rad_s"] = self.v[:, 6 + j]
            cols[f"{name}_a_rad_s2"] = self.a[:, 6 + j]
        return pd.DataFrame(cols)

    def zmp_frame(self) -> pd.DataFrame:
        """ZMP, COM, margin, phase, contacts and support polygon index per sample."""
        import pandas as pd

        st = self.stability
        cols: dict[str, Any] = {
            "t_s": self.t,
            "zmp_x_m": self.zmp[:, 0],
            "zmp_y_m": self.zmp[:, 1],
            "com_x_m": self.com[:, 0],
            "com_y_m": self.com[:, 1],
            "com_z_m": self.com[:, 2],
            "margin_m": st.margin,
            "unstable": st.unstable,
            "under_passive_toe": st.under_passive_toe,
            "phase": self.phase,
            "r_contact": self.contact["r"],
            "l_contact": self.contact["l"],
            "polygon": st.polygon_index,
        }
        for s in SIDES:
            if s in self.toe_state:
                cols[f"{s}_toe_state"] = self.toe_state[s]
        return pd.DataFrame(cols)

    def polygon_frame(self) -> pd.DataFrame:
        """Support polygon vertices: polygon, vertex, x_m, y_m (counter-clockwise)."""
        import pandas as pd

        rows = [
            {"polygon": k, "vertex": j, "x_m": float(x), "y_m": float(y)}
            for k, poly in enumerate(self.stability.polygons)
            for j, (x, y) in enumerate(poly)
        ]
        return pd.DataFrame(rows, columns=["polygon", "vertex", "x_m", "y_m"])

    def to_dict(self) -> dict[str, Any]:
        """The headline numbers (no per-sample arrays) for writers."""
        i = int(np.argmin(self.margin))
        return {
            "robot": self.robot_name,
            "rigid_feet": self.rigid_feet,
            "gait": self.gait,
            "samples": int(self.t.size),
            "dt_s": float(self.t[1] - self.t[0]),
            "stable": self.stable,
            "min_margin_m": float(self.margin[i]),
            "min_margin_t_s": float(self.t[i]),
            "min_margin_phase": str(self.phase[i]),
            "unstable_intervals": [
                {"t_start_s": a, "t_end_s": b, "reason": why}
                for a, b, why in self.stability.intervals
            ],
            "max_joint_speed_rad_s": dict(self.max_speed),
            "toe_events": {
                s: [{"t_s": t, "event": e} for t, e in ev] for s, ev in self.toe_events.items()
            },
            "toe": dict(self.toe_params),
        }

    def phase_table(self) -> list[dict[str, Any]]:
        """Stretches of constant phase: start, end [s], phase, right and left contact."""
        rows: list[dict[str, Any]] = []
        n = self.t.size
        start = 0
        for i in range(1, n + 1):
            if i == n or (
                self.phase[i] != self.phase[start]
                or self.contact["r"][i] != self.contact["r"][start]
                or self.contact["l"][i] != self.contact["l"][start]
            ):
                rows.append(
                    {
                        "t_start_s": float(self.t[start]),
                        "t_end_s": float(self.t[i - 1]),
                        "phase": str(self.phase[start]),
                        "r_contact": str(self.contact["r"][start]),
                        "l_contact": str(self.contact["l"][start]),
                        "min_margin_m": float(self.margin[start:i].min()),
                    }
                )
                start = i
        return rows

    def summary(self) -> str:
        """A few lines for the terminal."""
        feet = "rigid feet" if self.rigid_feet else "passive toes"
        i = int(np.argmin(self.margin))
        lines = [
            f"{self.gait.summary()}",
            f"robot {self.robot_name} ({feet}): {self.t.size} samples over "
            f"{self.t[-1]:.3f} s at dt {self.t[1] - self.t[0]:.4g} s",
            f"ZMP: {'stable' if self.stable else 'UNSTABLE'}; minimum margin "
            f"{self.margin[i] * 1000:.1f} mm at t = {self.t[i]:.3f} s ({self.phase[i]})",
        ]
        for t0, t1, why in self.stability.intervals[:8]:
            lines.append(f"  unstable {t0:.3f}–{t1:.3f} s: {why}")
        if len(self.stability.intervals) > 8:
            lines.append(f"  … {len(self.stability.intervals) - 8} more unstable stretches")
        speeds = ", ".join(f"{k} {v:.2f}" for k, v in self.max_speed.items())
        lines.append(f"max joint speed [rad/s]: {speeds}")
        if self.toe_state:
            lines.append(
                f"toe spring K {self.toe_params['stiffness']:.6g} N·m/rad, damper C "
                f"{self.toe_params['damping']:.6g} N·m·s/rad"
            )
        for s in SIDES:
            if s in self.toe_state and self.toe_state[s].size:
                qi = 7 + self.joint_names.index(f"{s}_toe")
                q = np.degrees(self.q[:, qi])
                lines.append(
                    f"{s}_toe: {q.min():.2f}..{q.max():.2f} deg, free (Eq. 9) "
                    f"{np.mean(self.toe_state[s] == 'free') * 100:.1f} % of the time"
                )
        return "\n".join(lines)


def _trailing(t: F64, plan: TaskPlan) -> NDArray[np.str_]:
    """(N,) the trailing foot: the one whose step (swing and the DS before it) is on."""
    sides = plan.swing_sides
    out = np.full(t.size, sides[0], dtype="<U1")
    tc = plan.gait.cycle_time
    for k, t0 in enumerate(plan.step_starts):
        out[(t >= t0) & (t < t0 + tc)] = sides[k]
    last_other = "l" if sides[-1] == "r" else "r"
    out[t >= plan.step_starts[-1] + tc] = last_other
    return out


def plan_walk(robot: Robot, gait: GaitParams, *, dt: float | None = None) -> GaitResult:
    """Plan a walk, solve its IK and toe angles, and check ZMP stability.

    Args:
        robot: The robot (:func:`toeid.robot.load_robot`).
        gait: Gait parameters (:func:`toeid.gait.read_gait_file`).
        dt: Sampling step [s]; ``None`` takes the gait file's ``dt``.

    Returns:
        The walk.

    Raises:
        KinematicsError: Unreachable pose, singular knee or joint out of range.
    """
    walk = solve_walk(robot, gait, dt=dt)
    g = float(np.linalg.norm(robot.model.gravity.linear))
    links = link_motion(robot, walk.q, walk.v, walk.a, poses=walk.poses)
    zmp = zmp_eq8(links, g)
    com = np.einsum("b,nbi->ni", links.mass, links.com) / links.mass.sum()
    fp = foot_points(robot)
    stability = assess_stability(walk.t, fp, walk.feet, zmp)
    contact = {s: walk.feet[s].contact for s in SIDES}
    phase = phase_labels(contact["r"], contact["l"], _trailing(walk.t, walk.plan))
    names = robot.joint_names
    max_speed = {n: float(np.abs(walk.v[:, robot.v_index(n)]).max()) for n in robot.actuated_joints}
    for name, speed in max_speed.items():
        limit = robot.limits[name].max_speed
        if speed > limit:
            logger.warning(
                "%s reaches %.3g rad/s, above its actuator's %.3g rad/s; slow the gait",
                name,
                speed,
                limit,
            )
    return GaitResult(
        t=walk.t,
        q=walk.q,
        v=walk.v,
        a=walk.a,
        joint_names=names,
        phase=phase,
        contact=contact,
        toe_state={s: tr.state for s, tr in walk.toes.items()},
        toe_events={s: tr.events for s, tr in walk.toes.items()},
        zmp=zmp,
        com=com,
        stability=stability,
        sole_pitch={s: walk.feet[s].pitch for s in SIDES},
        ankle={s: walk.feet[s].pos for s in SIDES},
        robot_name=robot.name,
        rigid_feet=robot.rigid_feet,
        gait=gait,
        toe_params={
            "stiffness": robot.toe_stiffness,
            "damping": robot.toe_damping,
            "rest_angle": robot.toe_rest_angle,
        },
        max_speed=max_speed,
    )
