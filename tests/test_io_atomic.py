"""Output paths and whole-folder outputs (toeid.io.atomic)."""

from pathlib import Path

import pytest

from toeid.errors import OutputError, ParameterError
from toeid.io import OUTPUT_MARKER, atomic_output_dir, check_inputs_outside, check_output_paths


def _run(dest: Path, files: dict[str, str]) -> None:
    with atomic_output_dir(dest) as tmp:
        for name, text in files.items():
            (tmp / name).write_text(text)


def test_output_folder_is_replaced_whole_so_stale_files_vanish(tmp_path):
    out = tmp_path / "run"
    _run(out, {"sweep.csv": "old", "phases.csv": "old", "summary.yaml": "old"})
    _run(out, {"summary.yaml": "new"})
    assert sorted(p.name for p in out.iterdir()) == [OUTPUT_MARKER, "summary.yaml"]
    assert (out / "summary.yaml").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # nothing left aside


def test_failed_run_leaves_the_old_folder_exactly_as_it_was(tmp_path):
    out = tmp_path / "run"
    _run(out, {"a.csv": "old"})
    with pytest.raises(RuntimeError), atomic_output_dir(out) as tmp:
        (tmp / "a.csv").write_text("half")
        raise RuntimeError("boom")
    assert (out / "a.csv").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_folder_of_other_files_is_never_replaced(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    with pytest.raises(OutputError, match="toeid did not write"):
        _run(mine, {"a.csv": "x"})
    assert (mine / "notes.txt").read_text() == "keep"
    empty = tmp_path / "empty"
    empty.mkdir()
    _run(empty, {"a.csv": "x"})
    assert (empty / "a.csv").is_file()


@pytest.mark.parametrize(
    ("outputs", "folders", "needle"),
    [
        ({"-o": "t.yaml", "--plot": "t.yaml"}, (), "-o and --plot both name"),
        ({"-o": "t.yaml", "--plot": "./sub/../t.yaml"}, (), "both name"),
        ({"-o": "plots/t.yaml", "--plot": "plots"}, ("--plot",), "lies inside --plot"),
        ({"-o": "adir"}, (), "-o adir is a folder, not a file"),
        ({"--plot": "afile"}, ("--plot",), "--plot afile is a file, not a folder"),
        ({"-o": "missing/t.yaml"}, (), "does not exist"),
    ],
)
def test_output_paths_are_checked_before_any_work(tmp_path, outputs, folders, needle):
    (tmp_path / "adir").mkdir()
    (tmp_path / "sub").mkdir()
    (tmp_path / "plots").mkdir()
    (tmp_path / "afile").write_text("x")
    paths = {k: tmp_path / v for k, v in outputs.items()}
    with pytest.raises(ParameterError) as info:
        check_output_paths(paths, [], folders=folders, files=("-o",))
    assert needle in str(info.value).replace(str(tmp_path) + "/", "")


def test_an_input_inside_the_output_folder_is_refused(tmp_path):
    out = tmp_path / "gait"
    _run(out, {"joints.csv": "t_s\n0\n"})
    with pytest.raises(ParameterError, match="holds the input"):
        check_inputs_outside(out, [tmp_path / "x.yaml", out / "joints.csv"], option="-o")
    with pytest.raises(ParameterError, match="holds the input"):
        check_output_paths({"-o": out}, [out / "joints.csv"], folders=("-o",))
    check_inputs_outside(out, [tmp_path / "gait2" / "joints.csv", None])
    check_output_paths({"-o": out, "--x": tmp_path / "t.yaml"}, [], folders=("-o",))


@pytest.mark.parametrize("folders", [(), ("-o",)])
def test_a_dash_is_refused_as_an_output_not_written_as_a_file_named_dash(
    tmp_path, monkeypatch, folders
):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ParameterError, match="not the standard output") as info:
        check_output_paths({"-o": Path("-")}, [], folders=folders)
    assert info.value.key == "-o"
    assert not (tmp_path / "-").exists()


def test_bench_fit_and_video_refuse_a_dash_before_any_work(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from toeid_cli.main import app

    monkeypatch.chdir(tmp_path)
    data = Path(__file__).resolve().parents[1] / "data"
    logs = [str(p) for p in sorted((data / "bench").glob("knee_trial*.csv"))]
    run = CliRunner().invoke(app, ["bench-fit", *logs, "--ki", "5.904", "-o", "-"])
    assert run.exit_code == 2 and "not the standard output" in run.output
    clip = next((data / "video").glob("*.mp4"))
    run = CliRunner().invoke(app, ["video", str(clip), "--inertia", "1.9e-4", "-o", "-"])
    assert run.exit_code == 2 and "not the standard output" in run.output
    assert list(tmp_path.iterdir()) == []


def test_two_outputs_named_dash_are_refused_as_dashes_first():
    with pytest.raises(ParameterError, match="not the standard output"):
        check_output_paths({"-o": Path("-"), "--plot": Path("-")}, [])
