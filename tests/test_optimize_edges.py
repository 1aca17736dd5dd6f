"""An optimum beside infeasible points: determined or not is read from feasible points."""

from __future__ import annotations

import math

import pytest
from test_sweep_design import write_design

from toeid.parallel import EngineOptions
from toeid.sweep import read_design
from toeid.sweep.determined import EDGE_POINTS, determine_parameters
from toeid.sweep.optimize import OptimizeOptions, _largest_batch, _neighbours, optimize_design
from toeid.sweep.search import SearchSpace

#: A cycle time axis, searched linearly; the optimum at its upper bound.
SPACE = SearchSpace(("cycle_time",), (0.3,), (1.6,), (False,))
BEST = {"cycle_time": 1.6}
#: Its local step below the optimum: 20 % of the bound span, 1.6 - 0.26 s.
BELOW = 1.6 - 0.2 * 1.3


def _energy(t):
    """Falls as the walk slows: 1000 J + 1000 J/s below 1.6 s."""
    return 1000.0 + 1000.0 * (1.6 - t)


def _feasible_above(limit):
    def evaluate(points):
        return [_energy(p["cycle_time"]) if p["cycle_time"] >= limit else math.nan for p in points]

    return evaluate


def test_an_optimum_whose_line_neighbours_are_infeasible_is_probed_towards_them():
    # Line points 0.3, 0.625, 0.95, 1.275 and the neighbour 1.34 (-20 % of the span) are
    # infeasible (below 1.35 s); only the points between 1.34 and 1.6 can say how the
    # energy moves.
    found = determine_parameters(SPACE, BEST, _energy(1.6), _feasible_above(1.35))["cycle_time"]
    step = (1.6 - BELOW) / (EDGE_POINTS + 1)
    lowest = 1.6 - EDGE_POINTS * step  # 1.405 s, the last probe, feasible
    assert found.determined and not found.pinned
    assert found.feasible == pytest.approx((lowest, 1.6))
    assert found.change_bound_pct == pytest.approx(100 * (_energy(lowest) - 1000.0) / 1000.0)
    assert found.change_local_pct is None  # 1.34 s infeasible, the step up is the bound itself
    assert found.range == (1.6, 1.6) and found.better is None
    statement = found.statement()
    assert statement.startswith("cycle_time = 1.6 s (objective changes 20 % over the feasible")
    assert "[1.405, 1.6] of [0.3, 1.6] s" in statement
    assert "no feasible point at ±20 % of the bound span" in statement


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
    assert not found.determined and found.range == pytest.approx((BELOW, 1.6))


#: A linear axis through 0 (degrees), with K and C searched.
SIGNED = SearchSpace(
    ("stiffness", "damping", "swing_pitch_deg"),
    (0.1, 1e-4, -10.0),
    (300.0, 0.1, 10.0),
    (True, True, False),
)
TOE = {"stiffness": 1.0, "damping": 1e-3}


def test_a_linear_axis_at_zero_moves_by_a_fifth_of_its_span():
    moves = dict(_neighbours(SIGNED, {**TOE, "swing_pitch_deg": 0.0}, TOE))
    assert moves["swing_pitch_deg-20%span"]["swing_pitch_deg"] == pytest.approx(-4.0)
    assert moves["swing_pitch_deg+20%span"]["swing_pitch_deg"] == pytest.approx(4.0)
    assert moves["K-20%"]["stiffness"] == pytest.approx(0.8)
    assert moves["C+20%"]["damping"] == pytest.approx(1.2e-3)
    for label, point in moves.items():  # each moves one variable
        assert sum(point[n] != v for n, v in {**TOE, "swing_pitch_deg": 0.0}.items()) == 1, label


def test_a_linear_step_stops_at_the_bound_and_a_step_it_leaves_at_the_optimum_is_not_sent():
    near = dict(_neighbours(SIGNED, {**TOE, "swing_pitch_deg": 8.0}, TOE))
    assert near["swing_pitch_deg+20%span"]["swing_pitch_deg"] == 10.0
    at = dict(_neighbours(SIGNED, {**TOE, "swing_pitch_deg": 10.0}, TOE))
    assert at["swing_pitch_deg-20%span"]["swing_pitch_deg"] == pytest.approx(6.0)
    assert "swing_pitch_deg+20%span" not in at
    # K and C step past a bound as they are (what the bound holds back)
    top = dict(_neighbours(SIGNED, {**TOE, "stiffness": 300.0, "swing_pitch_deg": 0.0}, TOE))
    assert top["K+20%"]["stiffness"] == pytest.approx(360.0)


def test_a_gait_only_design_reports_the_sensitivity_of_the_toe_and_of_its_variable(tmp_path):
    # 5 ms: the K+20 % neighbour (0.833 N·m/rad) rings too fast for 10 ms (K <= 0.7525)
    design = read_design(write_design(tmp_path, {"heel_off_deg": "5,20"}, options={"dt": 0.005}))
    opts = OptimizeOptions(method="nelder-mead", maxiter=1, seed=1)
    runs = []
    res = optimize_design(
        design, opts, engine=EngineOptions(workers=1), progress=lambda p: runs.append(p.total)
    )
    labels = ["K-20%", "K+20%", "C-20%", "C+20%", "heel_off_deg-20%span", "heel_off_deg+20%span"]
    assert list(res.sensitivity) == [k for k in labels if k in res.sensitivity]
    assert labels[:4] == list(res.sensitivity)[:4]
    heel = res.optimum.values["heel_off_deg"]
    tried = [r.values["heel_off_deg"] for r in res.evaluations]
    for label, step in (("heel_off_deg-20%span", -3.0), ("heel_off_deg+20%span", 3.0)):
        moved = min(max(heel + step, 5.0), 20.0)  # 20 % of the 15° span, within the bounds
        assert (label in res.sensitivity) is (moved != heel)
        assert any(v == pytest.approx(moved, rel=1e-12) for v in tried)
    line = next(x for x in res.summary().splitlines() if x.startswith("sensitivity at"))
    for label in res.sensitivity:
        assert f"{label} " in line
    # each entry is the objective of its row against the optimum's, none left undefined
    f_opt = res.objective(res.optimum)
    for entry in res.sensitivity.values():
        assert entry["change_pct"] == pytest.approx(100 * (entry["objective"] - f_opt) / f_opt)
    # the engine is sized for the largest batch: the references and the neighbours (9)
    assert 3 + len(res.sensitivity) in runs
    assert max(runs) == _largest_batch(res.space, opts, design) == 3 + 2 * 3
