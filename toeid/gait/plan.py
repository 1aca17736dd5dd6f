"""Task-space walk: foot pitch, ankle and pelvis trajectories from Eqs. 2–7.

A walk is ``start_time`` of standing, ``steps`` cycles of double support (DS, T_d)
then single support (SS, T_s), a final DS and ``stop_time`` of standing. Footholds
advance by D_c per step (Eq. 3): the first step moves the swing foot D_c ahead, the
steady steps 2·D_c, the last one brings the swing foot beside the other.

Within a step the swing foot is flat until T_dm2, rotates about a pivot on the
ground until T_d (heel-off, Q_fb: about the toe joint with toes, about the sole tip
for rigid feet), swings through the Eq. 2/4 keypoints, lands on its heel at T_c with
a toe-up pitch Q_ff and rotates about the heel until T_c + T_dm1. During the
rotations the ankle position is computed from the pitch exactly (rigid-body rotation
about the pivot), so the pivot does not slip; the swing splines are clamped to the
position, velocity and acceleration of those rotations, so everything is C².

Sign conventions: world x forward, y left, z up; pitch β is a rotation about +y
(positive = toe down), so heel-off has β = +Q_fb and heel strike β = −Q_ff.

The pelvis keypoints (Eqs. 5–7) are in :mod:`toeid.gait.pelvis`.
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toeid.gait.params import GaitParams
from toeid.gait.pelvis import Side, plan_pelvis
from toeid.gait.spline import Knot, QuinticSpline, fit_quintic_spline

__all__ = ["FootMotion", "FootPoints", "PelvisMotion", "TaskPlan", "plan_task_space"]

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class FootPoints:
    """Foot points in the sagittal plane of the foot frame, relative to the ankle [m].

    Attributes:
        ankle_height: L_an, ankle above the sole plane [m].
        toe_joint: (x, z) of the toe joint axis (the heel-off pivot with toes) [m].
        tip: (x, z) of the sole's front edge (the heel-off pivot of a rigid foot) [m].
        heel: (x, z) of the heel edge (the heel-strike pivot) [m].
        sole_width: Width of the sole [m].
        has_toe: Whether the foot has a passive toe joint.
    """

    ankle_height: float
    toe_joint: tuple[float, float]
    tip: tuple[float, float]
    heel: tuple[float, float]
    sole_width: float
    has_toe: bool

    @property
    def heel_off_pivot(self) -> tuple[float, float]:
        """Pivot of the heel-off rotation: toe joint with toes, sole tip otherwise."""
        return self.toe_joint if self.has_toe else self.tip


@dataclass(frozen=True)
class PelvisMotion:
    """Pelvis (floating base) position and derivatives; orientation stays level.

    Attributes:
        pos: (N, 3) [m]. vel: (N, 3) [m/s]. acc: (N, 3) [m/s²].
    """

    pos: F64
    vel: F64
    acc: F64


@dataclass(frozen=True)
class FootMotion:
    """Ankle position, foot pitch and their derivatives, and the contact state.

    Attributes:
        pos: Ankle centre (N, 3) [m]; vel (N, 3) [m/s]; acc (N, 3) [m/s²].
        pitch: β (N,) [rad], about +y; pitch_rate [rad/s]; pitch_acc [rad/s²].
        contact: (N,) "sole" | "toe" | "tip" | "heel" | "swing".
    """

    pos: F64
    vel: F64
    acc: F64
    pitch: F64
    pitch_rate: F64
    pitch_acc: F64
    contact: NDArray[np.str_]


def _rotation_about(
    pivot: tuple[float, float], r0: tuple[float, float], b: F64, bd: F64, bdd: F64
) -> tuple[F64, F64, F64, F64, F64, F64]:
    """Ankle (x, z) when the foot pitches by β about a fixed ground pivot.

    ``r0`` is ankle − pivot with the foot flat. Returns x, z, ẋ, ż, ẍ, z̈.
    """
    c, s = np.cos(b), np.sin(b)
    ux, uz = c * r0[0] + s * r0[1], -s * r0[0] + c * r0[1]
    dux, duz = -s * r0[0] + c * r0[1], -c * r0[0] - s * r0[1]
    x, z = pivot[0] + ux, pivot[1] + uz
    return x, z, dux * bd, duz * bd, -ux * bd**2 + dux * bdd, -uz * bd**2 + duz * bdd


@dataclass(frozen=True)
class _Segment:
    t0: float
    t1: float
    kind: Literal["hold", "toe", "tip", "heel", "swing"]
    x_hold: float = 0.0
    pivot: tuple[float, float] = (0.0, 0.0)
    r0: tuple[float, float] = (0.0, 0.0)
    x_spline: QuinticSpline | None = None
    z_spline: QuinticSpline | None = None


@dataclass(frozen=True)
class _FootPlan:
    y: float
    pitch: QuinticSpline
    segments: tuple[_Segment, ...]

    @functools.cached_property
    def starts(self) -> list[float]:
        return [s.t0 for s in self.segments]


@dataclass(frozen=True)
class TaskPlan:
    """The task-space walk: evaluate pelvis and feet at any times.

    Attributes:
        gait: The gait parameters.
        foot: The foot points used for the rotations.
        duration: Length of the walk [s].
        step_starts: Start time of each cycle's DS [s].
        swing_sides: The swing foot of each step ("r" first).
        footholds: Ankle x of each foot after each step, per side [m].
    """

    gait: GaitParams
    foot: FootPoints
    duration: float
    step_starts: tuple[float, ...]
    swing_sides: tuple[Side, ...]
    footholds: dict[str, tuple[float, ...]]
    pelvis_splines: tuple[QuinticSpline, QuinticSpline, QuinticSpline]
    _feet: dict[str, _FootPlan] = field(repr=False)

    def pelvis(self, t: ArrayLike) -> PelvisMotion:
        """Pelvis position, velocity and acceleration at times ``t`` (N,) [s]."""
        tt = np.asarray(t, dtype=float)
        sx, sy, sz = self.pelvis_splines
        pos = np.stack([sx(tt), sy(tt), sz(tt)], axis=-1)
        vel = np.stack([sx(tt, 1), sy(tt, 1), sz(tt, 1)], axis=-1)
        acc = np.stack([sx(tt, 2), sy(tt, 2), sz(tt, 2)], axis=-1)
        return PelvisMotion(pos, vel, acc)

    def foot_state(self, side: str, t: float) -> tuple[float, ...]:
        """Sagittal foot state at one time (fast scalar path of :meth:`foot_motion`).

        Returns:
            x, z, ẋ, ż, ẍ, z̈ of the ankle and β, β̇, β̈.
        """
        plan = self._feet[side]
        b, bd, bdd = plan.pitch.state(t)
        k = max(bisect.bisect_right(plan.starts, t) - 1, 0)
        seg = plan.segments[k]
        if seg.kind == "hold":
            return seg.x_hold, self.foot.ankle_height, 0.0, 0.0, 0.0, 0.0, b, bd, bdd
        if seg.kind == "swing":
            assert seg.x_spline is not None and seg.z_spline is not None
            x, xd, xdd = seg.x_spline.state(t)
            z, zd, zdd = seg.z_spline.state(t)
            return x, z, xd, zd, xdd, zdd, b, bd, bdd
        c, s = math.cos(b), math.sin(b)
        r0x, r0z = seg.r0
        ux, uz = c * r0x + s * r0z, -s * r0x + c * r0z
        dux, duz = -s * r0x + c * r0z, -c * r0x - s * r0z
        return (
            seg.pivot[0] + ux,
            seg.pivot[1] + uz,
            dux * bd,
            duz * bd,
            -ux * bd**2 + dux * bdd,
            -uz * bd**2 + duz * bdd,
            b,
            bd,
            bdd,
        )

    def foot_motion(self, side: str, t: ArrayLike) -> FootMotion:
        """Ankle and foot pitch of one foot at times ``t`` (N,) [s]."""
        plan = self._feet[side]
        tt = np.asarray(t, dtype=float)
        n = tt.size
        b, bd, bdd = plan.pitch(tt), plan.pitch(tt, 1), plan.pitch(tt, 2)
        x, z = np.zeros(n), np.full(n, self.foot.ankle_height)
        xd, zd, xdd, zdd = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
        contact = np.full(n, "sole", dtype="<U5")
        segs = plan.segments
        starts = np.array([s.t0 for s in segs])
        which = np.clip(np.searchsorted(starts, tt, side="right") - 1, 0, len(segs) - 1)
        for k, seg in enumerate(segs):
            m = which == k
            if not np.any(m):
                continue
            if seg.kind == "hold":
                x[m] = seg.x_hold
                # with the foot flat the pitch spline is exactly zero; keep it so
                continue
            if seg.kind == "swing":
                assert seg.x_spline is not None and seg.z_spline is not None
                tm = tt[m]
                x[m], xd[m], xdd[m] = seg.x_spline(tm), seg.x_spline(tm, 1), seg.x_spline(tm, 2)
                z[m], zd[m], zdd[m] = seg.z_spline(tm), seg.z_spline(tm, 1), seg.z_spline(tm, 2)
                contact[m] = "swing"
                continue
            rx, rz, rxd, rzd, rxdd, rzdd = _rotation_about(seg.pivot, seg.r0, b[m], bd[m], bdd[m])
            x[m], z[m], xd[m], zd[m], xdd[m], zdd[m] = rx, rz, rxd, rzd, rxdd, rzdd
            contact[m] = seg.kind
        y = np.full(n, plan.y)
        zeros = np.zeros(n)
        return FootMotion(
            pos=np.stack([x, y, z], axis=-1),
            vel=np.stack([xd, zeros, zd], axis=-1),
            acc=np.stack([xdd, zeros, zdd], axis=-1),
            pitch=b,
            pitch_rate=bd,
            pitch_acc=bdd,
            contact=contact,
        )


def _footholds(gait: GaitParams) -> tuple[list[Side], dict[str, list[float]]]:
    """Swing side per step and each foot's ankle x before and after each of its steps."""
    n, dc = gait.steps, gait.stride_length
    sides: list[Side] = ["r" if k % 2 == 0 else "l" for k in range(n)]
    holds: dict[str, list[float]] = {"r": [0.0], "l": [0.0]}
    for k, side in enumerate(sides):
        holds[side].append((k + 1) * dc if k < n - 1 else k * dc)
    return sides, holds


