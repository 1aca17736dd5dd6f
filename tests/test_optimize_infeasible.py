"""``toeid optimize`` refuses a search in which no candidate meets the constraints."""

from __future__ import annotations

import pytest
from refusal import assert_refused
from test_sweep_design import write_design

from toeid.errors import InfeasibleError
from toeid.parallel import EngineOptions
from toeid.sweep import read_design
from toeid.sweep.optimize import OptimizeOptions, optimize_design

#: A margin no walk on the shipped robot reaches: its soles are 0.26 m long.
UNREACHABLE_MM = 1000.0


def test_a_margin_no_candidate_reaches_is_refused_with_the_best_margin_reached(tmp_path):
    design = read_design(write_design(tmp_path, {"stiffness": "log:0.5:20:2"}))
    with pytest.raises(InfeasibleError) as caught:
        optimize_design(
            design,
            OptimizeOptions(min_margin=UNREACHABLE_MM * 1e-3, maxiter=1, popsize=2),
            engine=EngineOptions(workers=1),
        )
    best = caught.value.row
    message = str(caught.value)
    assert message.startswith(f"no design meets ZMP margin >= {UNREACHABLE_MM:g} mm")
    # the best margin is the reported row's, and no row is feasible: it is below the target
    assert f"(best {best.min_zmp_margin_m * 1e3:.1f} mm at stiffness " in message
    assert 0 < best.min_zmp_margin_m < UNREACHABLE_MM * 1e-3
    assert "lower min_margin or widen the axes of" in message


def test_the_command_exits_2_and_writes_nothing(tmp_path):
    path = write_design(tmp_path, {"stiffness": "log:0.5:20:2"})
    out = tmp_path / "out"
    args = ["optimize", str(path), "-o", str(out), "--workers", "1", "--maxiter", "1"]
    assert_refused(
        [*args, "--popsize", "2", "--min-margin", f"{UNREACHABLE_MM:g}"],
        watch=[tmp_path],
        names=["no design meets ZMP margin >= 1000 mm", "lower --min-margin", "design.yaml"],
    )
    assert not out.exists()
