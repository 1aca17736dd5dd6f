"""Synthetic free-decay signals with known ωn and ζ, for tests and benchmarks."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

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
    omega_d = omega_n * math.sqrt(1 - zeta**2)
    theta[after] = rest_angle + release * np.exp(-alpha * tau) * (
        np.cos(omega_d * tau) + alpha / omega_d * np.sin(omega_d * tau)
    )
    if noise > 0:
        theta = theta + gen.normal(0.0, noise, t.size)
    return t, theta
