"""The decay window ends where the swing meets the noise measured in the still tail."""

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from toeid.params import read_toe_file
from toeid.vibration import free_decay_signal, identify_toe, identify_track, read_track_csv
from toeid.vibration.decay import fit_free_decay
from toeid.vibration.decrement import find_extrema, leading_swings
from toeid.vibration.synth import nonlinear_decay_signal
from toeid_cli.main import app

PERIOD = 0.4  # s
NOISE = 3e-4  # m, on each coordinate
STOPS = 3.39  # s: the swing falls below the static friction (2.2 mm) here


def _tracker_like(path, seed=0):
    """A Tracker export (t,x,y in metres, 33 fps, ~4 s) of a swing with air drag.

    0.15 m released from rest, viscous ζ = 0.045 plus quadratic drag β = 4 /m (per-cycle
    ratio 0.3–0.45 at large amplitude, 0.72 at small), stopped by static friction at
    ~2 mm after ~8.5 cycles, then a still tail with 3e-4 m of noise.
    """
    t, s = nonlinear_decay_signal(
        33.0,
        omega_n=2 * math.pi / PERIOD,
        x0=0.15,
        zeta=0.045,
        drag=4.0,
        breakaway=0.0022,
        duration=4.2,
    )
    rng = np.random.default_rng(seed)
    x = 0.412 + s + rng.normal(0, NOISE, t.size)
    y = 0.187 + s**2 / 2.0 + rng.normal(0, NOISE, t.size)  # on an arc of 1 m radius
    rows = ["mass A", "t,x,y"] + [
        f"{a:.4f},{b:.5f},{c:.5f}" for a, b, c in zip(t, x, y, strict=True)
    ]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tracker_record_window_covers_the_cycles_above_the_still_tail_noise(tmp_path, seed):
    track = read_track_csv(_tracker_like(tmp_path / "tracker.csv", seed))
    ident = identify_track(track, inertia=1e-3)
    assert ident.noise is not None and ident.noise.source == "still tail"
    assert ident.noise.sd == pytest.approx(NOISE, rel=0.35)
    # The swing stops at 3.39 s (8.5 cycles): the window ends within half a period of it.
    assert STOPS - PERIOD < ident.t_end < STOPS + PERIOD
    cycles = ident.diagnosis.amplitude.size / 2
    assert 6.5 <= cycles <= 9.0
    assert "quadratic" in ident.diagnosis.verdict
    model = ident.diagnosis.model
    assert model is not None and model.varies()
    assert model.chosen.coefficients["quadratic"] == pytest.approx(4.0, rel=0.2)
    # Judged by the viscous fit's residual (model error of the drag), as before, the
    # window would hold at most 3 cycles: this is what the measured floor changes.
    t, x = track.t, track.signal
    fit = fit_free_decay(t, x)
    ext = find_extrema(t, x - fit.theta_eq, period=2 * math.pi / fit.omega_d)
    old = leading_swings(ext.t, ext.value, threshold=3 * fit.residual_sd, period=PERIOD)
    assert old / 2 <= 3 and cycles >= old / 2 + 3


def test_tracker_record_states_the_trend_and_writes_the_model(tmp_path):
    csv = _tracker_like(tmp_path / "tracker.csv")
    out = tmp_path / "toe.yaml"
    res = CliRunner().invoke(
        app, ["video", "--from-track", str(csv), "--inertia", "1e-3", "-o", str(out)]
    )
    assert res.exit_code == 0, res.output
    line = next(ln for ln in res.stdout.splitlines() if "damping falls with amplitude" in ln)
    assert "quadratic drag dominates" in line and "→" in line
    assert "still tail" in res.stdout
    joint = read_toe_file(out).toe_joint
    block = joint.damping_model
    assert "quadratic" in block["model"]
    assert block["coefficients"]["quadratic"]["drag"] == pytest.approx(4.0, rel=0.2)
    assert block["units"]["drag"].startswith("1/")
    assert len(block["equivalent_damping_ratio"]) == 5
    assert joint.fit["noise_floor"]["source"] == "still tail"


def test_shipped_style_decay_still_ringing_at_the_end_keeps_the_whole_record():
    # ζ = 0.0181 from 10°: 0.1° left after 4 s, far above 0.01° of noise.
    t, theta = free_decay_signal(240, duration=4.0, noise=math.radians(0.01), rng=3)
    ident = identify_toe(t, theta, inertia=1.906e-4)
    assert ident.noise is not None and ident.noise.source == "record end"
    assert ident.noise.sd == pytest.approx(math.radians(0.01), rel=0.3)
    assert ident.end_index == t.size
