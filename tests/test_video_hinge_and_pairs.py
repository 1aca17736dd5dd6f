"""A still marker at the hinge, and two oscillators in view (generated clock-pendulum clips).

The real case: a phone clip (568×320, 29.97 fps) of two clock pendula side by side,
each with a coloured dot on its still pivot and one on its bob. Auto mode said no
two moving candidates keep a constant distance; one-marker mode needed --pivot.
The clips here draw what it has, small: 320×240, 29.97 fps, H.264 at CRF 23.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from typer.testing import CliRunner

from toeid.params import read_toe_file
from toeid.video import track_video
from toeid.video.hinge import fit_hinge, still_at_hinge
from toeid.video.pendula import Pendulum, make_pendulum_clip
from toeid_cli.main import app

J = "1e-4"
runner = CliRunner()
ONE = (Pendulum((160.0, 30.0), 150.0, 6.0),)
TWO = (
    Pendulum((90.0, 30.0), 150.0, 6.0),
    Pendulum((230.0, 30.0), 120.0, 7.5, release_deg=10.0, hold_s=1.0),
)


@pytest.fixture(scope="module")
def one(tmp_path_factory):
    path = tmp_path_factory.mktemp("one") / "pendulum.mp4"
    return path, make_pendulum_clip(path, ONE, duration=6.0, rng=1)


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    path = tmp_path_factory.mktemp("two") / "pendula.mp4"
    return path, make_pendulum_clip(path, TWO, duration=6.0, rng=2)


def _identify(tmp_path, clip, *extra):
    out = tmp_path / "toe.yaml"
    res = runner.invoke(app, ["video", str(clip), "--inertia", J, "-o", str(out), *extra])
    assert res.exit_code == 0, res.output
    return read_toe_file(out).toe_joint


def test_fitted_hinge_holds_the_pivot_within_its_uncertainty():
    rng = np.random.default_rng(0)
    t = np.arange(180) / 30.0
    phi = math.radians(12.0) * np.exp(-0.06 * t) * np.cos(6.0 * t)
    bob = np.stack([160 + 150 * np.sin(phi), 30 + 150 * np.cos(phi)], 1)
    fit = fit_hinge(bob + rng.normal(0.0, 0.05, bob.shape))
    assert fit is not None
    assert abs(fit.radius - 150.0) < 1.0
    off = math.hypot(fit.centre[0] - 160.0, fit.centre[1] - 30.0)
    assert off < 3 * fit.sd_towards(160.0, 30.0) + 0.1
    # the dot on the pivot is its fixed end; a screw head 20 px beside it is not
    assert still_at_hinge(fit, [(180.0, 30.0, 5.0), (160.2, 29.9, 5.0)]) == 1
    assert still_at_hinge(fit, [(180.0, 30.0, 5.0)]) is None
    # a marker sliding on a line fixes no hinge
    line = np.stack([100 + 30 * np.sin(6.0 * t), np.full_like(t, 80.0)], 1)
    assert fit_hinge(line + rng.normal(0.0, 0.05, line.shape)) is None


def test_a_still_marker_at_the_hinge_is_the_pairs_fixed_end(one, tmp_path):
    path, truth = one
    (p,) = truth["pendula"]
    track = track_video(path)
    assert track.quantity == "angle"
    assert np.allclose(track.positions[:, 0], p["dot_px"], atol=0.5)  # the still dot
    bob = np.interp(track.t, truth["t"], p["bob_px"][:, 0])
    assert np.nanmedian(np.abs(track.positions[:, 1, 0] - bob)) < 0.5
    # the marker line is the pendulum's angle from the vertical, less 90°
    phi = np.interp(track.t, truth["t"], p["angle_rad"])
    assert np.nanmax(np.abs(track.signal - (phi - math.pi / 2))) < math.radians(0.3)
    joint = _identify(tmp_path, path)
    assert joint.natural_frequency == pytest.approx(p["omega_n"], rel=1e-3)


def test_one_marker_mode_takes_the_still_marker_at_the_hinge_as_pivot(one, tmp_path):
    path, truth = one
    (p,) = truth["pendula"]
    track = track_video(path, markers=1)
    assert track.quantity == "angle"
    px, py = track.source["pivot_px"]
    assert math.hypot(px - p["pivot_px"][0], py - p["pivot_px"][1]) < 0.5
    joint = _identify(tmp_path, path, "--markers", "1")
    assert joint.natural_frequency == pytest.approx(p["omega_n"], rel=1e-3)


def test_a_still_marker_off_the_hinge_is_no_fixed_end(tmp_path):
    # The dot 25 px beside the pivot (on the clock's case, say): no link, and no
    # wrong angle about it either.
    path = tmp_path / "off.mp4"
    make_pendulum_clip(
        path, (Pendulum((160.0, 30.0), 150.0, 6.0, dot_offset=(25.0, 0.0)),), duration=4.0, rng=3
    )
    out = tmp_path / "toe.yaml"
    res = runner.invoke(app, ["video", str(path), "--inertia", J, "-o", str(out)])
    assert res.exit_code == 2, res.output
    assert "only one moving marker" in res.stderr
    track = track_video(path, markers=1)
    assert track.quantity == "displacement" and track.source["pivot_px"] is None


@pytest.mark.parametrize("markers", ["2", "1"])
def test_two_pendula_in_view_are_listed_each_with_the_roi_that_picks_it(two, tmp_path, markers):
    path, truth = two
    out = tmp_path / "toe.yaml"
    res = runner.invoke(
        app, ["video", str(path), "--inertia", J, "-o", str(out), "--markers", markers]
    )
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.output and not out.exists()
    parts = re.findall(
        r"marker at \((\d+),(\d+)\)[^:]*: ωn ≈ ([\d.]+) rad/s, swing ±[\d.]+° "
        r"\([\d.]+ px\), --roi (\d+,\d+,\d+,\d+) picks it",
        lines[0],
    )
    assert len(parts) == 2, lines[0]
    for (x, _y, wn, roi), p in zip(parts, truth["pendula"], strict=True):
        assert abs(float(x) - p["pivot_px"][0]) < 40  # listed left to right
        assert float(wn) == pytest.approx(p["omega_n"], rel=0.02)
        joint = _identify(tmp_path, path, "--markers", markers, "--roi", roi)
        assert joint.natural_frequency == pytest.approx(p["omega_n"], rel=1e-3)


def test_the_phone_clips_two_clock_pendula_are_listed_and_the_pivot_picks_one(tmp_path):
    # The real clip's set-up: 568x320 at 29.97 fps, escapement-driven (no decay, no
    # hold), the left pendulum on a pivot at (232,21) at 5.504 rad/s.
    path = tmp_path / "clocks.mp4"
    make_pendulum_clip(
        path,
        (
            Pendulum((232.0, 21.0), 230.0, 5.504, zeta=0.0, release_deg=8.0, hold_s=0.0),
            Pendulum((400.0, 25.0), 180.0, 6.3, zeta=0.0, release_deg=7.0, hold_s=0.0),
        ),
        size=(568, 320),
        duration=8.0,
        rng=5,
    )
    out = tmp_path / "toe.yaml"
    res = runner.invoke(app, ["video", str(path), "--inertia", J, "-o", str(out)])
    assert res.exit_code == 2, res.output
    (line,) = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert line.startswith("error: 2 oscillators") and "(232,21)" in line, line
    args = ["--markers", "1", "--marker", "color:green", "--pivot", "232,21"]
    joint = _identify(tmp_path, path, *args)
    assert joint.natural_frequency == pytest.approx(5.504, rel=1e-3)
    # A pivot neither pendulum turns about: the angle about it would be wrong.
    args[-1] = "300,150"
    other = tmp_path / "other.yaml"
    res = runner.invoke(app, ["video", str(path), "--inertia", J, "-o", str(other), *args])
    assert res.exit_code == 2, res.output
    assert "no moving marker turns about the pivot given (300,150)" in res.stderr
    assert not other.exists()


def test_a_marker_that_drifts_less_than_two_cycles_is_no_second_oscillator(tmp_path):
    # The real cantilever clip's --markers 1 case: beside the ringing target, blobs
    # that creep with the light were listed as oscillators at ωn ≈ 0.02–0.15 rad/s,
    # a period longer than the clip. Here a slow pendulum (half a cycle in view)
    # beside a fast one: the fast one is the toe, no error.
    path = tmp_path / "drift.mp4"
    make_pendulum_clip(
        path,
        (
            Pendulum((90.0, 30.0), 150.0, 6.0),
            Pendulum((230.0, 30.0), 120.0, 0.5, release_deg=10.0, hold_s=0.0),
        ),
        duration=6.0,
        rng=7,
    )
    track = track_video(path, markers=1)
    assert abs(track.source["pivot_px"][0] - 90.0) < 0.5, track.source["pivot_px"]
    joint = _identify(tmp_path, path, "--markers", "1")
    assert joint.natural_frequency == pytest.approx(6.0, rel=1e-3)
