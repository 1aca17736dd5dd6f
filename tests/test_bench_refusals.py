"""Bench logs a user really produces that bench-fit must refuse, built from the shipped data.

Each input is the shipped knee trial changed in one known way (a column option naming
another quantity, a unit option against the header, a step or a wrap in the angle, the
current's sign flipped, a copy of a trial, unlabelled trial rows); the refusal must say
what is wrong, where and by how much, and never write the output.
"""

import math
import re
import shutil

import numpy as np
import pytest
from conftest import DATA
from refusal import assert_refused
from typer.testing import CliRunner

from toeid.bench import ColumnSpec, FitOptions, fit_transmission, read_bench_log
from toeid.errors import ParameterError
from toeid_cli.main import app

KNEE = DATA / "bench" / "knee_trial1.csv"
KI = 5.904  # data/bench/truth.yaml: knee torque_constant


def _command(tmp_path, args, ki):
    out = tmp_path / "transmission.yaml"
    return ["bench-fit", *map(str, args), "--ki", str(ki), "-o", str(out), "--no-sensitivity"]


def _bench_fit(tmp_path, *args, ki=KI):
    return CliRunner().invoke(app, _command(tmp_path, args, ki))


def _refused(tmp_path, *args, ki=KI):
    """The one ``error:`` line of a bench-fit run refused as :func:`assert_refused` checks."""
    result = assert_refused(_command(tmp_path, args, ki), watch=[tmp_path, KNEE])
    return next(line for line in result.stderr.splitlines() if line.startswith("error:"))


def _knee_rows():
    """The shipped knee trial: its header line and its rows (index, t [s], angle [rad], I [A])."""
    header, *lines = KNEE.read_text().splitlines()
    return header, np.array([[float(c) for c in line.split(",")] for line in lines])


def _write(path, header, rows):
    body = [f"{int(r[0])},{r[1]:.9g},{r[2]:.9g},{r[3]:.9g}" for r in rows]
    path.write_text("\n".join([header, *body]) + "\n")
    return path


@pytest.mark.parametrize(
    ("option", "named", "what", "wanted"),
    [
        (("--angle-col", "1"), "Time (sec)", "a time (s)", "an angle"),
        (("--current-col", "2"), "Angle (rad)", "an angle (rad)", "a current"),
        (("--velocity-col", "2"), "Angle (rad)", "an angle (rad)", "an angular velocity"),
        (("--angle-col", "3"), "Current (A)", "a current (A)", "an angle"),
        (("--current-col", "Angle (rad)"), "Angle (rad)", "an angle (rad)", "a current"),
    ],
)
def test_a_column_option_naming_another_quantity_is_refused_with_the_columns(
    tmp_path, option, named, what, wanted
):
    line = _refused(tmp_path, KNEE, *option)
    flag = f"{option[0]} {option[1]}" if option[1].isdigit() else f"{option[0]} '{option[1]}'"
    assert f"{flag} names '{named}', {what}, not {wanted};" in line
    assert line.endswith("the columns are: '', 'Time (sec)', 'Angle (rad)', 'Current (A)'")


def test_the_row_number_column_as_time_is_refused(tmp_path):
    # Read as 1 ms steps it gave J = 1.14 kg·m² against 4.585, exit 0.
    line = _refused(tmp_path, KNEE, "--time-col", "0")
    assert "--time-col 0 names '', the row number (0, 1, 2, …), not a time;" in line


@pytest.mark.parametrize(
    ("option", "stated"),
    [
        (("--angle-unit", "deg"), "'Angle (rad)', whose name states rad"),
        (("--current-unit", "mA"), "'Current (A)', whose name states A"),
    ],
)
def test_a_unit_option_against_the_headers_unit_is_refused_naming_both(tmp_path, option, stated):
    # The angle read in degrees gave J = 262.55 kg·m² against 4.585 and exit 0.
    line = _refused(tmp_path, KNEE, *option)
    assert f"{option[0]} {option[1]} contradicts column {stated};" in line


