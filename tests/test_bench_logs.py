"""Reading bench logs: column auto-detection, units, headerless logs, bad input."""

import math

import numpy as np
import pytest

from toeid.bench import ColumnSpec, read_bench_log
from toeid.errors import DataError, ParameterError


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def _rows(n=50):
    t = 0.001 * np.arange(n)
    return t, np.sin(t * 10), 1.0 + np.cos(t * 10)


def test_unit_carrying_names_and_unnamed_index_column_are_understood(tmp_path):
    t, q, i = _rows()
    lines = [",Time (sec),Angle (rad),Speed (rad/sec),Current (units)"]
    lines += [f"{k},{t[k]},{q[k]},0.0,{round(i[k] * 10)}" for k in range(t.size)]
    (trial,) = read_bench_log(_write(tmp_path / "log.csv", "\n".join(lines)))
    assert trial.current_unit == "raw"
    assert trial.velocity is None  # a logged speed is used only when asked for
    np.testing.assert_allclose(trial.t, t)
    np.testing.assert_allclose(trial.angle, q)
    assert trial.columns["time"] == "Time (sec) [s]"
    assert trial.columns["current"].endswith("[raw]")


def test_suffix_units_are_converted_to_si(tmp_path):
    t, q, i = _rows()
    lines = ["t_ms,joint_deg,current_mA"]
    lines += [f"{1e3 * t[k]},{math.degrees(q[k])},{1e3 * i[k]}" for k in range(t.size)]
    (trial,) = read_bench_log(_write(tmp_path / "log.csv", "\n".join(lines)))
    np.testing.assert_allclose(trial.t, t, atol=1e-12)
    np.testing.assert_allclose(trial.angle, q, atol=1e-12)
    np.testing.assert_allclose(trial.current, i, atol=1e-12)
    assert trial.current_unit == "A"


def test_headerless_log_with_many_columns_reads_by_index_and_counts(tmp_path):
    t, q, i = _rows()
    counts = np.round(q / (2 * math.pi) * 4096)
    rows = [
        " ".join(str(v) for v in [7.0] * 5 + [t[k] * 1e6, counts[k], 0.0, i[k]] + [3.0] * 20)
        for k in range(t.size)
    ]
    path = _write(tmp_path / "robot.log", "\n".join(rows))
    with pytest.raises(DataError, match="29 columns and no header row"):
        read_bench_log(path)
    spec = ColumnSpec(
        time=5, angle=6, current=8, time_unit="us", angle_unit="counts", counts_per_rev=4096
    )
    (trial,) = read_bench_log(path, spec)
    np.testing.assert_allclose(trial.t, t, atol=1e-12)
    np.testing.assert_allclose(trial.angle, counts * 2 * math.pi / 4096)
    assert trial.columns["angle"] == "#6 [counts]"


def test_trial_column_splits_one_file(tmp_path):
    t, q, i = _rows(40)
    lines = ["trial,time,theta,current"]
    lines += [f"{k // 20},{t[k % 20]},{q[k]},{i[k]}" for k in range(40)]
    trials = read_bench_log(_write(tmp_path / "two.csv", "\n".join(lines)))
    assert [tr.name for tr in trials] == ["two[0]", "two[1]"]
    assert all(tr.t.size == 20 for tr in trials)


def test_nan_rows_are_dropped_and_counted(tmp_path):
    t, q, i = _rows()
    lines = ["time,angle,current"] + [f"{t[k]},{q[k]},{i[k]}" for k in range(t.size)]
    lines[5] = f"{t[4]},,{i[4]}"
    lines[9] = f"{t[8]},{q[8]},nan"
    (trial,) = read_bench_log(_write(tmp_path / "gaps.csv", "\n".join(lines)))
    assert trial.dropped_rows == 2
    assert trial.t.size == t.size - 2
    assert "dropped 2 of 50 rows" in trial.warnings[0]


def test_an_explicit_unit_sets_a_unit_the_name_leaves_out_and_may_not_contradict_it(tmp_path):
    rows = [f"{k},{k * 0.01},{1.0}" for k in range(10)]
    path = _write(tmp_path / "x.csv", "\n".join(["time,angle,current", *rows]))
    (trial,) = read_bench_log(path, ColumnSpec(time_unit="ms"))
    assert trial.t[-1] == pytest.approx(0.009)
    path = _write(tmp_path / "deg.csv", "\n".join(["time,angle (rad),current", *rows]))
    with pytest.raises(
        ParameterError, match=r"angle_unit='deg' contradicts column 'angle \(rad\)'"
    ):
        read_bench_log(path, ColumnSpec(angle_unit="deg"))


