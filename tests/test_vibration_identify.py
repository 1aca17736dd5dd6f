import math

import numpy as np
import pytest

from toeid.errors import ParameterError
from toeid.io import load_yaml, write_yaml
from toeid.params import read_toe_file
from toeid.vibration import free_decay_signal, identify_toe, identify_track, write_toe_file
from toeid.vibration.trackcsv import TrackSeries

J, WN, ZETA = 1.906e-4, 60.3324, 0.0181


def _ident(fs=120, **kw):
    t, theta = free_decay_signal(fs, noise=math.radians(0.05), rng=11)
    return identify_toe(t, theta, inertia=J, **kw)


@pytest.mark.parametrize("inertia", [0.0, -1e-4, float("nan")])
def test_non_positive_inertia_is_rejected(inertia):
    t, theta = free_decay_signal(120)
    with pytest.raises(ParameterError, match=r"^inertia must be > 0"):
        identify_toe(t, theta, inertia=inertia)


def test_inertia_uncertainty_enters_stiffness_and_damping():
    a = _ident()
    b = _ident(inertia_sd=0.05 * J)
    assert a.stiffness == b.stiffness
    assert b.stiffness_sd / b.stiffness == pytest.approx(
        math.hypot(0.05, a.stiffness_sd / a.stiffness), rel=1e-9
    )
    assert b.damping_sd > a.damping_sd
    with pytest.raises(ParameterError, match=r"^inertia_sd must be between 0 and inertia="):
        _ident(inertia_sd=-1.0)


def test_low_frame_rate_warns_about_samples_per_cycle():
    ident = _ident(fs=30)
    assert any("samples per cycle" in w for w in ident.warnings)
    assert not any("samples per cycle" in w for w in _ident(fs=120).warnings)


def test_frequency_near_the_frame_rate_is_refused_when_its_alias_fits_as_well():
    # 9.6 Hz at 22 fps (0.44 × the rate): evenly spaced samples of 12.4 Hz are the same.
    from toeid.errors import IdentificationError

    t, theta = free_decay_signal(22.0, zeta=0.01, noise=math.radians(0.02), rng=2, duration=5)
    with pytest.raises(IdentificationError, match=r"its alias at 12\.4 Hz fits as well"):
        identify_toe(t, theta, inertia=J)


def test_motion_blur_and_few_cycles_warn():
    # ζ = 0.15 in 0.3° of noise: two cycles above the noise, fewer than the 3 a good ζ needs.
    t, theta = free_decay_signal(120, zeta=0.15, noise=math.radians(0.3), rng=3)
    ident = identify_toe(t, theta, inertia=J, blur_px=6.0)
    assert any("motion blur of 6.0 px" in w for w in ident.warnings)
    assert any("cycles above the noise" in w for w in ident.warnings)


def test_summary_reports_both_methods_and_the_r2_caveat():
    text = _ident().summary()
    assert "ωn =" in text and "ζ  =" in text and "K  =" in text and "C  =" in text
    assert "log decrement (Eq. 1): n =" in text
    assert "Cramér–Rao" in text
    assert "rest angle 2.0" in text


def test_r2_caveat_is_worded_for_the_signal_and_its_own_noise():
    # 0.5° of white noise on a 10° decay: a perfect model scores 1 − σ²/var(θ).
    t, theta = free_decay_signal(120, noise=math.radians(0.5), rng=11)
    ident = identify_toe(t, theta, inertia=J)
    seg = theta[ident.start_index : ident.end_index]
    cap = 1 - math.radians(0.5) ** 2 / float(np.var(seg))
    line = next(ln for ln in ident.summary().splitlines() if "R² =" in ln)
    assert "this angle's spread" in line and "°" in line
    printed = float(line.split("R² ≈ ")[1].split(";")[0])
    assert printed == pytest.approx(cap, abs=0.01)
    # A displacement (one marker, no pivot) is described as one, in its own unit.
    ident = identify_toe(t, theta * 100, inertia=J, quantity="displacement")
    line = next(ln for ln in ident.summary().splitlines() if "R² =" in ln)
    assert "this displacement's spread" in line and "px" in line and "°" not in line


def test_toe_yaml_round_trips_through_the_shared_reader(tmp_path):
    ident = _ident(inertia_sd=1e-5)
    prov = {"input": "clip.mp4", "input_sha256": "0" * 64, "frames": 420, "time_base": "pts"}
    path = write_toe_file(tmp_path / "toe.yaml", ident, prov)
    toe = read_toe_file(path)
    joint = toe.toe_joint
    assert joint.stiffness == pytest.approx(ident.stiffness)
    assert joint.damping == pytest.approx(ident.damping)
    assert joint.natural_frequency == pytest.approx(WN, rel=1e-3)
    assert joint.damping_ratio == pytest.approx(ZETA, rel=0.02)
    assert joint.inertia_sd == 1e-5
    assert joint.log_decrement["n_cycles"] >= 3
    assert joint.damping_model["verdict"] == "viscous"
    assert joint.cramer_rao["zeta_rel"] > 0
    assert toe.provenance["frames"] == 420


def test_unknown_key_in_toe_yaml_is_rejected_naming_the_key(tmp_path):
    path = write_toe_file(tmp_path / "toe.yaml", _ident(), {"input": "x"})
    data = load_yaml(path)
    data["toe_joint"]["stiffnes"] = 1.0
    write_yaml(path, data)
    with pytest.raises(ParameterError, match=r"toe.yaml:toe_joint.stiffnes: unknown key"):
        read_toe_file(path)


