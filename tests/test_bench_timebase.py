"""Timestamps as loggers write them: unit guesses, resent rows, counter wrap, clock restarts."""

import numpy as np
import pytest

from toeid.bench import ColumnSpec, read_bench_log
from toeid.bench.timebase import guess_time_unit, split_resets
from toeid.errors import DataError


def _log(path, t, header="time,angle,current", fmt="%.9g"):
    q = np.sin(np.arange(t.size) * 0.01)
    i = 1.0 + np.cos(np.arange(t.size) * 0.01)
    lines = [header] + [",".join(fmt % v for v in row) for row in zip(t, q, i, strict=True)]
    path.write_text("\n".join(lines))
    return path


@pytest.mark.parametrize(
    ("step", "unit"), [(0.002, "s"), (2.0, "ms"), (10.0, "ms"), (2000.0, "us"), (250.0, "ms")]
)
def test_time_unit_guess_from_the_step(step, unit):
    assert guess_time_unit(step * np.arange(100.0)) == (unit, pytest.approx(step))


def test_unitless_millisecond_time_is_read_as_ms_with_a_note(tmp_path):
    (trial,) = read_bench_log(_log(tmp_path / "ms.csv", 2.0 * np.arange(200)))
    assert trial.t[-1] == pytest.approx(0.398)
    assert trial.columns["time"] == "time [ms]"
    assert any("read as ms (2 ms steps); is the time unit right" in w for w in trial.warnings)


def test_a_wrong_explicit_time_unit_is_an_error_naming_the_likely_one(tmp_path):
    path = _log(tmp_path / "ms.csv", 2.0 * np.arange(200))
    with pytest.raises(DataError, match=r"median time step 2 s .* \(pass time_unit='ms'\)"):
        read_bench_log(path, ColumnSpec(time_unit="s"))
    path = _log(tmp_path / "sec.csv", 0.002 * np.arange(200))
    with pytest.raises(DataError, match=r"median time step 2e-09 s"):
        read_bench_log(path, ColumnSpec(time_unit="us"))


def test_exact_repeated_rows_are_dropped_and_counted(tmp_path):
    path = _log(tmp_path / "usb.csv", 0.002 * np.arange(300))
    lines = path.read_text().splitlines()
    lines = [*lines[:51], lines[50], lines[50], *lines[51:200], lines[199], *lines[200:]]
    path.write_text("\n".join(lines))
    (trial,) = read_bench_log(path)
    assert trial.t.size == 300
    assert np.all(np.diff(trial.t) > 0)
    assert any("dropped 3 row(s) repeating the row before" in w for w in trial.warnings)


def test_repeated_time_with_new_values_is_an_error_with_the_count(tmp_path):
    t = np.round(0.002 * np.arange(300), 2)  # 10 ms timestamps on 2 ms samples
    repeats = np.count_nonzero(np.diff(t) == 0)
    assert repeats > 200
    with pytest.raises(DataError, match=rf"repeats at data row 1 \(line 3\).*in {repeats} of 300"):
        read_bench_log(_log(tmp_path / "coarse.csv", t, fmt="%.6g"))


def test_counter_wrap_around_is_undone(tmp_path):
    t_us = (1000.0 * np.arange(200) + 2.0**16 - 60_500.0) % 2.0**16  # 16-bit µs counter
    unwrapped, segment, wraps = split_resets(t_us)
    assert wraps >= 1 and not segment.any()
    np.testing.assert_allclose(np.diff(unwrapped), 1000.0)
    (trial,) = read_bench_log(_log(tmp_path / "wrap.csv", t_us, header="t_us,angle,current"))
    np.testing.assert_allclose(np.diff(trial.t), 1e-3, atol=1e-12)
    assert any("wrap-around" in w for w in trial.warnings)


def test_clock_restart_between_trials_splits_the_file(tmp_path):
    t = np.concatenate([0.002 * np.arange(300), 0.002 * np.arange(250), 0.002 * np.arange(200)])
    trials = read_bench_log(_log(tmp_path / "three.csv", t))
    assert [tr.name for tr in trials] == ["three[1]", "three[2]", "three[3]"]
    assert [tr.t.size for tr in trials] == [300, 250, 200]
    assert any(
        "restarts at data row(s) 300, 550; read as 3 trials" in w for w in trials[0].warnings
    )


def test_a_small_step_back_is_still_an_error(tmp_path):
    t = 0.002 * np.arange(300)
    t[[100, 101]] = t[[101, 100]]
    with pytest.raises(DataError, match=r"time goes backwards at data row 101 \(line 103\)"):
        read_bench_log(_log(tmp_path / "swap.csv", t))


def test_seconds_in_a_column_named_ms_are_caught(tmp_path):
    path = _log(tmp_path / "named.csv", 0.001 * np.arange(300), header="t_ms,angle,current")
    with pytest.raises(DataError, match=r"median time step 1e-06 s .* \(pass time_unit='s'\)"):
        read_bench_log(path)


def test_clock_times_are_read_as_seconds_from_the_first_row(tmp_path):
    import pandas as pd

    from toeid.bench.timebase import clock_seconds

    iso = pd.Series(
        ["2024-03-01T12:00:00.000", "2024-03-01 12:00:00,002", "", "2024-03-01T12:00:00.010"]
    )
    np.testing.assert_allclose(clock_seconds(iso), [0.0, 0.002, np.nan, 0.010], atol=1e-9)
    day = pd.Series(["23:59:59.998", "23:59:59.999", "00:00:00.000", "00:00:00.001"])
    np.testing.assert_allclose(clock_seconds(day), [0.0, 0.001, 0.002, 0.003], atol=1e-9)
    assert clock_seconds(pd.Series(["0.0", "0.002"])) is None
    lines = ["Time,Position (deg),Current (mA)"]
    lines += [f"12:00:{k * 0.002:06.3f},{k * 0.01:.2f},{1000 + k}" for k in range(400)]
    path = tmp_path / "clock.csv"
    path.write_text("\n".join(lines))
    (trial,) = read_bench_log(path)
    np.testing.assert_allclose(trial.t, 0.002 * np.arange(400), atol=1e-9)
    assert trial.current[1] == pytest.approx(1.001)
    assert any("holds clock times (e.g. '12:00:00.000')" in w for w in trial.warnings)
