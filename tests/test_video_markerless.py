"""Markerless mode: a region's texture followed frame to frame, its displacement fitted."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import SHARED_REAL
from typer.testing import CliRunner

from toeid.errors import ParameterError, TrackingError
from toeid.io.h264 import ClipWriter
from toeid.vibration import identify_track
from toeid.video import TextureOptions, track_texture
from toeid.video.synth import free_decay_angle
from toeid_cli.main import app

runner = CliRunner()

REAL_CLIP = SHARED_REAL / "video" / "cantilever_mass_drop_30fps.mp4"
#: The accelerometer block and the beam under it, clear of the laptop and the hand; and
#: the wider box a user drew round the tip (laptop edge, boxes, the releasing hand).
REAL_ROIS = ("880,345,100,60", "880,330,160,100")
#: Beam's first mode with the mass on (the source's careful edge fit, 5.7–12 s).
REAL_OMEGA_N = 36.72

BEAM = {"x0": 20, "x1": 300, "y": 80, "thick": 8}
BLOCK = (250, 290, 62, 80)  # x0, x1, y0, y1 of the block on the beam near its tip [px]
BEAM_ROI = (240, 50, 60, 50)


def _texture(rng: np.random.Generator, h: int, w: int, sigma: float) -> np.ndarray:
    import cv2

    noise = rng.normal(0.0, 1.0, (h, w)).astype(np.float32)
    smooth = cv2.GaussianBlur(noise, (0, 0), sigma)
    return smooth / smooth.std()


def _beam_clip(
    path,
    *,
    omega_n: float,
    zeta: float,
    amplitude_px: float,
    fps: float = 60.0,
    seconds: float = 4.0,
    hold_s: float = 0.5,
    crf: int = 18,
    rng: int = 3,
) -> dict[str, float]:
    """A clamped beam without markers over a pegboard, ringing after a held deflection.

    Beam and block carry their own smooth texture; the beam bends in the static
    cantilever shape φ(s) = s²(3 − s)/2 with the tip's deflection u(t) a viscously
    damped free decay (``free_decay_angle`` in pixels). H.264 at ``crf``, 320×160.
    """
    import cv2

    gen = np.random.default_rng(rng)
    h, w = 160, 320
    bg = 120.0 + 25.0 * _texture(gen, h, w, 2.0)
    for yy in range(12, h, 28):
        for xx in range(10, w, 28):
            cv2.circle(bg, (xx, yy), 5, 35.0, -1, lineType=cv2.LINE_AA)
    fg = 175.0 + 25.0 * _texture(gen, h, w, 1.5)
    alpha = np.zeros((h, w), np.float32)
    alpha[
        BEAM["y"] - BEAM["thick"] // 2 : BEAM["y"] + BEAM["thick"] // 2, BEAM["x0"] : BEAM["x1"]
    ] = 1
    bx0, bx1, by0, by1 = BLOCK
    alpha[by0:by1, bx0:bx1] = 1
    fg[by0:by1, bx0:bx1] = 80.0 + 30.0 * _texture(gen, by1 - by0, bx1 - bx0, 1.2)
    alpha = cv2.GaussianBlur(alpha, (0, 0), 0.7)
    s = np.clip((np.arange(w, dtype=np.float32) - BEAM["x0"]) / (BEAM["x1"] - BEAM["x0"]), 0, 1)
    shape = s * s * (3 - s) / 2
    xs, ys = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    t = np.arange(round(seconds * fps)) / fps
    tip = free_decay_angle(
        t, omega_n=omega_n, zeta=zeta, rest_angle=0.0, release_angle=amplitude_px, hold_s=hold_s
    )
    options = {"crf": str(crf), "preset": "veryfast"}
    with ClipWriter(path, rate=fps, size=(w, h), options=options) as out:
        for u in tip:
            map_y = ys - np.float32(u) * shape[None, :]
            f = cv2.remap(fg, xs, map_y, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
            a = cv2.remap(alpha, xs, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
            img = bg * (1 - a) + f * a + gen.normal(0.0, 1.0, (h, w))
            gray = np.clip(img, 0, 255).astype(np.uint8)
            out.write(np.dstack([gray] * 3))
    return {"omega_n": omega_n, "zeta": zeta, "hold_s": hold_s}


@pytest.fixture(scope="module")
def beam(tmp_path_factory):
    path = tmp_path_factory.mktemp("beam") / "beam.mp4"
    # CRF 10: coding of sub-pixel texture motion at CRF 18 biases ζ by +3 % (see docs)
    truth = _beam_clip(path, omega_n=2 * math.pi * 3.0, zeta=0.02, amplitude_px=6.0, crf=10)
    return path, truth


@pytest.fixture(scope="module")
def still_beam(tmp_path_factory):
    path = tmp_path_factory.mktemp("still") / "still.mp4"
    _beam_clip(path, omega_n=20.0, zeta=0.02, amplitude_px=0.0, seconds=1.5)
    return path


def test_markerless_beam_gives_omega_n_within_0_1_percent_and_zeta_within_3_percent(beam):
    path, truth = beam
    track = track_texture(path, roi=BEAM_ROI)
    assert track.quantity == "displacement"
    assert track.positions.shape[1] == 1
    ident = identify_track(track, inertia=1e-3)
    assert ident.omega_n == pytest.approx(truth["omega_n"], rel=1e-3)
    assert ident.zeta == pytest.approx(truth["zeta"], rel=0.03)
    assert ident.t[ident.start_index] == pytest.approx(truth["hold_s"], abs=0.1)


def test_markerless_track_moves_along_the_beams_bending_direction(beam):
    path, _ = beam
    track = track_texture(path, roi=BEAM_ROI)
    d = track.positions[:, 0] - track.positions[0, 0]
    # the tip moves up and down: the vertical swing dwarfs the horizontal one
    assert np.ptp(d[:, 1]) > 5.0
    assert np.ptp(d[:, 0]) < 0.1 * np.ptp(d[:, 1])


def test_markerless_beam_with_a_pivot_gives_an_angle(beam):
    path, truth = beam
    track = track_texture(path, roi=BEAM_ROI, pivot=(float(BEAM["x0"]), float(BEAM["y"])))
    assert track.quantity == "angle"
    ident = identify_track(track, inertia=1e-3)
    assert ident.omega_n == pytest.approx(truth["omega_n"], rel=1e-3)


def test_markerless_still_roi_is_refused(still_beam):
    with pytest.raises(TrackingError, match="nothing moves"):
        track_texture(still_beam, roi=BEAM_ROI)


def test_markerless_needs_a_roi(beam):
    with pytest.raises(ParameterError, match="roi="):
        track_texture(beam[0], roi=None)


def test_texture_options_validate_themselves():
    with pytest.raises(ParameterError, match="fb_px"):
        TextureOptions(fb_px=0.0)


def _video(args, tmp_path):
    out = tmp_path / "toe.yaml"
    res = runner.invoke(app, ["video", *args, "--inertia", "1e-3", "-o", str(out)])
    return res, out


def test_cli_markers_0_without_roi_is_one_error_line_and_exit_2(beam, tmp_path):
    res, out = _video([str(beam[0]), "--markers", "0"], tmp_path)
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "--roi" in lines[0], res.stderr
    assert not out.exists()


def test_cli_markers_0_on_a_still_roi_exits_2(still_beam, tmp_path):
    roi = ",".join(str(v) for v in BEAM_ROI)
    res, out = _video([str(still_beam), "--markers", "0", "--roi", roi], tmp_path)
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "nothing moves" in lines[0], res.stderr
    assert not out.exists()


def test_cli_markers_0_refuses_a_marker_kind(beam, tmp_path):
    roi = ",".join(str(v) for v in BEAM_ROI)
    res, out = _video([str(beam[0]), "--markers", "0", "--roi", roi, "--marker", "dark"], tmp_path)
    assert res.exit_code == 2, res.output
    assert "--marker" in res.stderr
    assert not out.exists()


def test_cli_markers_0_on_the_beam_writes_toe_yaml(beam, tmp_path):
    path, truth = beam
    roi = ",".join(str(v) for v in BEAM_ROI)
    res, out = _video([str(path), "--markers", "0", "--roi", roi], tmp_path)
    assert res.exit_code == 0, res.output
    from toeid.params import read_toe_file

    toe = read_toe_file(out)
    assert toe.toe_joint.natural_frequency == pytest.approx(truth["omega_n"], rel=1e-3)


real = pytest.mark.skipif(not REAL_CLIP.is_file(), reason=f"real clip not present: {REAL_CLIP}")


@real
@pytest.mark.parametrize("roi", REAL_ROIS)
def test_real_cantilever_markerless_omega_n_within_1_percent(roi, tmp_path):
    # CC BY-SA 4.0, austindowney/Physics-Informed-Machine-Learning-Example (read in place)
    res, out = _video([str(REAL_CLIP), "--markers", "0", "--roi", roi], tmp_path)
    assert res.exit_code == 0, res.output
    from toeid.params import read_toe_file

    toe = read_toe_file(out)
    assert toe.toe_joint.natural_frequency == pytest.approx(REAL_OMEGA_N, rel=0.01)
    # the first release's decay (mass on, 5.84 Hz), not the second one's 6.43 Hz
    assert "free decay: 5." in res.stdout
