"""The toe-length axis: a stretched toe link (frames, mass, inertia) and its sweep points."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import yaml
from conftest import DATA
from refusal import assert_refused
from test_sweep_design import write_design

from toeid.errors import ParameterError
from toeid.robot import max_toe_length, with_toe_length
from toeid.robot.feet import check_frame_placements
from toeid.sweep import parse_axis_values, prepare_inputs, read_design
from toeid.sweep.evaluate import evaluate_point

#: The shipped toe (0.07 m) stretched to 0.105 m: s = 1.5. The URDF's moments about the
#: COM (Ixx, Iyy, Izz) = (2.138666667e-4, 4.46e-5, 2.541666667e-4) give the second moments
#: Σ = ½·tr(I) − I = (4.245e-5, 2.117166667e-4, 2.15e-6); stretched along x:
#: (1.5³·4.245e-5, 1.5·2.117166667e-4, 1.5·2.15e-6); I' = tr(Σ') − Σ'.
LENGTH = 0.105
MASS = 0.15
COM = (0.057, 0.0, 0.004)
MOMENTS = (3.2080000005e-4, 1.4649375e-4, 4.6084375005e-4)
J_ABOUT_JOINT = 1.4649375e-4 + 0.15 * (0.057**2 + 0.004**2)


def test_a_longer_toe_moves_its_contact_points_and_scales_its_link(robot):
    long = with_toe_length(robot, LENGTH)
    model = long.model
    for side in ("r", "l"):
        jid = model.getJointId(f"{side}_toe")
        inertia = model.inertias[jid]
        assert inertia.mass == pytest.approx(MASS, rel=1e-12)
        np.testing.assert_allclose(inertia.lever, COM, atol=1e-15)
        np.testing.assert_allclose(np.diag(inertia.inertia), MOMENTS, rtol=1e-9)
        frames = long.frames[side]
        for key, x in (("toe", LENGTH / 2), ("tip", LENGTH)):
            placement = model.frames[model.getFrameId(frames[key])].placement
            np.testing.assert_allclose(placement.translation, (x, 0.0, 0.0), atol=1e-15)
    assert long.foot.toe_length == LENGTH and long.foot.ankle_to_tip == pytest.approx(0.185)
    assert long.toe_link.inertia_about_joint == pytest.approx(J_ABOUT_JOINT, rel=1e-9)
    assert long.mass == pytest.approx(robot.mass + 2 * (MASS - 0.1), rel=1e-12)
    # The loader's own check: the frames sit where the new foot geometry says.
    check_frame_placements(model, long.frames, long.foot, "stretched")
    # The base robot is untouched, and stretching back restores it.
    assert robot.foot.toe_length == 0.07
    back = with_toe_length(long, 0.07).model.inertias[robot.model.getJointId("r_toe")]
    base = robot.model.inertias[robot.model.getJointId("r_toe")]
    np.testing.assert_allclose(back.inertia, base.inertia, rtol=1e-12, atol=1e-18)
    assert with_toe_length(robot, 0.07) is robot


@pytest.mark.parametrize("length", [0.0, -0.01, 0.181, math.nan])
def test_a_toe_length_the_foot_cannot_have_is_refused(robot, length):
    assert max_toe_length(robot.foot) == pytest.approx(0.18)
    with pytest.raises(ParameterError, match="toe_length") as err:
        with_toe_length(robot, length)
    assert err.value.key == "toe_length"


def _edited_robot_file(folder, length):
    """The shipped robot file and URDF with the toe link edited by hand to ``length``."""
    urdf = (DATA / "robots" / "surena3_like.urdf").read_text(encoding="utf-8")
    ixx, iyy, izz = MOMENTS
    urdf, n = re.subn(
        r'<origin xyz="0.038 -?0 0.004" rpy="0 0 0"/>\s*<mass value="0.1"/>\s*<inertia [^>]*/>',
        f'<origin xyz="{COM[0]} 0 {COM[2]}" rpy="0 0 0"/><mass value="{MASS}"/>'
        f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>',
        urdf,
    )
    assert n == 2
    urdf, n = re.subn(
        r'(_toe_contact_fixed".*?<origin xyz=")0.035 ', rf"\g<1>{length / 2} ", urdf, flags=re.S
    )
    assert n == 2
    urdf, n = re.subn(r'(_tip_fixed".*?<origin xyz=")0.07 ', rf"\g<1>{length} ", urdf, flags=re.S)
    assert n == 2
    (folder / "edited.urdf").write_text(urdf, encoding="utf-8")
    spec = yaml.safe_load((DATA / "robots" / "surena3_like.yaml").read_text(encoding="utf-8"))
    spec["urdf"] = "edited.urdf"
    spec["foot"]["toe_length"] = length
    path = folder / "edited.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def test_a_toe_length_point_equals_the_robot_file_edited_to_that_length(tmp_path):
    swept = prepare_inputs(read_design(write_design(tmp_path, {"toe_length": [0.05, LENGTH]})))
    edited_file = _edited_robot_file(tmp_path, LENGTH)
    edited = prepare_inputs(
        read_design(
            write_design(
                tmp_path, {"stiffness": 0.6938}, robot=str(edited_file), name="edited_design.yaml"
            )
        )
    )
    assert edited.robot.toe_link.inertia_about_joint == pytest.approx(J_ABOUT_JOINT, rel=1e-9)
    a = evaluate_point(swept, {"toe_length": LENGTH}).to_dict()
    b = evaluate_point(edited, {}).to_dict()
    assert a["status"] == b["status"] == "ok"
    numbers = [
        k for k, v in b.items() if isinstance(v, float) and k not in ("toe_length", "stiffness")
    ]
    for key in numbers:
        assert a[key] == pytest.approx(b[key], rel=1e-7, abs=1e-9), key
    # ... and the toe length matters: the base toe's point differs.
    base = evaluate_point(swept, {}).to_dict()
    assert abs(base["energy"] - a["energy"]) > 1e-3
    assert base["peak_torque_r_ankle_pitch"] != a["peak_torque_r_ankle_pitch"]


def test_robots_are_built_once_per_distinct_length(tmp_path):
    design = read_design(write_design(tmp_path, {"toe_length": "0.04:0.1:3", "stiffness": "0.7,7"}))
    inputs = prepare_inputs(design)
    assert design.n_points == 6 and sorted(inputs.toe_robots) == [0.04, 0.07, 0.1]
    assert inputs.robot_with_toe(0.04) is inputs.toe_robots[0.04]
    assert inputs.toe_robots[0.1].foot.toe_length == 0.1
    assert inputs.base_values == {"toe_length": 0.07, "stiffness": 0.6938}


def test_toe_length_values_are_checked_against_the_foot(tmp_path):
    with pytest.raises(ParameterError, match="toe length must be > 0"):
        parse_axis_values("0,0.05", name="toe_length")
    for spec, names in (
        ("0:0.1:3", ["axes.toe_length", "must be > 0"]),
        ("0.05,0.2", ["axes.toe_length", "0.2 m is longer than the foot allows", "0.18 m"]),
    ):
        path = write_design(tmp_path, {"toe_length": spec})
        assert_refused(
            ["sweep", str(path), "-o", str(tmp_path / "out"), "--workers", "1"],
            watch=[tmp_path],
            names=[str(path), *names],
        )
