"""``run_bench_fit`` + ``write_bench_fit`` from Python do what ``toeid bench-fit`` does."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from conftest import DATA
from typer.testing import CliRunner

from toeid.bench.run import BenchFitOptions, run_bench_fit, write_bench_fit
from toeid.bench.writer import check_merge_target
from toeid.errors import ParameterError
from toeid.params import read_transmission_file
from toeid_cli.main import app

BENCH = DATA / "bench"
TRUTH = yaml.safe_load((BENCH / "truth.yaml").read_text())["joints"]


def _without_write_times(path: Path) -> dict[str, object]:
    body = yaml.safe_load(path.read_text(encoding="utf-8"))
    for entry in body["provenance"]["joints"].values():
        assert entry.pop("written")  # the one field that differs: when each was written
    return body


@pytest.mark.slow
def test_the_knee_fitted_from_python_writes_the_file_and_plots_the_command_writes(
    tmp_path: Path,
) -> None:
    logs = tuple(sorted(BENCH.glob("knee_trial*.csv")))
    ki = TRUTH["knee"]["torque_constant"]
    options = BenchFitOptions(logs=logs, ki=ki, joint="knee")
    report = run_bench_fit(options)
    py, cli = tmp_path / "py.yaml", tmp_path / "cli.yaml"
    written = write_bench_fit(report, py, plot=tmp_path / "py")
    assert [p.name for p in written] == ["py.yaml", "knee_current.png", "knee_parameters.png"]
    args = ["bench-fit", *map(str, logs), "--ki", str(ki), "--joint", "knee", "-o", str(cli)]
    result = CliRunner().invoke(app, [*args, "--plot", str(tmp_path / "cli")])
    assert result.exit_code == 0, result.stderr
    assert _without_write_times(py) == _without_write_times(cli)
    for png in ("knee_current.png", "knee_parameters.png"):
        assert (tmp_path / "py" / png).read_bytes() == (tmp_path / "cli" / png).read_bytes()
    assert result.stdout.startswith(report.summary())
    # and the file holds the logs' known answer
    entry = read_transmission_file(py).joints["knee"]
    for name in ("inertia", "viscous", "coulomb"):
        assert getattr(entry, name) == pytest.approx(TRUTH["knee"][name], rel=0.02)
    assert [t.name for t in report.trials] == [p.stem for p in logs]


def test_bench_fit_options_refuse_a_bad_joint_name_and_no_logs() -> None:
    with pytest.raises(ParameterError, match="joint name 'left knee' is not an identifier"):
        BenchFitOptions(logs=(Path("a.csv"),), ki=1.0, joint="left knee")
    with pytest.raises(ParameterError, match="logs= is empty") as err:
        BenchFitOptions(logs=(), ki=1.0)
    assert err.value.key == "logs"


@pytest.mark.parametrize("ki", ["0", "-5.9", "nan", "inf"])
def test_a_bad_ki_is_refused_before_any_log_is_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, ki: str
) -> None:
    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("a log was read")

    monkeypatch.setattr("toeid.bench.run.read_bench_log", never)
    with pytest.raises(ParameterError, match="ki must be a positive number") as err:
        BenchFitOptions(logs=(Path("a.csv"),), ki=float(ki))
    assert err.value.key == "ki"
    log = sorted((DATA / "bench").glob("knee_trial*.csv"))[0]
    out = tmp_path / "t.yaml"
    res = CliRunner().invoke(app, ["bench-fit", str(log), "--ki", ki, "-o", str(out)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "--ki" in lines[0], res.stderr
    assert not out.exists()


def test_check_merge_target_refuses_a_users_file_and_a_broken_one(tmp_path: Path) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="is not a transmission file") as err:
        check_merge_target(notes)
    assert err.value.key == "output"
    broken = tmp_path / "t.yaml"
    broken.write_text("schema: toeid/transmission/1\njoints: 3\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="not merging into it"):
        check_merge_target(broken)
    check_merge_target(tmp_path / "new.yaml")  # a new file is fine
