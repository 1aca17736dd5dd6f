"""toeid export: simulator values from toeid's files, in MJCF, URDF and merged YAML."""

from __future__ import annotations

import hashlib
import logging
import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from export_files import (
    ANKLE,
    KNEE,
    ROBOTS,
    TOE_C,
    TOE_K,
    write_robot,
    write_toe,
    write_transmission,
)
from refusal import assert_refused
from typer.testing import CliRunner

import toeid
from toeid.errors import ModelError, ParameterError
from toeid.export import (
    MODEL_SCHEMA,
    build_mjcf,
    build_urdf,
    export_model,
    plan_export,
    read_model_file,
    urdf_spec,
)
from toeid.params import read_toe_file, read_transmission_file
from toeid_cli.main import app


@pytest.fixture
def files(tmp_path):
    return {
        "dir": tmp_path,
        "toe": write_toe(tmp_path),
        "tr": write_transmission(tmp_path),
    }


@pytest.fixture
def plan(files):
    return plan_export(transmission=files["tr"], toe=files["toe"])


@pytest.fixture
def mjcf(plan):
    return mujoco.MjModel.from_xml_string(build_mjcf(plan))


def test_drives_are_ki_times_the_eq_12_terms_on_both_legs(plan, mjcf):
    for side in "rl":
        for joint, entry in (("knee", KNEE), ("ankle_pitch", ANKLE)):
            dof = mjcf.joint(f"{side}_{joint}").dofadr[0]
            ki = entry["torque_constant"]
            assert mjcf.dof_armature[dof] == pytest.approx(ki * entry["inertia"], rel=1e-15)
            assert mjcf.dof_damping[dof] == pytest.approx(ki * entry["viscous"], rel=1e-15)
            assert mjcf.dof_frictionloss[dof] == pytest.approx(ki * entry["coulomb"], rel=1e-15)
        for joint in ("hip_yaw", "hip_roll", "hip_pitch", "ankle_roll"):
            dof = mjcf.joint(f"{side}_{joint}").dofadr[0]
            assert mjcf.dof_armature[dof] == mjcf.dof_damping[dof] == 0.0
            assert mjcf.dof_frictionloss[dof] == 0.0


def test_actuators_are_torque_motors_limited_to_the_robot_files_peak_torque(plan, mjcf):
    assert mjcf.nu == len(plan.robot.actuated_joints) == 12
    for name in plan.robot.actuated_joints:
        act = mjcf.actuator(name)
        assert mjcf.actuator_trnid[act.id, 0] == mjcf.joint(name).id
        assert act.gainprm[0] == 1.0 and act.biasprm[:3].tolist() == [0.0, 0.0, 0.0]
        assert act.gear[0] == 1.0
        peak = plan.robot.limits[name].peak_torque
        assert act.forcerange.tolist() == [-peak, peak]
        assert act.ctrlrange.tolist() == [-peak, peak]


def test_toe_joints_carry_the_toe_files_spring_and_damper(mjcf):
    for side in "rl":
        j = mjcf.joint(f"{side}_toe")
        assert mjcf.jnt_stiffness[j.id] == TOE_K
        assert mjcf.dof_damping[j.dofadr[0]] == TOE_C
        assert mjcf.qpos_spring[j.qposadr[0]] == 0.0
        assert mjcf.dof_armature[j.dofadr[0]] == 0.0


def test_raw_current_and_per_degree_entries_export_like_per_radian_ones(files):
    # Ki per raw unit (mA here) and J, C per degree: the loader's units convert them.
    raw = {
        "torque_constant": KNEE["torque_constant"] / 1000.0,
        "inertia": KNEE["inertia"] * 1000.0 * math.pi / 180.0,
        "viscous": KNEE["viscous"] * 1000.0 * math.pi / 180.0,
        "coulomb": KNEE["coulomb"] * 1000.0,
        "units": {
            "current": "raw",
            "torque_constant": "N·m/raw",
            "inertia": "raw·s²/deg",
            "viscous": "raw·s/deg",
            "coulomb": "raw",
        },
    }
    a = plan_export(transmission=write_transmission(files["dir"], {"knee": KNEE}, "a.yaml"))
    b = plan_export(transmission=write_transmission(files["dir"], {"knee": raw}, "b.yaml"))
    for x, y in zip(a.drives, b.drives, strict=True):
        assert y.armature == pytest.approx(x.armature, rel=1e-12)
        assert y.damping == pytest.approx(x.damping, rel=1e-12)
        assert y.frictionloss == pytest.approx(x.frictionloss, rel=1e-12)
    assert b.drive("r_knee").armature == pytest.approx(5.904 * 0.787, rel=1e-12)


