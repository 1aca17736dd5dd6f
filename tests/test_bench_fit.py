"""Identification of Eq. 12 on synthetic trials with known J, C, B."""

import logging
import re

import numpy as np
import pytest

from toeid.bench import (
    FitOptions,
    bench_trial,
    consistency,
    fit_transmission,
    make_bench_trial,
    sample_times,
)
from toeid.bench.lsq import solve_rows
from toeid.bench.signals import build_rows, lowpass, savgol_window
from toeid.errors import DataError, IdentificationError, ParameterError

TRUTH = {"J": 0.787, "C": 5.375, "B": 2.852}  # Table III means


def _trials(n=3, *, duration=12.0, dt=2e-3, seed=0, **kw):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        t = sample_times(duration, dt=dt, jitter=kw.pop("jitter", 0.0), rng=rng)
        s = make_bench_trial(
            t, inertia=TRUTH["J"], viscous=TRUTH["C"], coulomb=TRUTH["B"], rng=rng, **kw
        )
        out.append(bench_trial(f"trial{k + 1}", s.t, s.current, angle=s.angle))
    return out


def _quiet(**kw):
    return FitOptions(sensitivity=False, **kw)


def test_table_iii_consistency_reproduces_the_papers_percentages():
    # Table III: J 0.787 ± 0.396, C 5.375 ± 2.153, B 2.852 ± 0.205.
    assert round(consistency(0.787, 0.396), 1) == 50.3
    assert round(consistency(5.375, 2.153), 1) == 40.1
    assert round(consistency(2.852, 0.205), 2) == 7.19


def test_noise_free_trials_recover_j_c_b_within_1_percent():
    fit = fit_transmission(_trials(), ki=5.9, options=_quiet())
    for name, value in TRUTH.items():
        assert fit.pooled[name] == pytest.approx(value, rel=0.01)
        for trial in fit.trials:
            assert trial.params[name] == pytest.approx(value, rel=0.01)
    assert fit.headline == "pooled"
    assert fit.params == fit.pooled


def test_noisy_quantised_jittered_trials_recover_within_3_percent():
    trials = _trials(
        5, noise=0.15, drift=0.1, current_lsb=0.01, counts_per_rev=2**14, jitter=1e-4, seed=4
    )
    fit = fit_transmission(trials, ki=5.9, options=_quiet())
    for name, value in TRUTH.items():
        assert fit.pooled[name] == pytest.approx(value, rel=0.03)
        assert fit.spread[name].mean == pytest.approx(value, rel=0.03)
    # Across-trial statistics use the n − 1 sd and the consistency is sd/mean.
    j = np.array([t.params["J"] for t in fit.trials])
    assert fit.spread["J"].sd == pytest.approx(np.std(j, ddof=1))
    assert fit.spread["J"].sd_population == pytest.approx(np.std(j, ddof=0))
    assert fit.spread["J"].consistency == pytest.approx(100 * np.std(j, ddof=1) / j.mean())


def test_mixed_10_12_ms_steps_give_j_within_2_percent_of_a_uniform_copy():
    rng = np.random.default_rng(7)
    kw = {"inertia": 0.787, "viscous": 5.375, "coulomb": 2.852, "counts_per_rev": 2**14}
    mixed, uniform = [], []
    for k in range(3):
        seed = int(rng.integers(1 << 30))
        t_mixed = sample_times(40.0, dt=(0.010, 0.012), rng=rng)
        t_uni = sample_times(40.0, dt=0.010)
        s1 = make_bench_trial(t_mixed, rng=np.random.default_rng(seed), **kw)
        s2 = make_bench_trial(t_uni, rng=np.random.default_rng(seed), **kw)
        mixed.append(bench_trial(f"m{k}", s1.t, s1.current, angle=s1.angle))
        uniform.append(bench_trial(f"u{k}", s2.t, s2.current, angle=s2.angle))
    options = _quiet(cutoff=8.0)
    j_mixed = fit_transmission(mixed, ki=1.0, options=options).pooled["J"]
    j_uniform = fit_transmission(uniform, ki=1.0, options=options).pooled["J"]
    assert j_mixed == pytest.approx(j_uniform, rel=0.02)
    assert j_mixed == pytest.approx(0.787, rel=0.03)


def test_parallel_filtering_keeps_coulomb_unbiased_where_a_sharp_sign_column_does_not():
    (trial,) = _trials(1, noise=0.05)
    rows = build_rows(trial, cutoff=3.0)
    m = ~rows.edge & (np.abs(rows.qd) > 0.04)
    parallel = np.column_stack([rows.qdd, rows.qd, rows.sign])[m]
    sharp = np.column_stack([rows.qdd, rows.qd, np.sign(rows.qd)])[m]
    names = ["J", "C", "B"]
    p_parallel, *_ = solve_rows(parallel, rows.current[m], names)
    p_sharp, *_ = solve_rows(sharp, rows.current[m], names)
    assert p_parallel[2] == pytest.approx(TRUTH["B"], rel=0.01)
    assert abs(p_sharp[2] / TRUTH["B"] - 1) > 0.03


