"""``toeid bench-fit`` end to end: shipped data, merging joints, bad input leaves nothing."""

import numpy as np
import pytest
import yaml
from conftest import DATA
from typer.testing import CliRunner

from toeid.bench import make_bench_trial
from toeid.io import OUTPUT_MARKER
from toeid.params import read_transmission_file
from toeid_cli.main import app

BENCH = DATA / "bench"
TRUTH = yaml.safe_load((BENCH / "truth.yaml").read_text())["joints"]


def _run(*args):
    return CliRunner().invoke(app, ["bench-fit", *map(str, args)])


def _log(path, n=3000, **over):
    t = 2e-3 * np.arange(n)
    s = make_bench_trial(t, inertia=0.787, viscous=5.375, coulomb=2.852, noise=0.05)
    cols = {"time": s.t, "angle": s.angle, "current": s.current, **over}
    lines = [",".join(cols)]
    lines += [",".join(str(cols[c][k]) for c in cols) for k in range(t.size)]
    path.write_text("\n".join(lines))
    return path


@pytest.mark.slow
def test_shipped_knee_and_ankle_logs_fit_and_merge_into_one_file(tmp_path):
    out = tmp_path / "transmission.yaml"
    for joint in ("knee", "ankle_pitch"):
        logs = sorted(BENCH.glob(f"{joint}_trial*.csv"))
        ki = TRUTH[joint]["torque_constant"]
        result = _run(*logs, "--ki", ki, "--joint", joint, "-o", out, "--plot", tmp_path / "p")
        assert result.exit_code == 0, result.output
        assert "Across trials (n = 5; sd with n − 1)" in result.output
        assert "Headline (pooled fit over all trials)" in result.output
    file = read_transmission_file(out)
    assert set(file.joints) == {"knee", "ankle_pitch"}  # the second run kept the first joint
    for joint, entry in file.joints.items():
        truth = TRUTH[joint]
        assert entry.torque_constant == truth["torque_constant"]
        assert entry.inertia == pytest.approx(truth["inertia"], rel=0.02)
        assert entry.viscous == pytest.approx(truth["viscous"], rel=0.02)
        assert entry.coulomb == pytest.approx(truth["coulomb"], rel=0.02)
        assert len(entry.trials) == 5 and entry.spread["n_trials"] == 5
        assert entry.fit["headline"] == "pooled"
    prov = file.provenance["joints"]["knee"]
    assert len(prov["files"]) == 5 and len(prov["files"][0]["sha256"]) == 64
    # The plot folder is written whole: the second run's plots replace the first run's.
    assert {p.name for p in (tmp_path / "p").iterdir()} == {
        OUTPUT_MARKER,
        "ankle_pitch_current.png",
        "ankle_pitch_parameters.png",
    }


def test_rerunning_a_joint_replaces_only_that_entry(tmp_path):
    out = tmp_path / "t.yaml"
    log = _log(tmp_path / "a.csv")
    assert _run(log, "--ki", 2.0, "--joint", "knee", "-o", out, "--no-sensitivity").exit_code == 0
    assert _run(log, "--ki", 3.0, "--joint", "hip", "-o", out, "--no-sensitivity").exit_code == 0
    before = read_transmission_file(out).joints["hip"]
    result = _run(log, "--ki", 4.0, "--joint", "knee", "-o", out, "--no-sensitivity")
    assert result.exit_code == 0, result.output
    joints = read_transmission_file(out).joints
    assert joints["knee"].torque_constant == 4.0
    assert joints["hip"] == before


def test_raw_current_is_labelled_in_the_output(tmp_path):
    out = tmp_path / "t.yaml"
    log = _log(tmp_path / "a.csv")
    result = _run(log, "--ki", 0.01, "--current-unit", "raw", "-o", out, "--no-sensitivity")
    assert result.exit_code == 0, result.output
    assert "raw driver units" in result.output
    entry = read_transmission_file(out).joints["joint"]
    assert entry.units.current == "raw" and entry.units.torque_constant == "N·m/raw"


def _bad_logs(tmp_path):
    t = np.arange(0, 6, 2e-3)
    good = _log(tmp_path / "good.csv")
    text = good.read_text().splitlines()
    backwards = [*text[:100], text[102], text[101], *text[103:]]
    word = [*text[:50], "0.1,abc,1.0", *text[51:]]
    (tmp_path / "back.csv").write_text("\n".join(backwards))
    (tmp_path / "word.csv").write_text("\n".join(word))
    (tmp_path / "one.csv").write_text("\n".join(text[:2]))
    return {
        "missing column": (tmp_path / "nocur.csv", "no current column found"),
        "text in a number column": (tmp_path / "word.csv", "'abc' is not a number"),
        "time going backwards": (
            tmp_path / "back.csv",
            "time goes backwards at data row 100 (line 102)",
        ),
        "a single sample": (tmp_path / "one.csv", "has 1 sample"),
        "no motion": (_log(tmp_path / "still.csv", angle=0 * t), "no motion"),
        "all-zero current": (_log(tmp_path / "zero.csv", current=0 * t), "zero everywhere"),
    }