def test_exported_mjcf_keeps_mujocos_urdf_translation_at_full_precision(plan, mjcf):
    ref = urdf_spec(plan.urdf).compile()
    for b in range(1, ref.nbody):
        name = ref.body(b).name
        got = mjcf.body(name)
        np.testing.assert_array_equal(got.mass, ref.body(b).mass)
        np.testing.assert_array_equal(got.inertia, ref.body(b).inertia)
        np.testing.assert_array_equal(got.ipos, ref.body(b).ipos)
        np.testing.assert_array_equal(got.pos, ref.body(b).pos)
    assert float(mjcf.body_mass.sum()) == pytest.approx(plan.robot.mass, rel=1e-14)
    # The toe link's inertia about its joint is the J of the toe file and of Eq. 9.
    data = mujoco.MjData(mjcf)
    mujoco.mj_forward(mjcf, data)
    dense = np.zeros((mjcf.nv, mjcf.nv))
    mujoco.mj_fullM(mjcf, data, dense)
    dof = mjcf.joint("r_toe").dofadr[0]
    assert dense[dof, dof] == pytest.approx(plan.robot.toe_link.inertia_about_joint, rel=1e-12)


def test_exported_mjcf_has_a_floor_foot_contacts_and_a_standing_keyframe(plan, mjcf):
    data = mujoco.MjData(mjcf)
    mujoco.mj_resetDataKeyframe(mjcf, data, mjcf.key("stand").id)
    mujoco.mj_forward(mjcf, data)
    # Standing: the sole boxes rest on the floor (touching, not sinking).
    for side in "rl":
        g = mjcf.geom(f"{side}_sole_box")
        bottom = data.geom_xpos[g.id][2] - g.size[2]
        assert bottom == pytest.approx(0.0, abs=1e-9)
    assert mjcf.opt.timestep == 0.001
    assert mjcf.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    # 0.2 s on zero torque: the feet are in contact and the simulation stays finite.
    for _ in range(200):
        mujoco.mj_step(mjcf, data)
    assert data.ncon >= 4
    assert np.isfinite(data.qpos).all()
    # Every foot contact has the floor's μ = 0.6 (MuJoCo takes a pair's larger friction).
    floor = mjcf.geom("floor").id
    feet = [c for c in data.contact[: data.ncon] if floor in (c.geom1, c.geom2)]
    assert feet and all(c.friction[0] == pytest.approx(0.6) for c in feet)


def test_toes_positive_direction_bends_the_toe_down_in_both_exports(files):
    robot_yaml = write_robot(files["dir"], rest_angle=0.05)
    plan = plan_export(transmission=files["tr"], toe=files["toe"], robot=robot_yaml)
    m = mujoco.MjModel.from_xml_string(build_mjcf(plan))
    d = mujoco.MjData(m)
    j = m.joint("r_toe")
    assert m.qpos_spring[j.qposadr[0]] == 0.05  # toeid's rest angle, along +y
    mujoco.mj_kinematics(m, d)
    np.testing.assert_allclose(d.xaxis[j.id], [0.0, 1.0, 0.0], atol=1e-12)
    flat = d.xpos[m.body("r_tip").id][2]
    d.qpos[j.qposadr[0]] = 0.3
    mujoco.mj_forward(m, d)
    assert d.xpos[m.body("r_tip").id][2] < flat - 0.01  # positive: toe tip down
    assert d.qfrc_passive[j.dofadr[0]] == pytest.approx(-TOE_K * (0.3 - 0.05), rel=1e-12)

    root = ET.fromstring(build_urdf(plan))
    gz = next(g for g in root.iter("gazebo") if g.get("reference") == "r_toe")
    assert float(gz.findtext("springReference")) == 0.05
    assert float(gz.findtext("springStiffness")) == TOE_K
    joint = next(j for j in root.iter("joint") if j.get("name") == "r_toe")
    assert joint.find("axis").get("xyz") == "0 1 0"
    path = files["dir"] / "out.urdf"
    path.write_text(build_urdf(plan), "utf-8")
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    flat = data.oMf[model.getFrameId("r_tip")].translation[2]
    q[model.joints[model.getJointId("r_toe")].idx_q] = 0.3
    pin.framesForwardKinematics(model, data, q)
    assert data.oMf[model.getFrameId("r_tip")].translation[2] < flat - 0.01