def test_offset_with_symmetric_coulomb_is_recovered():
    rng = np.random.default_rng(3)
    trials = []
    for k in range(3):
        t = sample_times(12.0, dt=2e-3)
        s = make_bench_trial(
            t, inertia=0.5, viscous=3.0, coulomb=2.5, coulomb_negative=1.5, offset=0.3, rng=rng
        )
        trials.append(bench_trial(f"a{k}", s.t, s.current, angle=s.angle))
    fit = fit_transmission(trials, ki=2.0, options=_quiet(offset=True))
    # I = 2.8 A of friction for θ̇ > 0 and −1.2 A for θ̇ < 0: B = 2.0 A, I0 = 0.8 A.
    p = fit.pooled
    assert p["J"] == pytest.approx(0.5, rel=0.01)
    assert p["C"] == pytest.approx(3.0, rel=0.01)
    assert p["B"] == pytest.approx(2.0, rel=0.01)
    assert p["I0"] == pytest.approx(0.8, rel=0.01)
    entry = fit.to_joint()
    qd = np.array([1.0, -1.0])
    assert entry.current(qd, np.zeros(2)) == pytest.approx([3.0 + 2.8, -3.0 - 1.2], rel=0.01)


def test_asymmetric_coulomb_and_offset_together_are_rejected():
    with pytest.raises(ParameterError, match="not identifiable"):
        FitOptions(asymmetric=True, offset=True)


def test_dependent_regressor_columns_are_an_identification_error():
    a = np.column_stack([np.arange(10.0), 2 * np.arange(10.0), np.ones(10)])
    with pytest.raises(IdentificationError, match="linearly dependent"):
        solve_rows(a, np.ones(10), ["J", "C", "B"])


def test_asymmetric_coulomb_without_offset():
    rng = np.random.default_rng(5)
    t = sample_times(20.0, dt=2e-3)
    s = make_bench_trial(t, inertia=0.5, viscous=3.0, coulomb=2.5, coulomb_negative=1.5, rng=rng)
    fit = fit_transmission(
        [bench_trial("a", s.t, s.current, angle=s.angle)], ki=1.0, options=_quiet(asymmetric=True)
    )
    assert fit.pooled["B+"] == pytest.approx(2.5, rel=0.01)
    assert fit.pooled["B-"] == pytest.approx(1.5, rel=0.01)
    entry = fit.to_joint()
    assert entry.coulomb == pytest.approx(2.0, rel=0.01)
    qd = np.array([1.0, -1.0])
    assert entry.current(qd, np.zeros(2)) == pytest.approx([3.0 + 2.5, -3.0 - 1.5], rel=0.01)


def test_savgol_derivatives_recover_the_parameters():
    fit = fit_transmission(_trials(2, noise=0.05), ki=1.0, options=_quiet(filter="savgol"))
    for name, value in TRUTH.items():
        assert fit.pooled[name] == pytest.approx(value, rel=0.01)


def test_savgol_window_has_its_minus_3db_point_near_the_requested_cutoff():
    from scipy import signal

    fs, fc = 1000.0, 20.0
    window = savgol_window(fc, fs)
    taps = signal.savgol_coeffs(window, 3)
    f, h = signal.freqz(taps, worN=8192, fs=fs)
    f3 = f[np.argmax(np.abs(h) < 2**-0.5)]
    assert f3 == pytest.approx(fc, rel=0.15)


def test_lowpass_derivative_of_a_sine_is_exact_in_band():
    fs = 500.0
    t = np.arange(0, 10, 1 / fs)
    q = np.sin(2 * np.pi * 0.5 * t)
    qd = lowpass(q, fs, 20.0, deriv=1)
    inner = slice(500, -500)
    np.testing.assert_allclose(qd[inner], (np.pi * np.cos(np.pi * t))[inner], atol=2e-3)


def test_pooled_fit_separates_c_from_b_when_each_trial_holds_one_plateau_speed():
    trials = []
    for k, speed in enumerate((0.5, 1.0, 2.0, 3.0)):
        t = np.arange(0, 8, 2e-3)
        # Constant speed with a reversal each 2 s via a smooth 0.2 s transition.
        v = speed * np.tanh(np.sin(np.pi * t / 2) / 0.05)
        q = np.cumsum(v) * 2e-3
        a = np.gradient(v, 2e-3)
        i = TRUTH["J"] * a + TRUTH["C"] * v + TRUTH["B"] * np.sign(v)
        trials.append(bench_trial(f"plateau{k}", t, i, angle=q))
    fit = fit_transmission(trials, ki=1.0, options=_quiet(cutoff=10.0))
    assert fit.pooled["C"] == pytest.approx(TRUTH["C"], rel=0.02)
    assert fit.pooled["B"] == pytest.approx(TRUTH["B"], rel=0.02)
    assert any("no single trial separates C from B" in w for w in fit.warnings)


