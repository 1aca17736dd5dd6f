"""``toeid predict --uncertainty N``: the parameter files' uncertainty through the prediction."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from conftest import DATA
from typer.testing import CliRunner

from toeid.dynamics import PredictOptions, run_prediction
from toeid.dynamics.draws import parameter_distribution
from toeid.dynamics.uncertainty import headline_numbers
from toeid.params import read_toe_file, read_transmission_file
from toeid_cli.main import app

TOE = """schema: toeid/toe/1
toe_joint:
  stiffness: 0.6938
  damping: 0.0004
  inertia: 1.906e-4
  natural_frequency: 60.3324
  damping_ratio: 0.0181
"""

#: One entry per joint group; sds under ``fit`` and trials added per test.
ENTRY = {"torque_constant": 2.5, "inertia": 0.787, "viscous": 5.375, "coulomb": 2.852}


def _transmission(knee_fit=None, knee_trials=None):
    knee = dict(ENTRY)
    if knee_fit is not None:
        knee["fit"] = knee_fit
    if knee_trials is not None:
        knee["trials"] = knee_trials
    body = {"schema": "toeid/transmission/1", "joints": {"knee": knee, "ankle_pitch": ENTRY}}
    return yaml.safe_dump(body, sort_keys=False)


def _fit_sd(inertia=0.0, viscous=0.0, coulomb=0.0, **corr):
    return {
        "pooled_covariance_sd": {"inertia": inertia, "viscous": viscous, "coulomb": coulomb},
        "estimate_correlation": {"J~C": 0.0, "J~B": 0.0, "C~B": 0.0, **corr},
    }


@pytest.fixture
def gait(tmp_path):
    """The shipped gait cut to two steps at dt 10 ms."""
    body = yaml.safe_load((DATA / "gaits" / "paper_experiment.yaml").read_text(encoding="utf-8"))
    body.update(steps=2, start_time=0.3, stop_time=0.3, dt=0.01)
    path = tmp_path / "gait.yaml"
    path.write_text(yaml.safe_dump(body), encoding="utf-8")
    return path


def _files(tmp_path, toe=TOE, transmission=None):
    tp = tmp_path / "toe.yaml"
    tp.write_text(toe, encoding="utf-8")
    trp = tmp_path / "transmission.yaml"
    trp.write_text(transmission or _transmission(), encoding="utf-8")
    return tp, trp


def _predict(gait, toe_path, tr_path, **opts):
    return run_prediction(
        gait_file=gait,
        toe=read_toe_file(toe_path),
        toe_path=toe_path,
        transmission=read_transmission_file(tr_path),
        transmission_path=tr_path,
        options=PredictOptions(**opts),
    )


def _toe_with(**extra):
    return TOE + "".join(f"  {k}: {v}\n" for k, v in extra.items())


def _toe(folder, text):
    path = folder / "toe.yaml"
    path.write_text(text, encoding="utf-8")
    return read_toe_file(path).toe_joint


# -- the draws --------------------------------------------------------------------------


def test_draws_with_zero_sd_keep_every_value_exactly(tmp_path):
    toe = _toe(tmp_path, TOE)
    dist = parameter_distribution(toe, None)
    x = dist.draw(5, np.random.default_rng(0))
    assert np.array_equal(x, np.tile(dist.mean, (5, 1)))


def test_an_sd_as_large_as_its_value_is_said_to_cut_the_normal(tmp_path, caplog):
    """K 0.694 with sd 1.5: a third of the normal's draws are K <= 0 and are drawn again."""
    big = parameter_distribution(_toe(tmp_path, _toe_with(stiffness_sd=1.5)), None)
    with caplog.at_level("WARNING", logger="toeid.dynamics.draws"):
        x = big.draw(200, np.random.default_rng(1))
    assert np.all(x[:, 0] > 0)
    said = [r.getMessage() for r in caplog.records]
    assert len(said) == 1 and "the normal draws of toe K 32 % (sd 1.5 on 0.6938)" in said[0]
    caplog.clear()
    small = parameter_distribution(_toe(tmp_path, _toe_with(stiffness_sd=0.01)), None)
    with caplog.at_level("WARNING", logger="toeid.dynamics.draws"):
        small.draw(200, np.random.default_rng(1))
    assert not caplog.records


