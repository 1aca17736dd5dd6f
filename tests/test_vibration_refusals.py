"""No ωn and ζ from under two cycles, a swing that grows, or a frequency its alias fits as well."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import SHARED_REAL
from typer.testing import CliRunner

from toeid.errors import IdentificationError, ParameterError
from toeid.io.h264 import ClipWriter
from toeid.params import read_toe_file
from toeid.vibration import free_decay_signal, identify_toe
from toeid.video.synth import free_decay_angle
from toeid_cli.main import app

J = 1.906e-4
WN = 60.3324
runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]
CANTILEVER = SHARED_REAL / "video" / "cantilever_mass_drop_30fps.mp4"


def _csv(path: Path, t: np.ndarray, theta: np.ndarray) -> Path:
    """A Tracker-style angle export: t [s], θ [deg]."""
    rows = [f"{a:.6f},{math.degrees(b):.6f}" for a, b in zip(t, theta, strict=True)]
    path.write_text("\n".join(["t,θ (deg)", *rows]) + "\n", encoding="utf-8")
    return path


def _video(args: list[str], tmp_path: Path) -> tuple[int, str, Path]:
    out = tmp_path / "toe.yaml"
    res = runner.invoke(app, ["video", *args, "--inertia", str(J), "-o", str(out)])
    return res.exit_code, res.stderr, out


def _refused(args: list[str], tmp_path: Path, words: str) -> str:
    code, err, out = _video(args, tmp_path)
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert code == 2, err
    assert len(lines) == 1 and words in lines[0], err
    assert "Traceback" not in err
    assert not out.exists()
    assert list(tmp_path.glob(".toe.yaml*")) == []
    return lines[0]


def _half_cycle_decay() -> tuple[np.ndarray, np.ndarray]:
    # ζ = 0.45 released from 10° in 0.3° of noise: one half-cycle swings above 3 noise sd.
    # The code before this check answered ωn 59.7 rad/s, ζ 0.48 with exit 0.
    return free_decay_signal(120, zeta=0.45, hold=0.5, duration=2.0, noise=math.radians(0.3), rng=0)


def test_half_a_cycle_above_the_noise_is_refused_not_fitted():
    t, theta = _half_cycle_decay()
    with pytest.raises(IdentificationError, match=r"^only 0\.5 cycles above the noise") as err:
        identify_toe(t, theta, inertia=J)
    msg = str(err.value)
    assert "\n" not in msg
    assert "need at least 2" in msg and "start= and end=" in msg and "larger angle" in msg
    assert "higher frame rate" in msg


def test_half_a_cycle_from_track_exits_2_and_writes_nothing(tmp_path):
    csv = _csv(tmp_path / "tracker.csv", *_half_cycle_decay())
    line = _refused(["--from-track", str(csv)], tmp_path, "only 0.5 cycles above the noise")
    assert "--start and --end" in line


def test_two_cycles_above_the_noise_give_a_number_one_and_a_half_do_not(tmp_path):
    # ζ = 0.15 at 120 fps: each half-cycle keeps 62 % of the swing. In 0.3° of noise four
    # half-cycles swing above 3 noise sd (two cycles: identified); in 0.6°, three.
    t, theta = free_decay_signal(120, zeta=0.15, noise=math.radians(0.3), rng=0)
    ident = identify_toe(t, theta, inertia=J)
    assert ident.diagnosis.amplitude.size == 4
    assert abs(ident.zeta - 0.15) < 3 * ident.zeta_sd
    assert abs(ident.omega_n - WN) < 3 * ident.omega_n_sd
    assert any("only 2.0 cycles above the noise (need ≥ 3)" in w for w in ident.warnings)
    csv = _csv(tmp_path / "two.csv", t, theta)
    code, err, out = _video(["--from-track", str(csv)], tmp_path)
    assert code == 0, err
    assert read_toe_file(out).toe_joint.damping_ratio == pytest.approx(ident.zeta, rel=1e-3)

    t, theta = free_decay_signal(120, zeta=0.15, noise=math.radians(0.6), rng=0)
    with pytest.raises(IdentificationError, match=r"^only 1\.5 cycles above the noise"):
        identify_toe(t, theta, inertia=J)


def test_cycles_are_counted_across_frames_left_out_of_the_fit():
    # Matrix clip m019 (60 fps, a 36-px marker): frames bridged in the first swings are
    # left out, their turning points with them. The half-cycle chain of the damping
    # diagnosis stops at the gap; the cycles above the noise go on past it.
    t, theta = free_decay_signal(
        60, omega_n=61.57, zeta=0.0376, hold=0.48, duration=2.5, noise=1e-4, rng=7
    )
    theta[[30, 31, 32, 33, 37, 38, 39, 43, 44, 45]] = np.nan
    ident = identify_toe(t, theta, inertia=J)
    assert ident.diagnosis.amplitude.size < 4
    assert not any("cycles above the noise" in w for w in ident.warnings)
    assert ident.zeta == pytest.approx(0.0376, rel=0.01)
    assert ident.omega_n == pytest.approx(61.57, rel=1e-4)


def test_a_record_that_ends_in_its_second_cycle_says_to_record_longer():
    t, theta = free_decay_signal(240, hold=0.3, duration=0.2, noise=math.radians(0.05), rng=1)
    with pytest.raises(IdentificationError, match=r"cycles above the noise") as err:
        identify_toe(t, theta, inertia=J)
    assert "the record ends 0.19 s after the release while the toe still swings" in str(err.value)
    assert "record at least 0.31 s after the release" in str(err.value)


def test_a_chosen_window_under_two_cycles_says_to_widen_it():
    t, theta = free_decay_signal(240, noise=math.radians(0.05), rng=3)
    with pytest.raises(IdentificationError, match=r"cycles above the noise") as err:
        identify_toe(t, theta, inertia=J, start=1.5, end=1.65)
    assert "start= and end= keep 0.15 s, 1.4 periods; widen them to at least 0.31 s" in str(
        err.value
    )


@pytest.mark.parametrize("start", [0.0, 0.3])
def test_a_start_in_the_hold_names_the_release(start):
    t, theta = free_decay_signal(240, hold=0.5, noise=math.radians(0.02), rng=4)
    with pytest.raises(ParameterError, match=r"before the release at 0\.50\d s") as err:
        identify_toe(t, theta, inertia=J, start=start)
    assert err.value.key == "start" and "pass start=0.50" in str(err.value)
    at_release = identify_toe(t, theta, inertia=J, start=0.51)
    assert at_release.omega_n == pytest.approx(WN, rel=1e-4)


def _reversed(t: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return t, theta[::-1].copy()


def test_a_decay_played_backwards_is_refused_as_growing(tmp_path):
    # The sample clip's decay, time reversed: the fit (ζ ≥ 0) gave ζ = 0.00000 and
    # C = 1.4e-36 with exit 0 while the log decrement beside it said ζ = −0.018.
    t, theta = _reversed(*free_decay_signal(240, noise=math.radians(0.01), rng=5))
    with pytest.raises(IdentificationError, match=r"^the swing grows between") as err:
        identify_toe(t, theta, inertia=J)
    msg = str(err.value)
    assert "a free decay only shrinks" in msg and "runs forwards in time" in msg
    zeta = float(msg.split("gives ζ = ")[1].split(" ")[0])
    assert zeta == pytest.approx(-0.0181, rel=0.05)
    csv = _csv(tmp_path / "reversed.csv", t, theta)
    _refused(["--from-track", str(csv)], tmp_path, "the swing grows")


def test_a_steady_swing_is_not_taken_for_a_growing_one():
    # ζ = 0 (a pendulum kept swinging): the fit sits at its bound, and the free refit
    # finds no growth beyond the noise.
    t, theta = free_decay_signal(240, zeta=0.0, duration=3.0, noise=math.radians(0.05), rng=2)
    ident = identify_toe(t, theta, inertia=J)
    assert ident.zeta < 1e-3
    assert ident.omega_n == pytest.approx(WN, rel=1e-4)


def _reverse_clip(src: Path, dst: Path) -> None:
    """Re-encode a clip with its frames in the opposite order (timestamps still forwards)."""
    import av

    with av.open(str(src)) as inp:
        stream = inp.streams.video[0]
        rate = stream.average_rate
        frames = [f.to_ndarray(format="gray") for f in inp.decode(stream)]
    options = {"crf": "18", "preset": "ultrafast"}
    size = (frames[0].shape[1], frames[0].shape[0])
    with ClipWriter(dst, rate=float(rate), size=size, options=options) as out:
        for img in reversed(frames):
            out.write(img)


def test_the_sample_clip_reversed_in_time_exits_2(tmp_path):
    clip = tmp_path / "reversed.mp4"
    _reverse_clip(ROOT / "data" / "video" / "toe_vibration_240fps.mp4", clip)
    _refused([str(clip)], tmp_path, "the swing grows")


def test_a_generated_clip_reversed_in_time_exits_2(tmp_path):
    from toeid.video import make_vibration_clip

    forwards = tmp_path / "forwards.mp4"
    make_vibration_clip(forwards, fps=120.0, duration=2.0, hold_s=0.3, noise=1.0, rng=4)
    clip = tmp_path / "reversed.mp4"
    _reverse_clip(forwards, clip)
    _refused([str(clip)], tmp_path, "the swing grows")


def _jittered(fs: float, omega_n: float, jitter: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A held, released decay sampled at frame intervals (1 ± jitter)/fs."""
    rng = np.random.default_rng(seed)
    n = round(5.5 * fs)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(1 - jitter, 1 + jitter, n - 1) / fs)])
    theta = free_decay_angle(
        t,
        omega_n=omega_n,
        zeta=0.01,
        rest_angle=math.radians(2.0),
        release_angle=math.radians(10.0),
        hold_s=0.5,
    )
    return t, theta + rng.normal(0.0, math.radians(0.02), n)


