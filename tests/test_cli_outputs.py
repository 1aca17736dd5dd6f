from conftest import DATA
from typer.testing import CliRunner

from toeid_cli.main import app


def test_an_output_in_a_missing_folder_fails_before_any_work(tmp_path):
    out = tmp_path / "missing" / "transmission.yaml"
    logs = [str(p) for p in sorted((DATA / "bench").glob("knee_trial*.csv"))]
    res = CliRunner().invoke(
        app, ["bench-fit", *logs, "--ki", "5.9", "--joint", "knee", "-o", str(out)]
    )
    assert res.exit_code == 2
    assert "folder" in res.output and "does not exist; create it" in res.output
    assert not out.parent.exists()


def test_an_unwritable_output_folder_is_a_one_line_error(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    res = CliRunner().invoke(app, ["gait", "-o", str(blocker / "run")])
    assert res.exit_code == 2
    assert "cannot write here" in res.output and "Traceback" not in res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]
