"""The prediction's plots drawn in a child process: every PNG written, errors raised."""

from __future__ import annotations

import multiprocessing

import numpy as np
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

    plotter.send(PlotData(None, None, None))  # type: ignore[arg-type]  # no prediction to draw
    with pytest.raises(RuntimeError, match="background job failed"):
        plotter.result()
    assert not multiprocessing.active_children()


def test_plots_drawn_into_prepared_frames_are_the_images_of_fresh_ones(report, tmp_path):
    from PIL import Image

    from toeid.dynamics.plots import PlotData, prepare_frames, write_plots

    data = PlotData(report.prediction, report.prediction, None)  # with "rigid" lines
    fresh, ahead = tmp_path / "fresh", tmp_path / "ahead"
    fresh.mkdir()
    ahead.mkdir()
    frames = prepare_frames(report.prediction.joints)
    names = write_plots(fresh, data)
    assert write_plots(ahead, data, frames=frames) == names
    assert not frames  # every frame used, and used once
    for name in names:
        a = np.asarray(Image.open(fresh / name))
        b = np.asarray(Image.open(ahead / name))
        assert a.shape == b.shape and a.std() > 0, name
        np.testing.assert_array_equal(a, b, err_msg=name)


def test_frames_laid_out_for_other_joints_are_not_used(report, tmp_path):
    from toeid.dynamics.plots import PlotData, prepare_frames, write_plots

    other = prepare_frames(["r_knee", "l_knee"])
    write_plots(tmp_path, PlotData(report.prediction, None, None), frames=other)
    assert len(other) == 3


def test_the_run_hands_the_plots_their_data_before_the_report_is_written(tmp_path, monkeypatch):
    from toeid.dynamics import PredictOptions, run_prediction, writer

    monkeypatch.setattr(writer, "spare_core", lambda: False)  # inline: the order is visible
    plotter = writer.start_plotter()
    assert not plotter.sent
    report = run_prediction(options=PredictOptions(), plotter=plotter)
    assert plotter.sent  # sent by the run, once
    written = writer.write_prediction(tmp_path / "out", report, plotter=plotter)
    assert sorted(p.name for p in written if p.suffix == ".png") == [
        "energy.png",
        "torque_power.png",
        "zmp.png",
    ]
    with pytest.raises(RuntimeError, match="sent already"):
        plotter.send(None)  # type: ignore[arg-type]
