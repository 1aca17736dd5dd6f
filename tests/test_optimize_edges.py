"""An optimum beside infeasible points: determined or not is read from feasible points."""

from __future__ import annotations

import math

import pytest
from test_sweep_design import write_design

from toeid.parallel import EngineOptions
from toeid.sweep import read_design
from toeid.sweep.determined import EDGE_POINTS, determine_parameters
from toeid.sweep.optimize import OptimizeOptions, optimize_design
from toeid.sweep.search import SearchSpace

#: A cycle time axis, searched linearly; the optimum at its upper bound.
SPACE = SearchSpace(("cycle_time",), (0.3,), (1.6,), (False,))
BEST = {"cycle_time": 1.6}


def _energy(t):
    """Falls as the walk slows: 1000 J + 1000 J/s below 1.6 s."""
    return 1000.0 + 1000.0 * (1.6 - t)


def _feasible_above(limit):
    def evaluate(points):
        return [_energy(p["cycle_time"]) if p["cycle_time"] >= limit else math.nan for p in points]

    return evaluate


def test_an_optimum_whose_line_neighbours_are_infeasible_is_probed_towards_them():
    # Line points 0.3, 0.625, 0.95, 1.275 and the -20 % neighbour 1.28 are infeasible
    # (below 1.3 s); only the points between 1.28 and 1.6 can say how the energy moves.
    found = determine_parameters(SPACE, BEST, _energy(1.6), _feasible_above(1.3))["cycle_time"]
    nearest_infeasible = 1.6 * 0.8
    step = (1.6 - nearest_infeasible) / (EDGE_POINTS + 1)
    lowest = 1.6 - EDGE_POINTS * step  # 1.36 s, the last probe, feasible
    assert found.determined and not found.pinned
    assert found.feasible == pytest.approx((lowest, 1.6))
    assert found.change_bound_pct == pytest.approx(100 * (_energy(lowest) - 1000.0) / 1000.0)
    assert found.change_local_pct is None  # 1.28 s infeasible, +20 % is the bound itself
    assert found.range == (1.6, 1.6) and found.better is None
    statement = found.statement()
    assert statement.startswith("cycle_time = 1.6 s (objective changes 24 % over the feasible")
    assert "[1.36, 1.6] of [0.3, 1.6] s" in statement
    assert "no feasible point at ±20 %" in statement


def test_an_optimum_no_other_feasible_value_reaches_is_set_by_the_constraints():
    found = determine_parameters(SPACE, BEST, _energy(1.6), _feasible_above(1.59))["cycle_time"]
    assert found.determined and found.pinned and found.feasible == (1.6, 1.6)
    assert found.statement() == (
        "cycle_time = 1.6 s is set by the constraints: no other value tried in [0.3, 1.6] s "
        "meets them"
    )


def test_a_flat_feasible_line_is_still_not_determined():
    def evaluate(points):
        return [1000.0 if p["cycle_time"] >= 1.3 else math.nan for p in points]

    found = determine_parameters(SPACE, BEST, 1000.0, evaluate)["cycle_time"]
    assert not found.determined and found.range == pytest.approx((1.36, 1.6))


def test_a_gait_only_design_reports_the_sensitivity_of_the_toe_and_of_its_variable(tmp_path):
    design = read_design(write_design(tmp_path, {"heel_off_deg": "5,20"}))
    res = optimize_design(
        design, OptimizeOptions(maxiter=1, popsize=2, seed=1), engine=EngineOptions(workers=1)
    )
    expected = ["K-20%", "K+20%", "C-20%", "C+20%", "heel_off_deg-20%", "heel_off_deg+20%"]
    assert list(res.sensitivity) == expected
    heel = res.optimum.values["heel_off_deg"]
    tried = [r.values["heel_off_deg"] for r in res.evaluations]
    for factor in (0.8, 1.2):  # ±20 % of the optimum's, past a bound too
        assert any(v == pytest.approx(factor * heel, rel=1e-12) for v in tried)
    line = next(x for x in res.summary().splitlines() if x.startswith("sensitivity at"))
    for label in res.sensitivity:
        assert f"{label} " in line
    # each entry is the objective of its row against the optimum's, none left undefined
    f_opt = res.objective(res.optimum)
    for entry in res.sensitivity.values():
        assert entry["change_pct"] == pytest.approx(100 * (entry["objective"] - f_opt) / f_opt)