def test_a_time_unit_option_against_the_headers_unit_is_refused_by_the_step(tmp_path):
    # The option overrides the header's unit for time; the knee log's 1.8 ms steps read
    # in ms are 1.8 µs, no bench log's.
    line = _refused(tmp_path, KNEE, "--time-unit", "ms")
    assert "median time step 2e-06 s (5e+05 Hz) with time in ms is implausible" in line
    assert "it reads as s (pass --time-unit s)" in line


def test_a_unit_option_sets_the_unit_of_a_column_whose_name_states_none(tmp_path):
    header, rows = _knee_rows()
    rows[:, 2] = np.degrees(rows[:, 2])
    log = _write(tmp_path / "deg.csv", header.replace("Angle (rad)", "Angle"), rows)
    result = _bench_fit(tmp_path, log, "--angle-unit", "deg", "--joint", "knee")
    assert result.exit_code == 0, result.output
    assert "J = 4.585" in result.output  # as from the file in radians


def _torque_log(tmp_path):
    """The knee trial with its current replaced by the torque Ki·I, under ``tau_cmd (Nm)``."""
    header, rows = _knee_rows()
    rows[:, 3] *= KI
    return _write(tmp_path / "torque.csv", header.replace("Current (A)", "tau_cmd (Nm)"), rows)


def test_a_torque_column_as_the_current_is_fitted_with_ki_1(tmp_path):
    # Refused as "a torque, not a current" before; a log of the commanded torque is valid.
    log = _torque_log(tmp_path)
    result = _bench_fit(tmp_path, log, "--current-col", "tau_cmd (Nm)", "--joint", "knee", ki=1)
    assert result.exit_code == 0, result.output
    assert "J = 4.585" in result.output  # as from the current times Ki


def test_a_torque_column_as_the_current_with_another_ki_is_refused(tmp_path):
    line = _refused(tmp_path, _torque_log(tmp_path), "--current-col", "tau_cmd (Nm)")
    assert "the current column (tau_cmd (Nm) [N·m]) is a torque column: pass --ki 1" in line
    assert line.endswith(f"got --ki {KI:g}")


def test_a_torque_column_beside_a_current_column_is_refused(tmp_path):
    log = _torque_log(tmp_path)
    torque = read_bench_log(log, ColumnSpec(current="tau_cmd (Nm)"))
    with pytest.raises(ParameterError, match=r"trial 'knee_trial1' logs a current; with ki=1"):
        fit_transmission([*torque, *read_bench_log(KNEE)], ki=1.0)


def _changed(tmp_path, name, change):
    header, rows = _knee_rows()
    change(rows)
    return _write(tmp_path / name, header, rows)


def _add(rows_from, amount):
    def change(rows):
        rows[rows_from, 2] += amount

    return change


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        # +0.05 rad from data row 2500 on (line 2502): an encoder slip; J came out 0.072.
        (_add(slice(2500, None), 0.05), r"jumps by \+0\.05\d* rad between lines 2501 and 2502"),
        (_add(slice(2500, None), -0.2), r"jumps by -0\.2\d* rad between lines 2501 and 2502"),
        (_add(2500, 0.5), r"the angle sample at line 2502 \(t = 4\.99999 s\) is off by \+0\.5 rad"),
    ],
)
def test_a_jump_the_joint_cannot_make_is_refused_naming_the_line_and_size(
    tmp_path, change, expected
):
    line = _refused(tmp_path, _changed(tmp_path, "jump.csv", change))
    assert re.search(expected, line), line
    assert "× the log's normal sample-to-sample change (≤ 0.0031 rad for 95 % of its" in line
    assert "wrap" not in line


def test_a_whole_turn_jump_is_called_an_encoder_wrap(tmp_path):
    log = _changed(tmp_path, "wrap.csv", _add(slice(2500, None), 2 * math.pi))
    line = _refused(tmp_path, log)
    assert "jumps by +6.28 rad between lines 2501 and 2502" in line
    assert "1 turn(s) of 2π: it looks like an encoder wrap; unwrap the angle" in line


def test_an_angle_that_wraps_within_a_band_is_called_a_wrap_at_that_band(tmp_path):
    def wrap(rows):
        rows[:, 2] = np.mod(rows[:, 2], 0.1)

    line = _refused(tmp_path, _changed(tmp_path, "band.csv", wrap))
    assert re.search(
        r"all \d+ jumps are of ±0\.(1|099\d*) rad: it looks like an angle that wr", line
    )


