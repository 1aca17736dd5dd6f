"""Logs that cannot identify J, C, B are refused, not written: known-bad motions and columns."""

import dataclasses

import numpy as np
import pytest
from typer.testing import CliRunner

from toeid.bench import (
    FitOptions,
    bench_trial,
    fit_transmission,
    make_bench_trial,
    merge_transmission,
    write_transmission_file,
)
from toeid.errors import DataError, IdentificationError, ParameterError
from toeid.params import read_transmission_file
from toeid_cli.main import app

QUIET = FitOptions(sensitivity=False)
OLS = FitOptions(sensitivity=False, estimator="ols")


def _constant_speed(seed=0):
    t = np.arange(0, 8, 1e-3)
    q = 2.0 * t
    i = 5.375 * 2.0 + 2.852 + 0.05 * np.random.default_rng(seed).standard_normal(t.size)
    return bench_trial("plateau", t, i, angle=q)


def test_constant_speed_only_is_not_identifiable_and_not_written(tmp_path):
    with pytest.raises(IdentificationError, match=r"'plateau': the regressor columns J, C, B"):
        fit_transmission([_constant_speed()], ki=1.0, options=QUIET)  # iv: exactly dependent
    fit = fit_transmission([_constant_speed()], ki=1.0, options=OLS)
    assert any(p.startswith("J is not identifiable") for p in fit.problems)
    assert any("C~B correlation" in p for p in fit.problems)  # one speed: C and B collinear
    assert "not identified: J is not identifiable" in fit.summary()
    out = tmp_path / "t.yaml"
    with pytest.raises(IdentificationError, match=r"not written: J is not identifiable"):
        merge_transmission(out, fit)
    with pytest.raises(IdentificationError, match=r"pass force=True"):
        write_transmission_file(out, fit)
    assert not out.exists()
    # Even --force does not write what no reader accepts: this fit's J is negative.
    with pytest.raises(ParameterError, match=r"not written: J must be >= 0"):
        write_transmission_file(out, fit, force=True)
    assert not out.exists()
    # A flagged fit whose values are physical is written with --force, its problems kept.
    t = 2e-3 * np.arange(5000)
    s = make_bench_trial(t, inertia=0.787, viscous=5.375, coulomb=2.852, noise=0.05)
    good = fit_transmission([bench_trial("good", t, s.current, angle=s.angle)], ki=1, options=OLS)
    flagged = dataclasses.replace(good, problems=("J is not identifiable (test)",))
    with pytest.raises(IdentificationError, match=r"pass force=True"):
        write_transmission_file(out, flagged)
    write_transmission_file(out, flagged, force=True)
    entry = read_transmission_file(out).joints["joint"]
    assert any(w.startswith("not identified: J") for w in entry.warnings)


def test_current_of_another_joint_is_refused():
    t = 2e-3 * np.arange(5000)
    s = make_bench_trial(t, inertia=0.787, viscous=5.375, coulomb=2.852, noise=0.05)
    other = 0.01 * np.random.default_rng(3).standard_normal(t.size)
    fit = fit_transmission([bench_trial("mixed", t, other, angle=s.angle)], ki=1.0, options=QUIET)
    assert fit.pooled_nrmse > 0.95
    assert any("explains almost none of the current" in p for p in fit.problems)
    good = fit_transmission([bench_trial("good", t, s.current, angle=s.angle)], ki=1, options=QUIET)
    assert good.problems == ()


def test_an_encoder_that_only_jitters_is_no_motion():
    t = 2e-3 * np.arange(5000)
    rng = np.random.default_rng(1)
    q = 0.1 + np.round(0.5 * rng.standard_normal(t.size)) * 2 * np.pi / 16384
    trial = bench_trial("still", t, 0.02 * rng.standard_normal(t.size), angle=q)
    with pytest.raises(DataError, match=r"only jitters over \d encoder step"):
        fit_transmission([trial], ki=1.0, options=QUIET)


def test_cli_refuses_an_unidentifiable_log_in_one_line_and_writes_nothing(tmp_path):
    tr = _constant_speed()
    log = tmp_path / "plateau.csv"
    rows = [f"{a:.6f},{b:.6f},{c:.5f}" for a, b, c in zip(tr.t, tr.angle, tr.current, strict=True)]
    log.write_text("\n".join(["time,angle,current", *rows]))
    out = tmp_path / "t.yaml"
    base = ["bench-fit", str(log), "--ki", "1", "-o", str(out)]
    for extra, start, flags in [
        (
            ["--estimator", "ols"],
            "error: joint 'joint' not written: J is not identifiable",
            ("fix J with --inertia VALUE (from", "(pass --force to write it anyway)"),
        ),
        (
            [],
            "error: trial 'plateau': the regressor columns J, C, B are linearly dependent",
            ("drop --offset / --asymmetric;", "fix J with --inertia VALUE (datasheet"),
        ),
    ]:
        result = CliRunner().invoke(app, base + extra)
        assert result.exit_code == 2
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(start), lines
        assert all(f in lines[0] for f in flags), lines[0]
        assert "=" not in lines[0].replace(" = ", ""), lines[0]  # no library keyword left
        assert not out.exists()
    forced = [*base, "--estimator", "ols", "--force", "--no-sensitivity"]
    result = CliRunner().invoke(app, forced)  # its J is negative: no reader could use it
    assert result.exit_code == 2 and not out.exists()
    assert result.output.startswith("error: joint 'joint' not written: J must be >= 0")
