"""A design's ``uncertainty: N``: the optimum's saving against the identified toe, paired."""

from __future__ import annotations

import math

import pytest
import yaml
from refusal import assert_refused
from test_sweep_design import TOE, write_design
from typer.testing import CliRunner

from toeid.errors import ParameterError
from toeid.parallel import EngineOptions
from toeid.params import read_toe_file, read_transmission_file
from toeid.sweep import prepare_inputs, read_design, run_sweep
from toeid.sweep.objectives import objective_value
from toeid.sweep.optimize import OptimizeOptions, optimize_design
from toeid.sweep.saving import pair_batch, paired_savings, saving_draws, saving_interval
from toeid_cli.main import app

#: The toe and the knee's transmission with a stated sd (the ankle pitch's has none).
TOE_SD = TOE + "  stiffness_sd: 0.02\n  damping_sd: 0.00004\n"
TRANSMISSION_SD = """schema: toeid/transmission/1
joints:
  knee:
    torque_constant: 2.5
    inertia: 0.787
    viscous: 5.375
    coulomb: 2.852
    fit:
      pooled_covariance_sd: {inertia: 0.05, viscous: 0.4, coulomb: 0.2}
      estimate_correlation: {J~C: 0.0, J~B: 0.0, C~B: 0.0}
  ankle_pitch: {torque_constant: 2.5, inertia: 0.787, viscous: 5.375, coulomb: 2.852}
"""
OPTIONS = OptimizeOptions(maxiter=1, popsize=2, seed=3)


def _design(folder, n=4, stated_sd=False):
    # the 10 ms step shows K up to 0.7525
    path = write_design(folder, {"stiffness": "0.5,0.75"}, uncertainty=n)
    if stated_sd:
        (folder / "toe.yaml").write_text(TOE_SD, encoding="utf-8")
        (folder / "transmission.yaml").write_text(TRANSMISSION_SD, encoding="utf-8")
    return read_design(path)


def _pairs(design, optimum, n, seed=7):
    """The draws' rows, evaluated here (the same task the engine ships)."""
    inputs = prepare_inputs(design, rigid=True)
    pairs, drawn = saving_draws(
        inputs,
        optimum=optimum,
        base=inputs.base_values,
        draws=n,
        seed=seed,
        toe=read_toe_file(design.toe).toe_joint,
        transmission=read_transmission_file(design.transmission),
        transmission_path=str(design.transmission),
    )
    rows = [r for _, r in pair_batch(inputs, list(enumerate(pairs)))]
    return inputs, rows, drawn


def test_files_without_a_stated_sd_give_the_deterministic_saving_bit_for_bit(tmp_path):
    design = _design(tmp_path)
    inputs, rows, _ = _pairs(design, {"stiffness": 0.74}, 3)
    from toeid.sweep.evaluate import evaluate_point

    base = evaluate_point(inputs, inputs.base_values)
    opt = evaluate_point(inputs, {"stiffness": 0.74})
    for b, o in rows:
        assert b.to_dict() == base.to_dict() and o.to_dict() == opt.to_dict()
    fb, fo = objective_value(base, "energy"), objective_value(opt, "energy")
    nominal = 100.0 * (fb - fo) / fb
    assert paired_savings(rows, "energy") == [nominal] * 3
    got = saving_interval(rows, "energy", drawn=(), seed=7)
    assert got.low == got.high == nominal and got.mean == pytest.approx(nominal, rel=1e-15)
    assert got.sd < 1e-15


def test_paired_draws_give_a_narrower_saving_than_unpaired_ones(tmp_path):
    """The transmission draw is common to both walks of a pair and cancels from the saving;
    pairing each identified-toe walk with another draw's optimum does not cancel it."""
    design = _design(tmp_path, stated_sd=True)
    _, rows, drawn = _pairs(design, {"stiffness": 0.74}, 6)
    assert {"toe.stiffness", "toe.damping", "knee.inertia"} <= set(drawn)
    paired = saving_interval(rows, "energy", drawn=drawn, seed=7)
    shifted = [(rows[i][0], rows[(i + 1) % len(rows)][1]) for i in range(len(rows))]
    unpaired = saving_interval(shifted, "energy", drawn=drawn, seed=7)
    assert paired.sd < 0.5 * unpaired.sd
    assert paired.low <= paired.mean <= paired.high


def test_optimize_reports_the_saving_with_its_interval(tmp_path):
    design = _design(tmp_path, n=3, stated_sd=True)
    res = optimize_design(design, OPTIONS, engine=EngineOptions(workers=1))
    s = res.saving
    assert s is not None and s.draws == 3 and s.seed == OPTIONS.seed
    assert s.low <= s.mean <= s.high and math.isfinite(s.sd)
    d = res.to_dict()["saving_uncertainty"]
    assert d["draws"] == 3 and d["interval_95_pct"] == [s.low, s.high]
    assert "paired draws" in res.summary()
    # the same seed draws the same parameters: the same interval
    again = optimize_design(design, OPTIONS, engine=EngineOptions(workers=1)).saving
    assert again == s


def test_without_the_key_nothing_is_drawn(tmp_path):
    design = read_design(write_design(tmp_path, {"stiffness": "0.5,20"}))
    assert design.uncertainty is None


@pytest.mark.parametrize("value", [1, 0, -3, 2.5, "ten", True])
def test_a_bad_number_of_draws_is_refused(tmp_path, value):
    path = write_design(tmp_path, {"stiffness": "0.5,20"}, uncertainty=value)
    with pytest.raises(ParameterError, match="uncertainty: expected a number of draws >= 2"):
        read_design(path)


def test_a_sweep_refuses_the_key_before_any_point_runs(tmp_path):
    design = _design(tmp_path)
    with pytest.raises(ParameterError, match="a sweep does not draw its points"):
        run_sweep(design, tmp_path / "out", engine=EngineOptions(workers=1))
    assert not (tmp_path / "out").exists() and not (tmp_path / "out.partial").exists()
    path = design.path
    assert_refused(
        ["sweep", str(path), "-o", str(tmp_path / "o"), "--workers", "1"],
        watch=[tmp_path],
        names=("uncertainty",),
    )


def test_the_cli_prints_the_interval(tmp_path):
    design = _design(tmp_path, n=2)
    out = tmp_path / "opt"
    result = CliRunner().invoke(
        app,
        [
            *("optimize", str(design.path), "-o", str(out)),
            *("--maxiter", "1", "--popsize", "2", "--workers", "1"),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "saving against the identified toe over 2 paired draws" in result.output
    summary = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))
    assert summary["saving_uncertainty"]["draws"] == 2


def test_a_draw_without_numbers_refuses_the_interval_rather_than_giving_nan(tmp_path):
    from toeid.errors import DataError
    from toeid.sweep.row import PointStatus, SweepRow

    design = _design(tmp_path)
    _, rows, _ = _pairs(design, {"stiffness": 0.74}, 2)
    base, _ = rows[1]
    lost = SweepRow({"stiffness": 0.74}, PointStatus.UNREACHABLE, "foot out of reach", base.joints)
    with pytest.raises(DataError, match=r"draw 2 of 2 gives no saving.*unreachable"):
        saving_interval([rows[0], (base, lost)], "energy", drawn=(), seed=7)
