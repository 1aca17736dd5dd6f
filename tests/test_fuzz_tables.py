"""Fuzz the table readers: bench logs, joint trajectories, measured currents.

Every mutated table gives a clean ToeidError or a valid result, never another exception,
within a time bound (see tests/fuzzing.py).
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any

import numpy as np
from conftest import DATA
from fuzzing import clean_or_valid
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from toeid.bench import ColumnSpec, read_bench_log

FUZZ = settings(suppress_health_check=[HealthCheck.function_scoped_fixture])

BENCH = (DATA / "bench" / "knee_trial1.csv").read_text(encoding="utf-8").splitlines()[:120]

cells = st.one_of(
    st.sampled_from(
        ["", " ", "nan", "inf", "-inf", "1e308", "-1e308", "abc", "1,5", "0x10", "1e-7"]
    ),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**20), 10**20).map(str),
    st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=8),
)


@st.composite
def mutated_table(draw: st.DrawFn, lines: list[str]) -> str:
    """A CSV text with cells replaced, rows dropped, duplicated or swapped, or columns cut."""
    rows = [line.split(",") for line in lines]
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["cell", "drop", "dup", "swap", "header", "cut", "sep"]))
        if not rows:
            break
        i = draw(st.integers(0, len(rows) - 1))
        if kind == "cell" and rows[i]:
            rows[i][draw(st.integers(0, len(rows[i]) - 1))] = draw(cells)
        elif kind == "drop":
            rows.pop(i)
        elif kind == "dup":
            rows.insert(i, list(rows[i]))
        elif kind == "swap":
            j = draw(st.integers(0, len(rows) - 1))
            rows[i], rows[j] = rows[j], rows[i]
        elif kind == "header":
            rows[0] = [draw(cells) for _ in rows[0]]
        elif kind == "cut":
            k = draw(st.integers(0, max(len(r) for r in rows)))
            rows = [r[:k] for r in rows]
        elif kind == "sep":
            return "\n".join(";".join(r) for r in rows)
    return "\n".join(",".join(r) for r in rows)


def test_the_unmutated_bench_log_reads(tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    path.write_text("\n".join(BENCH), encoding="utf-8")
    assert len(read_bench_log(path)) == 1


@FUZZ
@given(data=st.data())
def test_a_mutated_bench_log_is_read_or_refused_cleanly(
    tmp_path: Path, data: st.DataObject
) -> None:
    path = tmp_path / "log.csv"
    path.write_text(data.draw(mutated_table(BENCH)), encoding="utf-8")
    spec = data.draw(
        st.sampled_from(
            [
                ColumnSpec(),
                ColumnSpec(time=1, angle=2, current=3),
                ColumnSpec(angle_unit="counts", counts_per_rev=4096.0),
                ColumnSpec(time_unit="ms", current_unit="mA"),
            ]
        )
    )
    clean_or_valid(lambda: read_bench_log(path, spec))


@FUZZ
@given(raw=st.binary(max_size=400))
def test_arbitrary_bytes_as_a_bench_log_are_read_or_refused_cleanly(
    tmp_path: Path, raw: bytes
) -> None:
    path = tmp_path / "log.csv"
    path.write_bytes(raw)
    clean_or_valid(lambda: read_bench_log(path))


@functools.lru_cache(maxsize=1)
def _walk() -> tuple[Any, Any, list[str], list[str]]:
    """A short planned walk, its robot, and its joints file in both formats (as lines)."""
    from toeid.dynamics import Trajectory, trajectory_frame
    from toeid.gait import plan_walk, read_gait_file
    from toeid.robot import load_robot

    robot = load_robot()
    gait = dataclasses.replace(
        read_gait_file(None), steps=2, start_time=0.2, stop_time=0.2, dt=0.01
    )
    result = plan_walk(robot, gait)
    traj = Trajectory.from_gait(result)
    csv = trajectory_frame(traj, robot).to_csv(index=False).splitlines()
    frame = result.joint_frame()
    frame["r_contact"] = result.contact["r"]
    frame["l_contact"] = result.contact["l"]
    gait_csv = frame.to_csv(index=False).splitlines()
    return robot, traj, csv, gait_csv


@FUZZ
@given(data=st.data())
def test_a_mutated_trajectory_is_read_or_refused_cleanly(
    tmp_path: Path, data: st.DataObject
) -> None:
    from toeid.dynamics import read_joint_trajectory

    robot, _, csv, gait_csv = _walk()
    lines = data.draw(st.sampled_from([csv, gait_csv]))
    path = tmp_path / "joints.csv"
    path.write_text(data.draw(mutated_table(lines)), encoding="utf-8")
    smooth = data.draw(st.sampled_from([None, 0.1]))
    got = clean_or_valid(lambda: read_joint_trajectory(path, robot, smooth=smooth))
    if got is not None:
        assert np.isfinite(got.q).all() and np.isfinite(got.v).all() and np.isfinite(got.a).all()
        assert np.all(np.diff(got.t) > 0)


@functools.lru_cache(maxsize=1)
def _prediction() -> tuple[Any, list[str]]:
    from toeid.dynamics import predict

    robot, traj, _, _ = _walk()
    pred = predict(robot, traj)
    k = pred.joints.index("r_knee")
    rows = ["t_s,r_knee_Nm,l_knee_A"]
    rows += [f"{t!r},{p!r},{p / 5.9!r}" for t, p in zip(pred.t, pred.power[:, k], strict=True)]
    return pred, rows


@FUZZ
@given(data=st.data())
def test_a_mutated_measured_log_is_compared_or_refused_cleanly(
    tmp_path: Path, data: st.DataObject
) -> None:
    from toeid.dynamics.measured import compare_measured

    pred, rows = _prediction()
    path = tmp_path / "currents.csv"
    path.write_text(data.draw(mutated_table(rows)), encoding="utf-8")
    ki = data.draw(st.sampled_from([{}, {"l_knee": 5.9}]))
    got = clean_or_valid(lambda: compare_measured(pred, path, ki))
    if got is not None:
        assert all(np.isfinite(v["measured"]) for v in got.joints.values())
