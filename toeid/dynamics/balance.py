"""Mechanical energy bookkeeping of a predicted motion, passive toes included.

Contacts do no work (pivots and edges do not slip, a resting toe tip only moves along
the ground), so the actuated joints' work over a motion is

    W_act = ΔKE + ΔPE_gravity + ΔPE_spring + D_damper + L_impact

with PE_spring = ½·K·(q_toe − q_rest)² the toe springs' energy, D_damper = ∫C·q̇_toe² dt
the toe dampers' loss and L_impact the kinetic energy lost in the toes' plastic
touch-downs (Eq. 9 ends when the tip reaches the ground and the toe's rate jumps to the
contact rate). Each touch-down's loss is computed from the velocity jump,
L = ½·(v⁻ − v⁺)ᵀ·M(q)·(v⁻ + v⁺), with v⁻ and v⁺ the one-sided velocities extrapolated to
the touch-down instant with the one-sided accelerations; power integrals are split at
that instant. What is left (``residual``) is integration error, O(dt²).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.energy import sample_weights
from toeid.dynamics.prediction import Prediction
from toeid.dynamics.trajectory import Trajectory

if TYPE_CHECKING:
    from toeid.robot import Robot

__all__ = ["EnergyBalance", "Impact", "energy_balance"]

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class Impact:
    """One plastic toe touch-down.

    Attributes:
        joint: Toe joint name.
        time: Estimated touch-down instant [s].
        rate_before, rate_after: Toe joint rate just before and after [rad/s].
        loss: Kinetic energy lost [J] (≥ 0 for a plastic impact).
    """

    joint: str
    time: float
    rate_before: float
    rate_after: float
    loss: float


@dataclass(frozen=True, eq=False)
class EnergyBalance:
    """Cumulative energy terms at every sample, 0 at the first [J].

    Attributes:
        t: Time (N,) [s].
        work_actuated: ∫Σ τ·q̇ dt of the actuated joints (transmission excluded).
        kinetic, gravity, spring: ΔKE, ΔPE of gravity, ΔPE of the toe springs.
        damper: Energy dissipated by the toe dampers.
        impact: Kinetic energy lost in toe touch-downs.
        impacts: The touch-downs found.
        effort: ∫Σ|τ·q̇| dt of the actuated joints over the motion [J] (the scale of the
            quadrature error).
    """

    t: F64
    work_actuated: F64
    kinetic: F64
    gravity: F64
    spring: F64
    damper: F64
    impact: F64
    impacts: tuple[Impact, ...]
    effort: float = 0.0

    #: Residual tolerance per unit effort and squared step [1/s²] (trapezoid rule, O(dt²)).
    TOLERANCE_PER_DT2: ClassVar[float] = 10.0

    @property
    def tolerance(self) -> float:
        """Largest residual [J] the trapezoid rule explains: 10/s²·dt²·effort (largest dt)."""
        dt = float(np.diff(self.t).max()) if len(self.t) > 1 else 0.0
        return self.TOLERANCE_PER_DT2 * dt * dt * max(self.effort, 1.0)

    @property
    def closes(self) -> bool:
        """True when the largest residual is within :attr:`tolerance`."""
        return float(np.abs(self.residual).max()) <= self.tolerance

    @property
    def residual(self) -> F64:
        """W_act − (ΔKE + ΔPE + ΔPE_spring + D + L) (N,) [J]: integration error only."""
        return self.work_actuated - (
            self.kinetic + self.gravity + self.spring + self.damper + self.impact
        )

    def to_dict(self) -> dict[str, Any]:
        """Totals over the motion [J]."""
        return {
            "work_actuated": float(self.work_actuated[-1]),
            "kinetic": float(self.kinetic[-1]),
            "gravity": float(self.gravity[-1]),
            "spring": float(self.spring[-1]),
            "damper": float(self.damper[-1]),
            "impact": float(self.impact[-1]),
            "residual_max": float(np.abs(self.residual).max()),
            "residual_tolerance": self.tolerance,
            "impacts": len(self.impacts),
        }

    def summary(self) -> str:
        """One line: each term's total and the largest residual."""
        d = self.to_dict()
        toes = (
            f" + toe springs {d['spring']:.4f} + toe dampers {d['damper']:.4f}"
            f" + {d['impacts']} toe impacts {d['impact']:.4f}"
            if self.impacts or self.damper.any() or self.spring.any()
            else ""
        )
        return (
            f"energy balance, multibody [J]: joint work {d['work_actuated']:.4f}"
            f" = ΔKE {d['kinetic']:.4f} + ΔPE {d['gravity']:.4f}{toes};"
            f" residual {d['residual_max']:.2e} (largest over the walk)"
        )


def _integrate(t: F64, f: F64, cuts: dict[int, tuple[float, float, float]]) -> F64:
    """Cumulative trapezoid of f; on an interval k in ``cuts`` (tc, f⁻, f⁺) it is split."""
    dt = np.diff(t)
    inc = 0.5 * (f[1:] + f[:-1]) * dt
    for k, (tc, fm, fp) in cuts.items():
        inc[k] = 0.5 * (f[k] + fm) * (tc - t[k]) + 0.5 * (fp + f[k + 1]) * (t[k + 1] - tc)
    return np.concatenate([[0.0], np.cumsum(inc)])


