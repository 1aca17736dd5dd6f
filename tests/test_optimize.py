"""``toeid optimize``: the optimiser finds known optima; constraints and reports on real points."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from refusal import assert_refused
from test_sweep_design import write_design

from toeid.errors import ParameterError
from toeid.parallel import EngineOptions
from toeid.sweep import prepare_inputs, read_design
from toeid.sweep.objectives import candidate_cost, check_objective
from toeid.sweep.optimize import (
    OptimizeOptions,
    constraint_violation,
    objective_value,
    optimize_design,
)
from toeid.sweep.row import PHASES, GroupEnergy, JointMeasures, Measures, PointStatus, SweepRow
from toeid.sweep.search import SearchSpace, search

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


def _row(groups=("knee", "ankle_pitch", "ankle_roll", "hip_pitch"), status="ok", **kw):
    """A computed row of a two-legged robot with these joint groups (energies 3, 2, 0.5, 1 J;
    peak power 40 W right, 55 W left in the first group, 99 W elsewhere)."""
    energies = dict(zip(groups, (3.0, 2.0, 0.5, 1.0), strict=False))
    joints = tuple(f"{side}_{g}" for side in ("r", "l") for g in groups)
    peak = {f"r_{groups[0]}": 40.0, f"l_{groups[0]}": 55.0}
    fields = {
        "energy": 10.0,
        "positive_work": 6.0,
        "net_work": 1.0,
        "bus_energy": 4.0,
        "phases": dict.fromkeys(PHASES, 10.0 / 3),
        "groups": {g: GroupEnergy(e, dict.fromkeys(PHASES, e / 3)) for g, e in energies.items()},
        "joints": {j: JointMeasures(1.0, 50.0, peak.get(j, 99.0)) for j in joints},
        "min_zmp_margin_m": 0.008,
        "unstable_samples": 0,
        "infeasible_samples": 7,
        "samples": 100,
        "limit_violations": 1,
        "limit_violation": "r_knee torque",
        **kw,
    }
    return SweepRow({"stiffness": 1.0}, PointStatus(status), "", joints, Measures(**fields))


def test_objectives_and_constraints_read_the_row():
    row = _row()
    assert objective_value(row, "energy") == 10.0
    assert objective_value(row, "bus") == 4.0
    assert objective_value(row, "knee-ankle") == 5.5
    assert objective_value(row, "peak-knee-power") == 55.0
    v = constraint_violation(row, min_margin=0.010, ds_split="qp")
    assert v == {"margin": pytest.approx(0.002), "limits": 1.0, "ds_infeasible": 7.0, "failed": 0.0}
    assert constraint_violation(row, min_margin=0.005, ds_split="pinv")["ds_infeasible"] == 0.0
    failed = SweepRow({"stiffness": 1.0}, PointStatus.UNREACHABLE, "no IK", row.joints)
    assert constraint_violation(failed, min_margin=0, ds_split="pinv")["failed"]
    assert math.isnan(objective_value(failed, "knee-ankle"))
    # a table row and back: the same row, column for column
    assert SweepRow.from_dict(row.to_dict(), ["stiffness"], row.joints) == row


def test_an_objective_over_groups_the_robot_lacks_is_refused_not_scored_zero():
    """A robot whose legs name their joints otherwise (shin, foot) has no knee: knee-ankle
    and peak-knee-power refuse, naming its groups, where a sum over the groups found would
    score 0 J and make the optimiser take that point as the best."""
    row = _row(groups=("hip", "shin", "foot_pitch", "foot_roll"), limit_violations=0)
    assert objective_value(row, "energy") == 10.0
    for objective in ("knee-ankle", "peak-knee-power"):
        with pytest.raises(ParameterError, match=r"no joint group knee.*hip, shin, foot_pitch"):
            objective_value(row, objective)
        with pytest.raises(ParameterError, match="no joint group knee"):
            candidate_cost(row, OptimizeOptions(objective=objective, min_margin=0.005), "pinv")
        with pytest.raises(ParameterError, match=f"objective '{objective}'.*its groups: hip"):
            check_objective(objective, row.joints)
    # a knee but no ankle roll: knee-ankle still refuses rather than sum knee and pitch
    partial = _row(groups=("knee", "ankle_pitch", "hip_yaw", "hip_roll"))
    with pytest.raises(ParameterError, match="no joint group ankle_roll"):
        objective_value(partial, "knee-ankle")
    assert objective_value(partial, "peak-knee-power") == 55.0
    check_objective("energy", row.joints)  # energy and bus need no group
    check_objective("bus", row.joints)


def test_peak_knee_power_is_the_knee_group_not_any_name_holding_knee():
    row = _row(groups=("knee", "ankle_pitch", "ankle_roll", "kneecap"))
    joints = dict(row.measures.joints)
    joints["r_kneecap"] = JointMeasures(1.0, 50.0, 500.0)
    row = SweepRow(row.values, row.status, "", row.joints, replace(row.measures, joints=joints))
    assert objective_value(row, "peak-knee-power") == 55.0


def test_optimize_refuses_an_objective_the_robot_cannot_be_scored_on(tmp_path):
    """Refused before the search starts: the groups are checked on the prepared robot."""
    design = read_design(write_design(tmp_path, {"stiffness": "0.5,20"}))
    inputs = prepare_inputs(design, rigid=True)
    names = tuple(j.replace("knee", "shin") for j in inputs.robot.actuated_joints)
    renamed = replace(inputs, robot=replace(inputs.robot, actuated_joints=names))
    with pytest.raises(ParameterError, match=r"objective 'knee-ankle'.*no joint group knee"):
        optimize_design(
            design,
            OptimizeOptions(objective="knee-ankle"),
            engine=EngineOptions(workers=1),
            inputs=renamed,
        )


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
    feasible = [
        r for r in res.evaluations if res.feasible(r) and not math.isnan(r.values["stiffness"])
    ]
    # the search's points and the determination's lines (to every bound), before the
    # references and the ±20 % neighbours, which come last
    searched = res.evaluations[: -(3 + 4)]
    best = min((r for r in searched if res.feasible(r)), key=lambda r: r.energy)
    assert res.optimum.energy == best.energy and res.feasible(res.optimum)
    assert (
        0.5 <= res.optimum.values["stiffness"] <= 20
        and 2e-4 <= res.optimum.values["damping"] <= 1e-2
    )
    assert feasible
    base = res.base
    assert (base.values["stiffness"], base.values["damping"]) == (0.6938, 0.0004)
    assert res.saving_pct(base) == pytest.approx(
        100 * (base.energy - res.optimum.energy) / base.energy, rel=1e-12
    )
    assert res.rigid.status == "ok" and math.isnan(res.rigid.values["stiffness"])
    assert res.rigid.energy != res.optimum.energy
    assert set(res.sensitivity) == {"K-20%", "K+20%", "C-20%", "C+20%"}
    for move in res.sensitivity.values():
        if move["change_pct"] is not None:
            assert move["change_pct"] == pytest.approx(
                100 * (move["objective"] - res.optimum.energy) / res.optimum.energy
            )
    assert any(move["change_pct"] is not None for move in res.sensitivity.values())
    d = res.to_dict()
    assert d["schema"] == "toeid/optimize-result/1"
    assert d["search"]["variables"]["stiffness"] == {"lower": 0.5, "upper": 20.0, "log": True}
    assert "saving" in res.summary() and "active:" in res.summary()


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

    # a 0.5 ms step: the toe rings at up to 890 rad/s at K = 150, and a step must be a
    # tenth of its period or less
    axes = {"stiffness": "log:20:150:2"}
    design = read_design(write_design(tmp_path, axes, options={"dt": 0.0005}))
    inputs = prepare_inputs(design)
    grid = np.geomspace(20, 150, 25)
    energy = [evaluate_point(inputs, {"stiffness": float(k)}).energy for k in grid]
    i = int(np.argmin(energy))
    assert 0 < i < len(grid) - 1  # an interior minimum
    res = optimize_design(
        design, OptimizeOptions(maxiter=15, popsize=6), engine=EngineOptions(workers=2)
    )
    # The fine grid brackets the minimum to its spacing (8 %); refine by a parabola in log K.
    x, y = np.log(grid[i - 1 : i + 2]), np.array(energy[i - 1 : i + 2])
    a, b, _ = np.polyfit(x, y, 2)
    k_min = math.exp(-b / (2 * a))
    assert res.optimum.values["stiffness"] == pytest.approx(k_min, rel=0.02)
