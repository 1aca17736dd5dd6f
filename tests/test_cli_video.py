import math

import numpy as np
import pytest
import yaml
from conftest import DATA
from typer.testing import CliRunner

from toeid.params import read_toe_file
from toeid.vibration import free_decay_signal
from toeid_cli.main import app

J = "1.906e-4"
runner = CliRunner()


def _tracker_csv(path, *, fs=120, noise_deg=0.05):
    t, theta = free_decay_signal(fs, noise=math.radians(noise_deg), rng=21)
    lines = ["mass A", "t,θ (deg)"] + [
        f"{a:.6f},{math.degrees(b):.5f}" for a, b in zip(t, theta, strict=True)
    ]
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def _fails(args, tmp_path, message):
    out = tmp_path / "toe.yaml"
    res = runner.invoke(app, ["video", *args, "-o", str(out)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and message in lines[0], res.stderr
    assert "Traceback" not in res.output
    assert not out.exists()
    assert list(tmp_path.glob(".toe.yaml.*")) == []
    return res


def test_from_track_on_a_tracker_csv_writes_a_readable_toe_yaml(tmp_path):
    csv = _tracker_csv(tmp_path / "tracker.csv")
    out, png = tmp_path / "toe.yaml", tmp_path / "fit.png"
    res = runner.invoke(
        app,
        [
            "video",
            "--from-track",
            str(csv),
            "--inertia",
            J,
            "--inertia-sd",
            "1e-5",
            "-o",
            str(out),
            "--plot",
            str(png),
        ],
    )
    assert res.exit_code == 0, res.output
    assert "natural frequency ωn = 60.3" in res.stdout
    assert "log decrement (Eq. 1)" in res.stdout
    toe = read_toe_file(out)
    assert toe.toe_joint.stiffness == pytest.approx(0.6938, rel=2e-3)
    assert toe.toe_joint.damping_ratio == pytest.approx(0.0181, rel=0.03)
    assert toe.toe_joint.inertia_sd == 1e-5
    assert toe.provenance["input"] == "tracker.csv"
    assert len(toe.provenance["input_sha256"]) == 64
    assert toe.provenance["frames"] > 400
    assert toe.provenance["toeid_version"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("inertia", ["0", "-2e-4"])
def test_non_positive_inertia_fails_before_any_work(tmp_path, inertia):
    csv = _tracker_csv(tmp_path / "tracker.csv")
    _fails(["--from-track", str(csv), "--inertia", inertia], tmp_path, "--inertia must be > 0")


def test_missing_video(tmp_path):
    _fails([str(tmp_path / "nope.mp4"), "--inertia", J], tmp_path, "does not exist")


def test_missing_track_file(tmp_path):
    _fails(["--from-track", str(tmp_path / "nope.csv"), "--inertia", J], tmp_path, "not found")


def test_not_a_video(tmp_path):
    fake = tmp_path / "clip.mp4"
    fake.write_text("this is not a video\n" * 50)
    _fails([str(fake), "--inertia", J], tmp_path, "clip.mp4")


def test_zero_frames(tmp_path):
    import av

    empty = tmp_path / "empty.mp4"
    with av.open(str(empty), "w") as container:
        stream = container.add_stream("libx264", rate=30)
        stream.width, stream.height = 64, 48
        stream.pix_fmt = "yuv420p"
    res = _fails([str(empty), "--inertia", J], tmp_path, "empty.mp4")
    assert "frame" in res.stderr


def test_no_oscillation_in_a_track_file(tmp_path):
    rng = np.random.default_rng(1)
    t = np.arange(0, 3, 1 / 120)
    flat = tmp_path / "flat.csv"
    flat.write_text(
        "t,angle_rad\n"
        + "\n".join(f"{a},{0.1 + b}" for a, b in zip(t, rng.normal(0, 1e-3, t.size), strict=True))
    )
    _fails(["--from-track", str(flat), "--inertia", J], tmp_path, "no oscillation")


def test_neither_video_nor_track(tmp_path):
    _fails(["--inertia", J], tmp_path, "missing VIDEO")


def test_bad_roi_and_missing_output_folder(tmp_path):
    csv = _tracker_csv(tmp_path / "tracker.csv")
    _fails(["x.mp4", "--inertia", J, "--roi", "1,2,3"], tmp_path, "--roi expects 4")
    res = runner.invoke(
        app,
        ["video", "--from-track", str(csv), "--inertia", J, "-o", str(tmp_path / "no" / "t.yaml")],
    )
    assert res.exit_code == 2 and "does not exist" in res.stderr


@pytest.fixture(scope="module")
def one_marker_clip(tmp_path_factory):
    from toeid.video import make_vibration_clip

    path = tmp_path_factory.mktemp("clips") / "one.mp4"
    make_vibration_clip(path, fps=60, duration=1.0, occlusions=((1, 0, 10_000),), rng=3)
    return path


def test_one_marker_visible_in_two_marker_mode(tmp_path, one_marker_clip):
    res = _fails([str(one_marker_clip), "--inertia", J], tmp_path, "marker")
    assert "--markers 1" in res.stderr or "--roi" in res.stderr or "--marker" in res.stderr


@pytest.fixture(scope="module")
def generated_clips(tmp_path_factory):
    from toeid.video import make_vibration_clip

    folder = tmp_path_factory.mktemp("clips")
    clips = {}
    for fps in (60, 120, 240):
        path = folder / f"decay_{fps}.mp4"
        truth = make_vibration_clip(path, fps=fps, duration=1.6, noise=4.0, blur=0.3, rng=fps)
        clips[fps] = (path, truth)
    return clips


@pytest.mark.parametrize("fps", [60, 120, 240])
def test_nls_on_generated_clips_recovers_omega_n_and_zeta(tmp_path, generated_clips, fps):
    path, truth = generated_clips[fps]
    out = tmp_path / "toe.yaml"
    res = runner.invoke(app, ["video", str(path), "--inertia", J, "-o", str(out)])
    assert res.exit_code == 0, res.output
    joint = read_toe_file(out).toe_joint
    assert joint.natural_frequency == pytest.approx(truth.omega_n, rel=1e-3)
    assert joint.damping_ratio == pytest.approx(truth.zeta, rel=0.02)
    assert joint.rest_angle == pytest.approx(truth.rest_angle_rad, abs=math.radians(0.1))


def test_track_csv_round_trips_through_from_track(tmp_path, generated_clips):
    path, _ = generated_clips[120]
    track, first, second = tmp_path / "track.csv", tmp_path / "a.yaml", tmp_path / "b.yaml"
    res = runner.invoke(
        app, ["video", str(path), "--inertia", J, "-o", str(first), "--track-csv", str(track)]
    )
    assert res.exit_code == 0, res.output
    res = runner.invoke(
        app, ["video", "--from-track", str(track), "--inertia", J, "-o", str(second)]
    )
    assert res.exit_code == 0, res.output
    a, b = read_toe_file(first).toe_joint, read_toe_file(second).toe_joint
    assert b.natural_frequency == pytest.approx(a.natural_frequency, rel=1e-6)
    assert b.damping_ratio == pytest.approx(a.damping_ratio, rel=1e-4)


SAMPLE = DATA / "video" / "toe_vibration_240fps.mp4"
SAMPLE_TRUTH = DATA / "video" / "toe_vibration_truth.yaml"


@pytest.mark.slow
def test_end_to_end_on_the_shipped_sample_clip(tmp_path):
    truth = yaml.safe_load(SAMPLE_TRUTH.read_text(encoding="utf-8"))["truth"]
    out, png, track = tmp_path / "toe.yaml", tmp_path / "fit.png", tmp_path / "track.csv"
    res = runner.invoke(
        app,
        [
            "video",
            str(SAMPLE),
            "--inertia",
            J,
            "-o",
            str(out),
            "--plot",
            str(png),
            "--track-csv",
            str(track),
        ],
    )
    assert res.exit_code == 0, res.output
    toe = read_toe_file(out)
    joint = toe.toe_joint
    assert joint.natural_frequency == pytest.approx(truth["natural_frequency"], rel=1e-3)
    assert joint.damping_ratio == pytest.approx(truth["damping_ratio"], rel=0.02)
    assert joint.stiffness == pytest.approx(float(J) * truth["natural_frequency"] ** 2, rel=2e-3)
    assert joint.rest_angle == pytest.approx(truth["rest_angle_rad"], abs=math.radians(0.05))
    assert joint.fit["release_detected"]
    assert joint.fit["t_start"] == pytest.approx(truth["release_time_s"], abs=0.02)
    assert joint.damping_model["verdict"] == "viscous"
    assert toe.provenance["input"] == SAMPLE.name
    assert toe.provenance["frames"] == truth["n_frames"]
    assert toe.provenance["time_base"] == "pts"
    assert png.stat().st_size > 10_000 and track.stat().st_size > 10_000


def test_video_options_with_a_track_file_are_refused(tmp_path):
    csv = _tracker_csv(tmp_path / "tracker.csv")
    _fails(
        ["--from-track", str(csv), "--inertia", J, "--fps", "240"],
        tmp_path,
        "--fps apply to a video",
    )


# Issue 9: every bad input is one error line naming the option or file, nothing written.
from refusal import assert_refused  # noqa: E402


def _flat_csv(path, values, fs=240.0):
    t = np.arange(values.size) / fs
    path.write_text(
        "t,angle_rad\n" + "\n".join(f"{a:.6f},{b:.9g}" for a, b in zip(t, values, strict=True))
    )
    return path


def test_header_only_track_file_is_refused(tmp_path):
    csv = tmp_path / "header_only.csv"
    csv.write_text("t,x,y\n")
    args = ["video", "--from-track", str(csv), "--inertia", J, "-o", str(tmp_path / "t.yaml")]
    assert_refused(args, watch=[tmp_path], names=["header_only.csv", "no data rows"])


@pytest.mark.parametrize("cell", ["1e300", "inf", "-1e+20"])
def test_absurd_cells_in_a_track_file_are_refused(tmp_path, cell):
    rows = [f"{i / 120:.5f},{math.cos(i / 3):.5f}" for i in range(100)]
    rows[5] = f"{5 / 120:.5f},{cell}"
    csv = tmp_path / "big.csv"
    csv.write_text("t,θ (deg)\n" + "\n".join(rows) + "\n")
    args = ["video", "--from-track", str(csv), "--inertia", J, "-o", str(tmp_path / "t.yaml")]
    assert_refused(args, watch=[tmp_path], names=["big.csv", "line 7 (data row 6)"])


@pytest.mark.parametrize(
    "extra,names",
    [
        (["--fps", "1e9"], ["--fps", "1e+09"]),
        (["--fps", "nan"], ["--fps"]),
        (["--start", "nan"], ["--start", "nan"]),
        (["--end", "inf"], ["--end", "inf"]),
        (["--pivot", "nan,nan", "--markers", "1"], ["--pivot", "nan"]),
        (["--roi", "nan,0,10,10"], ["--roi"]),
        (["--lever", "nan", "--markers", "1"], ["--lever"]),
        (["--inertia", "1e308"], ["--inertia", "1e+308"]),
        (["--inertia", "inf"], ["--inertia"]),
        (["--inertia-sd", "nan"], ["--inertia-sd"]),
    ],
)
def test_numeric_options_are_checked_finite_and_named_before_any_work(tmp_path, extra, names):
    out = tmp_path / "keep.yaml"
    out.write_text("an earlier result\n")
    args = ["video", str(SAMPLE), "--inertia", J, "-o", str(out), *extra]
    if extra[0] == "--inertia":
        args = ["video", str(SAMPLE), "-o", str(out), *extra]
    res = assert_refused(args, watch=[tmp_path], names=names)
    assert "keep.yaml" not in res.stderr  # the option is blamed, not the output file


def test_plot_equal_to_output_is_refused_before_any_work(tmp_path):
    csv = _tracker_csv(tmp_path / "tracker.csv")
    out = tmp_path / "t.yaml"
    args = ["video", "--from-track", str(csv), "--inertia", J, "-o", str(out), "--plot", str(out)]
    assert_refused(args, watch=[tmp_path], names=["--plot"])


def test_plot_naming_an_existing_folder_names_plot_before_the_fit(tmp_path):
    csv = _tracker_csv(tmp_path / "tracker.csv")
    folder = tmp_path / "figs"
    folder.mkdir()
    args = ["video", "--from-track", str(csv), "--inertia", J, "-o", str(tmp_path / "t.yaml")]
    res = assert_refused([*args, "--plot", str(folder)], watch=[tmp_path], names=["--plot"])
    assert "with -o" not in res.stderr


@pytest.mark.parametrize(
    "kind",
    ["white", "quantised", "flicker"],
)
def test_a_still_record_at_the_noise_level_is_refused(tmp_path, kind):
    # What a still video tracks to: centroid noise, pixel-locked values, or a frame-to-frame
    # flicker of the coding (whose best fit sits at the Nyquist limit).
    rng = np.random.default_rng(4)
    n = 720
    values = {
        "white": 0.05 + rng.normal(0, 1e-4, n),
        "quantised": 0.05 + np.round(rng.normal(0, 1e-4, n) / 4e-5) * 4e-5,
        "flicker": 0.05 + 3e-5 * (-1.0) ** np.arange(n) + rng.normal(0, 1e-5, n),
    }[kind]
    csv = _flat_csv(tmp_path / "still.csv", values)
    args = ["video", "--from-track", str(csv), "--inertia", J, "-o", str(tmp_path / "t.yaml")]
    res = assert_refused(args, watch=[tmp_path], names=["no oscillation"])
    if kind == "flicker":
        assert "Nyquist" in res.stderr
