"""``toeid predict --trajectory`` and ``--dt`` refuse what they cannot compute.

The joints files are a predict run's own ``joints.csv`` on the shipped robot and gait
(2 steps at 2 ms), changed the way real logs are: noise on one joint, rows missing, a
few rows only, times rounded, an unknown contact word.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import DATA
from refusal import assert_refused
from typer.testing import CliRunner

from toeid.dynamics.noise import acceleration_gain, column_noise
from toeid.errors import DataError, ParameterError
from toeid.gait.toe_step import check_toe_step, toe_step_limit
from toeid.robot import load_robot
from toeid_cli.main import app

K, J, ZETA = 0.6938, 1.906e-4, 0.0181  # the paper's toe (ωn = 60.33 rad/s)
TOE = f"""schema: toeid/toe/1
toe_joint:
  stiffness: {K}
  damping: {2 * ZETA * math.sqrt(K * J)}
  inertia: {J}
  natural_frequency: {math.sqrt(K / J)}
  damping_ratio: {ZETA}
"""
TRANSMISSION = """schema: toeid/transmission/1
joints:
  knee: {torque_constant: 5.904, inertia: 0.787, viscous: 5.375, coulomb: 2.852}
"""
STEP = 0.002


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The input files and a predict run's joints.csv (its ∫|P| too)."""
    root = tmp_path_factory.mktemp("traj")
    (root / "toe.yaml").write_text(TOE, encoding="utf-8")
    (root / "transmission.yaml").write_text(TRANSMISSION, encoding="utf-8")
    gait = yaml.safe_load((DATA / "gaits" / "paper_experiment.yaml").read_text(encoding="utf-8"))
    gait.update(steps=2, start_time=0.3, stop_time=0.3, dt=STEP)
    (root / "gait.yaml").write_text(yaml.safe_dump(gait), encoding="utf-8")
    res = _predict(root, "planned", "--gait", root / "gait.yaml")
    assert res.exit_code == 0, res.output
    return {"root": root, "joints": pd.read_csv(root / "planned" / "joints.csv")}


def _predict(root, out, *args):
    base = ["predict", "--toe", root / "toe.yaml", "--transmission", root / "transmission.yaml"]
    return CliRunner().invoke(app, [*map(str, base), "-o", str(root / out), "--no-plots", *args])


def _energy(res):
    return float(re.search(r"total: ∫\|P\| ([\d.]+) J", res.output)[1])


def _write(run, name, frame):
    path = run["root"] / "in" / f"{name}.csv"
    path.parent.mkdir(exist_ok=True)
    frame.to_csv(path, index=False)
    return path


def _refused(run, name, frame, names):
    path = _write(run, name, frame)
    root = run["root"]
    args = ["--toe", root / "toe.yaml", "--transmission", root / "transmission.yaml"]
    args += ["-o", root / name, "--no-plots", "--trajectory", path]
    return assert_refused(["predict", *map(str, args)], watch=[path.parent], names=names)


def test_white_noise_sd_is_recovered_from_a_walk_column_and_a_clean_one_has_none(run):
    table = run["joints"]
    t, knee = table["t_s"].to_numpy(), table["r_knee_rad"].to_numpy()
    assert column_noise(t, knee) < 1e-9
    noise = np.random.default_rng(5).normal(0.0, 2e-3, t.size)
    assert column_noise(t, knee + noise) == pytest.approx(2e-3, rel=0.06)
    # any sampling: the local cubic is fitted on the samples' own times
    uneven = np.sort(np.random.default_rng(6).uniform(0, 1, 3000))
    smooth = np.sin(2 * np.pi * uneven) + 0.3 * uneven**2
    assert column_noise(uneven, smooth) < 1e-7
    assert column_noise(
        uneven, smooth + np.random.default_rng(8).normal(0.0, 1e-4, 3000)
    ) == pytest.approx(1e-4, rel=0.06)