def test_the_toe_files_correlation_is_drawn_and_without_it_k_and_c_are_independent(tmp_path):
    with_rho = _toe(
        tmp_path, _toe_with(stiffness_sd=0.01, damping_sd=1e-5, stiffness_damping_correlation=0.8)
    )
    x = parameter_distribution(with_rho, None).draw(4000, np.random.default_rng(1))
    assert np.corrcoef(x.T)[0, 1] == pytest.approx(0.8, abs=0.03)
    np.testing.assert_allclose(x.std(axis=0, ddof=1), [0.01, 1e-5], rtol=0.05)
    without = parameter_distribution(
        _toe(tmp_path, _toe_with(stiffness_sd=0.01, damping_sd=1e-5)), None
    )
    assert "independent" in without.sources["toe"]
    assert np.corrcoef(without.draw(4000, np.random.default_rng(2)).T)[0, 1] == pytest.approx(
        0.0, abs=0.05
    )


def test_the_trial_spread_is_used_where_the_trials_disagree_more_than_the_fit_says(tmp_path):
    trials = [
        {"inertia": 0.78 + 0.01 * k, "viscous": 5.3 + 0.05 * k**2, "coulomb": 2.8 + 0.02 * k}
        for k in range(5)
    ]
    agree = _fit_sd(inertia=0.5, viscous=5.0, coulomb=2.0)
    disagree = _fit_sd(inertia=1e-4, viscous=1e-3, coulomb=1e-3, **{"C~B": -0.8})
    for fit, word in ((agree, "pooled fit"), (disagree, "trial spread")):
        _, tr = _files(tmp_path, transmission=_transmission(fit, trials))
        dist = parameter_distribution(None, read_transmission_file(tr))
        assert dist.sources["knee"].startswith(word)
        assert dist.sources["ankle_pitch"].startswith("no sd stated")
    spread = np.cov(np.array([[t[k] for k in ("inertia", "viscous", "coulomb")] for t in trials]).T)
    np.testing.assert_array_equal(dist.covariance[:3, :3], spread)
    _, tr = _files(tmp_path, transmission=_transmission(disagree))
    cov = parameter_distribution(None, read_transmission_file(tr)).covariance
    assert cov[1, 2] == pytest.approx(-0.8 * 1e-3 * 1e-3)


def test_the_same_seed_gives_the_same_draws_and_another_seed_others(tmp_path):
    dist = parameter_distribution(_toe(tmp_path, _toe_with(stiffness_sd=0.01)), None)
    a, b = (dist.draw(6, np.random.default_rng(7)) for _ in range(2))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, dist.draw(6, np.random.default_rng(8)))


# -- through the prediction ---------------------------------------------------------------


def test_with_sd_zero_every_draw_is_the_deterministic_prediction_bit_for_bit(tmp_path, gait):
    toe, tr = _files(tmp_path)
    report = _predict(gait, toe, tr, compare_rigid=True, uncertainty=3, seed=0, workers=1)
    u = report.uncertainty
    nominal = headline_numbers(report.prediction)
    nominal_rigid = headline_numbers(report.rigid)
    assert all(d == nominal for d in u.toes_draws)
    assert all(d == nominal_rigid for d in u.rigid_draws)
    assert all(s.sd == 0.0 for s in u.toes.values())
    assert report.to_dict()["uncertainty"]["toes"]["energy"]["nominal"] == nominal["energy"]


