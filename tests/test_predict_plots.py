"""The prediction's plots drawn in a child process: every PNG written, errors raised."""

from __future__ import annotations

import multiprocessing

import pytest

from toeid.dynamics.report import PredictionReport


@pytest.fixture(scope="module")
def report() -> PredictionReport:
    from toeid.dynamics.prediction import predict
    from toeid.dynamics.trajectory import Trajectory
    from toeid.gait import plan_walk, read_gait_file
    from toeid.robot import load_robot

    robot = load_robot()
    traj = Trajectory.from_gait(plan_walk(robot, read_gait_file(None)))
    return PredictionReport(predict(robot, traj), robot, traj, rigid=None, balance=None)


@pytest.mark.parametrize("parallel", [True, False], ids=["child", "inline"])
def test_every_plot_is_written_by_the_child_or_inline(report, tmp_path, monkeypatch, parallel):
    from toeid.dynamics import writer

    monkeypatch.setattr(writer, "spare_core", lambda: parallel)
    written = writer.write_prediction(tmp_path / "out", report, plotter=writer.start_plotter())
    pngs = sorted(p.name for p in written if p.suffix == ".png")
    assert pngs == ["energy.png", "torque_power.png", "zmp.png"]
    for p in written:
        if p.suffix == ".png":
            assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", p.name
    assert not multiprocessing.active_children()


def test_a_failing_plotting_child_raises_and_leaves_no_child(report, tmp_path, monkeypatch):
    from toeid.dynamics import writer

    monkeypatch.setattr(writer, "spare_core", lambda: True)
    plotter = writer.start_plotter()
    from toeid.dynamics.plots import PlotData

    plotter.send((tmp_path / "missing" / "folder", PlotData(report.prediction, None, None)))
    with pytest.raises(RuntimeError, match="background job failed"):
        plotter.result()
    assert not multiprocessing.active_children()