@pytest.mark.parametrize("window", [None, 0.021, 0.051])
def test_acceleration_gain_is_the_sd_of_differentiated_white_noise(window):
    from toeid.dynamics.derivatives import derivatives

    step, n = 1e-3, 40_000
    white = np.random.default_rng(7).normal(0.0, 1.0, (n, 1))
    acc = derivatives(white, np.arange(n) * step, window)[2][200:-200, 0]
    assert np.std(acc) * step**2 == pytest.approx(acceleration_gain(step, window), rel=0.03)
    if window is None:
        assert acceleration_gain(step, None) == pytest.approx(6.0, rel=1e-6)


def test_a_noisy_knee_is_refused_with_its_noise_and_a_window_that_works(run):
    table = run["joints"].copy()
    clean = _energy(_predict(run["root"], "clean", "--trajectory", _write(run, "clean", table)))
    table["r_knee_rad"] += np.random.default_rng(0).normal(0.0, 2e-3, len(table))
    res = _refused(run, "noisy", table, ["'r_knee_rad'", "rad/s² of acceleration noise"])
    sigma = float(re.search(r"its noise of about ([\d.e-]+) rad", res.stderr)[1])
    assert sigma == pytest.approx(2e-3, rel=0.1)
    window = re.search(r"--smooth ([\d.]+)", res.stderr)[1]
    noisy = run["root"] / "in" / "noisy.csv"
    smoothed = _predict(run["root"], "smoothed", "--trajectory", noisy, "--smooth", window)
    assert smoothed.exit_code == 0, smoothed.output
    assert _energy(smoothed) == pytest.approx(clean, rel=0.02)


def test_half_a_second_of_missing_rows_is_refused_as_a_gap_naming_line_and_times(run):
    table = run["joints"]
    t = table["t_s"].to_numpy()
    first = int(np.searchsorted(t, 1.0))
    holed = table.drop(index=range(first, first + 250))
    before, after = t[first - 1], t[first + 250]
    names = [
        f"a gap of {after - before:.4g} s before line {first + 2}",
        f"t = {before:.6g} s → {after:.6g} s",
        "split the log",
    ]
    _refused(run, "gap", holed, names)
    # a few dropped rows (steps of 2–3 times the median) are sampling, not a gap
    from toeid.dynamics import read_joint_trajectory

    path = _write(run, "dropped", table.drop(index=[first, first + 40, first + 41]))
    robot = load_robot()
    assert len(read_joint_trajectory(path, robot)) == len(table) - 3


def test_five_rows_are_refused_as_too_short_to_hold_a_step(run):
    table = run["joints"].iloc[:5]
    names = [f"5 rows over {4 * STEP:.4g} s", "no step", "lift-off"]
    _refused(run, "five", table, names)


def test_times_rounded_coarser_than_the_sampling_are_called_so(run):
    table = run["joints"].copy()
    table["t_s"] = table["t_s"].round(2)
    _refused(run, "coarse", table, ["repeats at line 3", "coarser than the sampling"])
    once = run["joints"].copy()
    once.loc[20, "t_s"] = once.loc[19, "t_s"]
    _refused(run, "once", once, ["repeats at line 22", "drop the repeated row"])


@pytest.mark.parametrize("rows", [slice(None), slice(100, 101)])
def test_a_contact_word_the_format_does_not_define_is_named_as_written(run, rows):
    table = run["joints"].copy()
    table.loc[table.index[rows], "r_contact"] = "none"
    first = table.index[rows][0]
    _refused(run, "none", table, ["'r_contact'", f"line {first + 2}", "'none'", "swing"])