def plan_task_space(gait: GaitParams, foot: FootPoints) -> TaskPlan:
    """Plan ankles, foot pitch and pelvis for a whole walk (Eqs. 2–7).

    Args:
        gait: Gait parameters.
        foot: Foot points (heel-off pivot, heel, ankle height).

    Returns:
        The task-space plan.
    """
    g = gait
    td, tc = g.double_support_time, g.cycle_time
    starts = [g.start_time + k * tc for k in range(g.steps)]
    end_ds = g.start_time + g.steps * tc  # start of the final DS
    duration = g.duration
    sides, holds = _footholds(g)
    lan = foot.ankle_height
    piv = foot.heel_off_pivot
    r0_off = (-piv[0], -piv[1])  # ankle − pivot, foot flat, pivot on the ground
    r0_heel = (-foot.heel[0], -foot.heel[1])
    off_kind: Literal["toe", "tip"] = "toe" if foot.has_toe else "tip"

    feet: dict[str, _FootPlan] = {}
    for side in ("r", "l"):
        pitch_knots = [Knot(0.0, 0.0, 0.0, 0.0)]
        segments: list[_Segment] = []
        seg_start, x_now, count = 0.0, 0.0, 0
        for k, t0 in enumerate(starts):
            if sides[k] != side:
                continue
            count += 1
            x_from, x_to = x_now, holds[side][count]
            t_off, t_lift, t_peak = t0 + g.toe_rotation_start, t0 + td, t0 + td + g.swing_peak_time
            t_land = t0 + tc
            t_flat = t_land + g.heel_rotation_end
            pitch_knots += [
                Knot(t_off, 0.0, 0.0, 0.0),
                Knot(t_lift, g.heel_off),
                Knot(t_peak, g.swing_pitch),
                Knot(t_land, -g.heel_strike),
                Knot(t_flat, 0.0, 0.0, 0.0),
            ]
            segments.append(_Segment(seg_start, t_off, "hold", x_hold=x_from))
            p_off = (x_from + piv[0], piv[1] + lan)  # pivot in world x, z (ground)
            p_heel = (x_to + foot.heel[0], foot.heel[1] + lan)
            segments.append(_Segment(t_off, t_lift, off_kind, pivot=p_off, r0=r0_off))
            segments.append(_Segment(t_lift, t_land, "swing"))  # splines filled below
            segments.append(_Segment(t_land, t_flat, "heel", pivot=p_heel, r0=r0_heel))
            seg_start, x_now = t_flat, x_to
        pitch_knots.append(Knot(duration + 1.0, 0.0, 0.0, 0.0))
        segments.append(_Segment(seg_start, duration + 1.0, "hold", x_hold=x_now))
        pitch = fit_quintic_spline(pitch_knots)
        # Clamp each swing to the rotations around it.
        done: list[_Segment] = []
        for i, seg in enumerate(segments):
            if seg.kind != "swing":
                done.append(seg)
                continue
            before, after = segments[i - 1], segments[i + 1]
            ends = []
            for tt, rot in ((seg.t0, before), (seg.t1, after)):
                arr = np.array([tt])
                rx, rz, rxd, rzd, rxdd, rzdd = _rotation_about(
                    rot.pivot, rot.r0, pitch(arr), pitch(arr, 1), pitch(arr, 2)
                )
                ends.append(
                    (
                        float(rx[0]),
                        float(rz[0]),
                        float(rxd[0]),
                        float(rzd[0]),
                        float(rxdd[0]),
                        float(rzdd[0]),
                    )
                )
            (x0, z0, xd0, zd0, xdd0, zdd0), (x1, z1, xd1, zd1, xdd1, zdd1) = ends
            t_peak = seg.t0 + g.swing_peak_time
            xs = fit_quintic_spline([Knot(seg.t0, x0, xd0, xdd0), Knot(seg.t1, x1, xd1, xdd1)])
            zs = fit_quintic_spline(
                [
                    Knot(seg.t0, z0, zd0, zdd0),
                    Knot(t_peak, lan + g.ankle_lift),
                    Knot(seg.t1, z1, zd1, zdd1),
                ]
            )
            done.append(_Segment(seg.t0, seg.t1, "swing", x_spline=xs, z_spline=zs))
        y_foot = (-0.5 if side == "r" else 0.5) * g.ankle_spacing
        feet[side] = _FootPlan(y=y_foot, pitch=pitch, segments=tuple(done))

    pelvis = plan_pelvis(g, starts, sides, holds, end_ds, duration)
    return TaskPlan(
        gait=g,
        foot=foot,
        duration=duration,
        step_starts=tuple(starts),
        swing_sides=tuple(sides),
        footholds={s: tuple(v) for s, v in holds.items()},
        pelvis_splines=pelvis,
        _feet=feet,
    )
