"""``run_identification`` + ``write_identification`` from Python do what ``toeid video`` does."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from toeid.errors import ParameterError
from toeid.params import read_toe_file
from toeid.vibration import free_decay_signal
from toeid.video import ClipTruth, make_vibration_clip
from toeid.video.options import IdentifyOptions
from toeid.video.run import run_identification, write_identification
from toeid_cli.main import app

J = 1.906e-4


@pytest.fixture(scope="module")
def clip(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, ClipTruth]:
    path = tmp_path_factory.mktemp("clip") / "decay.mp4"
    truth = make_vibration_clip(path, fps=120, duration=1.6, noise=2.0, rng=120)
    return path, truth


def _outputs(folder: Path) -> dict[str, Path]:
    folder.mkdir()
    return {"output": folder / "toe.yaml", "track_csv": folder / "t.csv", "plot": folder / "f.png"}


def test_a_clip_identified_from_python_writes_the_files_the_command_writes(
    tmp_path: Path, clip: tuple[Path, ClipTruth]
) -> None:
    path, truth = clip
    py, cli = _outputs(tmp_path / "py"), _outputs(tmp_path / "cli")
    report = run_identification(IdentifyOptions(inertia=J, video=path))
    written = write_identification(report, py["output"], track_csv=py["track_csv"], plot=py["plot"])
    assert written == [py["output"], py["track_csv"], py["plot"]]
    args = ["video", str(path), "--inertia", str(J), "-o", str(cli["output"])]
    args += ["--track-csv", str(cli["track_csv"]), "--plot", str(cli["plot"])]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.stderr
    for key in py:
        assert py[key].read_bytes() == cli[key].read_bytes(), key
    assert result.stdout.startswith(report.summary())
    # and they hold the clip's known answer
    omega_n, zeta = truth.omega_n, truth.zeta
    assert report.identification.omega_n == pytest.approx(omega_n, rel=2e-3)
    assert report.identification.zeta == pytest.approx(zeta, rel=0.05)
    assert report.identification.stiffness == pytest.approx(J * omega_n**2, rel=4e-3)
    assert read_toe_file(py["output"]).provenance["frames"] == report.track.t.size


def _track_file(path: Path) -> Path:
    """A tracker's export of a free decay: time and angle in degrees."""
    t, theta = free_decay_signal(120, noise=math.radians(0.05), rng=21)
    rows = [f"{a:.6f},{math.degrees(b):.5f}" for a, b in zip(t, theta, strict=True)]
    path.write_text("\n".join(["t,θ (deg)", *rows]), encoding="utf-8")
    return path


def test_a_track_file_identified_from_python_matches_the_command(tmp_path: Path) -> None:
    csv = _track_file(tmp_path / "tracker.csv")
    options = IdentifyOptions(inertia=J, from_track=csv, inertia_sd=1e-5)
    write_identification(run_identification(options), tmp_path / "py.yaml")
    args = ["video", "--from-track", str(csv), "--inertia", str(J), "--inertia-sd", "1e-5"]
    result = CliRunner().invoke(app, [*args, "-o", str(tmp_path / "cli.yaml")])
    assert result.exit_code == 0, result.stderr
    assert (tmp_path / "py.yaml").read_bytes() == (tmp_path / "cli.yaml").read_bytes()


@pytest.mark.parametrize(
    ("kwargs", "key", "message"),
    [
        ({"video": Path("c.mp4"), "markers": 3}, "markers", "markers must be 1 or 2, got 3"),
        ({}, None, "missing video="),
        ({"video": Path("c.mp4"), "from_track": Path("t.csv")}, None, "give either video="),
        ({"from_track": Path("t.csv"), "fps": 240.0}, None, "fps= apply to a video"),
        (
            {"from_track": Path("t.csv"), "roi": (0, 0, 9, 9), "marker": "dark"},
            None,
            "roi=, marker= apply to a video",
        ),
        ({"video": Path("c.mp4"), "inertia": 0.0}, "inertia", "inertia must be > 0"),
        ({"video": Path("c.mp4"), "fps": -1.0}, "fps", "fps must be a capture rate"),
        # a time-lapse rate (a typed 1e-6 for 1e6): every time 10⁶ × too long, ωn "0.0000"
        ({"video": Path("c.mp4"), "fps": 1e-6}, "fps", r"in \[1, 1e\+06\] frames/s, got 1e-06"),
    ],
)
def test_identify_options_refuse_bad_combinations_by_keyword(
    kwargs: dict[str, object], key: str | None, message: str
) -> None:
    with pytest.raises(ParameterError, match=message) as err:
        IdentifyOptions(**{"inertia": J, **kwargs})  # type: ignore[arg-type]
    assert err.value.key == key


def test_write_identification_refuses_a_users_file_unless_forced(tmp_path: Path) -> None:
    csv = _track_file(tmp_path / "tracker.csv")
    report = run_identification(IdentifyOptions(inertia=J, from_track=csv))
    mine = tmp_path / "notes.txt"
    mine.write_text("notes\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="force=True") as err:
        write_identification(report, mine)
    assert err.value.key == "output" and mine.read_text(encoding="utf-8") == "notes\n"
    with pytest.raises(ParameterError, match="track_csv= applies to a video"):
        write_identification(report, tmp_path / "toe.yaml", track_csv=tmp_path / "t.csv")
    assert not (tmp_path / "toe.yaml").exists()
    write_identification(report, mine, force=True)
    assert read_toe_file(mine).toe_joint.inertia == J


def test_identifying_a_clip_leaves_no_reference_cycles(
    tmp_path: Path, clip: tuple[Path, ClipTruth]
) -> None:
    """``toeid video`` runs with the collector off: its work must leave no cyclic garbage.

    (Garbage in cycles would then stay until the process ends, a clip's worth of it
    for a long clip.) In a fresh interpreter, as the command runs: this one's other
    tests leave threads and caches behind. The figure is left out: matplotlib's one
    figure holds cycles.
    """
    path, _ = clip
    code = (
        "import gc, sys\n"
        "from toeid.video.options import IdentifyOptions\n"
        "from toeid.video.run import run_identification, write_identification\n"
        f"options = IdentifyOptions(inertia={J!r}, video={str(path)!r})\n"
        f"outputs = dict(output={str(tmp_path / 'toe.yaml')!r}, "
        f"track_csv={str(tmp_path / 't.csv')!r}, force=True)\n"
        "write_identification(run_identification(options), **outputs)  # all it uses loaded\n"
        "gc.collect()\n"
        "gc.disable()\n"
        "write_identification(run_identification(options), **outputs)\n"
        "print(gc.collect())\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["0"]


@pytest.mark.parametrize("name", ["fig.jpg", "fig"])
def test_a_plot_not_named_png_is_refused_before_any_work(tmp_path, name):
    from toeid.errors import ParameterError
    from toeid.video.options import IdentifyOptions
    from toeid.video.run import check_identification_outputs

    options = IdentifyOptions(inertia=1.906e-4, video=tmp_path / "clip.mp4")
    with pytest.raises(ParameterError, match=r"the figure is a PNG; name it 'fig.png'"):
        check_identification_outputs(options, tmp_path / "toe.yaml", plot=tmp_path / name)