def test_bad_input_gives_one_line_nonzero_exit_and_writes_nothing(tmp_path):
    t = np.arange(0, 6, 2e-3)
    _log(tmp_path / "nocur.csv", current=0 * t)
    text = (tmp_path / "nocur.csv").read_text().replace("current", "torque_nm")
    (tmp_path / "nocur.csv").write_text(text)
    for case, (log, message) in _bad_logs(tmp_path).items():
        out = tmp_path / f"{case}.yaml"
        result = _run(log, "--ki", 1.0, "-o", out, "--plot", tmp_path / f"plots {case}")
        assert result.exit_code == 2, case
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), (case, result.output)
        assert message in lines[0], (case, lines[0])
        assert not out.exists() and not (tmp_path / f"plots {case}").exists(), case


def test_bad_input_leaves_an_existing_file_untouched(tmp_path):
    out = tmp_path / "t.yaml"
    good = _log(tmp_path / "good.csv")
    assert _run(good, "--ki", 1.0, "-o", out, "--no-sensitivity").exit_code == 0
    before = out.read_bytes()
    zero = _log(tmp_path / "zero.csv", current=np.zeros(3000))
    assert _run(zero, "--ki", 1.0, "-o", out, "--joint", "hip").exit_code == 2
    assert out.read_bytes() == before


def test_an_invalid_existing_file_is_not_overwritten(tmp_path):
    out = tmp_path / "t.yaml"
    out.write_text("schema: toeid/toe/1\n")
    result = _run(_log(tmp_path / "a.csv"), "--ki", 1.0, "-o", out, "--no-sensitivity")
    assert result.exit_code == 2 and "not merging" in result.output
    assert out.read_text() == "schema: toeid/toe/1\n"


def test_output_may_not_overwrite_an_input(tmp_path):
    log = _log(tmp_path / "a.csv")
    result = _run(log, "--ki", 1.0, "-o", log)
    assert result.exit_code == 2 and "is one of the input logs" in result.output


def test_bad_unit_option_is_rejected(tmp_path):
    result = _run(_log(tmp_path / "a.csv"), "--ki", 1.0, "--time-unit", "min")
    assert (
        result.exit_code == 2
        and "'--time-unit': 'min' is not one of 's', 'ms', 'us'" in result.output
    )


def test_headerless_multi_joint_log_with_index_columns(tmp_path):
    t = 4e-3 * np.arange(5000)
    s = make_bench_trial(t, inertia=0.5, viscous=3.0, coulomb=1.2, noise=0.02)
    table = np.zeros((t.size, 19))
    table[:, 0] = 1e3 * t
    table[:, 7] = np.round(s.angle / (2 * np.pi) * 409600)
    table[:, 9] = 1e3 * s.current
    log = tmp_path / "six_joints.log"
    np.savetxt(log, table, fmt="%.6f")
    out = tmp_path / "t.yaml"
    args = ["--time-col", 0, "--angle-col", 7, "--current-col", 9, "--time-unit", "ms"]
    args += ["--angle-unit", "counts", "--counts-per-rev", 409600, "--current-unit", "mA"]
    result = _run(log, "--ki", 3.0, "--joint", "knee", "-o", out, "--no-sensitivity", *args)
    assert result.exit_code == 0, result.output
    entry = read_transmission_file(out).joints["knee"]
    assert entry.inertia == pytest.approx(0.5, rel=0.01)
    assert entry.viscous == pytest.approx(3.0, rel=0.01)
    assert entry.coulomb == pytest.approx(1.2, rel=0.01)
    assert entry.trials[0]["columns"]["angle"] == "#7 [counts]"


