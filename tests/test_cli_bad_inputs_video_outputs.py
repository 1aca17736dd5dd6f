"""What ``toeid video`` and ``toeid bench-fit`` may replace, and option combinations refused early.

``toeid video`` replaces its outputs whole, so an existing file is replaced only when
it is of the kind written there (a toe.yaml, a toeid track table, a PNG) or with
``--force``, as ``toeid export`` does. ``toeid bench-fit`` merges its joint into ``-o``,
so a file that is not a transmission file is never replaced, with or without
``--force`` (which is about unidentifiable fits). Each refusal comes before any work:
the tracker, the track reader or the log reader never runs.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA
from export_files import write_toe, write_transmission
from refusal import assert_refused
from typer.testing import CliRunner

from toeid.bench import make_bench_trial
from toeid.params import read_toe_file, read_transmission_file
from toeid.vibration import free_decay_signal
from toeid_cli.main import app

J = "1.906e-4"
SAMPLE = DATA / "video" / "toe_vibration_240fps.mp4"
NOTES = "my own notes\n"


def _track(path: Path) -> Path:
    t, theta = free_decay_signal(120, noise=math.radians(0.05), rng=21)
    rows = [f"{a:.6f},{math.degrees(b):.5f}" for a, b in zip(t, theta, strict=True)]
    path.write_text("\n".join(["t,θ (deg)", *rows]) + "\n", encoding="utf-8")
    return path


def _log(path: Path) -> Path:
    t = np.arange(2500, dtype=np.float64) * 2e-3
    s = make_bench_trial(t, inertia=0.787, viscous=5.375, coulomb=2.852, noise=0.05)
    rows = [f"{a:.6f},{b:.8f},{c:.6f}" for a, b, c in zip(s.t, s.angle, s.current, strict=True)]
    path.write_text("\n".join(["time,angle,current", *rows]) + "\n", encoding="utf-8")
    return path


@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Reading a clip, a track file or a bench log fails the test: a refusal comes first."""

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("the run started before the refusal")

    monkeypatch.setattr("toeid.vibration.trackcsv.read_track_csv", never)
    monkeypatch.setattr("toeid.video.track.track_video", never)
    monkeypatch.setattr("toeid.bench.run.read_bench_log", never)


def _video(tmp_path: Path) -> list[str]:
    return ["video", "--from-track", str(_track(tmp_path / "track.csv")), "--inertia", J]


# -- toeid video: -o, --track-csv and --plot replace only their own kind -----------------


def test_video_refuses_to_replace_a_file_that_is_no_toe_yaml(tmp_path: Path, no_work: None) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_text(NOTES, encoding="utf-8")
    args = [*_video(tmp_path), "-o", str(notes)]
    names = ("-o", "notes.txt", "toeid did not write", "schema: toeid/toe/1", "--force")
    assert_refused(args, watch=[tmp_path], names=names)


def test_video_force_replaces_it_and_then_a_toe_yaml_is_replaced_freely(tmp_path: Path) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_text(NOTES, encoding="utf-8")
    args = [*_video(tmp_path), "-o", str(notes)]
    first = CliRunner().invoke(app, [*args, "--force"])
    assert first.exit_code == 0, first.stderr
    stiffness = read_toe_file(notes).toe_joint.stiffness
    assert stiffness == pytest.approx(0.6938, rel=2e-3)
    again = CliRunner().invoke(app, args)
    assert again.exit_code == 0, again.stderr
    assert read_toe_file(notes).toe_joint.stiffness == stiffness


def test_video_replaces_a_toe_yaml_it_did_not_write_itself(tmp_path: Path) -> None:
    old = write_toe(tmp_path, name="toe.yaml")  # a hand-written toe file is a toe file
    result = CliRunner().invoke(app, [*_video(tmp_path), "-o", str(old)])
    assert result.exit_code == 0, result.stderr
    assert read_toe_file(old).provenance["input"] == "track.csv"


