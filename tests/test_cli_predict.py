"""``toeid predict``: end-to-end runs on the shipped robot, bad input, round trips."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import DATA
from typer.testing import CliRunner

from toeid_cli.main import app

TOE = """schema: toeid/toe/1
toe_joint:
  stiffness: 0.6938
  damping: 0.0004
  inertia: 1.906e-4
  natural_frequency: 60.3324
  damping_ratio: 0.0181
"""

TRANSMISSION = """schema: toeid/transmission/1
joints:
  knee: {torque_constant: 2.5, inertia: 0.787, viscous: 5.375, coulomb: 2.852}
  ankle_pitch: {torque_constant: 2.5, inertia: 0.787, viscous: 5.375, coulomb: 2.852}
  hip_pitch: {torque_constant: 2.5, inertia: 0.787, viscous: 5.375, coulomb: 2.852}
"""


@pytest.fixture
def files(tmp_path):
    toe = tmp_path / "toe.yaml"
    toe.write_text(TOE, encoding="utf-8")
    tr = tmp_path / "transmission.yaml"
    tr.write_text(TRANSMISSION, encoding="utf-8")
    gait = yaml.safe_load((DATA / "gaits" / "paper_experiment.yaml").read_text(encoding="utf-8"))
    gait.update(steps=2, start_time=0.3, stop_time=0.3, dt=0.01)
    gfile = tmp_path / "gait.yaml"
    gfile.write_text(yaml.safe_dump(gait), encoding="utf-8")
    return {"toe": toe, "tr": tr, "gait": gfile, "dir": tmp_path}


def _run(args):
    return CliRunner().invoke(app, ["predict", *map(str, args)])


def _base(files, out):
    return [
        "--toe",
        files["toe"],
        "--transmission",
        files["tr"],
        "--gait",
        files["gait"],
        "-o",
        out,
    ]


def _analyse(files, out):
    """``_base`` without ``--gait``: a given trajectory is not planned."""
    args = _base(files, out)
    del args[4:6]
    return args


def test_predict_writes_summary_series_and_plots_with_the_rigid_comparison(files):
    out = files["dir"] / "out"
    res = _run([*_base(files, out), "--compare-rigid", "--ds-split", "qp"])
    assert res.exit_code == 0, res.output
    summary = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))
    assert summary["schema"] == "toeid/prediction/1"
    assert summary["units"]["peak_torque"] == "N·m" and summary["units"]["peak_power"] == "W"
    knee_row = summary["joints"]["r_knee"]
    assert knee_row["energy_transmission"] > 0 and "|P| tr [J]" in res.output
    assert summary["ds_split"] == "qp"
    for joint in ("r_knee", "l_ankle_pitch", "r_hip_yaw"):
        row = summary["joints"][joint]
        # every one of these joints moves under load: nothing may be zero
        assert row["peak_torque"] > 0 and row["peak_power"] > 0 and row["energy"] > 0
        assert set(row["energy_by_phase"]) == {"DS", "SS_stance", "SS_swing"}
        # ∫|P| splits exactly into the phases (no flight in a walk)
        assert sum(row["energy_by_phase"].values()) == pytest.approx(row["energy"], rel=1e-12)
        # ∫|P| ≥ ∫max(P, 0) ≥ ∫P, strictly: each of these joints does negative work
        assert row["energy"] > row["positive_work"] > row["net_work"]
    assert summary["feasibility"]["zmp_max_difference_m"] < 1e-6
    assert "stable" in summary["stability"]
    knee = summary["comparison"]["groups"]["knee"]["energy"]
    assert knee["paper_pct"] == -9.0
    assert knee["change_pct"] == pytest.approx(100 * (knee["toes"] - knee["rigid"]) / knee["rigid"])
    assert summary["provenance"]["toe_file"]["sha256"]
    for name in (
        "timeseries.csv",
        "timeseries_rigid.csv",
        "joints.csv",
        "zmp.png",
        "torque_power.png",
        "energy.png",
    ):
        assert (out / name).stat().st_size > 0, name
    series = pd.read_csv(out / "timeseries.csv")
    k = "r_knee"
    np.testing.assert_allclose(
        series[f"{k}_tau_Nm"],
        series[f"{k}_tau_multibody_Nm"] + series[f"{k}_tau_transmission_Nm"],
        atol=1e-9,
    )
    assert {"zmp_reactions_x_m", "zmp_kinematics_x_m", "r_foot_fz_N", "l_foot_cop_x_m"} <= set(
        series.columns
    )
    assert "passive toes vs rigid feet" in res.output and "paper" in res.output


def test_trajectory_file_round_trip_reproduces_the_planned_prediction(files):
    planned = files["dir"] / "planned"
    assert _run([*_base(files, planned), "--no-plots"]).exit_code == 0
    again = files["dir"] / "again"
    res = _run([*_analyse(files, again), "--no-plots", "--trajectory", planned / "joints.csv"])
    assert res.exit_code == 0, res.output
    a = yaml.safe_load((planned / "summary.yaml").read_text(encoding="utf-8"))
    b = yaml.safe_load((again / "summary.yaml").read_text(encoding="utf-8"))
    assert b["provenance"]["trajectory_file"]["path"].endswith("joints.csv")
    for joint in ("r_knee", "r_ankle_pitch", "l_hip_pitch"):
        # Spline derivatives of 10 ms samples vs the planner's analytic ones.
        assert b["joints"][joint]["energy"] == pytest.approx(a["joints"][joint]["energy"], rel=0.03)
        assert b["joints"][joint]["peak_torque"] == pytest.approx(
            a["joints"][joint]["peak_torque"], rel=0.05
        )


def test_measured_currents_of_the_predicted_torques_give_zero_energy_error(files):
    out = files["dir"] / "pred"
    assert _run([*_base(files, out), "--no-plots"]).exit_code == 0
    series = pd.read_csv(out / "timeseries.csv")
    log = pd.DataFrame(
        {
            "t_s": series["t_s"],
            "r_knee_A": series["r_knee_tau_Nm"] / 2.5,
            "l_knee_Nm": series["l_knee_tau_Nm"],
        }
    )
    log.to_csv(files["dir"] / "currents.csv", index=False)
    out2 = files["dir"] / "meas"
    res = _run([*_base(files, out2), "--no-plots", "--measured", files["dir"] / "currents.csv"])
    assert res.exit_code == 0, res.output
    measured = yaml.safe_load((out2 / "summary.yaml").read_text(encoding="utf-8"))["measured"]
    assert set(measured["joints"]) == {"r_knee", "l_knee"}
    assert abs(measured["total"]["error_pct"]) < 1e-6


def test_sweep_runs_in_parallel_and_summarises_table_iv(files):
    out = files["dir"] / "sweep"
    res = _run(
        [
            *_base(files, out),
            "--sweep-stiffness",
            "0.7,0.75",  # the 10 ms step shows K up to 0.7525
            "--sweep-damping",
            "0.0004,0.004",
            "--workers",
            "2",
        ]
    )
    assert res.exit_code == 0, res.output
    sweep = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))["sweep"]
    assert sweep["stiffness"] == [0.7, 0.75] and len(sweep["points"]) == 4
    for joint, row in sweep["table_iv"].items():
        for what in ("torque", "power"):
            assert set(row[what]) == {"K", "C"}, (joint, what)
            assert set(row[what].values()) <= {"↑", "↓", "–"}, (joint, what)
    assert len(sweep["table_iv"]) == 12
    assert (out / "sweep_stiffness.png").exists() and (out / "sweep_damping.png").exists()
    table = pd.read_csv(out / "sweep.csv")
    assert len(table) == 4 * 12
    assert "K–C sweep over the right heel-off" in res.output
    assert "l_ = the stance leg" in res.output and "Table IV, for reference" in res.output


def _bad_toe(files):
    (files["dir"] / "toe.yaml").write_text(
        TOE.replace("toeid/toe/1", "toeid/transmission/1"), encoding="utf-8"
    )
    return "schema: 'toeid/transmission/1' is not supported"


def _transmission_schema(files):
    (files["dir"] / "transmission.yaml").write_text(
        TRANSMISSION.replace("schema: toeid/transmission/1\n", ""), encoding="utf-8"
    )
    return "transmission.yaml:schema: missing; add 'schema: toeid/transmission/1'"


def _missing_key(files):
    (files["dir"] / "toe.yaml").write_text(
        TOE.replace("  stiffness: 0.6938\n", ""), encoding="utf-8"
    )
    return "toe_joint.stiffness: missing"


def _unit_mismatch(files):
    text = TRANSMISSION.replace(
        "knee: {torque_constant: 2.5,", "knee: {units: {inertia: 'A·s'}, torque_constant: 2.5,"
    )
    (files["dir"] / "transmission.yaml").write_text(text, encoding="utf-8")
    return "units.inertia: 'A·s' does not match"


def _unknown_joint(files):
    (files["dir"] / "transmission.yaml").write_text(
        TRANSMISSION.replace("hip_pitch:", "elbow:"), encoding="utf-8"
    )
    return "joints.elbow: the robot has no such joint; its joints are r_hip_yaw"


def _unwalkable(files):
    gait = yaml.safe_load(files["gait"].read_text(encoding="utf-8"))
    gait["stride_length"] = 1.5
    files["gait"].write_text(yaml.safe_dump(gait), encoding="utf-8")
    return "leg: ankle out of reach, hip–ankle distance"


def _bad_split(files):
    return "--ds-split 'equal' is not one of pinv, zmp, qp"


@pytest.mark.parametrize(
    "breaker",
    [
        _bad_toe,
        _transmission_schema,
        _missing_key,
        _unit_mismatch,
        _unknown_joint,
        _unwalkable,
        _bad_split,
    ],
)
def test_bad_input_is_one_line_error_nonzero_exit_and_nothing_written(files, breaker):
    expect = breaker(files)
    out = files["dir"] / "out"
    extra = ["--ds-split", "equal"] if breaker is _bad_split else []
    res = _run([*_base(files, out), "--no-plots", *extra])
    assert res.exit_code == 2, res.output
    assert expect in res.output
    errors = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1
    assert not out.exists()


def test_toeid_gait_output_is_read_exactly_as_a_trajectory(files):
    gait_dir = files["dir"] / "gait"
    res = CliRunner().invoke(
        app, ["gait", "--gait", str(files["gait"]), "--toe", str(files["toe"]), "-o", str(gait_dir)]
    )
    assert res.exit_code == 0, res.output
    planned = files["dir"] / "planned"
    assert _run([*_base(files, planned), "--no-plots"]).exit_code == 0
    again = files["dir"] / "again"
    res = _run([*_analyse(files, again), "--no-plots", "--trajectory", gait_dir / "joints.csv"])
    assert res.exit_code == 0, res.output
    a = yaml.safe_load((planned / "summary.yaml").read_text(encoding="utf-8"))
    b = yaml.safe_load((again / "summary.yaml").read_text(encoding="utf-8"))
    for joint, row in a["joints"].items():
        assert b["joints"][joint]["energy"] == pytest.approx(row["energy"], rel=1e-6)
        assert b["joints"][joint]["peak_torque"] == pytest.approx(row["peak_torque"], rel=1e-6)
    assert b["feasibility"]["zmp_max_difference_m"] < 1e-6


def test_rigid_feet_prediction_has_no_toe_and_refuses_a_comparison(files):
    out = files["dir"] / "rigid"
    res = _run([*_base(files, out), "--no-plots", "--rigid-feet"])
    assert res.exit_code == 0, res.output
    summary = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))
    assert summary["rigid_feet"] is True and summary["toe"] == {}
    assert "warning: --rigid-feet: the toe file's K and C are not used" in res.output
    res = _run([*_base(files, files["dir"] / "x"), "--rigid-feet", "--compare-rigid"])
    assert res.exit_code == 2 and "cannot be combined" in res.output
    assert not (files["dir"] / "x").exists()


def test_same_lift_heel_off_lifts_the_rigid_ankle_as_high_as_the_toed_one():
    import math

    from toeid.dynamics.compare import same_lift_heel_off
    from toeid.robot import load_robot

    foot = load_robot().foot
    q = math.radians(10.0)
    qr = same_lift_heel_off(foot, q)

    def height(angle, lever):
        return foot.ankle_height * math.cos(angle) + lever * math.sin(angle)

    assert height(qr, foot.ankle_to_tip) == pytest.approx(height(q, foot.ankle_to_toe_joint))
    assert math.degrees(qr) == pytest.approx(4.81, abs=0.01)  # shipped foot: 0.08 vs 0.15 m
    # a toe axis at the sole tip changes nothing
    same = SimpleNamespace(
        ankle_height=foot.ankle_height,
        ankle_to_toe_joint=foot.ankle_to_tip,
        ankle_to_tip=foot.ankle_to_tip,
    )
    assert same_lift_heel_off(same, q) == pytest.approx(q, abs=1e-12)


def test_rigid_heel_off_option_sets_the_rigid_walk_and_is_checked(files):
    out = files["dir"] / "out"
    res = _run(
        [*_base(files, out), "--no-plots", "--compare-rigid", "--rigid-heel-off", "same-lift"]
    )
    assert res.exit_code == 0, res.output
    summary = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))
    angles = summary["comparison"]["heel_off_deg"]
    assert angles["toes"] == 10.0 and angles["rigid"] == pytest.approx(4.81, abs=0.01)
    assert "vs 4.81° about the rigid sole's edge" in res.output
    for extra, message in (
        (["--rigid-heel-off", "6"], "--rigid-heel-off needs --compare-rigid"),
        (["--compare-rigid", "--rigid-heel-off", "flat"], "give an angle in degrees or same-lift"),
        (["--compare-rigid", "--rigid-heel-off", "75"], "must lie in [0, 60) deg, got 75.0"),
    ):
        bad = files["dir"] / "bad"
        res = _run([*_base(files, bad), "--no-plots", *extra])
        assert res.exit_code == 2 and message in res.output, res.output
        assert not bad.exists()


@pytest.mark.parametrize(
    ("extra", "names"),
    [
        (["--sweep-stiffness", ""], ["--sweep-stiffness", "empty"]),
        (["--sweep-stiffness", "inf,1"], ["--sweep-stiffness", "inf is not a finite number"]),
        (["--sweep-damping", "0.001,nan"], ["--sweep-damping", "nan is not a finite number"]),
        (
            ["--sweep-stiffness", "1:2:1000000000"],
            ["--sweep-stiffness", "at most 10000"],
        ),
        (
            ["--sweep-stiffness", "1:2:400", "--sweep-damping", "0.1:1:400"],
            ["--max-points", "160,000", "--force"],
        ),
        (
            ["--sweep-stiffness", "1,2", "--max-points", "1"],
            ["--max-points", "1: a sweep grid of 2"],
        ),
        (["--sweep-stiffness", "1,2", "--workers", "0"], ["--workers", "got 0"]),
        (["--sweep-stiffness", "1,2", "--workers", "-4"], ["--workers", "got -4"]),
        (["--smooth", "0.05"], ["--smooth applies to --trajectory"]),
        (["--compare-rigid", "--rigid-pivot", "heel"], ["--rigid-pivot", "'heel'", "toe-axis"]),
        (["--compare-rigid", "--rigid-pivot", "2"], ["--rigid-pivot", "[0.01, 0.5] m"]),
        (["--rigid-pivot", "tip"], ["--rigid-pivot needs --compare-rigid"]),
        (["--friction", "nan"], ["--friction", "nan"]),
        (["--dt", "inf"], ["--dt", "inf"]),
    ],
)
def test_bad_options_are_refused_before_any_work(files, extra, names):
    from refusal import assert_refused

    out = files["dir"] / "out"
    args = ["predict", *map(str, _base(files, out)), "--no-plots", *extra]
    assert_refused(args, watch=[files["dir"]], names=names)


@pytest.mark.parametrize(
    ("smooth", "shown"), [("-0.1", "-0.1"), ("1e6", "1000000.0"), ("0", "0.0")]
)
def test_smoothing_window_must_be_positive_and_short(files, smooth, shown):
    from refusal import assert_refused

    joints = files["dir"] / "in" / "joints.csv"
    joints.parent.mkdir()
    joints.write_text("t_s\n0\n", encoding="utf-8")
    out = files["dir"] / "out"
    args = ["predict", *map(str, _analyse(files, out)), "--trajectory", str(joints)]
    names = ["--smooth must lie in (0, 2] s", f"got {shown}"]
    assert_refused([*args, "--smooth", smooth], watch=[files["dir"]], names=names)


def test_an_input_inside_the_output_folder_is_refused(files):
    from refusal import assert_refused

    gait_dir = files["dir"] / "gait"
    res = CliRunner().invoke(
        app, ["gait", "--gait", str(files["gait"]), "--toe", str(files["toe"]), "-o", str(gait_dir)]
    )
    assert res.exit_code == 0, res.output
    args = [*map(str, _analyse(files, gait_dir)), "--trajectory", str(gait_dir / "joints.csv")]
    assert_refused(
        ["predict", *args],
        watch=[files["dir"]],
        names=["--trajectory", "joints.csv", "inside the output folder -o"],
    )
    # the toe file itself inside the output folder is refused the same way
    inner = files["dir"] / "o2" / "toe.yaml"
    inner.parent.mkdir()
    inner.write_text(TOE, encoding="utf-8")
    bad = [*map(str, _base(files, inner.parent))]
    bad[bad.index(str(files["toe"]))] = str(inner)
    assert_refused(["predict", *bad], watch=[files["dir"]], names=["--toe", "inside"])


def test_a_trajectory_with_both_feet_in_swing_is_refused_naming_the_samples(files):
    from refusal import assert_refused

    planned = files["dir"] / "planned"
    assert _run([*_base(files, planned), "--no-plots"]).exit_code == 0
    table = pd.read_csv(planned / "joints.csv")
    table.loc[10:14, ["r_contact", "l_contact"]] = "swing"
    flying = files["dir"] / "in" / "flying.csv"
    flying.parent.mkdir()
    table.to_csv(flying, index=False)
    t10 = table["t_s"][10]
    args = ["predict", *map(str, _analyse(files, files["dir"] / "o")), "--trajectory", str(flying)]
    assert_refused(
        args,
        watch=[files["dir"]],
        names=["5 of", "both feet in swing", f"t = {t10:.6g} s, sample 10", "r_contact"],
    )


def test_rigid_pivot_at_the_toe_axis_leaves_only_the_ankle_lift_difference(files):
    out = files["dir"] / "axis"
    args = [*_base(files, out), "--no-plots", "--compare-rigid", "--rigid-pivot", "toe-axis"]
    res = _run(args)
    assert res.exit_code == 0, res.output
    cmp = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))["comparison"]
    # a rigid foot pivoting on the toe axis has the toed foot's lever and ankle lift
    assert cmp["heel_off_pivot_m"] == {"toes": 0.08, "rigid": 0.08}
    assert cmp["ankle_lift_m"]["rigid"] == pytest.approx(cmp["ankle_lift_m"]["toes"], abs=1e-12)
    assert (
        "80 mm (toe axis) vs 80 mm (rigid sole edge)" in res.output and "+0 mm lever" in res.output
    )
    # the multibody-only column is the sum over the legs of the multibody energies
    for group, row in cmp["groups"].items():
        mb = row["energy_multibody"]
        members = [j for j in cmp["joints"] if j.endswith(f"_{group}")]
        assert mb["toes"] == pytest.approx(
            sum(cmp["joints"][j]["energy_multibody"]["toes"] for j in members)
        )
        assert mb["change_pct"] == pytest.approx(100 * (mb["toes"] - mb["rigid"]) / mb["rigid"])
    assert "mb only" in res.output and "(--rigid-pivot, --rigid-heel-off)" in res.output
    assert "(--ds-split qp) keeps every contact unilateral" in res.output  # pinv is not
    tip = files["dir"] / "tip"
    res = _run([*_base(files, tip), "--no-plots", "--compare-rigid"])
    cmp_tip = yaml.safe_load((tip / "summary.yaml").read_text(encoding="utf-8"))["comparison"]
    assert cmp_tip["heel_off_pivot_m"] == {"toes": 0.08, "rigid": pytest.approx(0.15)}
    # the same heel-off angle about a pivot 7 cm further ahead lifts the ankle more
    lift = cmp_tip["ankle_lift_m"]
    assert lift["rigid"] - lift["toes"] == pytest.approx(0.07 * np.sin(np.radians(10.0)))


def test_accelerations_that_do_not_belong_to_the_angles_warn_of_the_energy_balance(files):
    import shutil

    gait_dir = files["dir"] / "gait"
    res = CliRunner().invoke(
        app, ["gait", "--gait", str(files["gait"]), "--toe", str(files["toe"]), "-o", str(gait_dir)]
    )
    assert res.exit_code == 0, res.output
    bad = files["dir"] / "bad"
    bad.mkdir()
    shutil.copy(gait_dir / "zmp.csv", bad / "zmp.csv")
    table = pd.read_csv(gait_dir / "joints.csv")
    acc = [c for c in table.columns if c.endswith("_a_rad_s2") or c.endswith("_m_s2")]
    table[acc] *= 1.1
    table.to_csv(bad / "joints.csv", index=False)
    good = _run(
        [
            *_analyse(files, files["dir"] / "o1"),
            "--no-plots",
            "--trajectory",
            gait_dir / "joints.csv",
        ]
    )
    assert good.exit_code == 0 and "energy balance does not close" not in good.output
    res = _run(
        [*_analyse(files, files["dir"] / "o2"), "--no-plots", "--trajectory", bad / "joints.csv"]
    )
    assert res.exit_code == 0, res.output
    assert "warning: the energy balance does not close: residual" in res.output


def test_a_semicolon_measured_log_with_decimal_commas_and_units_gives_zero_energy_error(files):
    # The shipped walk, its currents logged as a European spreadsheet exports them: a
    # title line, ';' between cells, decimal commas, time in ms and current in mA.
    shipped = {**files, "gait": DATA / "gaits" / "paper_experiment.yaml"}
    out = files["dir"] / "pred"
    assert _run([*_base(shipped, out), "--no-plots"]).exit_code == 0
    series = pd.read_csv(out / "timeseries.csv")
    log = pd.DataFrame(
        {
            "t [ms]": series["t_s"] * 1e3,
            "r_knee (mA)": series["r_knee_tau_Nm"] / 2.5 * 1e3,
            "l_knee [N·m]": series["l_knee_tau_Nm"],
        }
    )
    path = files["dir"] / "currents_eu.csv"
    text = log.to_csv(index=False, sep=";", decimal=",", float_format="%.12g")
    path.write_text("Messung 3; Prüfstand B\n" + text, encoding="utf-8")
    assert ";" in text and "," in text
    out2 = files["dir"] / "meas"
    res = _run([*_base(shipped, out2), "--no-plots", "--measured", path])
    assert res.exit_code == 0, res.output
    measured = yaml.safe_load((out2 / "summary.yaml").read_text(encoding="utf-8"))["measured"]
    assert set(measured["joints"]) == {"r_knee", "l_knee"}
    assert abs(measured["total"]["error_pct"]) < 1e-6
    assert measured["total"]["measured"] > 0