def test_urdf_export_keeps_the_inertias_and_gives_mujoco_the_same_dynamics(plan, mjcf, files):
    path = files["dir"] / "out.urdf"
    path.write_text(build_urdf(plan), "utf-8")
    src = pin.buildModelFromUrdf(str(plan.urdf))
    out = pin.buildModelFromUrdf(str(path))
    assert [str(n) for n in out.names] == [str(n) for n in src.names]
    for a, b in zip(src.inertias, out.inertias, strict=True):
        np.testing.assert_array_equal(a.toDynamicParameters(), b.toDynamicParameters())
    # MuJoCo reads URDF <dynamics damping friction> as damping and frictionloss.
    m = mujoco.MjModel.from_xml_path(str(path))
    for name in (*plan.robot.actuated_joints, *plan.robot.toe_joints):
        a, b = m.joint(name).dofadr[0], mjcf.joint(name).dofadr[0]
        assert m.dof_damping[a] == pytest.approx(mjcf.dof_damping[b], rel=1e-12)
        assert m.dof_frictionloss[a] == pytest.approx(mjcf.dof_frictionloss[b], rel=1e-12)
    text = path.read_text("utf-8")
    assert "rotor inertia (armature) Ki*J = 4.646448" in text


def test_asymmetric_coulomb_warns_writes_the_mean_and_keeps_both(files, caplog):
    ankle = {**ANKLE, "coulomb_positive": 2.3, "coulomb_negative": 1.9, "offset": 0.05}
    tr = write_transmission(files["dir"], {"ankle_pitch": ankle}, "asym.yaml")
    with caplog.at_level(logging.WARNING, logger="toeid"):
        plan = plan_export(transmission=tr)
    d = plan.drive("r_ankle_pitch")
    assert d.frictionloss == pytest.approx(4.428 * 2.1, rel=1e-15)
    assert d.coulomb_positive == pytest.approx(4.428 * 2.3) and d.offset == pytest.approx(0.2214)
    text = "\n".join(r.getMessage() for r in caplog.records)
    assert "asymmetric Coulomb friction B+ = 2.3, B- = 1.9" in text
    assert "offset 0.05" in text
    for xml in (build_mjcf(plan), build_urdf(plan)):
        assert "Ki*B+ = 10.1844 N*m, Ki*B- = 8.4132 N*m" in xml


def test_every_export_names_its_inputs_their_sha256_and_the_toeid_version(files):
    for fmt in ("mjcf", "urdf", "yaml"):
        out = files["dir"] / f"model.{fmt}"
        export_model(out, transmission=files["tr"], toe=files["toe"], fmt=fmt)
        head = out.read_text("utf-8")[:3000]
        assert f"toeid {toeid.__version__}" in head
        for p in (
            files["toe"],
            files["tr"],
            ROBOTS / "surena3_like.yaml",
            ROBOTS / "surena3_like.urdf",
        ):
            assert f"{p.name}  sha256 {hashlib.sha256(p.read_bytes()).hexdigest()}" in head


def test_merged_yaml_reads_back_through_the_validating_loader(files, plan):
    out = files["dir"] / "model.yaml"
    export_model(out, transmission=files["tr"], toe=files["toe"], fmt="yaml")
    back = read_model_file(out)
    assert back.toe_joint == read_toe_file(files["toe"]).toe_joint
    assert back.transmission == read_transmission_file(files["tr"]).joints
    assert back.robot.name == "surena3_like" and back.robot.toe_joints == ["r_toe", "l_toe"]
    for d in plan.drives:
        j = back.joints[d.joint]
        assert (j.armature, j.damping, j.frictionloss) == (d.armature, d.damping, d.frictionloss)
        assert j.peak_torque == d.peak_torque and j.kind == "actuated"
    assert back.joints["l_toe"].stiffness == TOE_K and back.joints["l_toe"].kind == "passive"
    text = out.read_text("utf-8")
    bad = files["dir"] / "bad.yaml"
    bad.write_text(text.replace(MODEL_SCHEMA, "toeid/model/9"), "utf-8")
    with pytest.raises(ParameterError, match="this toeid reads version 1"):
        read_model_file(bad)
    bad.write_text(text.replace("    armature:", "    armatur:", 1), "utf-8")
    with pytest.raises(ParameterError, match="did you mean 'armature'"):
        read_model_file(bad)


