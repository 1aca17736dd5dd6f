"""Constant-speed friction tests with J fixed (inertia=VALUE): C and B from plateau trials.

Known answers: synthetic trials from Table III values (J 0.787, C 5.375, B 2.852) at
several plateau speeds; with J fixed at the truth C and B come back within 1 %, and with
J fixed wrong by δ the bias of (C, B) is the least-squares projection of the unexplained
current −δ·θ̈ on the friction columns, (ΔC, ΔB) = −δ·G⁻¹g with G = Σ∫[θ̇, 1]ᵀ[θ̇, 1]dt and
g = Σ∫θ̈·[θ̇, sgn θ̇]dt = Σ[Δ(θ̇²/2), Δ|θ̇|] over each used stretch of each trial.
"""

import numpy as np
import pytest
from typer.testing import CliRunner

from toeid.bench import FitOptions, bench_trial, fit_transmission, make_plateau_trial
from toeid.errors import IdentificationError, ParameterError
from toeid.params import read_transmission_file
from toeid_cli.main import app

J, C, B = 0.787, 5.375, 2.852  # Table III means
SPEEDS = (1.0, 2.0, 4.0, 6.0, 8.0)  # plateau speeds [rad/s]
RAMP, HOLD, REST = 0.5, 3.0, 0.3  # [s]


def _there_and_back(w):
    """Rest, ramp to +w, hold, ramp to −w, hold, ramp to rest, rest."""
    corners = [0.0, REST, REST + RAMP, REST + RAMP + HOLD, REST + 3 * RAMP + HOLD]
    corners += [REST + 3 * RAMP + 2 * HOLD, REST + 4 * RAMP + 2 * HOLD]
    speeds = [0.0, 0.0, w, w, -w, -w, 0.0]
    return tuple(zip(corners, speeds, strict=True)), corners[-1] + REST


def _up_and_hold(w):
    """Rest, ramp to +w, hold; the log stops while the joint still turns at w."""
    return ((0.0, 0.0), (REST, 0.0), (REST + RAMP, w)), REST + RAMP + HOLD


def _trials(profile, *, noise=0.0, counts=None, offset=0.0):
    out = []
    for k, w in enumerate(SPEEDS):
        knots, duration = profile(w)
        t = np.arange(0.0, duration, 1e-3)
        rng = np.random.default_rng(k)
        s = make_plateau_trial(
            t, knots=knots, inertia=J, viscous=C, coulomb=B, noise=noise, counts_per_rev=counts,
            rng=rng,
        )  # fmt: skip
        out.append(bench_trial(f"w{w:g}", t, s.current + offset, angle=s.angle))
    return out


def _opts(inertia, **kw):
    return FitOptions(sensitivity=False, inertia=inertia, **kw)


@pytest.mark.parametrize("estimator", ["iv", "ols"])
def test_plateau_trials_give_c_and_b_within_1_percent_with_j_fixed_at_truth(estimator):
    trials = _trials(_there_and_back, noise=0.05, counts=16384)
    fit = fit_transmission(trials, ki=1.0, options=_opts(J, estimator=estimator))
    assert list(fit.pooled) == ["C", "B"]  # J is not fitted
    assert fit.pooled["C"] == pytest.approx(C, rel=0.01)
    assert fit.pooled["B"] == pytest.approx(B, rel=0.01)
    assert fit.params == {"J": J, "C": fit.pooled["C"], "B": fit.pooled["B"]}
    assert fit.inertia_fixed == J
    assert fit.problems == ()
    assert not any("separate J" in w for w in fit.warnings)


def test_offset_is_fitted_with_j_fixed():
    trials = _trials(_there_and_back, offset=0.3)
    fit = fit_transmission(trials, ki=1.0, options=_opts(J, offset=True))
    assert list(fit.pooled) == ["C", "B", "I0"]
    assert fit.pooled["C"] == pytest.approx(C, rel=0.01)
    assert fit.pooled["B"] == pytest.approx(B, rel=0.01)
    assert fit.pooled["I0"] == pytest.approx(0.3, abs=0.01)


def test_trials_trimmed_to_one_plateau_each_separate_c_from_b_only_pooled():
    trials = []
    for w in SPEEDS:  # q = w·t: every trial at one constant speed, no ramp
        t = np.arange(0.0, 3.0, 1e-3)
        trials.append(bench_trial(f"w{w:g}", t, C * w + B + 0 * t, angle=w * t))
    with pytest.raises(IdentificationError, match=r"fix J with inertia=VALUE"):
        fit_transmission(trials, ki=1.0, options=FitOptions(sensitivity=False))
    for inertia in (J, 0.0, 3 * J):  # θ̈ = 0: the fixed J does not matter
        fit = fit_transmission(trials, ki=1.0, options=_opts(inertia))
        assert fit.pooled["C"] == pytest.approx(C, rel=1e-3)
        assert fit.pooled["B"] == pytest.approx(B, rel=1e-3)
        assert fit.problems == ()
        assert all(np.isnan(t.params["C"]) for t in fit.trials)
        assert fit.spread == {}
        assert any("5 of 5 trial(s) hold a single speed" in w for w in fit.warnings)