def test_one_parameter_varied_takes_all_the_variance_and_its_sd_is_the_linear_one(tmp_path, gait):
    sigma = 0.05  # knee C [A·s/rad], about 1 % of it: a small-perturbation regime
    toe, tr = _files(tmp_path, transmission=_transmission(_fit_sd(viscous=sigma)))
    report = _predict(gait, toe, tr, compare_rigid=True, uncertainty=12, seed=3, workers=1)
    u = report.uncertainty
    energy = u.toes["energy"]
    assert energy.dominant == "knee.viscous"
    assert energy.shares["knee.viscous"] > 0.999
    # Finite-difference sensitivity ∂E/∂C from two deterministic runs at C ± σ.
    ends = []
    for sign in (-1, 1):
        entry = {**ENTRY, "viscous": ENTRY["viscous"] + sign * sigma}
        body = {"schema": "toeid/transmission/1", "joints": {"knee": entry, "ankle_pitch": ENTRY}}
        sub = tmp_path / f"fd{sign}"
        sub.mkdir()
        t2, tr2 = _files(sub, transmission=yaml.safe_dump(body))
        ends.append(_predict(gait, t2, tr2).prediction.totals()["energy"])
    slope = (ends[1] - ends[0]) / (2 * sigma)
    drawn = u.draws[:, u.distribution.names.index("knee.viscous")]
    # Against the drawn C's own sd, the only difference left is the response's curvature.
    assert energy.sd == pytest.approx(abs(slope) * np.std(drawn, ddof=1), rel=0.01)
    # Against the file's sd, within the Monte Carlo error of an sd from 12 draws.
    assert abs(energy.sd - abs(slope) * sigma) < 3 * energy.sd_mc_error
    # Paired toed − rigid: the same transmission draw on both walks cancels most of it.
    diff = u.difference["energy"]
    assert diff.sd < 0.5 * diff.unpaired_sd
    lo, hi = diff.interval_95
    assert lo < diff.nominal < hi


def test_a_real_local_cluster_gives_the_serial_draws_for_a_fixed_seed(tmp_path, gait):
    toe, tr = _files(
        tmp_path,
        toe=_toe_with(stiffness_sd=0.02, damping_sd=2e-5),
        transmission=_transmission(_fit_sd(inertia=0.01, viscous=0.05, coulomb=0.03)),
    )
    serial = _predict(gait, toe, tr, uncertainty=4, seed=11, workers=1).uncertainty
    cluster = _predict(gait, toe, tr, uncertainty=4, seed=11, workers=2).uncertainty
    assert cluster.where.startswith("local cluster")
    assert serial.where == "serial"
    assert np.array_equal(serial.draws, cluster.draws)
    assert serial.toes_draws == cluster.toes_draws
    assert math.isfinite(serial.toes["energy"].sd) and serial.toes["energy"].sd > 0


# -- the command line ---------------------------------------------------------------------


def _cli(tmp_path, gait, *extra):
    toe, tr = _files(tmp_path)
    args = ["predict", "--toe", toe, "--transmission", tr, "--gait", gait, "--no-plots"]
    return CliRunner().invoke(app, [*map(str, args), "-o", str(tmp_path / "out"), *extra])


@pytest.mark.parametrize("n", ["0", "1", "-3"])
def test_fewer_than_two_draws_are_refused_in_one_line(tmp_path, gait, n):
    result = _cli(tmp_path, gait, "--uncertainty", n)
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "--uncertainty" in lines[0] and ">= 2" in lines[0]
    assert not (tmp_path / "out").exists()


def test_seed_without_uncertainty_is_refused_in_one_line(tmp_path, gait):
    result = _cli(tmp_path, gait, "--seed", "3")
    assert result.exit_code == 2
    assert len(result.output.strip().splitlines()) == 1 and "--uncertainty" in result.output