def test_rigid_robot_exports_without_toes(files):
    robot_yaml = write_robot(files["dir"], rigid=True)
    plan = plan_export(transmission=files["tr"], robot=robot_yaml)
    m = mujoco.MjModel.from_xml_string(build_mjcf(plan))
    assert m.njnt == 13 and not plan.toes
    assert m.geom("r_sole_box").size[0] == pytest.approx((0.08 + 0.07 + 0.10) / 2)


def test_cli_exports_and_replaces_an_earlier_output_atomically(files):
    out = files["dir"] / "robot.xml"
    out.write_text("<!-- Written by toeid 0.0.1 (toeid export, format mjcf) -->", "utf-8")
    args = [
        "export",
        "--toe",
        str(files["toe"]),
        "--transmission",
        str(files["tr"]),
        "-o",
        str(out),
    ]
    before = {p: p.read_bytes() for p in (files["toe"], files["tr"])}
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "r_knee" in result.stdout and f"wrote {out}" in result.stdout
    assert "no entry for r_hip_yaw" in result.stderr
    mujoco.MjModel.from_xml_path(str(out))
    assert {p: p.read_bytes() for p in before} == before
    assert sorted(p.name for p in files["dir"].iterdir()) == ["robot.xml", "toe.yaml", "tr.yaml"]


def _unknown_joint(f):
    write_transmission(f["dir"], {"knee": KNEE, "elbow": KNEE})
    return ["--toe", str(f["toe"])], ["tr.yaml:joints.elbow", "no such joint"]


def _toe_without_damping(f):
    write_toe(f["dir"], drop="damping")
    return ["--toe", str(f["toe"])], ["toe.yaml:toe_joint.damping: missing"]


def _rigid_robot_with_toe_file(f):
    robot = write_robot(f["dir"], rigid=True)
    return ["--toe", str(f["toe"]), "--robot", str(robot)], ["no passive toe joints", "--toe"]


def _output_is_an_input(f):
    return ["--toe", str(f["toe"]), "-o", str(f["toe"])], ["-o", "toe.yaml", "input"]


def _output_is_the_urdf(f):
    robot = write_robot(f["dir"], rest_angle=0.0)
    urdf = f["dir"] / "own.urdf"
    urdf.write_bytes((ROBOTS / "surena3_like.urdf").read_bytes())
    robot.write_text(robot.read_text("utf-8").replace(str(ROBOTS / "surena3_like.urdf"), str(urdf)))
    return ["--robot", str(robot), "-o", str(urdf), "--format", "urdf"], ["own.urdf", "input"]


def _negative_inertia(f):
    write_transmission(f["dir"], {"knee": {**KNEE, "inertia": -0.1}})
    return [], ["tr.yaml:joints.knee.inertia", "-0.1", "J must be >= 0"]


def _xml_named_yaml(f):
    out = str(f["dir"] / "model.yaml")
    return ["--toe", str(f["toe"]), "-o", out], ["model.yaml", "ends in .yaml", "yaml"]


def _bad_format(f):
    return ["--format", "sdf"], ["--format sdf is not one of", "mjcf, urdf, yaml"]


@pytest.mark.parametrize(
    "case",
    [
        _unknown_joint,
        _toe_without_damping,
        _rigid_robot_with_toe_file,
        _output_is_an_input,
        _output_is_the_urdf,
        _negative_inertia,
        _xml_named_yaml,
        _bad_format,
    ],
)
def test_bad_input_is_refused_with_one_line_and_nothing_written(files, case):
    extra, names = case(files)
    args = ["export", "--transmission", str(files["tr"])]
    if "-o" not in extra:
        args += ["-o", str(files["dir"] / "robot.xml")]
    assert_refused([*args, *extra], watch=[files["dir"]], names=names)