def test_correlated_residuals_trigger_the_spread_warning_with_lag1_autocorrelation():
    trials = _trials(5, drift=0.4, seed=11)
    fit = fit_transmission(trials, ki=1.0, options=_quiet())
    assert max(s.ratio for s in fit.spread.values()) > 3
    (w,) = [w for w in fit.warnings if "covariance sd" in w]
    assert re.search(r"lag-1 autocorrelation (0\.9\d|1\.00)", w)
    assert all(t.rho1 > 0.9 for t in fit.trials)


def test_constant_acceleration_ramps_cannot_separate_j_from_c():
    t = np.arange(0, 4, 1e-3)
    v = 0.2 + 0.5 * t  # θ̈ constant, θ̇ a ramp: J·θ̈ is indistinguishable from B
    q = 0.2 * t + 0.25 * t**2
    i = TRUTH["J"] * 0.5 + TRUTH["C"] * v + TRUTH["B"]
    fit = fit_transmission(
        [bench_trial("ramp", t, i + 1e-3 * np.sin(40 * t), angle=q)],
        ki=1.0,
        options=_quiet(cutoff=5.0, offset=False),
    )
    text = " ".join(fit.warnings)
    assert "poor excitation" in text
    assert "fewer than 2 velocity reversals" in text
    assert "cannot separate J from C and B (J is not positive" in text


def test_leave_one_trial_out_and_sensitivity_are_reported():
    fit = fit_transmission(_trials(3, noise=0.1), ki=5.9, joint="knee")
    assert set(fit.loto_nrmse) == {"trial1", "trial2", "trial3"}
    assert all(0 < v < 0.1 for v in fit.loto_nrmse.values())
    cutoffs = {r.cutoff for r in fit.sensitivity}
    dead_zones = {r.dead_zone for r in fit.sensitivity}
    assert len(cutoffs) >= 3 and len(dead_zones) >= 3
    base = [r for r in fit.sensitivity if r.cutoff == fit.cutoff and r.dead_zone == fit.dead_zone]
    assert base and all(abs(v) < 1e-9 for v in base[0].change.values())
    text = fit.summary()
    assert "Sensitivity" in text and "consistency" in text and "sd with n − 1" in text
    assert "Headline (pooled fit over all trials)" in text


def test_mean_headline_uses_the_trial_average():
    fit = fit_transmission(_trials(3, noise=0.2), ki=1.0, options=_quiet(headline="mean"))
    assert fit.headline == "mean"
    assert fit.params["J"] == pytest.approx(fit.spread["J"].mean)
    assert "mean of trials" in fit.summary()


def test_fit_logs_its_warnings(caplog):
    with caplog.at_level(logging.INFO, logger="toeid.bench"):
        fit_transmission(_trials(5, drift=0.4, seed=11), ki=1.0, options=_quiet())
    assert any("covariance sd" in r.getMessage() for r in caplog.records)


def test_no_motion_is_an_error():
    t = np.arange(0, 5, 1e-3)
    with pytest.raises(DataError, match="no motion"):
        fit_transmission([bench_trial("still", t, np.ones_like(t), angle=0 * t)], ki=1.0)


def test_motion_inside_the_dead_zone_only_is_an_error():
    t = np.arange(0, 5, 1e-3)
    q = 1e-4 * np.sin(t)
    with pytest.raises(DataError, match="no motion beyond"):
        fit_transmission(
            [bench_trial("creep", t, np.ones_like(t), angle=q)],
            ki=1.0,
            options=_quiet(dead_zone=0.5),
        )


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [({"ki": 0.0}, ParameterError), ({"ki": float("nan")}, ParameterError)],
)
def test_bad_ki_is_rejected(kwargs, error):
    with pytest.raises(error, match=r"^ki must be a positive number") as info:
        fit_transmission(_trials(1, duration=4.0), **kwargs)
    assert info.value.key == "ki"  # the CLI names the flag from it


def test_cutoff_above_nyquist_is_rejected():
    with pytest.raises(ParameterError, match="Nyquist"):
        fit_transmission(_trials(1, duration=4.0), ki=1.0, options=_quiet(cutoff=400.0))


def test_too_few_samples_outside_the_dead_zone_is_an_identification_error():
    with pytest.raises(IdentificationError, match="usable samples"):
        solve_rows(np.ones((2, 3)), np.ones(2), ["J", "C", "B"])


