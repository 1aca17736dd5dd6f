"""Synthetic bench trials with known J, C, B (Eq. 12): the reference problem of the tests.

The joint follows a smooth multi-sine trajectory (or, for constant-speed friction
tests, ramps between speed plateaus), known analytically, so θ̇ and θ̈ are exact.
The logged samples carry what real benches add: sampling-time jitter or mixed step
sizes, encoder quantisation, white and slowly varying current noise and current
quantisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["SyntheticTrial", "make_bench_trial", "make_plateau_trial", "sample_times"]


@dataclass(frozen=True)
class SyntheticTrial:
    """A generated trial.

    Attributes:
        t: (N,) sample times in [s].
        angle: (N,) logged (quantised) joint angle in [rad].
        current: (N,) logged current in [A].
        velocity: (N,) exact joint velocity in [rad/s].
        acceleration: (N,) exact joint acceleration in [rad/s²].
        true_current: (N,) noise-free model current in [A].
    """

    t: NDArray[np.float64]
    angle: NDArray[np.float64]
    current: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    true_current: NDArray[np.float64]


def sample_times(
    duration: float,
    *,
    dt: float | tuple[float, ...] = 1e-3,
    jitter: float = 0.0,
    rng: np.random.Generator | None = None,
) -> NDArray[np.float64]:
    """Sample instants: a uniform step, or steps drawn at random from several values.

    Args:
        duration: Length in [s].
        dt: Step in [s], or a tuple of steps drawn with equal probability (e.g.
            ``(0.010, 0.012)`` for a logger that mixes 10 and 12 ms steps).
        jitter: Sd of a Gaussian perturbation of each instant in [s] (clipped to
            ±0.4 step so time stays increasing).
        rng: Random generator.

    Returns:
        (N,) strictly increasing times starting at 0 in [s].
    """
    gen = rng or np.random.default_rng(0)
    steps = (dt,) if isinstance(dt, float | int) else tuple(dt)
    n = math.ceil(duration / min(steps)) + 1
    if len(steps) == 1:
        t = steps[0] * np.arange(n)
    else:
        t = np.concatenate([[0.0], np.cumsum(gen.choice(steps, size=n - 1))])
    t = t[t <= duration]
    if jitter > 0:
        limit = 0.4 * min(steps)
        t = t + np.clip(gen.normal(0.0, jitter, t.size), -limit, limit)
        t[0] = 0.0
    return np.asarray(t, dtype=np.float64)


def make_bench_trial(
    t: NDArray[np.float64],
    *,
    inertia: float,
    viscous: float,
    coulomb: float,
    coulomb_negative: float | None = None,
    offset: float = 0.0,
    speed: float = 2.0,
    frequencies: tuple[float, float] = (0.15, 1.2),
    components: int = 4,
    noise: float = 0.0,
    drift: float = 0.0,
    current_lsb: float = 0.0,
    counts_per_rev: int | None = None,
    rng: np.random.Generator | None = None,
) -> SyntheticTrial:
    """Generate a bench trial obeying I = J·θ̈ + C·θ̇ + B·sgn(θ̇) + I0 (Eq. 12).

    Args:
        t: (N,) sample times in [s], e.g. from :func:`sample_times`.
        inertia: J in [A·s²/rad].
        viscous: C in [A·s/rad].
        coulomb: B (or B+ when ``coulomb_negative`` is given) in [A].
        coulomb_negative: B− magnitude for θ̇ < 0 in [A]; ``None`` = symmetric.
        offset: Constant current offset I0 in [A].
        speed: Peak joint speed of the multi-sine in [rad/s].
        frequencies: Range of the sine frequencies in [Hz].
        components: Number of sines.
        noise: Sd of white current noise in [A].
        drift: Sd of a slowly varying (1 Hz first-order) current disturbance in [A].
        current_lsb: Current quantisation step in [A] (0 = none).
        counts_per_rev: Encoder counts per revolution (``None`` = no quantisation).
        rng: Random generator (phases, frequencies, noise).

    Returns:
        The trial with exact and logged signals.
    """
    gen = rng or np.random.default_rng(0)
    freqs = gen.uniform(*frequencies, components)
    phases = gen.uniform(0, 2 * math.pi, components)
    weights = gen.uniform(0.5, 1.0, components)
    w = 2 * math.pi * freqs
    # Amplitudes so the velocity components weigh alike; then scale to the peak speed.
    amp = weights / w
    vel = (amp * w * np.cos(np.outer(t, w) + phases)).sum(axis=1)
    amp *= speed / max(float(np.max(np.abs(vel))), 1e-12)
    angle = (amp * np.sin(np.outer(t, w) + phases)).sum(axis=1)
    velocity = (amp * w * np.cos(np.outer(t, w) + phases)).sum(axis=1)
    acceleration = -(amp * w**2 * np.sin(np.outer(t, w) + phases)).sum(axis=1)
    b_neg = coulomb if coulomb_negative is None else coulomb_negative
    friction = np.where(velocity > 0, coulomb, 0.0) - np.where(velocity < 0, b_neg, 0.0)
    true_current = inertia * acceleration + viscous * velocity + friction + offset
    current = true_current + gen.normal(0.0, noise, t.size) if noise > 0 else true_current.copy()
    if drift > 0:
        # Slow disturbance (e.g. cogging, temperature): first-order 1 Hz low-pass noise.
        dt = np.diff(t, prepend=t[0])
        a = np.exp(-2 * math.pi * 1.0 * dt)
        white = gen.normal(0.0, 1.0, t.size) * np.sqrt(1 - a**2)
        d = np.empty_like(white)
        d[0] = gen.normal()
        for k in range(1, t.size):
            d[k] = a[k] * d[k - 1] + white[k]
        current = current + drift * d
    if current_lsb > 0:
        current = current_lsb * np.round(current / current_lsb)
    return _logged_trial(t, angle, current, velocity, acceleration, true_current, counts_per_rev)


def make_plateau_trial(
    t: NDArray[np.float64],
    *,
    knots: tuple[tuple[float, float], ...],
    inertia: float,
    viscous: float,
    coulomb: float,
    noise: float = 0.0,
    counts_per_rev: int | None = None,
    rng: np.random.Generator | None = None,
) -> SyntheticTrial:
    """A constant-speed friction trial: speed ramps linearly between plateaus (Eq. 12).

    Args:
        t: (N,) sample times in [s].
        knots: (time [s], speed [rad/s]) corners of the piecewise-linear speed profile,
            times increasing; the speed is held at the last value after the last knot,
            e.g. ``((0, 0), (0.5, 0), (1.0, 4), (5, 4), (6, -4), (10, -4), (10.5, 0))``.
        inertia: J in [A·s²/rad].
        viscous: C in [A·s/rad].
        coulomb: B in [A].
        noise: Sd of white current noise in [A].
        counts_per_rev: Encoder counts per revolution (``None`` = no quantisation).
        rng: Random generator (noise).

    Returns:
        The trial with exact and logged signals.
    """
    gen = rng or np.random.default_rng(0)
    kt = np.array([k[0] for k in knots] + [math.inf], dtype=float)
    kv = np.array([k[1] for k in knots] + [knots[-1][1]], dtype=float)
    slopes = np.diff(kv) / np.diff(kt)  # the last (held) segment has slope 0
    # Angle at each knot: exact integral of the piecewise-linear speed.
    q_knot = np.concatenate([[0.0], np.cumsum(0.5 * (kv[1:-1] + kv[:-2]) * np.diff(kt[:-1]))])
    seg = np.clip(np.searchsorted(kt, t, side="right") - 1, 0, len(knots) - 1)
    tau = t - kt[seg]
    velocity = kv[seg] + slopes[seg] * tau
    acceleration = slopes[seg].astype(float)
    angle = q_knot[seg] + kv[seg] * tau + 0.5 * slopes[seg] * tau**2
    true_current = inertia * acceleration + viscous * velocity + coulomb * np.sign(velocity)
    current = true_current + gen.normal(0.0, noise, t.size) if noise > 0 else true_current.copy()
    return _logged_trial(t, angle, current, velocity, acceleration, true_current, counts_per_rev)


def _logged_trial(
    t: NDArray[np.float64],
    angle: NDArray[np.float64],
    current: NDArray[np.float64],
    velocity: NDArray[np.float64],
    acceleration: NDArray[np.float64],
    true_current: NDArray[np.float64],
    counts_per_rev: int | None,
) -> SyntheticTrial:
    """Bundle a trial, quantising the logged angle to the encoder's counts when given."""
    logged_angle = angle
    if counts_per_rev:
        q = 2 * math.pi / counts_per_rev
        logged_angle = q * np.round(angle / q)
    return SyntheticTrial(
        t=np.asarray(t, dtype=float),
        angle=logged_angle,
        current=current,
        velocity=velocity,
        acceleration=acceleration,
        true_current=true_current,
    )