def _predicted_bias(delta, dead_zone, fit):
    """(ΔC, ΔB) = −δ·G⁻¹g for ramp-and-hold trials, from their used samples."""
    gram, g = np.zeros((2, 2)), np.zeros(2)
    for w, tf in zip(SPEEDS, fit.trials, strict=True):
        a = w / RAMP
        t0 = dead_zone / a  # the ramp counts from |θ̇| = dead zone on
        ramp = RAMP - t0
        hold = tf.samples * 1e-3 - ramp  # the filter edges trim the hold
        s2 = a * a * (RAMP**3 - t0**3) / 3 + w * w * hold  # ∫θ̇²
        s1 = a * (RAMP**2 - t0**2) / 2 + w * hold  # ∫θ̇
        gram += [[s2, s1], [s1, ramp + hold]]
        g += [(w * w - dead_zone**2) / 2, w - dead_zone]  # ∫θ̈θ̇, ∫θ̈ sgn θ̇
    return -delta * np.linalg.solve(gram, g)


@pytest.mark.parametrize("estimator", ["iv", "ols"])
@pytest.mark.parametrize("error", [-1.0, -0.3, 0.3])
def test_a_wrong_j_biases_c_and_b_as_the_model_predicts(estimator, error):
    trials = _trials(_up_and_hold)
    fit = fit_transmission(trials, ki=1.0, options=_opts((1 + error) * J, estimator=estimator))
    d_c, d_b = fit.pooled["C"] - C, fit.pooled["B"] - B
    p_c, p_b = _predicted_bias(error * J, fit.dead_zone, fit)
    assert abs(p_b) > 0.1 * abs(error) * B  # a sizeable bias, mostly into B
    assert d_c == pytest.approx(p_c, rel=0.06)
    assert d_b == pytest.approx(p_b, rel=0.06)


def test_trials_from_rest_to_rest_are_not_biased_by_a_wrong_j():
    # Each used stretch starts and ends at |θ̇| = dead zone: ∫θ̈θ̇ = ∫θ̈ sgn θ̇ = 0, so g = 0.
    trials = _trials(_there_and_back)
    ref = fit_transmission(trials, ki=1.0, options=_opts(J)).pooled
    for inertia in (0.0, 2 * J):
        fit = fit_transmission(trials, ki=1.0, options=_opts(inertia))
        assert fit.pooled["C"] == pytest.approx(ref["C"], rel=2e-3)
        assert fit.pooled["B"] == pytest.approx(ref["B"], rel=2e-3)


def test_refusal_of_an_unidentifiable_j_suggests_fixing_it():
    t = np.arange(0, 8, 1e-3)
    rng = np.random.default_rng(0)
    trial = bench_trial("plateau", t, C * 2 + B + 0.05 * rng.standard_normal(t.size), angle=2 * t)
    fit = fit_transmission([trial], ki=1.0, options=FitOptions(sensitivity=False, estimator="ols"))
    assert any(p.startswith("J is not identifiable") and "inertia=VALUE" in p for p in fit.problems)
    with pytest.raises(IdentificationError, match=r"fix J with inertia=VALUE"):
        fit_transmission([trial], ki=1.0, options=FitOptions(sensitivity=False))


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"inertia": -0.1}, r"^inertia must be a finite J ≥ 0"),
        ({"inertia": float("nan")}, r"^inertia must be a finite J ≥ 0"),
        ({"inertia_source": "datasheet"}, r"^inertia_source='datasheet' needs inertia=VALUE"),
    ],
)
def test_bad_inertia_options_are_refused(kw, match):
    with pytest.raises(ParameterError, match=match):
        FitOptions(**kw)


def test_cli_writes_the_fixed_j_and_its_source(tmp_path):
    logs = []
    for tr in _trials(_there_and_back, noise=0.05):
        path = tmp_path / f"{tr.name}.csv"
        rows = [
            f"{a:.4f},{b:.7f},{c:.4f}" for a, b, c in zip(tr.t, tr.angle, tr.current, strict=True)
        ]
        path.write_text("\n".join(["time,angle,current", *rows]))
        logs.append(str(path))
    out = tmp_path / "t.yaml"
    args = ["bench-fit", *logs, "--ki", "2", "-o", str(out), "--no-sensitivity"]
    result = CliRunner().invoke(app, [*args, "--inertia", "0.787", "--inertia-source", "datasheet"])
    assert result.exit_code == 0, result.output
    assert "J = 0.787 A·s²/rad fixed, not fitted (source: datasheet)" in result.output
    assert "Headline (pooled fit over all trials; J fixed): J = 0.787 A·s²/rad" in result.output
    entry = read_transmission_file(out).joints["joint"]
    assert entry.inertia == 0.787
    assert entry.viscous == pytest.approx(C, rel=0.01)
    assert entry.coulomb == pytest.approx(B, rel=0.01)
    assert entry.fit["inertia_fixed"] is True and entry.fit["inertia_source"] == "datasheet"
    assert "with J fixed" in entry.fit["model"]
    assert "inertia" not in entry.fit["pooled"] and "inertia" not in entry.spread
    prov = read_transmission_file(out).provenance["joints"]["joint"]["options"]
    assert prov["inertia_fixed"] == 0.787 and prov["inertia_source"] == "datasheet"
    result = CliRunner().invoke(app, [*args, "--inertia", "-1"])
    assert result.exit_code == 2 and "error: --inertia must be a finite J ≥ 0" in result.output
    result = CliRunner().invoke(app, [*args, "--inertia-source", "datasheet"])
    assert result.exit_code == 2
    assert "error: --inertia-source datasheet needs --inertia VALUE" in result.output
