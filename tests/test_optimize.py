"""``toeid optimize``: the optimiser finds known optima; constraints and reports on real points."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import yaml
from refusal import assert_refused
from test_sweep_design import write_design
from typer.testing import CliRunner

from toeid.parallel import EngineOptions
from toeid.sweep import read_design
from toeid.sweep.optimize import (
    OptimizeOptions,
    constraint_violation,
    objective_value,
    optimize_design,
)
from toeid.sweep.search import SearchSpace, search
from toeid_cli.main import app

K_STAR = 7.3


def _toy(values):
    """A smooth, non-quadratic valley in log K with a ripple: argmin near, not at, K*."""
    x = math.log(values["stiffness"])
    return (x - math.log(K_STAR)) ** 2 + 0.1 * math.sin(3 * x)


@pytest.mark.parametrize("method", ["differential-evolution", "nelder-mead"])
def test_the_optimiser_lands_within_2_percent_of_the_brute_force_argmin(method):
    space = SearchSpace(("stiffness",), (0.1,), (100.0,), (True,))
    batches = []

    def many(points):
        batches.append(len(points))
        return [_toy(p) for p in points]

    found = search(many, space, method=method, maxiter=40, popsize=10, start={"stiffness": 1.0})
    grid = np.geomspace(0.1, 100.0, 200_001)
    best = grid[np.argmin([_toy({"stiffness": k}) for k in grid])]
    assert found.values["stiffness"] == pytest.approx(best, rel=0.02)
    assert found.evaluations == sum(batches)  # every point evaluated once
    if method == "differential-evolution":
        assert max(batches) >= 10  # a generation is one parallel batch


def test_a_two_variable_search_finds_a_known_optimum_in_log_k_and_c():
    space = SearchSpace(("stiffness", "damping"), (0.1, 1e-5), (100.0, 0.1), (True, True))

    def many(points):
        return [
            (math.log(p["stiffness"] / 3.0)) ** 2 + (math.log(p["damping"] / 2e-3)) ** 2
            for p in points
        ]

    found = search(many, space, maxiter=60, popsize=12, tol=1e-8)
    assert found.values["stiffness"] == pytest.approx(3.0, rel=0.02)
    assert found.values["damping"] == pytest.approx(2e-3, rel=0.02)


def test_objectives_and_constraints_read_the_row():
    row = {
        "status": "ok",
        "energy": 10.0,
        "bus_energy": 4.0,
        "energy_knee": 3.0,
        "energy_ankle_pitch": 2.0,
        "energy_ankle_roll": 0.5,
        "peak_power_r_knee": 40.0,
        "peak_power_l_knee": 55.0,
        "peak_power_r_hip_pitch": 99.0,
        "min_zmp_margin_m": 0.008,
        "limit_violations": 1,
        "infeasible_samples": 7,
    }
    assert objective_value(row, "energy") == 10.0
    assert objective_value(row, "bus") == 4.0
    assert objective_value(row, "knee-ankle") == 5.5
    assert objective_value(row, "peak-knee-power") == 55.0
    v = constraint_violation(row, min_margin=0.010, ds_split="qp")
    assert v == {"margin": pytest.approx(0.002), "limits": 1.0, "ds_infeasible": 7.0, "failed": 0.0}
    assert constraint_violation(row, min_margin=0.005, ds_split="pinv")["ds_infeasible"] == 0.0
    assert constraint_violation({**row, "status": "unreachable"}, min_margin=0, ds_split="pinv")[
        "failed"
    ]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    folder = tmp_path_factory.mktemp("opt")
    design = read_design(
        write_design(folder, {"stiffness": "log:0.5:20:2", "damping": "log:0.0002:0.01:2"})
    )
    options = OptimizeOptions(maxiter=2, popsize=3, seed=1)
    return folder, optimize_design(design, options, engine=EngineOptions(workers=1))


def test_the_optimum_is_the_best_feasible_point_and_the_savings_follow(small):
    _, res = small
    feasible = [r for r in res.evaluations if res.feasible(r) and not math.isnan(r["stiffness"])]
    # the references, ±20 % and the determination lines (7 points per variable) come last
    search_rows = res.evaluations[: -(3 + 4 + 2 * 7)]
    best = min((r for r in search_rows if res.feasible(r)), key=lambda r: r["energy"])
    assert res.optimum["energy"] == best["energy"] and res.feasible(res.optimum)
    assert 0.5 <= res.optimum["stiffness"] <= 20 and 2e-4 <= res.optimum["damping"] <= 1e-2
    assert feasible
    base = res.base
    assert (base["stiffness"], base["damping"]) == (0.6938, 0.0004)
    assert res.saving_pct(base) == pytest.approx(
        100 * (base["energy"] - res.optimum["energy"]) / base["energy"], rel=1e-12
    )
    assert res.rigid["status"] == "ok" and math.isnan(res.rigid["stiffness"])
    assert res.rigid["energy"] != res.optimum["energy"]
    assert set(res.sensitivity) == {"K-20%", "K+20%", "C-20%", "C+20%"}
    k_up = res.sensitivity["K+20%"]
    assert k_up["change_pct"] == pytest.approx(
        100 * (k_up["objective"] - res.optimum["energy"]) / res.optimum["energy"]
    )
    d = res.to_dict()
    assert d["schema"] == "toeid/optimize-result/1"
    assert d["search"]["variables"]["stiffness"] == {"lower": 0.5, "upper": 20.0, "log": True}
    assert "saving" in res.summary() and "active:" in res.summary()


def test_a_margin_no_point_reaches_is_reported_as_infeasible(tmp_path):
    path = write_design(tmp_path, {"stiffness": "log:0.5:20:2"})
    out = tmp_path / "out"
    res = CliRunner().invoke(
        app,
        [
            "optimize",
            str(path),
            "-o",
            str(out),
            "--workers",
            "1",
            "--maxiter",
            "1",
            "--popsize",
            "2",
            "--min-margin",
            "500",
        ],
    )
    assert res.exit_code == 0, res.output
    assert "NO FEASIBLE POINT FOUND" in res.stdout
    summary = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))
    assert summary["optimum"]["feasible"] is False
    assert summary["constraints"]["min_zmp_margin_m"] == 0.5
    table = pd.read_parquet(out / "evaluations.parquet")
    assert not table["feasible"].any() and len(table) == summary["search"]["evaluations"]


def test_bad_optimize_options_are_refused(tmp_path):
    path = write_design(tmp_path, {"stiffness": "log:0.5:20:2"})
    assert_refused(
        ["optimize", str(path), "-o", str(tmp_path / "o"), "--objective", "joules"],
        watch=[tmp_path],
        names=["--objective", "'joules'"],
    )
    fixed = write_design(tmp_path, {"stiffness": 3.0}, name="fixed.yaml")
    assert_refused(
        ["optimize", str(fixed), "-o", str(tmp_path / "o"), "--workers", "1"],
        watch=[tmp_path],
        names=["nothing to optimise"],
    )


@pytest.mark.long
def test_on_a_real_k_line_the_optimiser_finds_the_brute_force_minimum(tmp_path):
    from toeid.sweep import prepare_inputs
    from toeid.sweep.evaluate import evaluate_point

    design = read_design(write_design(tmp_path, {"stiffness": "log:20:150:2"}))
    inputs = prepare_inputs(design)
    grid = np.geomspace(20, 150, 25)
    energy = [evaluate_point(inputs, {"stiffness": float(k)})["energy"] for k in grid]
    i = int(np.argmin(energy))
    assert 0 < i < len(grid) - 1  # an interior minimum
    res = optimize_design(
        design, OptimizeOptions(maxiter=15, popsize=6), engine=EngineOptions(workers=2)
    )
    # The fine grid brackets the minimum to its spacing (8 %); refine by a parabola in log K.
    x, y = np.log(grid[i - 1 : i + 2]), np.array(energy[i - 1 : i + 2])
    a, b, _ = np.polyfit(x, y, 2)
    k_min = math.exp(-b / (2 * a))
    assert res.optimum["stiffness"] == pytest.approx(k_min, rel=0.02)
