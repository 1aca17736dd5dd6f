"""The passive toe angle: kinematics on the ground, Eq. 9 in the air.

Angles here follow Eq. 9: counter-clockwise in the x–z plane seen from the robot's
left (+y towards the viewer... i.e. a rotation about −y). A URDF pitch about +y has
the opposite sign: the toe link's absolute angle is ``q_t = −(β + q_toe)`` with β the
sole pitch and ``q_toe`` the URDF toe joint angle, and the sole's Eq. 9 angle is
``q_f = −β``.

Eq. 9 (paper) for a toe link of mass M, COM at distance L from the joint axis at an
angle φ to the link's sole line, inertia J about its COM, on a pivot accelerating by
(ẍ_t, z̈_t):

    (J + M·L²)·q̈_t + C·(q̇_t − q̇_f) + K·(q_t − q_f − q_0)
        + M·L·[(z̈_t + g)·cos(q_t + φ) − ẍ_t·sin(q_t + φ)] = 0

(the paper has φ = 0 and q_0 = 0; q_0 = −rest angle). While the toe touches the ground
it is kinematic: flat (q_t = 0) while the pivot is on the ground, tip on the ground
while the pivot is above it; it leaves when the ground would have to pull
(the contact torque of Eq. 9's left-hand side turns negative) and lands when its
tip reaches the ground (a plastic impact: the rate jumps to the contact rate).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.errors import KinematicsError
from toeid.gait.ode import Flight, brent_root, dop853, radau
from toeid.robot.params import ToeSpring

__all__ = ["PivotMotion", "ToeModel", "ToeTrajectory", "simulate_toe"]

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class ToeModel:
    """Sagittal toe link for Eq. 9: its mass properties and the passive joint's spring.

    Attributes:
        inertia_about_joint: J + M·L² [kg·m²].
        mass: M [kg].
        com: (x, z) of the COM in the toe joint frame [m].
        tip: (x, z) of the toe's front contact edge in the toe joint frame [m].
        spring: The joint's K, C and rest angle (the robot's passive-joint parameters).
        gravity: g [m/s²].
    """

    inertia_about_joint: float
    mass: float
    com: tuple[float, float]
    tip: tuple[float, float]
    spring: ToeSpring
    gravity: float

    @property
    def stiffness(self) -> float:
        """K [N·m/rad]."""
        return self.spring.stiffness

    @property
    def damping(self) -> float:
        """C [N·m·s/rad]."""
        return self.spring.damping

    @property
    def rest_angle(self) -> float:
        """URDF toe angle with the spring relaxed [rad]."""
        return self.spring.rest_angle

    def with_spring(self, stiffness: float, damping: float) -> ToeModel:
        """The same link on another spring (same rest angle).

        Args:
            stiffness: K [N·m/rad].
            damping: C [N·m·s/rad].

        Raises:
            ParameterError: K not > 0 or C negative.
        """
        spring = ToeSpring(stiffness, damping, self.spring.rest_angle)
        return dataclasses.replace(self, spring=spring)

    @property
    def lever(self) -> tuple[float, float]:
        """(M·L, φ): first moment of the link about its joint [kg·m] and its angle [rad]."""
        return self.mass * math.hypot(*self.com), math.atan2(self.com[1], self.com[0])


@dataclass(frozen=True)
class PivotMotion:
    """Toe pivot (joint axis) and sole angle at some times, in Eq. 9's convention.

    Attributes:
        x, z: Pivot position [m]; xd, zd [m/s]; xdd, zdd [m/s²].
        qf, qfd: Sole angle q_f = −β [rad] and rate [rad/s]; qfdd [rad/s²].
    """

    x: F64
    z: F64
    xd: F64
    zd: F64
    xdd: F64
    zdd: F64
    qf: F64
    qfd: F64
    qfdd: F64


@dataclass(frozen=True)
class ToeTrajectory:
    """Toe link angle at the samples of one foot.

    Attributes:
        qt, qtd, qtdd: Eq. 9 absolute toe angle [rad], rate [rad/s], acceleration [rad/s²].
        state: (N,) "ground" (toe flat on the ground), "tip" (toe tip on the ground,
            pivot above it) or "free" (Eq. 9).
        events: (time [s], what) for every lift-off and touch-down.
    """

    qt: F64
    qtd: F64
    qtdd: F64
    state: NDArray[np.str_]
    events: tuple[tuple[float, str], ...]


def _eq9_lhs(m: ToeModel, p: PivotMotion, q: F64, qd: F64, qdd: F64) -> F64:
    ml, phi = m.lever
    return np.asarray(
        m.inertia_about_joint * qdd
        + m.damping * (qd - p.qfd)
        + m.stiffness * (q - p.qf + m.rest_angle)
        + ml * ((p.zdd + m.gravity) * np.cos(q + phi) - p.xdd * np.sin(q + phi)),
        dtype=np.float64,
    )


def _eq9_qdd(m: ToeModel, p: PivotMotion, q: F64, qd: F64) -> F64:
    zero = np.zeros_like(q)
    return np.asarray(-_eq9_lhs(m, p, q, qd, zero) / m.inertia_about_joint, dtype=np.float64)


def _tip_contact(m: ToeModel, p: PivotMotion) -> tuple[F64, F64, F64]:
    """Toe angle, rate, acceleration that keep its tip on the ground (z = 0)."""
    r = math.hypot(*m.tip)
    psi = math.atan2(m.tip[1], m.tip[0])
    s = np.clip(-p.z / r, -1.0, 1.0)
    u = np.arcsin(s)  # u = q + ψ
    cu = np.cos(u)
    ud = -p.zd / (r * cu)
    udd = (r * np.sin(u) * ud**2 - p.zdd) / (r * cu)
    return u - psi, ud, udd


MIN_DT = 1e-5
"""Finest sampling step a gait file allows [s] (``toeid.gait.params``)."""
STIFF_STEPS = 20.0
"""Above this fastest-mode rate × sample step the toe ODE counts as stiff (implicit solver)."""


def fastest_rate(model: ToeModel) -> float:
    """Magnitude of the fastest eigenvalue of the free toe's linearised Eq. 9 [1/s].

    With ωn = √(K/I) and ζ = C/(2√(K·I)) it is ωn for ζ ≤ 1 and ωn·(ζ + √(ζ² − 1))
    (≈ C/I) for an overdamped toe.
    """
    k, c, i = model.stiffness, model.damping, model.inertia_about_joint
    if k <= 0:
        return c / i
    wn = math.sqrt(k / i)
    zeta = c / (2.0 * math.sqrt(k * i))
    return wn * (zeta + math.sqrt(zeta * zeta - 1.0)) if zeta > 1 else wn


def _ode_method(model: ToeModel, dt: float) -> str:
    """DOP853 for an ordinary toe; Radau (L-stable, implicit) when Eq. 9 is stiff.

    An explicit method's step is bounded by ~3/λ_max however smooth the motion is, so an
    overdamped toe with 2ζ·ωn·dt ≫ 1 (ζ = 1e9) would take minutes; Radau steps over
    its decayed fast mode.

    Args:
        model: The toe link.
        dt: Sample step [s].
    """
    return "Radau" if fastest_rate(model) * dt > STIFF_STEPS else "DOP853"


def simulate_toe(
    model: ToeModel,
    t: F64,
    ground: NDArray[np.bool_],
    pivot: Callable[[F64], PivotMotion],
    pivot_at: Callable[[float], tuple[float, ...]],
    *,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> ToeTrajectory:
    """Toe angle over a walk from the foot's kinematics (Eq. 9 while free).

    Args:
        model: The toe link.
        t: Sample times (N,) [s], increasing.
        ground: (N,) True where the foot's sole or toe stands on the ground (the toe
            link is then flat on it).
        pivot: Pivot and sole motion at any times (vectorised).
        pivot_at: The same at one time, as floats (x, z, ẋ, ż, ẍ, z̈, q_f, q̇_f, q̈_f);
            the integrator calls it.
        rtol: Relative tolerance of the Eq. 9 integration.
        atol: Absolute tolerance [rad].

    Returns:
        The toe trajectory at the samples.

    Raises:
        KinematicsError: The integration fails.
    """
    n = t.size
    qt = np.zeros(n)
    qtd = np.zeros(n)
    qtdd = np.zeros(n)
    state = np.full(n, "ground", dtype="<U6")
    events: list[tuple[float, str]] = []
    # Windows where the foot is off the ground: toe starts flat, ends flat.
    edges = np.flatnonzero(np.diff(ground.astype(np.int8)))
    lifts = [int(i) + 1 for i in edges if ground[i]]
    lands = [int(i) + 1 for i in edges if not ground[i]]
    r_tip = math.hypot(*model.tip)
    ml, phi = model.lever
    inertia, damping, stiffness = model.inertia_about_joint, model.damping, model.stiffness
    rest, gravity = model.rest_angle, model.gravity
    method = _ode_method(model, float(np.median(np.diff(t))) if n > 1 else 1e-3)

    def one(tt: float) -> PivotMotion:
        return pivot(np.array([tt]))

    def contact_torque(tt: float) -> float:
        p = one(tt)
        q, qd, qdd = _tip_contact(model, p)
        return float(_eq9_lhs(model, p, q, qd, qdd)[0])

    for i0 in lifts:
        later = [j for j in lands if j > i0]
        i1 = later[0] if later else n
        t_end = float(t[i1 - 1]) if i1 == n else float(t[i1])
        # the pivot leaves the ground at the last grounded sample
        tc = float(t[i0 - 1])
        touched = -math.inf
        short_flight = False
        y: tuple[float, float] | None = None  # None: tip on the ground
        if abs(float(pivot(np.array([tc])).z[0])) > 1e-9:
            # the pivot is not on the ground: the flat toe starts free, at rest
            y = (0.0, 0.0)
            events.append((tc, "toe lifts off"))
        else:
            events.append((tc, "toe on tip"))
        while tc < t_end:
            if y is None:
                # Tip contact until the ground would pull or the pivot is too high.
                grid = t[(t > tc) & (t <= t_end)]
                if grid.size == 0:
                    break
                pg = pivot(grid)
                q, qd, qdd = _tip_contact(model, pg)
                torque = _eq9_lhs(model, pg, q, qd, qdd)
                bad = np.flatnonzero((torque < 0) | (pg.z >= 0.999 * r_tip))
                if bad.size == 0:
                    tc = t_end
                    break
                k = int(bad[0])
                hi = float(grid[k])
                lo = float(grid[k - 1]) if k > 0 else tc
                if torque[k] < 0 and contact_torque(lo) > 0:
                    t_rel = brent_root(contact_torque, lo, hi, xtol=1e-13)
                else:
                    t_rel = lo
                if t_rel <= touched + 1e-12:
                    # Right after a plastic touch-down the ground would have to pull: the
                    # toe bounces off at once with its post-impact rate. Only if its last
                    # flight was vanishingly short (chatter in place) is it kept on the
                    # ground until the next sample.
                    t_rel = touched
                    if short_flight:
                        t_rel = hi
                        if t_rel >= t_end:
                            tc = t_end
                            break
                p = one(t_rel)
                q0, qd0, _ = _tip_contact(model, p)
                y = (float(q0[0]), float(qd0[0]))
                tc = t_rel
                events.append((tc, "toe lifts off"))
            else:

                def rhs(tt: float, s: Sequence[float]) -> list[float]:
                    _, _, _, _, xdd, zdd, qf, qfd, _ = pivot_at(tt)
                    q, qd = float(s[0]), float(s[1])
                    lhs = (
                        damping * (qd - qfd)
                        + stiffness * (q - qf + rest)
                        + ml * ((zdd + gravity) * math.cos(q + phi) - xdd * math.sin(q + phi))
                    )
                    return [qd, -lhs / inertia]

                def tip_height(tt: float, s: Sequence[float]) -> float:
                    z = pivot_at(tt)[1]
                    return z + model.tip[0] * math.sin(s[0]) + model.tip[1] * math.cos(s[0])

                def jac(tt: float, s: Sequence[float]) -> list[list[float]]:
                    _, _, _, _, xdd, zdd, _, _, _ = pivot_at(tt)
                    u = float(s[0]) + phi
                    dq = stiffness - ml * ((zdd + gravity) * math.sin(u) + xdd * math.cos(u))
                    return [[0.0, 1.0], [-dq / inertia, -damping / inertia]]

                if method == "DOP853":
                    sol: Flight = dop853(
                        rhs, tc, y, t_end, rtol=rtol, atol=atol, first_step=1e-5, event=tip_height
                    )
                else:
                    sol = radau(rhs, jac, tip_height, tc, y, t_end, rtol=rtol, atol=atol)
                if sol.status < 0:
                    raise KinematicsError(
                        f"Eq. 9 integration of the toe failed at {tc:.4f} s: {sol.message}",
                        time=tc,
                    )
                t_stop = float(sol.t)
                short_flight = t_stop - tc < 1e-9
                m = (t > tc) & (t <= t_stop)
                if np.any(m):
                    s = sol(t[m])
                    qt[m], qtd[m] = s[0], s[1]
                    qtdd[m] = _eq9_qdd(model, pivot(t[m]), s[0], s[1])
                    state[m] = "free"
                tc = t_stop
                y = None
                if sol.status == 1:
                    events.append((tc, "toe touches down"))
                    touched = tc
                    continue
                break
        # Tip-contact samples are whatever is not free in the window.
        w = np.zeros(n, dtype=bool)
        w[i0:i1] = True
        w &= state != "free"
        if np.any(w):
            q, qd, qdd = _tip_contact(model, pivot(t[w]))
            qt[w], qtd[w], qtdd[w] = q, qd, qdd
            state[w] = "tip"
    return ToeTrajectory(qt, qtd, qtdd, state, tuple(events))