def test_a_trial_pasted_after_itself_is_refused_at_the_seam(tmp_path):
    # Time goes on, the angle starts again: J came out 0.0327 against 4.585.
    header, rows = _knee_rows()
    second = rows.copy()
    second[:, 0] += rows.shape[0]
    second[:, 1] += rows[-1, 1] + np.median(np.diff(rows[:, 1]))
    log = _write(tmp_path / "twice.csv", header, np.vstack([rows, second]))
    line = _refused(tmp_path, log)
    assert "between lines 5002 and 5003 (t = 10.0018 s)" in line
    assert "wrap" not in line  # the angle leaves any band the jump could wrap
    assert line.endswith("split the log there, or fix the encoder")


def test_the_angle_across_a_pause_in_the_logging_is_no_jump(tmp_path):
    # 1 s without samples: the joint moved meanwhile, as the log's own motion can.
    header, rows = _knee_rows()
    log = _write(tmp_path / "pause.csv", header, np.delete(rows, slice(2000, 2500), axis=0))
    result = _bench_fit(tmp_path, log, "--joint", "knee")
    assert result.exit_code == 0, result.output
    assert "1 gap(s) in the timestamps" in result.output


def test_a_current_of_the_opposite_sign_is_named_with_the_negative_j_it_gives(tmp_path):
    # Eq. 12 is linear in I: −I gives exactly −J, −C, −B, as sharply determined.
    (trial,) = read_bench_log(KNEE)
    j = KI * fit_transmission([trial], ki=KI, options=FitOptions(sensitivity=False)).pooled["J"]

    def negate(rows):
        rows[:, 3] = -rows[:, 3]

    line = _refused(tmp_path, _changed(tmp_path, "neg.csv", negate))
    assert f"J comes out negative ({-j:.4g} ± " in line
    assert "kg·m²), and so do C and B: the current's sign is opposite to the angle's" in line
    assert "multiply the current column (or the angle column) by −1" in line
    assert "not identifiable" not in line


def test_a_copy_of_a_trial_under_another_name_is_refused(tmp_path):
    # Its trial sd is 0 and the pooled sd √2 too small: it is no second trial.
    copy = tmp_path / "copy.csv"
    shutil.copyfile(KNEE, copy)
    line = _refused(tmp_path, KNEE, copy)
    assert f"{KNEE} and {copy} hold the same bytes (SHA-256 " in line
    assert line.endswith("give each log once")


def test_rows_without_a_trial_label_are_named_not_fitted_as_a_trial(tmp_path):
    header, rows = _knee_rows()
    labels = np.where(np.arange(rows.shape[0]) < 2500, "a", "b")
    labels[100:111] = ""
    body = [
        f"{int(r[0])},{r[1]:.9g},{r[2]:.9g},{r[3]:.9g},{label}"
        for r, label in zip(rows, labels, strict=True)
    ]
    log = tmp_path / "labelled.csv"
    log.write_text("\n".join([header + ",trial", *body]) + "\n")
    line = _refused(tmp_path, log, "--trial-col", "trial")
    assert "11 row(s) have no label in the trial column 'trial' (line(s) 102–112)" in line
    assert "[nan]" not in line


def test_a_refusal_states_every_problem_of_the_fit(tmp_path):
    def constant(rows):
        rows[:, 3] = 1.0

    line = _refused(tmp_path, _changed(tmp_path, "flat.csv", constant))
    assert "the model explains almost none of the current (pooled NRMSE 9" in line
    assert "; and J is not identifiable from these logs" in line
    assert "more problem" not in line


def test_a_trial_too_short_to_fit_is_called_short_not_still(tmp_path):
    """Ten samples of a joint moving at ~1 rad/s span only nine of its steps."""
    header, rows = _knee_rows()
    moving = rows[np.argmax(np.abs(np.diff(rows[:, 2])) > 0) :][:10]
    line = _refused(tmp_path, _write(tmp_path / "ten.csv", header, moving))
    assert "has 10 samples over" in line and "needs at least 50" in line
    assert "does not move" not in line