def test_a_time_header_over_values_in_another_unit_is_read_as_the_option_says(tmp_path):
    # `time (s)` over milliseconds at 2 ms steps: the step says ms, and so does the
    # refusal; the option then overrides the header's unit, with a note.
    rows = [f"{2 * k},{k * 0.01},{1.0}" for k in range(50)]
    path = _write(tmp_path / "s.csv", "\n".join(["time (s),angle,current (A)", *rows]))
    with pytest.raises(DataError, match=r"median time step 2 s .* \(pass time_unit='ms'\)"):
        read_bench_log(path)
    (trial,) = read_bench_log(path, ColumnSpec(time_unit="ms"))
    assert trial.t[-1] == pytest.approx(0.098)
    assert trial.warnings == (
        "s.csv: time column 'time (s)' states s; read in ms as time_unit='ms' says",
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("time,angle,amps_x\n0,0,1\n1,1,1\n2,2,1\n", r"no current column found"),
        (
            "time,angle,current\n0,0,1\n0.1,0.1,abc\n0.2,0.2,1\n",
            r"column 'current', line 3 \(data row 2\): 'abc' is not a number",
        ),
        ("time,angle,current\n0,0,1\n0.2,0.1,1\n0.1,0.2,1\n", r"time goes backwards at data row 2"),
        ("time,angle,current\n0,0,1\n", r"has 1 sample"),
        ("time,angle,current\n0,0,0\n0.1,0.1,0\n0.2,0.2,0\n", r"zero everywhere"),
        ("time,angle,current,position\n0,0,1,0\n", r"several columns could be the angle"),
    ],
)
def test_bad_logs_raise_one_clear_error(tmp_path, text, message):
    with pytest.raises(DataError, match=message):
        read_bench_log(_write(tmp_path / "bad.csv", text))


def test_column_index_out_of_range_names_the_column_count(tmp_path):
    path = _write(tmp_path / "h.csv", "0 0 1\n1 1 1\n2 2 1\n")
    with pytest.raises(ParameterError, match=r"index 7 is out of range; the log has 3 columns"):
        read_bench_log(path, ColumnSpec(time=0, angle=1, current=7))


def test_counts_need_counts_per_rev():
    with pytest.raises(ParameterError, match=r"^angle_unit='counts' needs counts_per_rev=N"):
        ColumnSpec(angle_unit="counts")


def test_implausible_time_step_warns_about_the_unit(tmp_path):
    lines = ["time,angle,current"] + [f"{k * 10},{k * 0.01},1.0" for k in range(10)]
    (trial,) = read_bench_log(_write(tmp_path / "ms.csv", "\n".join(lines)))
    assert any("is the time unit right" in w for w in trial.warnings)


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("Time (sec)", ("time", "s")),
        ("t_ms", ("time", "ms")),
        ("timestamp [us]", ("time", "us")),
        ("Current (A)", ("current", "A")),
        ("current_mA", ("current", "mA")),
        ("Current (units)", ("current", "raw")),
        ("Angle (rad)", ("angle", "rad")),
        ("joint_deg", ("angle", "deg")),
        ("encoder_counts", ("angle", "counts")),
        ("Speed (rad/sec)", ("velocity", "rad/s")),
        ("pos (rad/s)", ("velocity", "rad/s")),
        ("theta", ("angle", None)),
        ("temperature", (None, None)),
    ],
)
def test_column_names_map_to_quantity_and_unit(name, expected):
    from toeid.bench.columns import classify_column

    assert classify_column(name) == expected


def test_a_log_with_velocity_and_no_angle_uses_the_velocity(tmp_path):
    t, _q, i = _rows()
    w = 10 * np.cos(t * 10)  # dθ/dt of sin(10 t) in rad/s
    lines = ["t  vel_rpm  I"] + [
        f"{t[k]:.4f}  {w[k] * 60 / (2 * math.pi):.6f}  {i[k]:.5f}" for k in range(t.size)
    ]
    (trial,) = read_bench_log(_write(tmp_path / "vel.txt", "\n".join(lines)))
    assert trial.angle is None
    np.testing.assert_allclose(trial.velocity, w, atol=1e-5)
    assert trial.columns["velocity"] == "vel_rpm [rpm]"


def test_a_sample_counter_as_the_time_is_read_in_the_unit_given(tmp_path):
    # A logger's `sample` counter at 1 kHz: the row number unless a unit says what a
    # count is; with time_unit='ms' it was refused as the row number all the same.
    rows = [f"{k},{math.sin(k / 50)},{1.0}" for k in range(200)]
    path = _write(tmp_path / "counter.csv", "\n".join(["sample,angle,current", *rows]))
    with pytest.raises(DataError, match=r"time='sample' names 'sample', the row number"):
        read_bench_log(path, ColumnSpec(time="sample"))
    (trial,) = read_bench_log(path, ColumnSpec(time="sample", time_unit="ms"))
    assert trial.t == pytest.approx(np.arange(200) * 1e-3)


def test_a_current_or_velocity_without_a_unit_is_said_with_the_unit_it_is_read_in(tmp_path):
    """Logged in mA or deg/s under a bare name, J, C and B come out 1000 or 57 times off."""
    t, angle, current = _rows()
    rows = [f"{a:.4f},{b:.6f},{1e3 * c:.3f}" for a, b, c in zip(t, angle, current, strict=True)]
    (bare,) = read_bench_log(
        _write(tmp_path / "ma.csv", "\n".join(["t_s,angle_rad,Current", *rows]))
    )
    said = [w for w in bare.warnings if "column 'Current' has no unit" in w]
    assert said and "read as A (peak 2000 A)" in said[0] and "current_unit='mA'" in said[0]
    (named,) = read_bench_log(
        _write(tmp_path / "a.csv", "\n".join(["t_s,angle_rad,current_mA", *rows]))
    )
    assert not any("no unit" in w for w in named.warnings)
    speed = [
        f"{a:.4f},{10 * math.cos(10 * a):.6f},{c:.4f}" for a, c in zip(t, current, strict=True)
    ]
    (vel,) = read_bench_log(
        _write(tmp_path / "v.csv", "\n".join(["t_s,Velocity,current_A", *speed]))
    )
    assert any("velocity column 'Velocity' has no unit; read as rad/s" in w for w in vel.warnings)
