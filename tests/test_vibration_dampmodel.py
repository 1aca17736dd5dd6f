"""Amplitude-dependent damping: the right model is chosen and its coefficients come back."""

import math

import numpy as np
import pytest
from scipy.signal import find_peaks

from toeid.vibration import identify_toe
from toeid.vibration.dampmodel import half_cycle_map, select_damping_model
from toeid.vibration.synth import nonlinear_decay_signal

J, WN = 1.906e-4, 60.3324
X0 = math.radians(10.0)


def _turning_points(t, x):
    i, _ = find_peaks(np.abs(x))
    return np.r_[x[0], x[i]]


@pytest.mark.parametrize(
    "kw",
    [
        dict(zeta=0.2),
        dict(friction=0.01),
        dict(drag=4.0),
        dict(zeta=0.045, friction=0.002, drag=4.0),
    ],
)
def test_half_cycle_map_matches_an_ode_solver_at_strong_damping(kw):
    # The ODE solver (DOP853 between turning points) is an independent engine.
    t, x = nonlinear_decay_signal(40_000, omega_n=10.0, x0=0.15, duration=1.6, **kw)
    e = np.abs(_turning_points(t, x))
    e = e[e > 0.01]
    pred = half_cycle_map(
        e[:-1],
        zeta=kw.get("zeta", 0.0),
        friction=kw.get("friction", 0.0),
        drag=kw.get("drag", 0.0),
    )
    # Sample-resolution peaks at 40 kHz: 1e-5 relative; the map itself is ~1e-5.
    np.testing.assert_allclose(pred, e[1:], rtol=1e-4)


CASES = {
    "viscous": dict(zeta=0.02),
    "coulomb": dict(friction=math.radians(0.3)),
    "quadratic": dict(drag=2.0),
    "viscous+coulomb": dict(zeta=0.01, friction=math.radians(0.1)),
    "viscous+quadratic": dict(zeta=0.01, drag=1.5),
}
COEF = {"zeta": "viscous", "friction": "coulomb", "drag": "quadratic"}


@pytest.mark.parametrize("name", list(CASES))
def test_decay_of_known_damping_chooses_that_model_and_returns_its_coefficients(name):
    kw = CASES[name]
    t, x = nonlinear_decay_signal(
        240, omega_n=WN, x0=X0, hold=0.3, duration=3.0, noise=math.radians(0.02), rng=5, **kw
    )
    ident = identify_toe(t, x + math.radians(3), inertia=J)
    model = ident.diagnosis.model
    assert model is not None
    assert ident.diagnosis.verdict == name, [(c.name, round(c.weight, 3)) for c in model.candidates]
    assert model.chosen.weight > 0.5
    for key, value in kw.items():
        term = COEF[key]
        got, sd = model.chosen.coefficients[term], model.chosen.sd(term)
        assert got == pytest.approx(value, rel=0.1), (term, got, sd)
        assert abs(got - value) < 4 * sd + 0.02 * value  # the error bar covers the truth
    assert ident.stiffness == pytest.approx(J * WN**2, rel=0.01)


def _true_zeta(amplitude, **kw):
    """ζ of the viscous decay with the same first half-cycle ratio, from an ODE solver."""
    t, x = nonlinear_decay_signal(20_000, omega_n=WN, x0=amplitude, duration=0.06, **kw)
    ratio = abs(_turning_points(t, x)[1]) / amplitude
    delta = -2 * math.log(ratio)
    return delta / math.sqrt(4 * math.pi**2 + delta**2)


def test_zeta_of_amplitude_follows_the_drag_and_the_trend_is_stated():
    # Quadratic drag: ζ_eq grows with amplitude (≈ (4/3π)·β·A for small damping).
    t, x = nonlinear_decay_signal(
        240, omega_n=WN, x0=X0, hold=0.3, duration=3.0, noise=math.radians(0.02), rng=2, drag=2.0
    )
    ident = identify_toe(t, x, inertia=J)
    model = ident.diagnosis.model
    assert model is not None and model.varies()
    for row in model.zeta_table():
        expected = _true_zeta(row["amplitude"], drag=2.0)
        assert row["damping_ratio"] == pytest.approx(expected, rel=0.1)
        assert abs(row["damping_ratio"] - expected) < 4 * row["damping_ratio_sd"] + 0.01 * expected
    text = ident.summary()
    assert "damping falls with amplitude: ζ" in text
    assert "quadratic drag dominates" in text
    assert "describes only the swings of" in text
    block = ident.to_toe_yaml()["damping_model"]
    assert block["model"] == "quadratic"
    assert block["coefficients"]["quadratic"]["drag"] == pytest.approx(2.0, rel=0.1)
    assert block["coefficients"]["quadratic"]["drag_torque_coefficient"] == pytest.approx(
        J * 2.0, rel=0.1
    )
    assert block["units"]["drag"] == "1/rad"
    assert block["varies_with_amplitude"] is True
    assert block["statement"].startswith("damping falls with amplitude")
    assert sum(c["weight"] for c in block["selection"]["candidates"]) == pytest.approx(1.0)