def test_displacement_gives_k_and_c_and_a_lever_gives_the_angle():
    # K = J·ωn² and C = 2ζJωn need only ωn and ζ, which any linear coordinate carries.
    t, theta = free_decay_signal(120, rest_angle=0.0, noise=math.radians(0.02), rng=4)
    lever = 150.0  # px
    disp = lever * np.sin(theta) + 37.0
    series = TrackSeries(t=t, signal=disp, quantity="displacement", positions=None)
    plain = identify_track(series, inertia=J)
    assert plain.quantity == "displacement"
    assert plain.stiffness == pytest.approx(J * WN**2, rel=2e-3)
    assert plain.to_toe_yaml()["rest_angle"] is None
    assert "px" in plain.summary()
    angled = identify_track(series, inertia=J, lever=lever)
    assert angled.quantity == "angle"
    assert angled.fit.amplitude == pytest.approx(math.radians(10), rel=0.02)
    assert angled.to_toe_yaml()["rest_angle"] is None
    with pytest.raises(ParameterError, match=r"^lever must be > 0"):
        identify_track(series, inertia=J, lever=0.0)


def test_correlated_residuals_widen_and_a_tracking_floor_adds_in_quadrature():
    from toeid.vibration.identify import correlation_inflation

    assert correlation_inflation(0.6) == pytest.approx(2.0)
    assert correlation_inflation(-0.3) == 1.0
    t, theta = free_decay_signal(120, noise=math.radians(0.05), rng=4)
    bare = identify_toe(t, theta, inertia=J)
    floored = identify_toe(t, theta, inertia=J, tracking_floor={"zeta": 0.01, "omega_n": 1e-4})
    inflate = bare.uncertainty["correlation_inflation"]
    assert bare.zeta_sd == pytest.approx(inflate * bare.fit.sd("zeta"))
    assert floored.zeta_sd == pytest.approx(math.hypot(bare.zeta_sd, 0.01 * bare.zeta))
    assert floored.omega_n_sd == pytest.approx(math.hypot(bare.omega_n_sd, 1e-4 * bare.omega_n))
    assert floored.damping_sd > bare.damping_sd
    assert "tracking floor 1 % on ζ" in floored.summary()


def test_too_few_cycles_says_why_clip_too_short_or_toe_heavily_damped():
    # 0.3 s of free decay at ζ = 0.0181: the record, not the swing, is too short.
    t, theta = free_decay_signal(240, hold=0.3, duration=0.3, noise=math.radians(0.05), rng=1)
    short = identify_toe(t, theta, inertia=J)
    (msg,) = [w for w in short.warnings if "cycles above the noise" in w]
    assert "the clip ends 0.29 s after the release" in msg and "film at least 0.31 s" in msg
    # ζ = 0.15: gone in two cycles whatever the clip length.
    t, theta = free_decay_signal(240, zeta=0.15, duration=1.5, noise=math.radians(0.3), rng=1)
    damped = identify_toe(t, theta, inertia=J)
    (msg,) = [w for w in damped.warnings if "cycles above the noise" in w]
    assert f"heavily damped toe (ζ = {damped.fit.zeta:.2f})" in msg
    assert abs(damped.fit.zeta - 0.15) < 0.015


def test_long_decay_cramer_rao_bound_is_not_quoted_for_a_short_record():
    t, theta = free_decay_signal(240, noise=math.radians(0.05), rng=3)
    full = identify_toe(t, theta, inertia=J)
    assert full.cramer_rao["applies"] and "[Cramér–Rao ±" in full.summary()
    # 0.28 s (two cycles above the noise) of a decay whose time constant is 0.9 s: the
    # bound (for the whole decay) claims ζ to ±7e-5 while these samples tell it to ±6e-4.
    part = identify_toe(t, theta, inertia=J, start=1.5, end=1.78)
    assert not part.cramer_rao["applies"]
    assert part.cramer_rao["zeta_sd"] < 0.2 * part.zeta_sd
    bound = part.cramer_rao["samples_zeta_sd"]
    assert bound == pytest.approx(part.fit.sd("zeta"))
    assert f"[Cramér–Rao ±{bound:.2g} for these samples" in part.summary()


@pytest.mark.parametrize(
    ("fs", "n", "sigma", "seed"),
    [(240, 480, 6, 0), (240, 480, 6, 3), (60, 120, 3, 9), (33, 129, 2, 6), (240, 2000, 10, 9)],
)
def test_a_smooth_random_walk_is_refused_not_fitted_as_a_decay(fs, n, sigma, seed):
    # Drift of a loose camera or a marker sliding: no free decay, whatever a fit of
    # one makes of it (it landed at ζ 0.2–0.7 with exit 0).
    from scipy.ndimage import gaussian_filter1d

    from toeid.errors import IdentificationError

    rng = np.random.default_rng(seed)
    x = gaussian_filter1d(np.cumsum(rng.normal(0.0, 1e-3, n)), sigma)
    with pytest.raises(IdentificationError, match=r"noise|oscillation|decay"):
        identify_toe(np.arange(n) / fs, x, inertia=J)


def test_a_short_record_with_no_still_stretch_is_refused_naming_what_to_record():
    # 0.8 s at 30 fps, no hold: 24 samples, no tail and no hold to measure the noise on.
    from toeid.errors import IdentificationError

    t, x = free_decay_signal(30, hold=0.0, duration=0.8, noise=1e-4, rng=1)
    with pytest.raises(IdentificationError, match="noise") as err:
        identify_toe(t, x, inertia=J)
    assert "hold" in str(err.value) and "rest" in str(err.value)
    # With a hold before the release the same swing is identified.
    t, x = free_decay_signal(30, hold=0.5, duration=1.3, noise=1e-4, rng=1)
    ident = identify_toe(t, x, inertia=J)
    assert ident.noise.source in ("hold", "still tail", "record end")
    assert ident.omega_n == pytest.approx(WN, rel=2e-3)