def _first_root(h: float, hd: float, hdd: float, span: float) -> float:
    """Smallest τ in [0, span] with h + hd·τ + ½·hdd·τ² = 0 (span if none) [s]."""
    roots = np.roots([0.5 * hdd, hd, h]) if hdd != 0.0 else np.array([-h / hd if hd else -1.0])
    real = [float(r.real) for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12 and r.real >= 0]
    return min([r for r in real if r <= span], default=span)


def energy_balance(robot: Robot, traj: Trajectory, pred: Prediction) -> EnergyBalance:
    """Energy bookkeeping of a multibody prediction.

    Args:
        robot: The :class:`toeid.robot.Robot` the prediction used.
        traj: The motion; toe touch-downs are found from the jumps of the toe rates and,
            when known, the planner's toe states (free flight ends by a touch-down).
        pred: Its prediction.

    Returns:
        The cumulative terms; ``residual`` should be integration error only.
    """
    import pinocchio as pin

    model, data = robot.model, robot.model.createData()
    t, q, v, a = traj.t, traj.q, traj.v, traj.a
    n = len(t)
    kin = np.empty(n)
    pot = np.empty(n)
    for i in range(n):
        kin[i] = pin.computeKineticEnergy(model, data, q[i], v[i])
        pot[i] = pin.computePotentialEnergy(model, data, q[i])
    act = np.array([robot.v_index(j) for j in pred.joints])
    power = (pred.tau_multibody * v[:, act]).sum(axis=1)
    spring = np.zeros(n)
    damper = np.zeros(n)
    loss_cum = np.zeros(n)
    impacts: list[Impact] = []
    cuts_power: dict[int, tuple[float, float, float]] = {}
    k_toe, c_toe, rest = robot.toe_stiffness, robot.toe_damping, robot.toe_rest_angle
    for j in robot.toe_joints:
        iq, iv = robot.q_index(j), robot.v_index(j)
        spring += 0.5 * k_toe * ((q[:, iq] - rest) ** 2 - (q[0, iq] - rest) ** 2)
        rate = v[:, iv]
        # A touch-down shows as a jump of the toe's rate that the accelerations on
        # either side cannot explain (an acceleration step inside an interval changes
        # the trapezoid by at most |Δa|·dt/2).
        dt = np.diff(t)
        mismatch = np.abs(rate[1:] - rate[:-1] - 0.5 * (a[1:, iv] + a[:-1, iv]) * dt)
        jumps = mismatch > 10.0 * np.abs(a[1:, iv] - a[:-1, iv]) * dt + 1e-3
        state = traj.toe_state.get(j[0])
        if state is not None and len(state) == n:
            # the planner's free flight ends only by a touch-down
            st = np.asarray(state)
            jumps |= (st[:-1] == "free") & (st[1:] != "free")
        cuts_damp: dict[int, tuple[float, float, float]] = {}
        if jumps.any():
            tip = model.getFrameId(robot.frames[j[0]]["tip"])
            for k in map(int, np.flatnonzero(jumps)):
                # touch-down instant: first root of the free side's tip height, to
                # second order in time from its height, speed and acceleration
                pin.forwardKinematics(model, data, q[k], v[k], a[k])
                pin.updateFramePlacements(model, data)
                world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
                h = float(data.oMf[tip].translation[2])
                hd = float(pin.getFrameVelocity(model, data, tip, world).linear[2])
                hdd = float(pin.getFrameClassicalAcceleration(model, data, tip, world).linear[2])
                tc = float(t[k]) + _first_root(h, hd, hdd, float(t[k + 1] - t[k]))
                tc = min(max(tc, float(t[k])), float(t[k + 1]))
                vm = v[k] + a[k] * (tc - t[k])
                vp = v[k + 1] - a[k + 1] * (t[k + 1] - tc)
                jump = np.zeros(model.nv)
                jump[iv] = vm[iv] - vp[iv]  # only the free toe's rate jumps
                vp_full = vm - jump
                qc = pin.integrate(model, q[k], v[k] * (tc - t[k]))
                mass = pin.crba(model, data, qc)
                mass = np.triu(mass) + np.triu(mass, 1).T
                loss = float(0.5 * jump @ mass @ (vm + vp_full))
                impacts.append(Impact(j, tc, float(vm[iv]), float(vp[iv]), loss))
                loss_cum[k + 1 :] += loss
                cuts_damp[k] = (tc, c_toe * vm[iv] ** 2, c_toe * vp[iv] ** 2)
                pm = power[k]
                if k > 0 and not jumps[k - 1]:
                    pm += (power[k] - power[k - 1]) / (t[k] - t[k - 1]) * (tc - t[k])
                pp = power[k + 1]
                if k + 2 < n and not jumps[min(k + 1, n - 2)]:
                    pp = power[k + 1] - (power[k + 2] - power[k + 1]) / (t[k + 2] - t[k + 1]) * (
                        t[k + 1] - tc
                    )
                cuts_power[k] = (tc, float(pm), float(pp))
        damper += _integrate(t, c_toe * rate**2, cuts_damp)
    work = _integrate(t, power, cuts_power)
    return EnergyBalance(
        t,
        work,
        kin - kin[0],
        pot - pot[0],
        spring,
        damper,
        loss_cum,
        tuple(impacts),
        effort=float(sample_weights(t) @ np.abs(pred.tau_multibody * v[:, act]).sum(axis=1)),
    )
