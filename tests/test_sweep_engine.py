"""The sweep on a real Dask cluster (2 worker processes on TCP localhost) vs the serial run."""

from __future__ import annotations

import os
import signal

import pandas as pd
import pytest
from test_sweep_design import GRID_12, write_design

from toeid.parallel import EngineOptions
from toeid.parallel.engine import batch_size
from toeid.sweep import read_design, run_sweep, write_sweep


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    # The sweep's engine is the only client (as on a user's cluster).
    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=":0",
    ) as c:
        yield c


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    folder = tmp_path_factory.mktemp("serial")
    design = read_design(write_design(folder, GRID_12))
    run = run_sweep(design, folder / "out", engine=EngineOptions(workers=1, batch=1))
    return design, run


def test_the_serial_grid_has_a_row_per_point_with_its_status(serial):
    _, run = serial
    frame = run.to_frame()
    assert list(frame["point"]) == list(range(12))
    # K 7 and 20 ring too fast for the design's 10 ms step (K 0.7525 at most): error rows
    coarse = frame["stiffness"] > 0.7525
    assert set(frame.loc[coarse, "status"]) == {"error"}
    assert frame.loc[coarse, "message"].str.contains("too coarse for the passive toe").all()
    reach = (frame["stride_length"] == 0.4) & ~coarse
    assert set(frame.loc[~reach & ~coarse, "status"]) == {"unreachable"}
    assert frame.loc[~reach & ~coarse, "message"].str.contains("out of reach").all()
    assert frame.loc[~reach, "energy"].isna().all()
    narrow = reach & (frame["pelvis_sway_max"] == 0.02)
    assert set(frame.loc[narrow, "status"]) == {"unstable"}
    assert (frame.loc[narrow, "min_zmp_margin_m"] < 0).all()
    assert (frame.loc[narrow, "energy"] > 0).all()  # still computed
    good = reach & (frame["pelvis_sway_max"] == 0.09)
    assert set(frame.loc[good, "status"]) == {"ok"}
    assert (frame.loc[good, "min_zmp_margin_m"] > 0).all()
    # Joint-group energies (both legs) add up to the total, and so do the phases.
    joints = [c.removeprefix("peak_torque_") for c in frame if c.startswith("peak_torque_")]
    groups = sorted({j[2:] for j in joints})
    assert {"knee", "ankle_pitch", "hip_pitch"} <= set(groups) and len(joints) == 12
    rows = frame[good]
    by_group = rows[[f"energy_{g}" for g in groups]].sum(axis=1).to_numpy()
    assert by_group == pytest.approx(rows["energy"].to_numpy(), rel=1e-12)
    phases = rows[["energy_DS", "energy_SS_stance", "energy_SS_swing"]].sum(axis=1)
    assert phases.to_numpy() == pytest.approx(rows["energy"].to_numpy(), rel=1e-12)
    for g in groups:
        parts = rows[[f"energy_{g}_{ph}" for ph in ("DS", "SS_stance", "SS_swing")]].sum(axis=1)
        assert parts.to_numpy() == pytest.approx(rows[f"energy_{g}"].to_numpy(), rel=1e-12)


def test_a_two_worker_cluster_gives_the_serial_table_bit_for_bit(cluster, serial, tmp_path):
    c = cluster
    assert c.scheduler_address.startswith("tcp://127.0.0.1:")
    design, want = serial
    got = run_sweep(design, tmp_path / "out", engine=EngineOptions(scheduler=c.scheduler_address))
    assert got.where == c.scheduler_address and got.workers == 2
    pd.testing.assert_frame_equal(got.to_frame(), want.to_frame(), check_exact=True)
    written = write_sweep(tmp_path / "out", got, plots=False)
    table = pd.read_parquet(tmp_path / "out" / "points.parquet")
    pd.testing.assert_frame_equal(table, want.to_frame(), check_exact=True)
    assert not (tmp_path / "out.partial").exists()
    assert {p.name for p in written} == {"points.parquet", "summary.yaml"}


def test_a_worker_killed_mid_sweep_loses_no_point(cluster, serial, tmp_path):
    c = cluster
    design, want = serial
    victim = min(nanny.process.pid for nanny in c.workers.values())
    killed = []

    def kill_one(progress):
        if not killed and progress.done >= 2:
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    got = run_sweep(
        design,
        tmp_path / "out",
        engine=EngineOptions(scheduler=c.scheduler_address, batch=1),
        progress=kill_one,
    )
    assert killed
    assert len(got.rows) == 12 and got.computed == 12
    # Every point exactly once, with the serial run's numbers.
    pd.testing.assert_frame_equal(got.to_frame(), want.to_frame(), check_exact=True)
    c.wait_for_workers(2, timeout=60)  # the nanny restarts the killed worker


def test_tasks_last_a_few_seconds_and_balance_the_workers():
    # 3,000 points of 1.5 s on 8 workers: tasks of 2 points (3 s); 100 cheap points on 2
    # workers: at least 4 tasks per worker.
    assert batch_size(3000, 8, 1.5, 3.0) == 2
    assert batch_size(100, 2, 0.01, 3.0) == 13
    assert batch_size(5, 4, 10.0, 3.0) == 1


def _fails_at_two(shared, batch):
    return [(i, 1 / (2 - i)) for i, _ in batch]


def test_without_on_failure_the_first_failed_task_fails_the_run():
    from toeid.parallel import Engine, EngineOptions

    with Engine(EngineOptions(workers=1, batch=1)) as engine:
        handle = engine.share(None)
        items = [(i, None) for i in range(4)]
        with pytest.raises(ZeroDivisionError):
            engine.run(_fails_at_two, handle, items, point_seconds=0.01)
        got = engine.run(
            _fails_at_two, handle, items, point_seconds=0.01, on_failure=lambda item, err: -1.0
        )
    assert got == {0: 0.5, 1: 1.0, 2: -1.0, 3: -1.0}


def test_the_summary_says_why_points_failed_each_status_once(serial):
    from toeid.sweep.outputs import summary_text

    _, run = serial
    frame = run.to_frame()
    text = summary_text(run)
    for status in ("error", "unreachable", "unstable"):
        n = int((frame["status"] == status).sum())
        first = frame[frame["status"] == status].iloc[0]
        line = [s for s in text.splitlines() if s.startswith(f"status {status}: ")]
        assert len(line) == 1, text
        assert line[0].startswith(f"status {status}: {n} point(s), the first at ")
        assert line[0].endswith(first["message"])
    assert "status ok" not in text