def test_six_joint_headerless_log_names_the_moving_columns_and_fits_the_chosen_joint(tmp_path):
    # 30 columns: time, then per joint angle, velocity, current, command; 5 status columns.
    t = 2e-3 * np.arange(4000)
    s = make_bench_trial(t, inertia=0.787, viscous=5.375, coulomb=2.852, noise=0.05)
    rng = np.random.default_rng(4)
    cols = [t]
    for j in range(6):
        if j == 2:
            cols += [s.angle, s.velocity, s.current, np.zeros_like(t)]
        else:
            still = np.full_like(t, 0.1 * j)
            cols += [still, 0 * t, np.round(0.01 * rng.standard_normal(t.size), 3), 0 * t]
    cols += [np.full_like(t, 48.0), np.full_like(t, 30.0), 0 * t, 0 * t, 0 * t + 1]
    log = tmp_path / "robot.csv"
    np.savetxt(log, np.column_stack(cols), delimiter=",", fmt="%.7g")
    out = tmp_path / "t.yaml"
    moving = "columns that change: 0, 3, 7, 9, 10, 11, 15, 19, 23 (of 30)"
    result = _run(log, "--ki", 1, "-o", out)
    assert result.exit_code == 2 and "30 columns and no header row" in result.output
    assert moving in result.output
    idle = _run(log, "--ki", 1, "-o", out, "--time-col", 0, "--angle-col", 5, "--current-col", 7)
    assert idle.exit_code == 2 and not out.exists()
    assert "no motion, the angle column #5 spans 0 rad" in idle.output and moving in idle.output
    args = ["--time-col", 0, "--angle-col", 9, "--current-col", 11, "--no-sensitivity"]
    result = _run(log, "--ki", 1, "-o", out, *args)
    assert result.exit_code == 0, result.output
    entry = read_transmission_file(out).joints["joint"]
    assert entry.inertia == pytest.approx(0.787, rel=0.01)
    assert entry.viscous == pytest.approx(5.375, rel=0.01)
    assert entry.coulomb == pytest.approx(2.852, rel=0.01)


def test_logs_of_the_same_name_in_two_folders_are_told_apart_and_a_repeat_is_refused(tmp_path):
    for run, n in (("run1", 3000), ("run2", 3100)):  # two recordings, not one copied
        (tmp_path / run).mkdir()
        _log(tmp_path / run / "log.csv", n)
    out = tmp_path / "t.yaml"
    a, b = tmp_path / "run1" / "log.csv", tmp_path / "run2" / "log.csv"
    result = _run(a, b, "--ki", 1, "-o", out, "--no-sensitivity")
    assert result.exit_code == 0, result.output
    names = [t["name"] for t in read_transmission_file(out).joints["joint"].trials]
    assert names == ["run1/log", "run2/log"]
    again = _run(a, a, "--ki", 1, "-o", tmp_path / "u.yaml")
    assert again.exit_code == 2 and "the same log is given twice" in again.output
    assert not (tmp_path / "u.yaml").exists()


def test_library_keywords_become_the_commands_flags():
    from cli.bench_fit import _FLAGS
    from cli.flags import with_flags

    cases = {
        "fix J with inertia=VALUE (from a datasheet)": "fix J with --inertia VALUE (from a datasheet)",
        "refit with asymmetric=True (or offset=True)": "refit with --asymmetric (or --offset)",
        "use estimator='ols'": "use --estimator ols",
        "pass time_unit='s'|'ms'|'us' to set it": "pass --time-unit s|ms|us to set it",
        "pass angle=NAME|INDEX or velocity=NAME|INDEX": "pass --angle-col NAME|INDEX or "
        "--velocity-col NAME|INDEX",
        "lower dead_zone or check": "lower --dead-zone or check",
        "inertia_source='motor sheet' needs inertia=VALUE": "--inertia-source 'motor sheet' "
        "needs --inertia VALUE",
        "cutoff=500 Hz must be below Nyquist": "--cutoff 500 Hz must be below Nyquist",
        # prose and other tokens stay: a current offset, a 'dead_zone_test' trial, J = 1
        "a current offset I0 in 'dead_zone_test', J = 1": "a current offset I0 in "
        "'dead_zone_test', J = 1",
    }
    for library, cli in cases.items():
        assert with_flags(library, _FLAGS) == cli
        assert with_flags(cli, _FLAGS) == cli  # idempotent
    assert with_flags("cutoff must be > 0 Hz", _FLAGS, "cutoff") == "--cutoff must be > 0 Hz"
    assert with_flags("cutoff must be > 0 Hz", _FLAGS) == "cutoff must be > 0 Hz"


def test_unit_choices_are_the_unit_tables():
    """The unit types bench logs and bench-fit take list the unit table's units."""
    import typing

    from toeid.io.columns import AngleUnit, CurrentUnit, TimeUnit, units_of

    for alias, quantity in [(TimeUnit, "time"), (AngleUnit, "angle"), (CurrentUnit, "current")]:
        assert list(typing.get_args(alias)) == units_of(quantity)


def test_the_command_line_imports_no_numpy():
    """``toeid --help`` stays instant: the unit choices come from toeid.io.columns alone."""
    import subprocess
    import sys

    code = (
        "import sys, toeid_cli.main; print(sorted({'numpy', 'yaml', 'pandas'} & set(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
