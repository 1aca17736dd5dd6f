import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from toeid.errors import IdentificationError
from toeid.vibration import cramer_rao_long_decay, fit_free_decay, free_decay_signal, identify_toe
from toeid.vibration.decay import _jacobian, damped_cosine

WN, ZETA, J = 60.3324, 0.0181, 1.906e-4


@pytest.mark.parametrize("fs", [60, 120, 240])
def test_nls_recovers_omega_n_within_0p1_percent_and_zeta_within_2_percent(fs):
    # 0.02° ≈ the angle noise of sub-pixel centroids 200 px apart.
    t, theta = free_decay_signal(fs, noise=math.radians(0.02), rng=fs)
    ident = identify_toe(t, theta, inertia=J)
    assert ident.omega_n == pytest.approx(WN, rel=1e-3)
    assert ident.zeta == pytest.approx(ZETA, rel=0.02)


def test_generator_matches_an_independent_ode_integration():
    t, theta = free_decay_signal(240, rest_angle=0.0, release=0.2, hold=0.0, phase_offset=0.0)

    def rhs(_, y):
        return [y[1], -2 * ZETA * WN * y[1] - WN**2 * y[0]]

    sol = solve_ivp(rhs, (0, t[-1]), [0.2, 0.0], t_eval=t, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(sol.y[0] - theta)) < 1e-7


def test_analytic_jacobian_matches_finite_differences():
    tau = np.linspace(0, 2, 300)
    p = np.array([0.03, 0.17, 0.02, 60.0, 0.4])
    jac = _jacobian(tau, p)
    for k in range(5):
        h = 1e-6 * max(abs(p[k]), 1e-3)
        dp = np.zeros(5)
        dp[k] = h
        fd = (damped_cosine(tau, *(p + dp)) - damped_cosine(tau, *(p - dp))) / (2 * h)
        assert np.allclose(jac[:, k], fd, rtol=1e-5, atol=1e-8)


def test_cramer_rao_formula_gives_the_reference_numbers():
    # The long-decay bound 4·(σ/A)·√(ζωn/fs): 0.5° noise on a 10° release gives 3.8 % at
    # 30 fps, 1.35 % at 240 fps.
    for fs, expected in ((30, 0.038), (240, 0.0135)):
        rel_zeta, rel_wn = cramer_rao_long_decay(
            noise_sd=0.5, amplitude=10.0, zeta=ZETA, omega_n=WN, sampling_rate=fs
        )
        assert rel_zeta == pytest.approx(expected, rel=0.02)
        assert rel_wn == pytest.approx(ZETA * rel_zeta)


def test_long_decay_bound_equals_the_exact_fisher_information_of_a_long_record():
    fs, sigma, amp = 120.0, 0.01, 0.17
    tau = np.arange(0, 40 / (ZETA * WN), 1 / fs)  # 40 time constants
    p = np.array([0.0, amp, ZETA, WN, 0.0])
    jac = _jacobian(tau, p)
    cov = sigma**2 * np.linalg.inv(jac.T @ jac)
    rel_zeta, rel_wn = cramer_rao_long_decay(
        noise_sd=sigma, amplitude=amp, zeta=ZETA, omega_n=WN, sampling_rate=fs
    )
    assert math.sqrt(cov[2, 2]) / ZETA == pytest.approx(rel_zeta, rel=0.05)
    assert math.sqrt(cov[3, 3]) / WN == pytest.approx(rel_wn, rel=0.05)


def test_nls_at_30_fps_does_no_worse_than_the_cramer_rao_bound():
    # Monte Carlo over seeds: 0.5° noise on a 10° release, ~3 samples per cycle.
    fs, sigma = 30, math.radians(0.5)
    zetas, omegas = [], []
    for seed in range(40):
        t, theta = free_decay_signal(
            fs, noise=sigma, hold=0.0, duration=3.0, phase_offset=0.0, rng=seed
        )
        fit = fit_free_decay(t, theta)
        zetas.append(fit.zeta)
        omegas.append(fit.omega_n)
    # Exact finite-record bound at the true parameters over the same samples.
    t, _ = free_decay_signal(fs, hold=0.0, duration=3.0, phase_offset=0.0)
    tau = t - t[0]
    p0 = np.array([0.0, math.radians(10.0), ZETA, WN, 0.0])
    cov = sigma**2 * np.linalg.inv(_jacobian(tau, p0).T @ _jacobian(tau, p0))
    crb_zeta, crb_wn = math.sqrt(cov[2, 2]), math.sqrt(cov[3, 3])
    zetas, omegas = np.array(zetas), np.array(omegas)
    # sd over 40 seeds scatters by ~11 %; allow 30 % above the bound, and no bias.
    assert zetas.std(ddof=1) <= 1.3 * crb_zeta
    assert omegas.std(ddof=1) <= 1.3 * crb_wn
    assert abs(zetas.mean() - ZETA) < 3 * crb_zeta / math.sqrt(40) + 0.1 * crb_zeta
    assert abs(omegas.mean() - WN) < 3 * crb_wn / math.sqrt(40) + 0.1 * crb_wn


def test_fit_reports_standard_errors_close_to_the_monte_carlo_scatter():
    fs, sigma = 120, math.radians(0.3)
    zetas, ses = [], []
    for seed in range(25):
        t, theta = free_decay_signal(
            fs, noise=sigma, hold=0.0, duration=2.5, phase_offset=0.0, rng=100 + seed
        )
        fit = fit_free_decay(t, theta)
        zetas.append(fit.zeta)
        ses.append(fit.sd("zeta"))
    assert np.std(zetas, ddof=1) == pytest.approx(np.mean(ses), rel=0.4)


def test_pure_noise_is_not_an_oscillation():
    rng = np.random.default_rng(0)
    t = np.arange(0, 3, 1 / 120)
    with pytest.raises(IdentificationError, match="no oscillation"):
        identify_toe(t, 0.05 + rng.normal(0, 0.01, t.size), inertia=J)


def test_constant_signal_is_not_an_oscillation():
    t = np.arange(0, 3, 1 / 120)
    with pytest.raises(IdentificationError, match="no oscillation"):
        identify_toe(t, np.full(t.size, 0.3), inertia=J)