def test_the_command_writes_and_prints_the_uncertainty_section(tmp_path, gait):
    result = _cli(tmp_path, gait, "--uncertainty", "2", "--seed", "5", "--workers", "1")
    assert result.exit_code == 0, result.output
    assert "uncertainty: 2 draws" in result.output and "95 % interval" in result.output
    summary = yaml.safe_load((tmp_path / "out" / "summary.yaml").read_text(encoding="utf-8"))
    section = summary["uncertainty"]
    assert section["draws"] == 2 and section["seed"] == 5
    assert set(section["toes"]["energy"]) >= {"mean", "sd", "interval_95", "variance_share"}
    assert summary["provenance"]["options"]["uncertainty"] == 2
    # One aligned table: every row as wide as its header, cells apart.
    lines = result.output.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("quantity"))
    table = lines[start : lines.index("", start)]
    assert len(table) > 5
    ends = {ln.rindex("]") for ln in table[1:]}  # the interval's, right-aligned
    assert len(ends) == 1 and table[0].index("interval") + len("interval") - 1 == ends.pop()


def test_the_table_keeps_long_numbers_apart():
    from toeid.io.aligned import aligned

    rows = [
        ["quantity", "nominal", "mean", "sd", "95 % interval", "dominant (share)"],
        ["energy hip_yaw [J]", "-0.000515486", "-0.00051548", "8.3e-08", "[-1, 1]", "toe K"],
        ["energy [J]", "56.2", "56.1", "0.04", "[56.1, 56.3]", "knee C (0.69)"],
    ]
    lines = aligned(rows, left=(0, 5))
    assert "-0.000515486  -0.00051548" in lines[1]
    assert len({len(ln.rstrip()) for ln in lines[:1]}) == 1
    assert lines[1].index("8.3e-08") + 7 == lines[2].index("0.04") + 4  # right-aligned


# -- the shipped pipeline -----------------------------------------------------------------


@pytest.mark.slow
def test_on_the_shipped_pipeline_the_paired_difference_is_narrower_than_unpaired(tmp_path):
    """The README's files (clip → toe.yaml, bench logs → transmission.yaml), at a 10 ms step."""
    runner = CliRunner()
    toe_path, tr_path = tmp_path / "toe.yaml", tmp_path / "transmission.yaml"
    clip = DATA / "video" / "toe_vibration_240fps.mp4"
    commands = [["video", str(clip), "--inertia", "1.906e-4", "-o", str(toe_path)]]
    for joint, ki in (("knee", "5.904"), ("ankle_pitch", "4.428")):
        logs = map(str, sorted((DATA / "bench").glob(f"{joint}_trial*.csv")))
        commands.append(["bench-fit", *logs, "--ki", ki, "--joint", joint, "-o", str(tr_path)])
    for args in commands:
        result = runner.invoke(app, args)
        assert result.exit_code == 0, result.output
    toe = read_toe_file(toe_path).toe_joint
    assert toe.stiffness_damping_correlation is not None
    report = run_prediction(
        toe=read_toe_file(toe_path),
        toe_path=toe_path,
        transmission=read_transmission_file(tr_path),
        transmission_path=tr_path,
        options=PredictOptions(compare_rigid=True, uncertainty=6, seed=21, workers=1, dt=0.01),
    )
    u = report.uncertainty
    assert "correlation" in u.distribution.sources["toe"]
    assert all(
        u.distribution.sources[j].startswith("trial spread") for j in ("knee", "ankle_pitch")
    )
    diff = u.difference["energy"]
    # Each walk's spread is the transmissions'; the same draw on both cancels it.
    assert u.toes["energy"].sd > 10 * diff.sd
    assert diff.sd < 0.2 * diff.unpaired_sd
    lo, hi = diff.interval_95
    assert lo <= diff.mean <= hi


def test_the_local_clusters_workers_keep_the_allocators_adaptive_thresholds():
    """Dask's nanny would set MALLOC_TRIM_THRESHOLD_, which maps every large array afresh."""
    import os

    from toeid.parallel.engine import Engine, EngineOptions

    ours = os.environ.get("MALLOC_TRIM_THRESHOLD_")  # read before a nanny could set it
    with Engine[int](EngineOptions(workers=2), points=2) as engine:
        assert engine.client is not None
        seen = engine.client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
    assert len(seen) == 2
    assert set(seen.values()) == {ours}
