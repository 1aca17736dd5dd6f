"""``toeid optimize`` says which free parameters its objective cannot determine."""

from __future__ import annotations

import math

import pytest
from test_sweep_design import write_design

from toeid.parallel import EngineOptions
from toeid.sweep import read_design
from toeid.sweep.determined import UNDETERMINED_FRACTION, determine_parameters
from toeid.sweep.optimize import OptimizeOptions, optimize_design
from toeid.sweep.search import SearchSpace

SPACE = SearchSpace(("stiffness", "damping"), (0.1, 1e-4), (300.0, 0.1), (True, True))
BEST = {"stiffness": 10.0, "damping": 2.257e-3}


def _valley(points, *, damping_weight):
    """Energy-like toy: a valley in log K, and in log C with the given weight."""
    return [
        1000.0
        + (math.log(p["stiffness"] / 10.0)) ** 2
        + damping_weight * (math.log(p["damping"] / 2.257e-3)) ** 2
        for p in points
    ]


def test_a_parameter_the_objective_is_flat_in_is_a_range_not_a_point():
    f_opt = _valley([BEST], damping_weight=0.0)[0]
    found = determine_parameters(SPACE, BEST, f_opt, lambda pts: _valley(pts, damping_weight=0))
    c, k = found["damping"], found["stiffness"]
    assert not c.determined and c.change_bound_pct == 0.0
    assert c.range == (1e-4, 0.1)
    assert c.statement().startswith("C is not determined by this objective within its bounds")
    assert "[0.0001, 0.1]" in c.statement()
    assert k.determined and k.change_bound_pct > 100 * UNDETERMINED_FRACTION
    assert k.statement().startswith("K = 10 N·m/rad")
    assert k.better is None  # the toy's optimum is the line's minimum


def test_the_verdict_is_absent_when_the_objective_moves_with_the_parameter():
    f_opt = _valley([BEST], damping_weight=1.0)[0]
    found = determine_parameters(SPACE, BEST, f_opt, lambda pts: _valley(pts, damping_weight=1))
    assert all(d.determined for d in found.values())
    assert "not determined" not in found["damping"].statement()
    # -20 % of C moves the toy most: (ln 0.8)² = 0.050 of 1000, 0.0050 %
    assert found["damping"].change_local_pct == pytest.approx(
        100 * math.log(0.8) ** 2 / 1000, rel=1e-9
    )


def test_the_threshold_is_the_stated_fraction_of_the_objective():
    # Over C's bound the toy moves by weight · (ln(0.1/2.257e-3))² ≈ weight · 14.4.
    spread = max(math.log(0.1 / 2.257e-3), math.log(2.257e-3 / 1e-4)) ** 2
    for weight, determined in ((0.9 * 0.5 / spread, False), (1.1 * 0.5 / spread, True)):
        f_opt = _valley([BEST], damping_weight=weight)[0]
        found = determine_parameters(
            SPACE, BEST, f_opt, lambda pts, w=weight: _valley(pts, damping_weight=w)
        )
        assert found["damping"].determined is determined  # 0.05 % of ~1000 is 0.5


def test_infeasible_line_points_are_left_out_and_a_lower_point_is_reported():
    def evaluate(points):
        out = _valley(points, damping_weight=0.0)
        return [math.nan if p["damping"] > 0.05 else f for p, f in zip(points, out, strict=True)]

    off = {"stiffness": 3.0, "damping": 2.257e-3}
    f_opt = _valley([off], damping_weight=0.0)[0]
    found = determine_parameters(SPACE, off, f_opt, evaluate)
    assert found["damping"].range[1] < 0.05  # the infeasible upper bound is not in the range
    k = found["stiffness"]
    assert k.better is not None and k.better[1] > 0
    assert "had not converged" in k.statement()


def test_a_real_optimisation_reports_its_determination(tmp_path):
    design = read_design(
        write_design(tmp_path, {"stiffness": "log:0.5:20:2", "damping": "log:0.0002:0.01:2"})
    )
    res = optimize_design(
        design, OptimizeOptions(maxiter=1, popsize=2, seed=1), engine=EngineOptions(workers=1)
    )
    assert set(res.determination) == {"stiffness", "damping"}
    d = res.to_dict()
    assert set(d["determination"]["damping"]) >= {
        "change_over_bounds_pct",
        "change_over_20pct_pct",
        "determined",
        "range",
        "statement",
    }
    assert d["determination"]["damping"]["threshold_pct"] == 100 * UNDETERMINED_FRACTION
    summary = res.summary()
    for det in res.determination.values():
        assert det.statement() in summary
    for name, (lo, hi) in res.undetermined.items():
        assert d["undetermined"][name] == [lo, hi]
        assert "(not determined)" in summary.splitlines()[2]