def test_a_frequency_its_alias_fits_as_well_is_refused(tmp_path):
    # 9.6 Hz at 22 fps (0.44 × the rate), evenly sampled: a toe at 12.4 Hz leaves the
    # same samples. The code before this check answered 9.6 Hz with a warning.
    t, theta = _jittered(22.0, WN, 0.0, 1)
    with pytest.raises(IdentificationError, match=r"its alias at 12\.4 Hz fits as well"):
        identify_toe(t, theta, inertia=J)
    csv = _csv(tmp_path / "alias.csv", t, theta)
    line = _refused(["--from-track", str(csv)], tmp_path, "alias at 12.4 Hz")
    assert "film at ≥ 31 fps" in line and "--fps" in line


def test_uneven_frame_times_rule_out_the_alias_and_give_the_frequency():
    t, theta = _jittered(22.0, WN, 0.1, 1)
    ident = identify_toe(t, theta, inertia=J)
    assert ident.omega_n == pytest.approx(WN, rel=1e-3)
    assert any("the uneven frame times rule out its alias" in w for w in ident.warnings)


def test_a_toe_faster_than_half_the_frame_rate_is_refused_when_the_frame_times_show_it():
    # 12.4 Hz at 22 fps with uneven frame times: the fit finds the 9.5 Hz alias, and the
    # true frequency fits better.
    t, theta = _jittered(22.0, 2 * math.pi * 12.4, 0.05, 1)
    with pytest.raises(IdentificationError, match=r"fits better, so the toe rings faster"):
        identify_toe(t, theta, inertia=J)


