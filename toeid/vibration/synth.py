"""Synthetic free-decay signals with known ωn and ζ, for tests and benchmarks."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from toeid.vibration.relations import damped_omega

__all__ = ["free_decay_signal"]

FloatArray = NDArray[np.float64]


def free_decay_signal(
    fs: float,
    *,
    omega_n: float = 60.3324,
    zeta: float = 0.0181,
    rest_angle: float = math.radians(2.0),
    release: float = math.radians(10.0),
    hold: float = 0.5,
    duration: float = 3.0,
    noise: float = 0.0,
    phase_offset: float = 0.3,
    rng: np.random.Generator | int | None = None,
) -> tuple[FloatArray, FloatArray]:
    """A toe held deflected, released from rest, decaying freely, sampled at ``fs``.

    θ(t) = θ_rest + θ_rel for t < t_r, and for t ≥ t_r the exact solution of
    θ̈ + 2ζωn·θ̇ + ωn²·(θ − θ_rest) = 0 from rest:
    θ_rest + θ_rel·e^(−ζωn·τ)·(cos ωd·τ + (ζωn/ωd)·sin ωd·τ), τ = t − t_r.

    Args:
        fs: Sampling rate in [Hz].
        omega_n: ωn in [rad/s].
        zeta: ζ.
        rest_angle: Equilibrium angle in [rad].
        release: Deflection from rest during the hold in [rad].
        hold: Hold duration before release in [s].
        duration: Decay duration after release in [s].
        noise: White Gaussian noise sd in [rad].
        phase_offset: Release instant after the last held sample, in sample intervals.
        rng: Seed or generator for the noise.

    Returns:
        (t [s], θ [rad]), each shape (N,).
    """
    gen = np.random.default_rng(rng)
    t = np.arange(0.0, hold + duration, 1.0 / fs)
    t_r = hold + phase_offset / fs
    theta = np.full(t.size, rest_angle + release)
    after = t >= t_r
    tau = t[after] - t_r
    alpha = zeta * omega_n
    omega_d = damped_omega(omega_n, zeta)
    theta[after] = rest_angle + release * np.exp(-alpha * tau) * (
        np.cos(omega_d * tau) + alpha / omega_d * np.sin(omega_d * tau)
    )
    if noise > 0:
        theta = theta + gen.normal(0.0, noise, t.size)
    return t, theta


def nonlinear_decay_signal(
    fs: float,
    *,
    omega_n: float,
    x0: float,
    zeta: float = 0.0,
    friction: float = 0.0,
    drag: float = 0.0,
    breakaway: float = 0.0,
    hold: float = 0.0,
    duration: float = 3.0,
    noise: float = 0.0,
    rng: np.random.Generator | int | None = None,
) -> tuple[FloatArray, FloatArray]:
    """A decay with viscous, Coulomb and quadratic damping, integrated numerically.

    Solves ẍ + 2ζωn·ẋ + ωn²·(x + c·sgn ẋ) + β·ẋ·|ẋ| = 0 from rest at x0 (after an
    optional hold at x0), one half-cycle at a time between the turning points (where
    sgn ẋ is constant, so the dry friction needs no smoothing), with
    :func:`scipy.integrate.solve_ivp` (DOP853, rtol 1e-10). The joint sticks at the first
    turning point where the spring cannot overcome the friction, |x| ≤ max(c, breakaway)
    (``breakaway`` > c models static friction above the sliding one).

    Args:
        fs: Sampling rate in [Hz].
        omega_n: ωn in [rad/s].
        x0: Deflection at release (signal unit).
        zeta: Viscous damping ratio ζ.
        friction: c = F/K, sliding friction over stiffness (signal unit).
        drag: β, the quadratic drag coefficient (1/signal unit).
        breakaway: Static-friction deflection below which the joint sticks (signal unit).
        hold: Time held at x0 before the release in [s].
        duration: Time after the release in [s].
        noise: White Gaussian noise sd (signal unit).
        rng: Seed or generator for the noise.

    Returns:
        (t [s], x), each shape (N,), x relative to the rest position.
    """
    from scipy.integrate import solve_ivp

    gen = np.random.default_rng(rng)
    t = np.arange(0.0, hold + duration, 1.0 / fs)
    x = np.full(t.size, float(x0))
    stick = max(friction, breakaway)
    t0, pos = hold, float(x0)
    omega_d = damped_omega(omega_n, zeta)

    def turning(_: float, y: FloatArray) -> float:
        return float(y[1])

    turning.terminal = True  # type: ignore[attr-defined]
    while t0 < t[-1] and abs(pos) > stick:
        direction = -math.copysign(1.0, pos)  # the swing moves back towards rest

        def rhs(_: float, y: FloatArray, s: float = direction) -> list[float]:
            v = y[1]
            return [
                v,
                -2 * zeta * omega_n * v - omega_n**2 * (y[0] + friction * s) - drag * v * abs(v),
            ]

        # Start just off the turning point so the event does not fire at once.
        eps = 1e-6 / omega_n
        y0 = [pos - 0.5 * omega_n**2 * (pos + friction * direction) * eps**2, 0.0]
        y0[1] = -(omega_n**2) * (pos + friction * direction) * eps
        sol = solve_ivp(
            rhs,
            (t0 + eps, t0 + 2 * math.pi / omega_d),
            y0,
            method="DOP853",
            rtol=1e-10,
            atol=1e-12 * max(abs(pos), 1e-300),
            events=turning,
            dense_output=True,
        )
        t1 = float(sol.t_events[0][0]) if sol.t_events[0].size else float(sol.t[-1])
        sel = (t >= t0) & (t < t1)
        if np.any(sel):
            x[sel] = sol.sol(np.maximum(t[sel], t0 + eps))[0]
        t0, pos = t1, float(sol.sol(t1)[0])
    x[t >= t0] = pos
    if noise > 0:
        x = x + gen.normal(0.0, noise, t.size)
    return t, x
