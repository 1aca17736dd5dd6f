from conftest import DATA
from typer.testing import CliRunner

from toeid_cli.main import app


def test_an_output_in_a_missing_folder_is_a_one_line_error(tmp_path):
    out = tmp_path / "missing" / "transmission.yaml"
    logs = [str(p) for p in sorted((DATA / "bench").glob("knee_trial*.csv"))]
    res = CliRunner().invoke(
        app, ["bench-fit", *logs, "--ki", "5.9", "--joint", "knee", "-o", str(out)]
    )
    assert res.exit_code == 2
    assert "cannot write here" in res.output and "Traceback" not in res.output
    assert not out.parent.exists()