@pytest.mark.skipif(not CANTILEVER.exists(), reason=f"real clip not present at {CANTILEVER}")
def test_real_cantilever_tracked_in_its_noise_gives_no_wrong_answer(tmp_path):
    # A steel cantilever ringing at 36.7 rad/s (accelerometer), one marker in a roi on
    # its block: the track holds half a cycle above the noise, which gave ωn 3.9 rad/s
    # and ζ 0.54 with exit 0. Now: refused, or (with a tracker that follows the block)
    # the accelerometer's ωn.
    code, err, out = _video(
        [str(CANTILEVER), "--markers", "1", "--roi", "880,330,160,100"], tmp_path
    )
    if code == 0:
        joint = read_toe_file(out).toe_joint
        assert joint.natural_frequency == pytest.approx(36.7, rel=0.01)
    else:
        lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
        assert code == 2 and len(lines) == 1, err
        assert not out.exists()


def test_the_real_cantilever_at_5_samples_a_cycle_is_not_said_to_lose_frames(tmp_path):
    """At 30 fps a 5.8 Hz beam's turning points fall between frames: long half-cycles."""
    if not CANTILEVER.exists():
        pytest.skip(f"the real clip is not here: {CANTILEVER}")
    args = [str(CANTILEVER), "--markers", "0", "--roi", "880,345,100,60", "--inertia", "1e-3"]
    res = runner.invoke(app, ["video", *args, "-o", str(tmp_path / "beam.yaml")])
    assert res.exit_code == 0, res.stderr
    assert "samples per cycle" in res.stdout  # the clip is that coarse
    assert "repeated or missing unseen" not in res.stdout + res.stderr
