"""User robot files: clear errors for what toeid cannot use, and what it can build itself."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import DATA

from toeid.errors import ModelError, ParameterError
from toeid.robot import load_robot

ROBOTS = DATA / "robots"
URDF = (ROBOTS / "surena3_like.urdf").read_text(encoding="utf-8")
YAML = (ROBOTS / "surena3_like.yaml").read_text(encoding="utf-8")


def _write(tmp_path, urdf=URDF, yaml=YAML):
    (tmp_path / "surena3_like.urdf").write_text(urdf, encoding="utf-8")
    path = tmp_path / "robot.yaml"
    path.write_text(yaml, encoding="utf-8")
    return path


def _without_toes(urdf: str) -> str:
    """Drop the toe joints, toe links and the frames they carry."""
    for side in "rl":
        for name in ("toe", "toe_contact_fixed", "tip_fixed"):
            urdf = re.sub(rf'  <joint name="{side}_{name}".*?</joint>\n', "", urdf, flags=re.S)
        for name in ("toe_link", "toe_contact", "tip"):
            urdf = re.sub(rf'  <link name="{side}_{name}">.*?</link>\n', "", urdf, flags=re.S)
    return urdf


def _no_frames(yaml: str) -> str:
    return re.sub(r"frames:.*?\n(?=# Joint range)", "", yaml, flags=re.S)


def test_the_shipped_files_load_from_a_copy(tmp_path):
    shutil.copy(ROBOTS / "surena3_like.urdf", tmp_path)
    path = _write(tmp_path)
    robot = load_robot(path)
    assert robot.mass == pytest.approx(98.0) and robot.source["robot_file"] == str(path)


def test_a_urdf_without_toe_joints_is_refused_with_the_joints_it_has(tmp_path):
    path = _write(tmp_path, urdf=_without_toes(URDF), yaml=_no_frames(YAML))
    with pytest.raises(ModelError) as err:
        load_robot(path)
    msg = str(err.value)
    assert "missing joint(s) r_toe, l_toe" in msg
    assert "r_ankle_roll" in msg and "l_hip_yaw" in msg and "rigid_feet=True" in msg


def test_a_urdf_without_toes_loads_as_rigid_feet_with_frames_built_from_the_foot(tmp_path):
    path = _write(tmp_path, urdf=_without_toes(URDF), yaml=_no_frames(YAML))
    robot = load_robot(path, rigid_feet=True)
    reference = load_robot(rigid_feet=True)
    assert robot.mass == pytest.approx(reference.mass - 2 * reference.toe_link.mass)
    assert robot.toe_joints == () and robot.model.nv == 18
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.standing())
    tip = data.oMf[robot.model.getFrameId(robot.frames["l"]["tip"])].translation
    np.testing.assert_allclose(tip, [0.15, 0.115, 0.0], atol=1e-12)


def test_a_frame_named_in_the_robot_file_must_exist(tmp_path):
    path = _write(tmp_path, yaml=YAML.replace('heel: "{side}_heel"', 'heel: "{side}_back"'))
    with pytest.raises(ModelError, match=r"frame 'r_back' \(frames.heel\).*frames there: .*r_heel"):
        load_robot(path)


def test_an_unknown_robot_file_key_names_file_and_key(tmp_path):
    path = _write(
        tmp_path, yaml=YAML.replace("  rest_angle: 0.0", "  rest_angle: 0.0\n  spring: 1")
    )
    with pytest.raises(ParameterError, match=r"robot.yaml:toe.spring: unknown key"):
        load_robot(path)


def test_a_wrong_schema_or_limit_key_is_refused(tmp_path):
    path = _write(tmp_path, yaml=YAML.replace("toeid/robot/1", "toeid/gait/1"))
    with pytest.raises(ParameterError, match="schema"):
        load_robot(path)
    path = _write(tmp_path, yaml=YAML.replace("  knee: ", "  kneee: "))
    with pytest.raises(ModelError, match=r"limits.kneee: unknown joint"):
        load_robot(path)


def test_an_inertia_breaking_the_triangle_inequality_names_the_link(tmp_path):
    # SURENA IV's hip link: ixx + iyy < izz
    bad = re.sub(
        r'(<link name="r_hip_roll_link">\s*<inertial>.*?)<inertia [^>]*/>',
        r'\1<inertia ixx="0.001754" ixy="0" ixz="0" iyy="0.001753" iyz="0" izz="0.025712"/>',
        URDF,
        count=1,
        flags=re.S,
    )
    path = _write(tmp_path, urdf=bad)
    with pytest.raises(ModelError, match="link 'r_hip_roll_link' breaks the triangle inequality"):
        load_robot(path)


def test_a_non_positive_mass_is_refused(tmp_path):
    bad = URDF.replace('<mass value="2.998"/>', '<mass value="0"/>', 1)
    path = _write(tmp_path, urdf=bad)
    with pytest.raises(ModelError, match=r"link 'r_thigh' has mass 0.0"):
        load_robot(path)


def test_a_knee_about_the_wrong_axis_is_refused(tmp_path):
    bad = re.sub(r'(<joint name="l_knee".*?<axis xyz=")0 1 0', r"\g<1>1 0 0", URDF, flags=re.S)
    path = _write(tmp_path, urdf=bad)
    with pytest.raises(ModelError, match=r"joint 'l_knee' turns about \[1.0, 0.0, 0.0\]"):
        load_robot(path)


def test_a_toe_joint_that_disagrees_with_the_foot_geometry_is_refused(tmp_path):
    path = _write(
        tmp_path, yaml=YAML.replace("ankle_to_toe_joint: 0.08", "ankle_to_toe_joint: 0.10")
    )
    with pytest.raises(ModelError, match="ankle_to_toe_joint"):
        load_robot(path)


def test_a_missing_urdf_is_reported_with_its_path(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_text(YAML, encoding="utf-8")
    with pytest.raises(ModelError, match=r"urdf: .*surena3_like.urdf not found"):
        load_robot(path)


def test_without_a_frames_section_the_urdf_frames_of_the_default_names_are_used(tmp_path):
    path = _write(tmp_path, yaml=_no_frames(YAML))
    robot = load_robot(path)
    assert robot.frames["r"]["toe"] == "r_toe_contact"
    parent = robot.model.frames[robot.model.getFrameId("r_toe_contact")].parentJoint
    assert robot.model.names[parent] == "r_toe"
    assert sum(f.name == "r_toe_contact" for f in robot.model.frames) == 1


def test_a_link_cut_off_the_tree_is_reported_before_pinocchio_reads_the_file(tmp_path):
    bad = re.sub(r'  <joint name="l_toe".*?</joint>\n', "", URDF, flags=re.S)
    path = _write(tmp_path, urdf=bad)
    with pytest.raises(ModelError, match=r"exactly one root link, found 2: .*l_toe_link"):
        load_robot(path)
    bad = URDF.replace('<parent link="r_shank"/>', '<parent link="r_shin"/>')
    path = _write(tmp_path, urdf=bad)
    with pytest.raises(ModelError, match=r"joint 'r_ankle_pitch' names parent link 'r_shin'"):
        load_robot(path)


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        # The segfault case: a joint whose child is its own parent.
        (
            (
                '<parent link="r_foot"/>\n    <child link="r_toe_link"/>',
                '<parent link="r_toe_link"/>\n    <child link="r_toe_link"/>',
            ),
            "joint 'r_toe' makes link 'r_toe_link' its own parent",
        ),
        # A cycle: the toe link becomes the foot's parent as well as its child.
        (
            (
                '<parent link="r_foot"/>\n    <child link="r_toe_link"/>',
                '<parent link="r_toe_link"/>\n    <child link="r_foot"/>',
            ),
            "link 'r_foot' is the child of two joints",
        ),
        (
            ('<link name="r_toe_link">', '<link name="r_foot">'),
            "link 'r_foot' is defined twice",
        ),
        (
            ('<joint name="r_toe" type="revolute">', '<joint name="l_toe" type="revolute">'),
            "joint 'l_toe' is defined twice",
        ),
    ],
)
def test_a_urdf_that_is_not_one_tree_is_refused_before_pinocchio_reads_it(tmp_path, change, needle):
    old, new = change
    assert old in URDF
    path = _write(tmp_path, urdf=URDF.replace(old, new, 1))
    with pytest.raises(ModelError) as info:
        load_robot(path)
    assert needle in str(info.value) and "surena3_like.urdf" in str(info.value)


def test_a_cycle_cut_off_from_the_root_is_reported():
    from xml.etree import ElementTree as ET

    from toeid.robot.checks import _check_tree

    root = ET.fromstring(
        '<robot name="x"><link name="a"/><link name="b"/><link name="c"/>'
        '<joint name="j1"><parent link="b"/><child link="c"/></joint>'
        '<joint name="j2"><parent link="c"/><child link="b"/></joint></robot>'
    )
    with pytest.raises(ModelError, match=r"links 'b', 'c' form a cycle of joints"):
        _check_tree(root, Path("x.urdf"))


@pytest.mark.parametrize("pattern", ["{side}_{0}_{foo}", "{0}", "{foo}", "{side", "}"])
def test_a_frame_pattern_with_other_placeholders_names_the_key(tmp_path, pattern):
    yaml = YAML.replace('sole: "{side}_sole"', f'sole: "{pattern}"')
    with pytest.raises(ParameterError, match=r"robot.yaml:frames.sole: .* is not a frame name"):
        load_robot(_write(tmp_path, yaml=yaml))
