"""Nonlinear least-squares fit of a viscously damped free decay, and its Cramér–Rao bound.

The model is the free response of J·θ̈ + C·θ̇ + K·(θ − θ_eq) = 0,

    θ(t) = θ_eq + A·exp(−ζ·ωn·τ)·cos(ωd·τ + φ),   ωd = ωn·√(1 − ζ²),   τ = t − t_ref,

fitted by bounded Levenberg–Marquardt (:mod:`toeid.vibration.lsq`) from an initial guess
found by an FFT peak and a small variable-projection grid over (ωd, ζ).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.errors import IdentificationError
from toeid.vibration.lsq import solve_least_squares
from toeid.vibration.relations import damped_omega
from toeid.vibration.sampling import sampling_rate

__all__ = [
    "DecayFit",
    "cramer_rao_long_decay",
    "damped_cosine",
    "dominant_frequency",
    "fit_free_decay",
    "refit_free_decay",
]

FloatArray = NDArray[np.float64]

# Parameter order of the fit vector.
_NAMES = ("theta_eq", "amplitude", "zeta", "omega_n", "phase")


def damped_cosine(
    t: FloatArray, theta_eq: float, amplitude: float, zeta: float, omega_n: float, phase: float
) -> FloatArray:
    """Evaluate θ_eq + A·exp(−ζωn·t)·cos(ωd·t + φ).

    Args:
        t: Time since the reference instant in [s], shape (N,).
        theta_eq: Rest value (angle in [rad] or displacement in [px]).
        amplitude: A, same unit as ``theta_eq``.
        zeta: Damping ratio ζ (0 ≤ ζ < 1).
        omega_n: Natural frequency ωn in [rad/s].
        phase: φ in [rad].

    Returns:
        The model values, shape (N,).
    """
    omega_d = damped_omega(omega_n, zeta)
    return theta_eq + amplitude * np.exp(-zeta * omega_n * t) * np.cos(omega_d * t + phase)


def _jacobian(t: FloatArray, p: FloatArray) -> FloatArray:
    _, amplitude, zeta, omega_n, phase = p
    root = damped_omega(1.0, zeta)
    omega_d = omega_n * root
    env = np.exp(-zeta * omega_n * t)
    c = np.cos(omega_d * t + phase)
    s = np.sin(omega_d * t + phase)
    jac = np.empty((t.size, 5))
    jac[:, 0] = 1.0
    jac[:, 1] = env * c
    jac[:, 2] = -amplitude * t * env * (omega_n * c - omega_n * zeta / root * s)
    jac[:, 3] = -amplitude * t * env * (zeta * c + root * s)
    jac[:, 4] = -amplitude * env * s
    return jac


def dominant_frequency(t: FloatArray, x: FloatArray) -> float:
    """Angular frequency of the strongest spectral peak of a (possibly decaying) signal.

    Uses a zero-padded FFT on the mean-sampling grid and a parabolic interpolation of the
    log-magnitude around the peak bin.

    Args:
        t: Sample times in [s], shape (N,), increasing.
        x: Samples, shape (N,).

    Returns:
        The peak frequency in [rad/s].

    Raises:
        IdentificationError: The signal is constant or too short to show a peak.
    """
    n = x.size
    if n < 8 or float(np.ptp(x)) == 0.0:
        raise IdentificationError(
            f"no oscillation: the signal is constant or has only {n} samples; "
            "check that what is tracked moves with the toe link"
        )
    dt = float(t[-1] - t[0]) / (n - 1)
    uniform = np.interp(t[0] + dt * np.arange(n), t, x)
    uniform = uniform - uniform.mean()
    # Zero-padding 16× for short records (sub-bin peaks), less for long ones (a million
    # samples already resolve the peak; 16× would cost seconds).
    nfft = max(16 * (1 << math.ceil(math.log2(min(n, 1 << 16)))), 1 << math.ceil(math.log2(n)))
    # No taper: a decay is strongest at the start, where a taper would hide it.
    spectrum = np.abs(np.fft.rfft(uniform, nfft))
    freqs = np.fft.rfftfreq(nfft, dt)
    # Ignore the slow drift band: at least ~1.5 cycles must fit in the record.
    low = freqs < 1.5 / (n * dt)
    spectrum[low] = 0.0
    k = int(np.argmax(spectrum))
    if spectrum[k] == 0.0:
        raise IdentificationError("no oscillation: no spectral peak above the drift band")
    if 0 < k < spectrum.size - 1 and min(spectrum[k - 1], spectrum[k + 1]) > 0:
        a, b, c = np.log(spectrum[k - 1 : k + 2])
        denom = a - 2 * b + c
        shift = 0.5 * (a - c) / denom if denom < 0 else 0.0
    else:
        shift = 0.0
    return float(2 * math.pi * (freqs[k] + shift * (freqs[1] - freqs[0])))


#: Samples the initial-guess grid looks at, at most (the start of a long record).
GUESS_SAMPLES = 20_000


def _initial_guess(tau: FloatArray, x: FloatArray) -> FloatArray:
    """Grid over (ωd, ζ) with the linear parameters solved exactly (variable projection).

    A long record is cut to its first :data:`GUESS_SAMPLES` samples (the decay is at
    the start), thinned to ~32 samples per period: a start value needs no more, and the
    grid then costs the same for a million samples as for a thousand.
    """
    if tau.size > GUESS_SAMPLES:
        tau, x = tau[:GUESS_SAMPLES], x[:GUESS_SAMPLES]
    omega0 = dominant_frequency(tau, x)
    per_period = 2 * math.pi / omega0 / (float(tau[-1] - tau[0]) / (tau.size - 1))
    stride = max(1, int(per_period // 32))
    if stride > 1:
        tau, x = tau[::stride], x[::stride]
    span = float(tau[-1] - tau[0])
    half_bin = math.pi / span
    zetas = np.geomspace(1e-4, 0.5, 36)
    roots = np.array([damped_omega(1.0, z) for z in zetas])  # ωd/ωn of each ζ
    best: tuple[float, FloatArray] | None = None
    for omega_d in omega0 + half_bin * np.linspace(-1.0, 1.0, 9):
        if omega_d <= 0:
            continue
        # Every ζ of the grid at once: the columns [1, e·cos, e·sin] of each ζ's design
        # matrix (e its envelope), solved by their 3×3 normal equations.
        omega_n = omega_d / roots
        env = np.exp(-(zetas * omega_n)[:, None] * tau[None, :])
        cos, sin = np.cos(omega_d * tau), np.sin(omega_d * tau)
        env2 = env * env
        sc, ss = env @ cos, env @ sin
        gram = np.empty((zetas.size, 3, 3))
        gram[:, 0, 0] = tau.size
        gram[:, 0, 1] = gram[:, 1, 0] = sc
        gram[:, 0, 2] = gram[:, 2, 0] = ss
        gram[:, 1, 1] = env2 @ (cos * cos)
        gram[:, 1, 2] = gram[:, 2, 1] = env2 @ (cos * sin)
        gram[:, 2, 2] = env2 @ (sin * sin)
        rhs = np.stack([np.full(zetas.size, x.sum()), env @ (cos * x), env @ (sin * x)], axis=1)
        coef = np.linalg.solve(gram, rhs[:, :, None])[:, :, 0]
        resid = coef[:, :1] + env * (coef[:, 1:2] * cos + coef[:, 2:3] * sin) - x
        rss = np.einsum("kn,kn->k", resid, resid)
        k = int(np.argmin(rss))
        if best is None or rss[k] < best[0]:
            c = coef[k]
            amplitude = math.hypot(c[1], c[2])
            phase = math.atan2(-c[2], c[1])
            best = (float(rss[k]), np.array([c[0], amplitude, zetas[k], omega_n[k], phase]))
    assert best is not None  # omega0 > 0 always yields candidates
    return best[1]


@dataclass(frozen=True)
class DecayFit:
    """Result of :func:`fit_free_decay`.

    Attributes:
        t_ref: Reference instant τ = 0 of the model in [s] (first fitted sample).
        theta_eq: Rest value θ_eq (unit of the signal: [rad] or [px]).
        amplitude: A at ``t_ref`` (unit of the signal).
        zeta: Damping ratio ζ.
        omega_n: Natural frequency ωn in [rad/s].
        phase: φ in [rad].
        covariance: Parameter covariance s²·(JᵀJ)⁻¹, order (θ_eq, A, ζ, ωn, φ), shape (5, 5).
        residual_sd: Residual standard deviation s (unit of the signal).
        residual_lag1: Lag-1 autocorrelation of the residuals (≈ 0 for white noise).
        r_squared: 1 − RSS/TSS over the fitted samples.
        n_samples: Number of fitted samples.
        sampling_rate: Sampling rate in [Hz] (mean step, gaps left out).
    """

    t_ref: float
    theta_eq: float
    amplitude: float
    zeta: float
    omega_n: float
    phase: float
    covariance: FloatArray
    residual_sd: float
    residual_lag1: float
    r_squared: float
    n_samples: int
    sampling_rate: float

    @property
    def parameters(self) -> FloatArray:
        """The fit vector (θ_eq, A, ζ, ωn, φ), a start for :func:`refit_free_decay`."""
        return np.array([self.theta_eq, self.amplitude, self.zeta, self.omega_n, self.phase])

    @property
    def rss(self) -> float:
        """Residual sum of squares (unit of the signal, squared)."""
        return self.residual_sd**2 * max(self.n_samples - len(_NAMES), 1)

    @property
    def omega_d(self) -> float:
        """Damped angular frequency ωd = ωn·√(1 − ζ²) in [rad/s]."""
        return damped_omega(self.omega_n, self.zeta)

    @property
    def decay_rate(self) -> float:
        """Envelope decay rate ζ·ωn in [1/s]."""
        return self.zeta * self.omega_n

    def sd(self, name: str) -> float:
        """Standard error of one parameter (``theta_eq``, ``amplitude``, ``zeta``, ...)."""
        i = _NAMES.index(name)
        return float(math.sqrt(max(self.covariance[i, i], 0.0)))

    def cov(self, a: str, b: str) -> float:
        """Covariance of two parameters."""
        return float(self.covariance[_NAMES.index(a), _NAMES.index(b)])

    def evaluate(self, t: FloatArray) -> FloatArray:
        """Model value at absolute times ``t`` in [s]."""
        return damped_cosine(
            np.asarray(t, dtype=float) - self.t_ref,
            self.theta_eq,
            self.amplitude,
            self.zeta,
            self.omega_n,
            self.phase,
        )

    def envelope(self, t: FloatArray) -> FloatArray:
        """Amplitude envelope A·exp(−ζωn·(t − t_ref)) at absolute times ``t`` in [s]."""
        out: FloatArray = self.amplitude * np.exp(
            -self.decay_rate * (np.asarray(t, dtype=float) - self.t_ref)
        )
        return out


def fit_free_decay(t: FloatArray, theta: FloatArray, *, tick: float = 0.0) -> DecayFit:
    """Fit θ(t) = θ_eq + A·exp(−ζωn·τ)·cos(ωd·τ + φ) by nonlinear least squares.

    Args:
        t: Sample times in [s], shape (N,), strictly increasing.
        theta: Angle in [rad] (or displacement), shape (N,), the free decay only.
        tick: Resolution of ``t`` [s] (0 if unknown), for the sampling rate
            (:func:`toeid.vibration.sampling.sampling_rate`).

    Returns:
        The fit with its covariance.

    Raises:
        IdentificationError: Too few samples, no oscillation, or an overdamped response.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(theta, dtype=float)
    if x.size < 10:
        raise IdentificationError(
            f"only {x.size} samples in the free decay; need at least 10 "
            "(widen start= and end= or film at a higher frame rate)"
        )
    fit = refit_free_decay(t, x, _initial_guess(t - float(t[0]), x), tick=tick)
    if fit.zeta >= 0.98:
        raise IdentificationError(
            f"no underdamped oscillation: the best fit has zeta = {fit.zeta:.2f}; "
            "check the clip shows the toe swinging freely after release"
        )
    if fit.amplitude < 4 * fit.residual_sd:
        raise IdentificationError(
            f"no oscillation above the noise: fitted amplitude {fit.amplitude:.3g} vs residual "
            f"sd {fit.residual_sd:.3g}, so the record is not one decaying swing (a release or a "
            "knock inside it, or points that do not move with the link); start after the "
            "release with start=, end it with end=, or check what is tracked"
        )
    return fit


