"""The correlation of K and C that ``toe.yaml`` states, against Monte Carlo over noisy decays."""

import math

import numpy as np
import pytest

from toeid.dynamics.draws import parameter_distribution
from toeid.params import read_toe_file
from toeid.vibration import free_decay_signal, identify_toe, write_toe_file
from toeid.vibration.uncertainty import (
    TRACKING_FLOOR,
    stiffness_and_damping,
    stiffness_damping_correlation,
)

J, WN = 1.906e-4, 60.3324
#: A heavily damped toe at 240 fps: C = 2·J·ζωn and K = J·ωn² share the fit's errors
#: enough for a correlation of about 0.3 that 200 decays tell from 0.
ZETA, FS = 0.35, 240.0
N_DECAYS = 200


def _decays(
    rng: np.random.Generator,
    *,
    noise_deg: float,
    lag1: float = 0.0,
    floor: dict[str, float] | None = None,
    inertia_rel_sd: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Identify N_DECAYS noisy decays: K, C, the stated ρ of each, the mean inflation.

    A tracking floor is drawn as what it stands for, a bias of ζ and ωn that changes from
    clip to clip; an uncertain J as a user's value off the true one by its sd.
    """
    k, c, rho, inflation = [], [], [], []
    for _ in range(N_DECAYS):
        zeta, omega_n = ZETA, WN
        if floor is not None:
            zeta *= 1 + floor["zeta"] * rng.standard_normal()
            omega_n *= 1 + floor["omega_n"] * rng.standard_normal()
        t, theta = free_decay_signal(
            FS, zeta=zeta, omega_n=omega_n, duration=1.0, phase_offset=rng.uniform()
        )
        noise = rng.standard_normal(t.size) * math.radians(noise_deg)
        for i in range(1, t.size):  # AR(1): correlated residuals
            noise[i] = lag1 * noise[i - 1] + math.sqrt(1 - lag1**2) * noise[i]
        inertia = J * (1 + inertia_rel_sd * rng.standard_normal())
        ident = identify_toe(
            t,
            theta + noise,
            inertia=inertia,
            inertia_sd=inertia_rel_sd * J if inertia_rel_sd else None,
            tracking_floor=floor,
        )
        assert ident.stiffness_damping_correlation is not None
        k.append(ident.stiffness)
        c.append(ident.damping)
        rho.append(ident.stiffness_damping_correlation)
        inflation.append(ident.uncertainty["correlation_inflation"])
    return np.array(k), np.array(c), np.array(rho), float(np.mean(inflation))


@pytest.mark.parametrize(
    ("case", "options"),
    [
        ("white noise", {"noise_deg": 0.01}),
        # Lag-1 0.3: the factor 1.25, as on the sample clip (1.26).
        ("correlated residuals (sd ×factor)", {"noise_deg": 0.005, "lag1": 0.3}),
        (
            "tracking floor and uncertain J",
            {"noise_deg": 0.01, "floor": TRACKING_FLOOR, "inertia_rel_sd": 0.003},
        ),
    ],
)
def test_stated_correlation_matches_monte_carlo_over_noisy_decays(case, options):
    k, c, rho, inflation = _decays(np.random.default_rng(21), **options)
    # Fisher's z: atanh of a sample correlation has sd 1/√(N − 3) whatever ρ is.
    z_sd = 1 / math.sqrt(N_DECAYS - 3)
    empirical = float(np.corrcoef(k, c)[0, 1])
    stated = float(np.mean(rho))
    assert abs(math.atanh(empirical) - math.atanh(stated)) < 3 * z_sd, (case, empirical, stated)
    # The case tells a stated correlation from independence (ρ = 0).
    assert math.atanh(stated) > 3 * z_sd, (case, stated)
    if "lag1" in options:
        assert inflation > 1.2  # the sd are widened, their correlation is not changed


def test_correlation_is_that_of_the_first_order_map_of_j_zeta_omega_n():
    """Draws of (J, ζ, ωn) through K = J·ωn², C = 2ζωn·J: the correlation and both sd."""
    sd_j, sd_z, sd_w, rho_zw = 2e-6, 1.5e-4, 0.02, -0.4
    args = {
        "omega_n_sd": sd_w,
        "zeta_sd": sd_z,
        "cov_zeta_omega_n": rho_zw * sd_z * sd_w,
        "inertia_sd": sd_j,
    }
    rho = stiffness_damping_correlation(WN, 0.0181, J, **args)
    _, k_sd, _, c_sd = stiffness_and_damping(WN, 0.0181, J, **args)
    cov = np.diag([sd_j**2, sd_z**2, sd_w**2])
    cov[1, 2] = cov[2, 1] = rho_zw * sd_z * sd_w
    j, z, w = np.random.default_rng(1).multivariate_normal([J, 0.0181, WN], cov, 400_000).T
    k, c = j * w**2, 2 * z * w * j
    assert rho is not None
    assert float(np.corrcoef(k, c)[0, 1]) == pytest.approx(rho, abs=0.01)
    assert float(np.std(k)) == pytest.approx(k_sd, rel=0.01)
    assert float(np.std(c)) == pytest.approx(c_sd, rel=0.01)


def test_correlation_is_one_when_only_j_is_uncertain_and_undefined_without_any_sd():
    only_j = {"omega_n_sd": 0.0, "zeta_sd": 0.0, "inertia_sd": 1e-6}
    assert stiffness_damping_correlation(WN, 0.0181, J, **only_j) == pytest.approx(1.0)
    assert stiffness_damping_correlation(WN, 0.0181, J, omega_n_sd=0.0, zeta_sd=0.0) is None


def test_toe_yaml_states_the_correlation_and_predict_draws_with_it(tmp_path):
    t, theta = free_decay_signal(FS, zeta=ZETA, duration=1.0, noise=math.radians(0.01), rng=4)
    ident = identify_toe(t, theta, inertia=J, inertia_sd=0.003 * J)
    path = write_toe_file(tmp_path / "toe.yaml", ident, {"input": "synthetic"})
    toe = read_toe_file(path).toe_joint
    assert toe.stiffness_damping_correlation == ident.stiffness_damping_correlation
    dist = parameter_distribution(toe, None)
    rho = dist.covariance[0, 1] / (dist.sd[0] * dist.sd[1])
    assert rho == pytest.approx(ident.stiffness_damping_correlation, rel=1e-12)
    assert dist.sd[0] == ident.stiffness_sd
    assert dist.sd[1] == pytest.approx(ident.damping_sd, rel=1e-12)
    assert "correlation" in dist.sources["toe"]