def test_coulomb_friction_makes_damping_rise_as_the_amplitude_falls():
    t, x = nonlinear_decay_signal(
        240,
        omega_n=WN,
        x0=X0,
        hold=0.3,
        duration=3.0,
        noise=math.radians(0.02),
        rng=3,
        friction=math.radians(0.3),
    )
    ident = identify_toe(t, x, inertia=J)
    assert "damping rises as the amplitude falls" in ident.summary()
    assert "dry (Coulomb) friction dominates" in ident.summary()


def test_viscous_decay_does_not_claim_an_amplitude_trend():
    t, x = nonlinear_decay_signal(
        240, omega_n=WN, x0=X0, hold=0.3, duration=3.0, noise=math.radians(0.05), rng=4, zeta=0.02
    )
    ident = identify_toe(t, x, inertia=J)
    assert ident.diagnosis.model is not None and not ident.diagnosis.model.varies()
    assert "damping falls" not in ident.summary() and "damping rises" not in ident.summary()


def _short_decays(count, **kw):
    # Small-matrix clip m006: 4.7 cycles at 120 fps, 0.86 decay time constants, a
    # 6.4° swing tracked to 0.11°.
    common = dict(omega_n=37.0, x0=math.radians(6.4), hold=0.3, duration=0.8)
    for seed in range(count):
        yield nonlinear_decay_signal(120, noise=math.radians(0.113), rng=seed, **common, **kw)


def test_a_short_viscous_decay_is_not_taken_for_friction():
    # One coding of m006 favoured Coulomb friction over the viscous model by BIC weights
    # of 0.35 against 0.10, and the headline ζ became the viscous part of a viscous +
    # Coulomb fit: 0.0045 ± 0.0056 against the true 0.028. White noise alone does that
    # to 10 of these 60 decays when the smallest BIC wins; at the margin of 6 to none.
    for t, x in _short_decays(60, zeta=0.028):
        ident = identify_toe(t, x, inertia=J)
        assert ident.diagnosis.verdict == "viscous", ident.diagnosis.reason
        assert ident.zeta == pytest.approx(0.028, rel=0.06)


def test_clear_friction_in_a_short_decay_is_still_found():
    # 0.3° of F/K takes 1.2° a cycle off a 6.4° swing: found in each of 20 decays (at
    # 0.2°, in 25 of 60; with the smallest BIC winning, in 55).
    for t, x in _short_decays(20, friction=math.radians(0.3)):
        ident = identify_toe(t, x, inertia=J)
        assert ident.diagnosis.verdict == "coulomb", ident.diagnosis.reason


def test_a_weakly_favoured_friction_model_is_named_but_not_taken():
    # The turning points of m006's track in that coding [rad from rest]: the smallest BIC
    # is a friction model's, but not by 6.
    e = np.array([-0.1022, 0.0929, -0.0845, 0.0775, -0.0737, 0.0653, -0.0585, 0.0520, -0.0446])
    model = select_damping_model(e)
    assert model is not None
    assert model.candidates[0].terms != ("viscous",)
    assert model.chosen.terms == ("viscous",)
    assert model.chosen.bic - model.candidates[0].bic < 6.0
    assert model.runner_up() is model.candidates[0]


def test_too_few_turning_points_leave_the_model_undetermined():
    assert select_damping_model(np.array([1.0, -0.8, 0.6, -0.5, 0.4])) is None


def test_toe_yaml_with_the_model_round_trips_and_older_files_still_read(tmp_path):
    from toeid.errors import ParameterError
    from toeid.io import load_yaml, write_yaml
    from toeid.params import read_toe_file
    from toeid.vibration import write_toe_file

    t, x = nonlinear_decay_signal(
        240, omega_n=WN, x0=X0, hold=0.3, duration=3.0, noise=math.radians(0.02), rng=2, drag=2.0
    )
    ident = identify_toe(t, x, inertia=J)
    path = write_toe_file(tmp_path / "toe.yaml", ident, {"input": "x"})
    joint = read_toe_file(path).toe_joint
    assert joint.damping_model["model"] == "quadratic"
    assert joint.damping == pytest.approx(ident.damping)
    # A file from before the model (verdict and regression only) reads as it did.
    body = load_yaml(path)
    body["toe_joint"]["damping_model"] = {"verdict": "viscous", "amplitude_dependent": False}
    write_yaml(tmp_path / "old.yaml", body)
    assert read_toe_file(tmp_path / "old.yaml").toe_joint.damping_model["verdict"] == "viscous"
    # A negative drag is refused with its key.
    body = load_yaml(path)
    body["toe_joint"]["damping_model"]["coefficients"]["quadratic"]["drag"] = -1.0
    write_yaml(tmp_path / "bad.yaml", body)
    with pytest.raises(ParameterError, match=r"damping_model\.coefficients\.quadratic\.drag"):
        read_toe_file(tmp_path / "bad.yaml")
