"""Checkpoints and ``--resume``: an interrupted sweep resumes to the uninterrupted table."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from test_sweep_design import write_design
from typer.testing import CliRunner

from toeid.io import OUTPUT_MARKER
from toeid.parallel import EngineOptions
from toeid.sweep import read_design, run_sweep, write_sweep
from toeid.sweep.checkpoint import Checkpoint, checkpoint_folder, checkpointed_points
from toeid_cli.main import app

AXES = {"stiffness": "0.7,3", "damping": "0.0004,0.004"}


class Stop(KeyboardInterrupt):
    """What Ctrl-C raises, at a chosen moment."""


def _interrupt_after(n):
    def progress(p):
        if p.done >= n:
            raise Stop

    return progress


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    folder = tmp_path_factory.mktemp("whole")
    design = read_design(write_design(folder, AXES))
    return run_sweep(design, folder / "out", engine=EngineOptions(workers=1, batch=1))


def test_a_resumed_sweep_equals_an_uninterrupted_one_without_recomputing(tmp_path, uninterrupted):
    design = read_design(write_design(tmp_path, AXES))
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            design, out, engine=EngineOptions(workers=1, batch=1), progress=_interrupt_after(2)
        )
    # Only the checkpoints, beside the output folder: one file per finished task; the
    # output folder itself does not exist.
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("out")) == ["out.partial"]
    tasks = sorted((tmp_path / "out.partial").glob("task-*.json"))
    assert len(tasks) == 2
    kept = {p.name: p.read_bytes() for p in tasks}

    seen = []
    run = run_sweep(
        design,
        out,
        engine=EngineOptions(workers=1, batch=1),
        resume=True,
        progress=lambda p: seen.append(p.done),
    )
    assert (run.resumed, run.computed) == (2, 2)
    assert seen == [1, 2]  # two points ran, the two checkpointed ones did not
    assert {p.name: p.read_bytes() for p in tasks} == kept  # untouched
    pd.testing.assert_frame_equal(run.to_frame(), uninterrupted.to_frame(), check_exact=True)
    write_sweep(out, run, plots=False)
    assert not (tmp_path / "out.partial").exists()
    table = pd.read_parquet(out / "points.parquet")
    pd.testing.assert_frame_equal(table, uninterrupted.to_frame(), check_exact=True)


def test_an_interrupt_before_any_task_finished_leaves_no_folder(tmp_path):
    out = tmp_path / "new" / "deeper" / "out"
    checkpoint = Checkpoint(out, "key", resume=False)
    assert (tmp_path / "new" / "deeper" / "out.partial" / "manifest.json").is_file()
    assert not out.exists()  # checkpoints never create the output folder
    checkpoint.abandon()  # what run_sweep does on an interrupt
    assert not any(tmp_path.iterdir())  # the folders it made are gone too
    # A folder the user had is kept, only the empty checkpoints go.
    out.mkdir(parents=True)
    Checkpoint(out, "key", resume=False).abandon()
    assert out.is_dir() and not any(out.iterdir()) and sorted(out.parent.iterdir()) == [out]


def test_an_interrupted_rerun_leaves_the_previous_outputs_as_they_were(tmp_path, uninterrupted):
    design = read_design(write_design(tmp_path, AXES))
    out = tmp_path / "out"
    write_sweep(out, uninterrupted, plots=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            design, out, engine=EngineOptions(workers=1, batch=1), progress=_interrupt_after(1)
        )
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert checkpointed_points(out) == 1
    assert [p.name for p in checkpoint_folder(out).glob("task-*.json")] == ["task-00000000-1.json"]


def test_a_resume_after_the_inputs_changed_is_refused(tmp_path):
    design = read_design(write_design(tmp_path, AXES))
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            design, out, engine=EngineOptions(workers=1, batch=1), progress=_interrupt_after(1)
        )
    toe = tmp_path / "toe.yaml"
    toe.write_text(toe.read_text(encoding="utf-8").replace("0.0004", "0.0005"), encoding="utf-8")
    res = CliRunner().invoke(
        app, ["sweep", str(tmp_path / "design.yaml"), "-o", str(out), "--resume", "--workers", "1"]
    )
    assert res.exit_code == 2
    assert "another design or other input files" in res.stderr
    manifest = json.loads((tmp_path / "out.partial" / "manifest.json").read_text(encoding="utf-8"))
    assert len(manifest["fingerprint"]) == 64


def test_the_cli_resumes_and_writes_every_output(tmp_path, uninterrupted):
    design = read_design(write_design(tmp_path, AXES))
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            design, out, engine=EngineOptions(workers=1, batch=1), progress=_interrupt_after(1)
        )
    res = CliRunner().invoke(
        app, ["sweep", str(tmp_path / "design.yaml"), "-o", str(out), "--resume", "--workers", "1"]
    )
    assert res.exit_code == 0, res.output
    assert "3 computed, 1 resumed" in res.stdout
    names = sorted(p.name for p in out.iterdir() if p.name != OUTPUT_MARKER)
    assert names == [
        "energy_kc.png",
        "energy_vs_damping.png",
        "energy_vs_stiffness.png",
        "pareto.png",
        "points.parquet",
        "summary.yaml",
    ]
    table = pd.read_parquet(out / "points.parquet")
    pd.testing.assert_frame_equal(table, uninterrupted.to_frame(), check_exact=True)
    assert not (tmp_path / "out.partial").exists()


@pytest.mark.parametrize("command", ["sweep", "optimize"])
def test_an_output_folder_of_the_users_own_files_is_refused_before_any_point(tmp_path, command):
    write_design(tmp_path, AXES)
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me", encoding="utf-8")
    res = CliRunner().invoke(
        app, [command, str(tmp_path / "design.yaml"), "-o", str(out), "--workers", "1"]
    )
    assert res.exit_code == 2, res.output
    assert res.stderr.startswith("error: -o "), res.stderr
    assert (out / "notes.txt").read_text(encoding="utf-8") == "keep me"
    assert not checkpoint_folder(out).exists()  # refused before the first point
