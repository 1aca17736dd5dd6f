"""bench-fit on five real DC-motor identification trials (read in place, never copied)."""

import pytest
from conftest import SHARED_REAL

from toeid.bench import fit_transmission, read_bench_log

DC_MOTOR = SHARED_REAL / "dc_motor"
LOGS = sorted(DC_MOTOR.glob("Identification_traj_*.csv")) if DC_MOTOR.is_dir() else []

pytestmark = pytest.mark.skipif(not LOGS, reason=f"real logs not present in {DC_MOTOR}")


@pytest.fixture(scope="module")
def fit():
    trials = [t for p in LOGS for t in read_bench_log(p)]
    return fit_transmission(trials, ki=1.0, joint="dc_motor")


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


def test_real_inertia_falls_as_the_filter_widens(fit):
    rows = sorted(
        (r for r in fit.sensitivity if r.dead_zone == fit.dead_zone), key=lambda r: r.cutoff
    )
    assert rows[-1].cutoff > fit.cutoff
    assert rows[-1].params["J"] < fit.pooled["J"] < rows[0].params["J"]
