import re
import shutil

import pandas as pd
import pytest
import yaml
from conftest import DATA
from typer.testing import CliRunner

from toeid.robot import DEFAULT_ROBOT
from toeid_cli.main import app

runner = CliRunner()


def _short_gait(tmp_path, **changes):
    text = (DATA / "gaits" / "paper_experiment.yaml").read_text()
    values = {"steps": 2, "dt": 0.004, **changes}
    for key, value in values.items():
        text = re.sub(rf"^{key}:\s*\S+", f"{key}: {value}", text, flags=re.M)
    path = tmp_path / "gait.yaml"
    path.write_text(text)
    return path


@pytest.mark.slow
def test_gait_command_writes_every_output_on_shipped_data(tmp_path):
    out = tmp_path / "out"
    res = runner.invoke(app, ["gait", "--gait", str(_short_gait(tmp_path)), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "ZMP: stable" in res.output
    for name in (
        "joints.csv",
        "phases.csv",
        "zmp.csv",
        "support_polygons.csv",
        "summary.yaml",
        "toe_swing.png",
        "zmp.png",
        "sticks.png",
    ):
        assert (out / name).stat().st_size > 0, name
    joints = pd.read_csv(out / "joints.csv")
    assert ",-0," not in (out / "joints.csv").read_text()  # no negative zeros printed
    assert {"r_toe_q_rad", "r_toe_v_rad_s", "r_toe_a_rad_s2", "l_knee_q_rad"} <= set(joints)
    zmp = pd.read_csv(out / "zmp.csv")
    assert len(zmp) == len(joints) and zmp["margin_m"].min() > 0
    summary = yaml.safe_load((out / "summary.yaml").read_text())
    assert summary["stable"] is True


def test_rigid_feet_run_without_plots(tmp_path):
    out = tmp_path / "rigid"
    res = runner.invoke(
        app,
        [
            "gait",
            "--gait",
            str(_short_gait(tmp_path)),
            "--rigid-feet",
            "--no-plots",
            "-o",
            str(out),
        ],
    )
    assert res.exit_code == 0, res.output
    assert "rigid feet" in res.output
    joints = pd.read_csv(out / "joints.csv")
    assert "r_toe_q_rad" not in joints


def test_unreachable_stride_exits_nonzero_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    res = runner.invoke(
        app, ["gait", "--gait", str(_short_gait(tmp_path, stride_length=1.3)), "-o", str(out)]
    )
    assert res.exit_code == 2
    assert "out of reach" in res.output and "leg" in res.output
    assert not out.exists()


def test_heel_off_beyond_toe_range_exits_nonzero(tmp_path):
    res = runner.invoke(
        app,
        ["gait", "--gait", str(_short_gait(tmp_path, heel_off_deg=50)), "-o", str(tmp_path / "o")],
    )
    assert res.exit_code == 2
    assert "r_toe" in res.output and "lower limit" in res.output


def test_unknown_gait_key_exits_nonzero(tmp_path):
    path = _short_gait(tmp_path)
    path.write_text(path.read_text() + "swing_height: 0.1\n")
    res = runner.invoke(app, ["gait", "--gait", str(path), "-o", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "swing_height: unknown key" in res.output


def test_urdf_without_toe_joints_needs_rigid_feet(tmp_path):
    folder = tmp_path / "robot"
    shutil.copytree(DEFAULT_ROBOT.parent, folder)
    urdf = folder / "surena3_like.urdf"
    text = urdf.read_text()
    text = re.sub(
        r'<joint name="(r|l)_toe" type="revolute">', r'<joint name="\1_toe" type="fixed">', text
    )
    urdf.write_text(text)
    res = runner.invoke(
        app,
        [
            "gait",
            "--robot",
            str(folder / DEFAULT_ROBOT.name),
            "--gait",
            str(_short_gait(tmp_path)),
            "-o",
            str(tmp_path / "o"),
        ],
    )
    assert res.exit_code == 2, res.output
    assert "missing joint(s) r_toe, l_toe" in res.output and "--rigid-feet" in res.output


def test_toe_file_overrides_the_robot_spring(tmp_path):
    toe = tmp_path / "toe.yaml"
    toe.write_text(
        "schema: toeid/toe/1\n"
        "toe_joint:\n  stiffness: 2.0\n  damping: 0.001\n  inertia: 1.906e-4\n"
        f"  natural_frequency: {(2.0 / 1.906e-4) ** 0.5}\n  damping_ratio: 0.0256\n"
    )
    out = tmp_path / "o"
    res = runner.invoke(
        app,
        [
            "gait",
            "--gait",
            str(_short_gait(tmp_path)),
            "--toe",
            str(toe),
            "--no-plots",
            "-o",
            str(out),
        ],
    )
    assert res.exit_code == 0, res.output
    assert "K 2 N·m/rad" in res.output and "C 0.001 N·m·s/rad" in res.output
    summary = yaml.safe_load((out / "summary.yaml").read_text())
    assert summary["toe"]["stiffness"] == 2.0
