import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from toeid.vibration import free_decay_signal, identify_toe

J, WN = 1.906e-4, 60.3324
K = J * WN**2


def _coulomb_clip(fs, *, zeta, friction, noise_deg, seed, hold=0.4, duration=3.0):
    """Hold, then release, integrated by an ODE solver (an independent engine)."""
    damping = 2 * zeta * math.sqrt(K * J)

    def rhs(_, y):
        # Smoothed sign; the 1e-3 rad/s width is far below the swing speeds (~10 rad/s).
        return [y[1], (-K * y[0] - damping * y[1] - friction * np.tanh(y[1] / 1e-3)) / J]

    tt = np.arange(0, duration, 1 / fs)
    sol = solve_ivp(
        rhs, (0, duration), [math.radians(10), 0.0], t_eval=tt, rtol=1e-9, atol=1e-12, max_step=1e-3
    )
    n_hold = round(hold * fs)
    t = np.concatenate([np.arange(n_hold) / fs, tt + n_hold / fs])
    theta = np.concatenate([np.full(n_hold, math.radians(10)), sol.y[0]]) + math.radians(3)
    rng = np.random.default_rng(seed)
    return t, theta + rng.normal(0, math.radians(noise_deg), t.size)


@pytest.mark.parametrize("fs", [120, 240])
def test_coulomb_decay_is_flagged_amplitude_dependent_with_the_right_friction(fs):
    friction = 0.004  # N·m, F/K = 0.33°: the amplitude falls by 1.3° per cycle
    t, theta = _coulomb_clip(fs, zeta=0.0, friction=friction, noise_deg=0.05, seed=fs)
    ident = identify_toe(t, theta, inertia=J)
    assert ident.diagnosis.verdict == "coulomb"
    assert ident.diagnosis.amplitude_dependent
    # Regression intercept 4F/K and the mixed-model fit both give F.
    assert ident.diagnosis.intercept == pytest.approx(4 * friction / K, rel=0.1)
    assert ident.coulomb_friction == pytest.approx(friction, rel=0.05)
    assert ident.zeta < 0.003
    assert ident.stiffness == pytest.approx(K, rel=0.005)
    assert ident.method == "nls-coulomb-viscous"
    assert any("amplitude-dependent" in w for w in ident.warnings)
    assert "amplitude-dependent" in ident.summary()
    block = ident.to_toe_yaml()
    assert block["coulomb_friction"] == pytest.approx(friction, rel=0.05)
    assert block["damping_model"]["verdict"] == "coulomb"


def test_mixed_decay_separates_viscous_and_dry_friction():
    t, theta = _coulomb_clip(240, zeta=0.01, friction=0.002, noise_deg=0.03, seed=7)
    ident = identify_toe(t, theta, inertia=J)
    assert ident.diagnosis.verdict == "viscous+coulomb"
    assert ident.zeta == pytest.approx(0.01, rel=0.1)
    assert ident.coulomb_friction == pytest.approx(0.002, rel=0.1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_viscous_decay_is_diagnosed_viscous(seed):
    t, theta = free_decay_signal(120, noise=math.radians(0.2), rng=seed)
    ident = identify_toe(t, theta, inertia=J)
    assert ident.diagnosis.verdict == "viscous"
    assert ident.coulomb is None and ident.coulomb_friction is None
    # slope ≈ 1 − e^(−δ) with δ = 2πζ/√(1−ζ²)
    delta = 2 * math.pi * 0.0181 / math.sqrt(1 - 0.0181**2)
    assert ident.diagnosis.slope == pytest.approx(1 - math.exp(-delta), abs=0.03)
    assert len(ident.to_toe_yaml()["cycles"]) == ident.diagnosis.amplitude.size


def test_coulomb_decay_is_used_until_the_joint_sticks():
    # Dry friction F/K = 0.3°: 1.2° lost per cycle from 10°, the toe sticks after ~8 cycles.
    # The viscous fit's residuals (model error, ~0.4°) must not end the decay early.
    import math

    from toeid.vibration import identify_toe
    from toeid.vibration.damping import coulomb_decay

    fs, wn, c, noise = 240.0, 60.3324, math.radians(0.3), math.radians(0.05)
    t = np.arange(0.0, 4.0, 1 / fs)
    t0 = 0.5 + 0.3 / fs
    clean = coulomb_decay(
        t, theta_eq=0.05, x0=math.radians(10), t0=t0, omega_n=wn, zeta=0.0, friction=c
    )
    clean[t < t0] = 0.05 + math.radians(10)
    stuck = float(t[np.flatnonzero(np.abs(np.diff(clean)) > 1e-12)[-1] + 1])
    x = clean + np.random.default_rng(1).normal(0.0, noise, t.size)
    ident = identify_toe(t, x, inertia=1.906e-4)
    assert ident.method == "nls-coulomb-viscous"
    assert stuck - 0.01 < ident.t_end < stuck + 2 * math.pi / wn
    assert ident.coulomb is not None
    assert abs(ident.coulomb.residual_sd / noise - 1) < 0.15
    assert abs(ident.coulomb.friction - c) < 3 * ident.coulomb.sd["friction"]
    assert abs(ident.omega_n - wn) < 3 * ident.omega_n_sd
