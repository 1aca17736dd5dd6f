"""The prediction's plots split between processes: each drawn once, all of them written."""

from __future__ import annotations

import multiprocessing

import pytest

from toeid.dynamics.plots import PlotData, planned_plots, share
from toeid.dynamics.writer import PLOT_PROCESSES, Plotter


@pytest.fixture(scope="module")
def data() -> PlotData:
    from toeid.dynamics.prediction import predict
    from toeid.dynamics.trajectory import Trajectory
    from toeid.gait import plan_walk, read_gait_file
    from toeid.robot import load_robot

    robot = load_robot()
    traj = Trajectory.from_gait(plan_walk(robot, read_gait_file(None)))
    return PlotData(predict(robot, traj), None, None)


def test_every_plot_is_drawn_by_exactly_one_process_and_the_costliest_alone(data):
    plans = planned_plots(data)
    assert list(plans) == ["zmp.png", "torque_power.png", "energy.png"]
    parts = [share(plans, k, PLOT_PROCESSES) for k in range(PLOT_PROCESSES)]
    assert sorted(n for part in parts for n in part) == sorted(plans)
    assert parts[0] == ["torque_power.png"]  # 13 axes against 3 + 2
    assert share(plans, 0, 1) == list(plans)


def test_share_balances_any_costs():
    plans = {"a": 25.0, "b": 25.0, "c": 13.0, "d": 3.0, "e": 2.0}
    loads = [sum(plans[n] for n in share(plans, k, 2)) for k in range(2)]
    assert sorted(loads) == [30.0, 38.0]


@pytest.mark.parametrize("parallel", [True, False], ids=["children", "inline"])
def test_the_plotter_writes_every_planned_png(data, tmp_path, parallel):
    plotter = Plotter(parallel=parallel)
    plotter.send((tmp_path, data))
    names = plotter.result()
    assert sorted(names) == sorted(planned_plots(data))
    for name in names:
        head = (tmp_path / name).read_bytes()[:8]
        assert head == b"\x89PNG\r\n\x1a\n", name


def test_a_failing_child_raises_and_leaves_no_child_behind(data, tmp_path):
    plotter = Plotter(parallel=True)
    plotter.send((tmp_path / "missing" / "folder", data))
    with pytest.raises(RuntimeError, match="background job failed"):
        plotter.result()
    assert not multiprocessing.active_children()
