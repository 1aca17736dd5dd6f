"""MJCF export: the robot's URDF through MuJoCo's own compiler, then toeid's values on top.

MuJoCo reads the URDF (kinematics, inertias, limits) itself, so the bodies and joints are
MuJoCo's own translation, not a hand-written copy. On top of it the export sets the toes'
spring and damper, the drives' armature, damping and frictionloss, torque motors, a
floor, foot contact boxes and solver settings for walking (MuJoCo documentation: XML
reference ``joint``, ``motor``, ``option``; Computation: "Passive forces", "Constraint").
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from toeid.errors import ModelError
from toeid.export.plan import ExportPlan
from toeid.export.precision import exact_xml
from toeid.export.provenance import header_lines

if TYPE_CHECKING:
    import mujoco
    from numpy.typing import ArrayLike, NDArray

    from toeid.robot import Robot

__all__ = [
    "FLOOR_FRICTION",
    "FRICTIONLOSS_SOLREF",
    "NOSLIP_ITERATIONS",
    "ROOT_JOINT",
    "TIMESTEP",
    "build_mjcf",
    "mujoco_qpos",
    "urdf_spec",
]

ROOT_JOINT = "root"
TIMESTEP = 0.001  # [s]; 1 kHz resolves the toe's ~10 Hz vibration and foot impacts
FLOOR_FRICTION = 0.6  # μ, the friction coefficient toeid predict checks the cone with
# MuJoCo gives a contact the larger friction of its two geoms, so the foot boxes carry the
# floor's: with MuJoCo's default of 1.0 on them, the robot would walk at μ = 1.
CONTACT_FRICTION = [FLOOR_FRICTION, 0.005, 0.0001]  # sliding, torsional, rolling
# Coulomb friction (frictionloss) is a soft constraint in MuJoCo: below the speed at which
# the constraint force saturates it acts as a stiff viscous regulariser, not B·sgn(θ̇).
# With MuJoCo's default friction time constant (0.02 s) a driven knee stays unsaturated
# up to 0.145 rad/s and lags each reversal, and a bench fit of the simulated joint comes
# back with B −2.6 %, J +1.2 %; with 2·timestep (the shortest MuJoCo accepts) it is
# B·sgn(θ̇) exactly above 0.013 rad/s and the fit is within 0.6 % (J), 0.1 % (C),
# 0.35 % (B). The noslip pass changes nothing on frictionloss and is left off.
# Measured by benchmarks/bench_export.py (tests/test_export_roundtrip.py checks it).
FRICTIONLOSS_SOLREF = (2 * TIMESTEP, 1.0)  # (time constant [s], damping ratio)
NOSLIP_ITERATIONS = 0
SOLE_THICKNESS = 0.01  # [m] contact boxes under the foot and toe link


def urdf_spec(urdf: Path) -> mujoco.MjSpec:
    """Compile a URDF with MuJoCo's URDF parser, keeping visuals and every link as a body.

    Args:
        urdf: The URDF file.

    Returns:
        The ``mujoco.MjSpec`` (no free joint yet).

    Raises:
        ModelError: MuJoCo cannot read the file.
    """
    import mujoco

    tree = ET.parse(urdf)
    root = tree.getroot()
    ext = root.find("mujoco")
    if ext is None:
        ext = ET.Element("mujoco")
        root.insert(0, ext)
    compiler = ext.find("compiler")
    if compiler is None:
        compiler = ET.SubElement(ext, "compiler")
    # Keep the visual geoms (drawn, never colliding) and fixed links as bodies, so the
    # contact frames (soles, heels, toe tips) stay named bodies of the model.
    compiler.set("discardvisual", "false")
    compiler.set("fusestatic", "false")
    compiler.set("balanceinertia", "false")
    if root.find(".//mesh") is not None and "meshdir" not in compiler.attrib:
        compiler.set("meshdir", str(urdf.resolve().parent))
    _resolve_meshes(urdf, root, compiler.get("meshdir", str(urdf.resolve().parent)))
    text = ET.tostring(root, encoding="unicode")
    try:
        return mujoco.MjSpec.from_string(text)
    except ValueError as err:
        raise ModelError(f"{urdf}: MuJoCo cannot read it ({err}); fix the URDF") from err


def _resolve_meshes(urdf: Path, root: ET.Element, meshdir: str) -> None:
    """Give every mesh of ``root`` the path of a file that exists, or refuse the URDF.

    A ROS URDF names its meshes ``package://<package>/…``: the package is looked for in
    the folders of ``ROS_PACKAGE_PATH``, as ROS does; ``file://`` is a plain path.
    """
    roots = [Path(d) for d in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if d]
    for link in root.iter("link"):
        for mesh in link.iter("mesh"):
            name = mesh.get("filename", "")
            where = f"{urdf}: mesh {name!r} of link {link.get('name')!r}"
            if name.startswith("package://"):
                package, _, rest = name[len("package://") :].partition("/")
                found = [d / package / rest for d in roots if (d / package).is_dir()]
                found += [d / rest for d in roots if d.name == package]
                if not found:
                    raise ModelError(
                        f"{where} is in the ROS package {package!r}, which no folder of "
                        f"ROS_PACKAGE_PATH ({os.environ.get('ROS_PACKAGE_PATH') or 'unset'}) "
                        "holds; set ROS_PACKAGE_PATH to the folder that holds the package, "
                        "or write the path relative to the URDF"
                    )
                path = found[0]
            else:
                path = Path(name[len("file://") :] if name.startswith("file://") else name)
                path = path if path.is_absolute() else Path(meshdir) / path
            if not path.is_file():
                raise ModelError(f"{where}: {path} does not exist; fix the path or add the file")
            mesh.set("filename", str(path.resolve()))


def _limits(plan: ExportPlan, joint: str) -> tuple[float, float]:
    lim = plan.robot.limits.get(joint)
    if lim is None:
        raise ModelError(f"no joint range for {joint!r} in the robot file")
    return float(lim.lower), float(lim.upper)


def mujoco_qpos(model: mujoco.MjModel, robot: Robot, q: ArrayLike) -> NDArray[np.float64]:
    """A Pinocchio configuration of ``robot`` as MuJoCo ``qpos`` of an exported model.

    Pinocchio's free flyer is ``[x, y, z, qx, qy, qz, qw]``, MuJoCo's free joint
    ``[x, y, z, qw, qx, qy, qz]``; joints are matched by name.

    Args:
        model: The compiled ``mujoco.MjModel`` of an export.
        robot: The :class:`toeid.robot.Robot` it was exported from.
        q: Configuration, shape (nq,), or configurations (N, nq).

    Returns:
        ``qpos``, shape (model.nq,) or (N, model.nq).
    """
    q = np.asarray(q, dtype=float)
    out = np.zeros((*q.shape[:-1], model.nq))
    out[..., :3] = q[..., :3]
    out[..., 3:7] = q[..., [6, 3, 4, 5]]
    names = robot.joint_names
    out[..., [model.joint(j).qposadr[0] for j in names]] = q[..., [robot.q_index(j) for j in names]]
    return out


def _foot_boxes(spec: mujoco.MjSpec, plan: ExportPlan) -> None:
    """Collision boxes under each foot (and toe link), sized from the robot file."""
    import mujoco

    foot = plan.robot.foot
    half_w = foot.sole_width / 2.0
    rigid = not plan.toes
    for side in ("r", "l"):
        sole_front = foot.ankle_to_toe_joint + (foot.toe_length if rigid else 0.0)
        # The body a joint moves is the joint's parent in the spec: the foot, the toe link.
        body = spec.joint(f"{side}_ankle_roll").parent
        body.add_geom(
            name=f"{side}_sole_box",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[(sole_front + foot.ankle_to_heel) / 2.0, half_w, SOLE_THICKNESS / 2.0],
            pos=[
                (sole_front - foot.ankle_to_heel) / 2.0,
                0.0,
                -foot.ankle_height + SOLE_THICKNESS / 2.0,
            ],
            contype=1,
            conaffinity=0,
            group=3,
            friction=CONTACT_FRICTION,
            rgba=[0.2, 0.5, 0.8, 0.4],
        )
        if not rigid:
            toe_body = spec.joint(f"{side}_toe").parent
            toe_body.add_geom(
                name=f"{side}_toe_box",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[foot.toe_length / 2.0, half_w, SOLE_THICKNESS / 2.0],
                pos=[foot.toe_length / 2.0, 0.0, SOLE_THICKNESS / 2.0],
                contype=1,
                conaffinity=0,
                group=3,
                friction=CONTACT_FRICTION,
                rgba=[0.8, 0.5, 0.2, 0.4],
            )


def _lock_unmoved_joints(spec: mujoco.MjSpec, robot: Robot) -> None:
    """Fix each hinge a rigid-foot robot does not move (toes of its URDF) at the rest angle.

    The child body's frame in its parent becomes ``T · Trans(p) · Rot(a, q0) · Trans(−p)``,
    with p and a the joint's position and axis in the body frame: the pose the hinge had
    at q0 (as Pinocchio's rigid model fixes it).
    """
    import mujoco

    moved = {*robot.joint_names, ROOT_JOINT}
    for joint in [j for j in spec.joints if j.name not in moved]:
        if joint.type != mujoco.mjtJoint.mjJNT_HINGE:
            raise ModelError(f"joint {joint.name!r} of a rigid-foot robot is not a hinge")
        body = joint.parent
        rot = np.zeros(4)
        mujoco.mju_axisAngle2Quat(rot, np.asarray(joint.axis, dtype=float), robot.toe_rest_angle)
        pivot = np.asarray(joint.pos, dtype=float)
        moved_pivot = np.zeros(3)
        mujoco.mju_rotVecQuat(moved_pivot, pivot, rot)
        quat, shift = np.zeros(4), np.zeros(3)
        body_quat = np.asarray(body.quat, dtype=float)
        mujoco.mju_mulQuat(quat, body_quat, rot)
        mujoco.mju_rotVecQuat(shift, pivot - moved_pivot, body_quat)
        body.quat = quat
        body.pos = np.asarray(body.pos, dtype=float) + shift
        spec.delete(joint)


def build_mjcf(plan: ExportPlan) -> str:
    """The MJCF text of an export: header comment, MuJoCo's URDF translation, toeid's values.

    A rigid-foot robot whose URDF has toe hinges gets them fixed at the rest angle.

    Args:
        plan: From :func:`toeid.export.plan_export`.

    Returns:
        The XML text; it compiles with ``mujoco.MjModel.from_xml_string``.

    Raises:
        ModelError: MuJoCo cannot read the URDF or compile the result.
    """
    import mujoco

    spec = urdf_spec(plan.urdf)
    robot = plan.robot
    spec.modelname = robot.name
    spec.comment = "\n" + "\n".join(header_lines(plan, "mjcf")) + "\n"
    root_body = spec.worldbody.first_body()
    root_body.add_freejoint(name=ROOT_JOINT)
    if robot.rigid_feet:
        _lock_unmoved_joints(spec, robot)

    for d in plan.drives:
        j = spec.joint(d.joint)
        j.armature = d.armature
        j.damping = [d.damping, 0.0, 0.0]
        j.frictionloss = d.frictionloss
        j.solref_friction = list(FRICTIONLOSS_SOLREF)
        j.range = list(_limits(plan, d.joint))
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        act = spec.add_actuator(name=d.joint, target=d.joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        if math.isfinite(d.peak_torque):
            act.ctrlrange = [-d.peak_torque, d.peak_torque]
            act.forcerange = [-d.peak_torque, d.peak_torque]
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            j.actfrcrange = [-d.peak_torque, d.peak_torque]
            j.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
    for t in plan.toes:
        j = spec.joint(t.joint)
        j.stiffness = [t.stiffness, 0.0, 0.0]
        j.damping = [t.damping, 0.0, 0.0]
        j.springref = t.springref
        j.armature = 0.0
        j.frictionloss = 0.0
        lo, hi = _limits(plan, t.joint)
        j.range = sorted([t.axis_sign * lo, t.axis_sign * hi])
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE

    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        contype=0,
        conaffinity=1,
        friction=CONTACT_FRICTION,
        rgba=[0.85, 0.85, 0.85, 1.0],
    )
    spec.worldbody.add_light(name="sun", pos=[0.0, -1.0, 3.0], dir=[0.0, 0.3, -1.0])
    _foot_boxes(spec, plan)

    opt = spec.option
    opt.timestep = TIMESTEP
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = 10.0  # stiffer tangential (no-slip) contact friction for walking
    opt.noslip_iterations = NOSLIP_ITERATIONS
    try:
        model = spec.compile()
    except ValueError as err:
        raise ModelError(f"MuJoCo cannot compile the export of {plan.urdf} ({err})") from err
    key = spec.add_key(name="stand")
    key.qpos = list(mujoco_qpos(model, robot, robot.standing()))
    try:
        spec.compile()
    except ValueError as err:  # pragma: no cover - the same model compiled just above
        raise ModelError(f"MuJoCo cannot compile the export of {plan.urdf} ({err})") from err
    for t in plan.toes:
        _check_toe_axis(model, t.joint, t.axis_sign)
    return exact_xml(str(spec.to_xml()), spec)


def _check_toe_axis(model: mujoco.MjModel, joint: str, sign: float) -> None:
    """The compiled joint axis must be ``sign``·y in the world at qpos0 (toe convention)."""
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    axis = np.asarray(data.xaxis[model.joint(joint).id])
    if not np.allclose(axis, [0.0, sign, 0.0], atol=1e-9):
        raise ModelError(
            f"MuJoCo compiled {joint!r} about {np.round(axis, 6).tolist()}, expected "
            f"{[0.0, sign, 0.0]}; the toe's positive direction would be lost"
        )