def test_a_long_logging_gap_is_left_out_and_reported():
    rng = np.random.default_rng(9)
    t = sample_times(12.0, dt=2e-3)
    s = make_bench_trial(t, inertia=TRUTH["J"], viscous=TRUTH["C"], coulomb=TRUTH["B"], rng=rng)
    keep = (s.t < 5.0) | (s.t > 6.5)  # the logger stalled for 1.5 s
    trial = bench_trial("stall", s.t[keep], s.current[keep], angle=s.angle[keep])
    fit = fit_transmission([trial], ki=1.0, options=_quiet())
    for name, value in TRUTH.items():
        assert fit.pooled[name] == pytest.approx(value, rel=0.01)
    (w,) = [w for w in fit.warnings if "gap" in w]
    assert "1 gap(s) in the timestamps (longest 1.5 s from t = 4.998 s)" in w


def test_instrumental_variables_remove_most_of_the_coarse_encoder_bias_of_j():
    # 2048 counts/rev at 1 kHz: at a 20 Hz cut-off the quantisation noise of θ̈ biases the
    # least-squares J about 12 % low; instruments filtered at 10 Hz remove most of it.
    t = 1e-3 * np.arange(20000)
    truth = {"inertia": TRUTH["J"], "viscous": TRUTH["C"], "coulomb": TRUTH["B"]}
    s = make_bench_trial(t, **truth, noise=0.05, counts_per_rev=2048, rng=np.random.default_rng(2))
    trial = [bench_trial("coarse", t, s.current, angle=s.angle)]
    ols = fit_transmission(trial, ki=1.0, options=_quiet(cutoff=20.0, estimator="ols"))
    iv = fit_transmission(trial, ki=1.0, options=_quiet(cutoff=20.0, estimator="iv"))
    assert ols.pooled["J"] < 0.9 * TRUTH["J"]
    assert iv.pooled["J"] == pytest.approx(TRUTH["J"], rel=0.04)
    assert iv.pooled["C"] == pytest.approx(TRUTH["C"], rel=0.01)
    assert iv.pooled["B"] == pytest.approx(TRUTH["B"], rel=0.01)
    assert iv.instrument_cutoff == pytest.approx(10.0)


def test_asymmetric_friction_fitted_symmetrically_is_reported_with_its_size():
    # B+ = 3.0, B- = 2.0: a symmetric fit leaves (B+ - B-)/2 = 0.5 A in both directions.
    rng = np.random.default_rng(5)
    t = sample_times(10.0, dt=2e-3, rng=rng)
    s = make_bench_trial(
        t, inertia=0.787, viscous=5.375, coulomb=3.0, coulomb_negative=2.0, noise=0.05, rng=rng
    )
    trial = [bench_trial("asym", s.t, s.current, angle=s.angle)]
    fit = fit_transmission(trial, ki=1.0, options=_quiet())
    (w,) = [w for w in fit.warnings if "asymmetric" in w]
    i0 = float(re.search(r"B\+ − B− ≈ ([\d.]+) A", w).group(1))
    assert i0 == pytest.approx(1.0, rel=0.1)
    both = fit_transmission(trial, ki=1.0, options=_quiet(asymmetric=True))
    assert both.pooled["B+"] == pytest.approx(3.0, rel=0.01)
    assert both.pooled["B-"] == pytest.approx(2.0, rel=0.01)
    assert not any("asymmetric" in w for w in both.warnings)
    symmetric = fit_transmission(_trials(1, noise=0.05), ki=1.0, options=_quiet())
    assert not any("asymmetric" in w for w in symmetric.warnings)


def test_trials_of_two_set_ups_are_said_to_fall_into_two_groups():
    """Logs of two joints given as one joint's trials: a blend of both is written."""
    rng = np.random.default_rng(4)
    trials = []
    for k, inertia in enumerate([0.787] * 3 + [0.52] * 3):
        t = sample_times(12.0, dt=2e-3, rng=rng)
        s = make_bench_trial(t, inertia=inertia, viscous=5.375, coulomb=2.852, rng=rng)
        trials.append(bench_trial(f"trial{k + 1}", s.t, s.current, angle=s.angle))
    mixed = fit_transmission(trials, ki=5.9, options=_quiet())
    said = [w for w in mixed.warnings if w.startswith("the trials fall into two groups")]
    assert said and "trial1, trial2, trial3" in said[0] and "trial4, trial5, trial6" in said[0]
    assert not any("trial-to-trial sd" in w for w in mixed.warnings)  # not the residuals
    one = fit_transmission(trials[:3], ki=5.9, options=_quiet())
    assert not any("two groups" in w for w in one.warnings)