def test_video_refuses_to_replace_a_csv_that_is_no_toeid_track(
    tmp_path: Path, no_work: None
) -> None:
    data = tmp_path / "data.csv"
    data.write_text("t,x\n0,1\n", encoding="utf-8")
    args = ["video", str(SAMPLE), "--inertia", J, "-o", str(tmp_path / "toe.yaml")]
    names = ("--track-csv", "data.csv", "frame,t_s,", "--force")
    assert_refused([*args, "--track-csv", str(data)], watch=[tmp_path], names=names)


def test_video_refuses_to_replace_a_file_that_is_no_png_with_its_figure(
    tmp_path: Path, no_work: None
) -> None:
    notes = tmp_path / "fit.png"
    notes.write_text(NOTES, encoding="utf-8")
    args = [*_video(tmp_path), "-o", str(tmp_path / "toe.yaml"), "--plot", str(notes)]
    assert_refused(args, watch=[tmp_path], names=("--plot", "fit.png", "not a PNG", "--force"))


def test_video_replaces_a_png_with_its_figure(tmp_path: Path) -> None:
    png = tmp_path / "fit.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + b"an earlier figure")
    args = [*_video(tmp_path), "-o", str(tmp_path / "toe.yaml"), "--plot", str(png)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.stderr
    assert png.stat().st_size > 10_000


def test_video_track_csv_with_a_track_file_is_refused_before_reading_it(
    tmp_path: Path, no_work: None
) -> None:
    args = [*_video(tmp_path), "-o", str(tmp_path / "toe.yaml")]
    args += ["--track-csv", str(tmp_path / "again.csv")]
    assert_refused(args, watch=[tmp_path], names=("--track-csv applies to a video", "--from-track"))


@pytest.mark.parametrize("markers", ["3", "-1"])
def test_video_markers_out_of_range_names_the_flag_before_decoding(
    tmp_path: Path, no_work: None, markers: str
) -> None:
    args = ["video", str(SAMPLE), "--inertia", J, "-o", str(tmp_path / "toe.yaml")]
    names = (f"--markers must be 1 or 2, got {markers} (or 0: markerless)",)
    assert_refused([*args, "--markers", markers], watch=[tmp_path], names=names)


def test_video_given_both_a_clip_and_a_track_file_is_refused(tmp_path: Path, no_work: None) -> None:
    args = [*_video(tmp_path), str(SAMPLE), "-o", str(tmp_path / "toe.yaml")]
    assert_refused(args, watch=[tmp_path], names=("give either VIDEO or --from-track, not both",))


# -- toeid bench-fit: -o is merged into, so only a transmission file is ------------------


def _bench(tmp_path: Path, out: Path, *extra: str) -> list[str]:
    log = _log(tmp_path / "log.csv")
    return ["bench-fit", str(log), "--ki", "5.9", "--no-sensitivity", "-o", str(out), *extra]


@pytest.mark.parametrize("extra", [(), ("--force",)])
def test_bench_fit_never_merges_into_a_file_that_is_no_transmission_file(
    tmp_path: Path, no_work: None, extra: tuple[str, ...]
) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_text(NOTES, encoding="utf-8")
    names = ("-o", "notes.txt", "is not a transmission file", "not merging", "another name")
    assert_refused(_bench(tmp_path, notes, *extra), watch=[tmp_path], names=names)


def test_bench_fit_refuses_a_broken_transmission_file_before_reading_the_logs(
    tmp_path: Path, no_work: None
) -> None:
    broken = tmp_path / "t.yaml"
    broken.write_text("schema: toeid/transmission/1\njoints: 3\n", encoding="utf-8")
    names = ("t.yaml:joints", "not merging")
    assert_refused(_bench(tmp_path, broken), watch=[tmp_path], names=names)


def test_bench_fit_merges_into_a_transmission_file_it_did_not_write_itself(
    tmp_path: Path,
) -> None:
    given = write_transmission(tmp_path, name="t.yaml")
    result = CliRunner().invoke(app, _bench(tmp_path, given, "--joint", "hip"))
    assert result.exit_code == 0, result.stderr
    assert sorted(read_transmission_file(given).joints) == ["ankle_pitch", "hip", "knee"]
