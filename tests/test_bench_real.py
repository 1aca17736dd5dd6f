"""bench-fit on five real DC-motor identification trials (read in place, never copied)."""

import pytest
from conftest import SHARED_REAL

from toeid.bench import FitOptions, fit_transmission, read_bench_log

DC_MOTOR = SHARED_REAL / "dc_motor"
LOGS = sorted(DC_MOTOR.glob("Identification_traj_*.csv")) if DC_MOTOR.is_dir() else []

pytestmark = pytest.mark.skipif(not LOGS, reason=f"real logs not present in {DC_MOTOR}")


@pytest.fixture(scope="module")
def trials():
    return [t for p in LOGS for t in read_bench_log(p)]


@pytest.fixture(scope="module")
def fit(trials):
    return fit_transmission(trials, ki=1.0, joint="dc_motor")


@pytest.fixture(scope="module")
def ols_fit(trials):
    return fit_transmission(trials, ki=1.0, joint="dc_motor", options=FitOptions(estimator="ols"))


def test_real_logs_are_read_as_they_are(fit):
    assert len(fit.trials) == 5
    assert fit.current_unit == "raw"
    assert fit.trials[0].columns["time"] == "Time (sec) [s]"
    assert fit.trials[0].columns["current"] == "Current (units) [raw]"


def test_real_trials_give_consistent_parameters(fit):
    # The source notes ~3 % (J), 9 % (C), 6 % (B) for a careful fit.
    assert fit.spread["J"].consistency < 5.0
    assert fit.spread["C"].consistency < 12.0
    assert fit.spread["B"].consistency < 10.0
    assert all(v > 0 for v in fit.pooled.values())


def test_real_covariance_sd_understates_the_spread_and_says_so(fit):
    for name in ("J", "C", "B"):
        single = fit.spread[name].covariance_sd / abs(fit.spread[name].mean)
        assert 0.001 < single < 0.02  # 0.3-1.5 % per single fit in the source notes
        assert fit.spread[name].ratio > 3
    assert any("covariance sd understates" in w for w in fit.warnings)
    assert fit.pooled_rho1 > 0.9


def _by_cutoff(fit):
    rows = [r for r in fit.sensitivity if r.dead_zone == fit.dead_zone]
    return sorted(rows, key=lambda r: r.cutoff)


def test_real_inertia_falls_as_the_filter_widens(ols_fit):
    fit = ols_fit
    rows = _by_cutoff(fit)
    assert rows[-1].cutoff > fit.cutoff
    assert rows[-1].params["J"] < fit.pooled["J"] < rows[0].params["J"]
    assert rows[-1].params["J"] < 0.8 * fit.pooled["J"]  # -33 % at twice the cut-off
    assert "biases J low" in fit.summary()


def test_real_instrumental_variables_keep_j_over_the_cutoffs(fit, ols_fit):
    assert fit.estimator == "iv" and fit.instrument_cutoff == pytest.approx(fit.cutoff / 2)
    j = [r.params["J"] for r in _by_cutoff(fit) if r.cutoff > fit.instrument_cutoff]
    assert len(j) >= 3 and (max(j) - min(j)) < 0.02 * fit.pooled["J"]
    # The least-squares J at the same cut-off is biased low.
    assert ols_fit.pooled["J"] < fit.pooled["J"] < 1.05 * ols_fit.pooled["J"]


def test_real_coulomb_asymmetry_is_reported_and_matches_the_asymmetric_fit(fit, trials):
    import re

    (w,) = [w for w in fit.warnings if "asymmetric" in w]
    reported = float(re.search(r"B\+ − B− ≈ (-?[\d.]+) raw", w).group(1))
    options = FitOptions(asymmetric=True, sensitivity=False)
    both = fit_transmission(trials, ki=1.0, options=options)
    difference = both.pooled["B+"] - both.pooled["B-"]
    assert difference < 0 and reported == pytest.approx(difference, rel=0.1)