def test_urdf_export_elsewhere_warns_about_relative_mesh_paths(files, caplog):
    robot = write_robot(files["dir"], rest_angle=0.0)
    urdf = files["dir"] / "meshy.urdf"
    text = (ROBOTS / "surena3_like.urdf").read_text("utf-8")
    mesh = '<visual><geometry><mesh filename="meshes/toe.stl"/></geometry></visual>'
    urdf.write_text(text.replace('<link name="r_sole">', f'<link name="r_sole">{mesh}'), "utf-8")
    robot.write_text(robot.read_text("utf-8").replace(str(ROBOTS / "surena3_like.urdf"), str(urdf)))
    out = files["dir"] / "sub"
    out.mkdir()
    with caplog.at_level(logging.WARNING, logger="toeid"):
        export_model(out / "x.urdf", transmission=files["tr"], robot=robot, fmt="urdf")
    assert "meshes by relative path (meshes/toe.stl)" in caplog.text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="toeid"):
        export_model(files["dir"] / "x.urdf", transmission=files["tr"], robot=robot, fmt="urdf")
    assert "relative path" not in caplog.text


def test_docs_snippet_loads_the_export_and_the_robot_stands(files, monkeypatch, capsys):
    import re

    page = (ROBOTS.parents[1] / "docs" / "export.md").read_text("utf-8")
    snippet = re.search(r"```python\n(.*?)```", page, re.S).group(1)
    export_model(files["dir"] / "surena.xml", transmission=files["tr"], toe=files["toe"])
    monkeypatch.chdir(files["dir"])
    exec(compile(snippet, "docs/export.md snippet", "exec"), {})
    out = capsys.readouterr().out
    height = float(re.search(r"pelvis height ([0-9.]+) m", out).group(1))
    stand = mujoco.MjModel.from_xml_path(str(files["dir"] / "surena.xml")).key("stand").qpos[2]
    assert height == pytest.approx(stand, abs=0.01)
    assert "r_knee armature 4.646 kg·m²" in out


def _tetrahedron_stl(path):
    """A binary STL of a 2 cm tetrahedron (80-byte header, count, 50 bytes a facet)."""
    import struct

    v = [(0, 0, 0), (0.02, 0, 0), (0, 0.02, 0), (0, 0, 0.02)]
    facets = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    body = b"".join(struct.pack("<12fH", 0, 0, 0, *v[a], *v[b], *v[c], 0) for a, b, c in facets)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"\0" * 80 + struct.pack("<I", len(facets)) + body)


def _robot_with_mesh(files, filename):
    robot = write_robot(files["dir"], rest_angle=0.0)
    urdf = files["dir"] / "ros.urdf"
    text = (ROBOTS / "surena3_like.urdf").read_text("utf-8")
    mesh = f'<visual><geometry><mesh filename="{filename}"/></geometry></visual>'
    urdf.write_text(text.replace('<link name="r_sole">', f'<link name="r_sole">{mesh}'), "utf-8")
    robot.write_text(robot.read_text("utf-8").replace(str(ROBOTS / "surena3_like.urdf"), str(urdf)))
    return robot


def test_a_ros_urdfs_package_meshes_are_found_through_ros_package_path(files, monkeypatch):
    robot = _robot_with_mesh(files, "package://surena_description/meshes/toe.stl")
    out = files["dir"] / "x.xml"
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    with pytest.raises(ModelError, match=r"ROS package 'surena_description', which no folder"):
        export_model(out, transmission=files["tr"], robot=robot)
    assert not out.exists()
    ros = files["dir"] / "ros_ws" / "src"
    _tetrahedron_stl(ros / "surena_description" / "meshes" / "toe.stl")
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(ros))
    export_model(out, transmission=files["tr"], robot=robot)
    assert mujoco.MjModel.from_xml_path(str(out)).nmesh == 1


def test_a_mesh_file_that_is_missing_is_named_with_its_link(files):
    robot = _robot_with_mesh(files, "meshes/none.stl")
    with pytest.raises(
        ModelError, match=r"mesh 'meshes/none.stl' of link 'r_sole'.*does not exist"
    ):
        export_model(files["dir"] / "x.xml", transmission=files["tr"], robot=robot)