def refit_free_decay(
    t: FloatArray,
    theta: FloatArray,
    start: FloatArray,
    *,
    zeta_min: float = 0.0,
    tick: float = 0.0,
) -> DecayFit:
    """The least-squares fit of :func:`fit_free_decay` from a given start, unchecked.

    For the alternatives a fit is weighed against: the alias of its frequency, or a
    swing that may grow (``zeta_min`` < 0). The result is not checked for a swing above
    the noise or an underdamped ζ.

    Args:
        t: Sample times in [s], shape (N,), strictly increasing, N ≥ 6.
        theta: Signal (angle in [rad] or displacement), shape (N,).
        start: Start values (θ_eq, A, ζ, ωn, φ), τ counted from ``t[0]``.
        zeta_min: Lowest ζ the fit may reach (≥ −0.99); a negative ζ is a growing swing.
        tick: Resolution of ``t`` [s], as for :func:`fit_free_decay`.

    Returns:
        The fit with its covariance.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(theta, dtype=float)
    t_ref = float(t[0])
    tau = t - t_ref
    lower = np.array([-np.inf, 0.0, max(zeta_min, -0.99), 0.0, -np.inf])
    upper = np.array([np.inf, np.inf, 0.99, np.inf, np.inf])
    p0 = np.clip(np.asarray(start, dtype=float), lower + 1e-12, upper - 1e-12)
    res = solve_least_squares(
        lambda p: damped_cosine(tau, *p) - x,
        p0,
        jac=lambda p: _jacobian(tau, p),
        bounds=(lower, upper),
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=500,
    )
    p = res.x
    resid = res.fun
    n, k = x.size, p.size
    rss = float(resid @ resid)
    s2 = rss / max(n - k, 1)
    cov = s2 * np.linalg.pinv(res.jac.T @ res.jac)
    tss = float(np.sum((x - x.mean()) ** 2))
    r2 = 1.0 - rss / tss if tss > 0 else 0.0
    lag1 = 0.0
    if n > 2 and rss > 0:
        lag1 = float(resid[1:] @ resid[:-1] / rss)
    return DecayFit(
        t_ref=t_ref,
        theta_eq=float(p[0]),
        amplitude=float(p[1]),
        zeta=float(p[2]),
        omega_n=float(p[3]),
        phase=float(p[4]),
        covariance=cov,
        residual_sd=math.sqrt(s2),
        residual_lag1=lag1,
        r_squared=r2,
        n_samples=n,
        sampling_rate=sampling_rate(t, tick),
    )


def cramer_rao_long_decay(
    *, noise_sd: float, amplitude: float, zeta: float, omega_n: float, sampling_rate: float
) -> tuple[float, float]:
    """Cramér–Rao bound of ζ and ωn for a long decay in white noise.

    For N → ∞ samples of A·exp(−ζωn·t)·cos(ωd·t + φ) + noise (sd σ) at rate fs,
    the Fisher information gives sd(ζωn) = 4·(σ/A)·√((ζωn)³/fs), hence

        sd(ζ)/ζ ≈ 4·(σ/A)·√(ζωn/fs),    sd(ωn)/ωn ≈ ζ·sd(ζ)/ζ

    (Fisher information of a damped sinusoid in white noise; Yao & Pandit, "Cramér–Rao
    lower bounds for a damped sinusoidal process", IEEE Trans. Signal Process., 1995).

    Args:
        noise_sd: White-noise standard deviation σ (unit of the amplitude).
        amplitude: Initial amplitude A.
        zeta: Damping ratio ζ.
        omega_n: Natural frequency ωn in [rad/s].
        sampling_rate: Sampling rate fs in [Hz].

    Returns:
        (relative sd of ζ, relative sd of ωn), both dimensionless.
    """
    rel_zeta = 4.0 * (noise_sd / amplitude) * math.sqrt(zeta * omega_n / sampling_rate)
    return rel_zeta, zeta * rel_zeta