def test_the_largest_step_is_a_tenth_of_the_toes_period():
    robot = load_robot()
    limit = 2 * math.pi / math.sqrt(robot.toe_stiffness / robot.toe_link.inertia_about_joint) / 10
    assert toe_step_limit(robot) == pytest.approx(limit, rel=1e-12)
    assert toe_step_limit(robot) == pytest.approx(0.010414, rel=1e-4)  # K 0.6938, J 1.906e-4
    check_toe_step(robot, limit)
    with pytest.raises(ParameterError, match=r"dt=0.0105 s .* use dt <= 0.0104 s"):
        check_toe_step(robot, 0.0105)
    assert toe_step_limit(load_robot(rigid_feet=True)) is None


@pytest.mark.parametrize("command", ["gait", "predict"])
def test_a_dt_that_undersamples_the_toe_is_refused_before_planning(run, command):
    root = run["root"]
    toe = ["--toe", str(root / "toe.yaml")]
    if command == "predict":
        toe += ["--transmission", str(root / "transmission.yaml")]
    args = [command, *toe, "-o", str(root / f"dt-{command}"), "--no-plots", "--dt", "0.04"]
    names = ["--dt 0.04 s", "ωn = 60.33 rad/s", "2π/ωn of 0.1041 s", "dt <= 0.0104 s"]
    assert_refused(args, watch=[root / "toe.yaml"], names=names)
    assert not (root / f"dt-{command}").exists()


def test_a_log_sampled_above_a_tenth_of_the_toes_period_is_refused(run):
    table = run["joints"]
    _refused(run, "every-6th", table.iloc[::6], ["step 0.012 s", "at most 0.0104 s"])
    from toeid.dynamics import read_joint_trajectory

    path = _write(run, "every-5th", table.iloc[::5])  # 0.010 s: allowed
    assert len(read_joint_trajectory(path, load_robot())) == len(table.iloc[::5])


def test_a_gait_files_own_coarse_dt_is_named_by_its_file(run):
    root = run["root"]
    gait = yaml.safe_load((root / "gait.yaml").read_text(encoding="utf-8"))
    gait["dt"] = 0.02
    (root / "coarse_gait.yaml").write_text(yaml.safe_dump(gait), encoding="utf-8")
    args = ["gait", "--toe", str(root / "toe.yaml"), "--gait", str(root / "coarse_gait.yaml")]
    args += ["-o", str(root / "dt-file"), "--no-plots"]
    assert_refused(args, watch=[root / "coarse_gait.yaml"], names=["coarse_gait.yaml:dt = 0.02"])


def test_a_trajectory_that_holds_a_step_passes_the_step_check():
    from toeid.dynamics.trajectory import check_holds_step

    t = np.arange(6) * 0.1
    walk = {
        "r": np.array(["sole", "sole", "swing", "swing", "heel", "sole"]),
        "l": np.array(["sole"] * 6),
    }
    check_holds_step(DATA, walk, t)
    lifted = {"r": walk["r"][:4], "l": walk["l"][:4]}  # lifts off, never lands
    with pytest.raises(DataError, match=r"4 rows over 0\.3 s"):
        check_holds_step(DATA, lifted, t[:4])


@pytest.mark.parametrize(
    ("change", "names"),
    [
        ("gap", ["a gap of", "split the log"]),
        ("rounded", ["repeats at line 3", "coarser than the sampling"]),
    ],
)
def test_a_measured_log_gets_the_same_time_rules(run, change, names):
    series = pd.read_csv(run["root"] / "planned" / "timeseries.csv")
    log = pd.DataFrame({"t_s": series["t_s"], "r_knee_Nm": series["r_knee_tau_Nm"]})
    log = log.drop(index=range(1000, 1300)) if change == "gap" else log.round({"t_s": 2})
    path = _write(run, f"measured-{change}", log)
    root = run["root"]
    args = ["--toe", root / "toe.yaml", "--transmission", root / "transmission.yaml"]
    args += ["-o", root / f"m-{change}", "--no-plots", "--gait", root / "gait.yaml"]
    args += ["--measured", path]
    assert_refused(["predict", *map(str, args)], watch=[path.parent], names=names)
