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


def test_five_rows_are_refused_as_too_short_with_the_rows_a_joints_file_needs(run):
    from toeid.dynamics.noise import MIN_ROWS

    table = run["joints"].iloc[:5]
    names = [f"5 row(s) over {4 * STEP:.4g} s", f"needs at least {MIN_ROWS} samples"]
    _refused(run, "five", table, names)
    _refused(run, "short", run["joints"].iloc[: MIN_ROWS - 1], [f"{MIN_ROWS - 1} row(s)"])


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
    with pytest.raises(ParameterError, match=r"^a step of 0.0105 s .* use dt <= 0.0104 s$"):
        check_toe_step(robot, 0.0105)
    assert toe_step_limit(load_robot(rigid_feet=True)) is None


@pytest.mark.parametrize("command", ["gait", "predict"])
def test_a_dt_that_undersamples_the_toe_is_refused_before_planning(run, command):
    root = run["root"]
    toe = ["--toe", str(root / "toe.yaml")]
    if command == "predict":
        toe += ["--transmission", str(root / "transmission.yaml")]
    args = [command, *toe, "-o", str(root / f"dt-{command}"), "--no-plots", "--dt", "0.04"]
    names = [
        "--dt 0.04: a step of 0.04 s",
        "ωn = 60.33 rad/s",
        "2π/ωn of 0.1041 s",
        "dt <= 0.0104 s",
    ]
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
    assert_refused(
        args, watch=[root / "coarse_gait.yaml"], names=["coarse_gait.yaml:dt: a step of 0.02 s"]
    )


def test_a_standing_log_is_read_and_predicted_still_or_squatting(run):
    # the planned walk's first 0.3 s: both soles flat while the pelvis lowers and shifts
    table, root = run["joints"], run["root"]
    start = table[table["t_s"] <= 0.3]
    assert (start["r_contact"] == "sole").all() and (start["l_contact"] == "sole").all()
    squat = _predict(root, "squat", "--trajectory", _write(run, "squat", start))
    assert squat.exit_code == 0, squat.output
    series = pd.read_csv(root / "planned" / "timeseries.csv")
    window = series[series["t_s"] <= 0.3]
    power = window[[c for c in window.columns if c.endswith("_power_W")]].abs().sum(axis=1)
    planned = float(np.trapezoid(power, window["t_s"]))
    assert planned > 0.3
    assert _energy(squat) == pytest.approx(planned, rel=0.02)
    still = pd.concat([start.iloc[:1]] * 200, ignore_index=True)
    still["t_s"] = np.arange(200) * STEP
    held = _predict(root, "still", "--trajectory", _write(run, "still", still))
    assert held.exit_code == 0, held.output
    assert _energy(held) == 0.0  # the joints never move: ∫|τ·θ̇| is 0 whatever τ holds them


def test_an_11_ms_stall_in_a_1_khz_log_is_no_gap_but_half_a_second_is():
    from toeid.dynamics.trajectory import STALL_STEPS
    from toeid.io.timestamps import checked_times

    def check(t, **kw):
        return checked_times(t, path="log.csv", line_of=lambda i: i + 2, at_least=2, **kw)

    t = np.arange(3000) * 1e-3
    t[1500:] += 0.010  # one 11 ms step among 1 ms ones
    longest = STALL_STEPS * toe_step_limit(load_robot())
    assert check(t, min_gap=longest).size == 3000
    with pytest.raises(DataError, match=r"a gap of 0\.011 s before line 1502"):
        check(t)  # the median rule alone
    t[2000:] += 0.5
    with pytest.raises(DataError, match=r"a gap of 0\.501 s before line 2002.*0\.02083 s the"):
        check(t, min_gap=longest)


def test_a_1_khz_joints_file_with_a_logger_stall_of_11_ms_is_read(run):
    from scipy.interpolate import CubicSpline

    from toeid.dynamics import read_joint_trajectory

    table = run["joints"]
    step, stall = 1e-3, 0.011  # 11 median steps: a gap by the median rule alone
    t = np.arange(round(table["t_s"].iloc[-1] / step) + 1) * step
    labels = [c for c in table.columns if not pd.api.types.is_numeric_dtype(table[c])]
    numbers = [c for c in table.columns if c not in labels and c != "t_s"]
    fine = pd.DataFrame(CubicSpline(table["t_s"], table[numbers])(t), columns=numbers)
    rows = np.searchsorted(table["t_s"].to_numpy(), t + 1e-9, side="right") - 1
    fine[labels] = table[labels].to_numpy()[rows]
    fine.insert(0, "t_s", t)
    fine = fine.drop(index=range(600, 600 + round(stall / step) - 1))
    assert np.diff(fine["t_s"]).max() == pytest.approx(stall)
    path = _write(run, "stall", fine)
    assert len(read_joint_trajectory(path, load_robot())) == len(fine)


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


def test_the_motion_step_is_a_tenth_of_the_fastest_joints_period():
    from types import SimpleNamespace

    from toeid.dynamics.measured import motion_step

    t = np.linspace(0.0, 2 * np.pi, 20000, endpoint=False)  # whole periods of both
    w = np.array([3.0, 12.0])  # [rad/s]: the second joint is the fastest
    motion = SimpleNamespace(qd=np.cos(np.outer(t, w)) * w, qdd=-np.sin(np.outer(t, w)) * w**2)
    assert motion_step(motion) == pytest.approx(2 * np.pi / 12.0 / 10, rel=1e-9)
    still = SimpleNamespace(qd=np.zeros((5, 2)), qdd=np.zeros((5, 2)))
    assert motion_step(still) == 0.0


def test_a_measured_log_with_a_logger_stall_is_compared(run):
    series = pd.read_csv(run["root"] / "planned" / "timeseries.csv")
    log = pd.DataFrame({"t_s": series["t_s"], "r_knee_Nm": series["r_knee_tau_Nm"]})
    log = log.drop(index=range(1000, 1010))  # a 22 ms step among 2 ms ones: a logger's stall
    path = _write(run, "measured-stall", log)
    root = run["root"]
    res = _predict(root, "m-stall", "--gait", root / "gait.yaml", "--measured", path)
    assert res.exit_code == 0, res.output
    assert "measured" in res.output
