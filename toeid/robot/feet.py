"""The feet: contact frames, the toe joint's place, leg geometry and the toe link's inertia."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ModelError
from toeid.robot.model import GEOMETRY_TOL, JOINT_AXES, SIDES, LegGeometry, ToeLink
from toeid.robot.params import FootGeometry, FrameNames, RobotFile

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "check_frame_placements",
    "check_toe_placement",
    "contact_frames",
    "leg_geometry",
    "toe_link_inertia",
]

logger = logging.getLogger(__name__)


def contact_frames(
    model: pin.Model, spec: RobotFile, urdf_path: Path, has_toes: bool
) -> dict[str, dict[str, str]]:
    """Find (or create from the foot geometry) the contact frames of both feet."""
    import pinocchio as pin

    names = spec.frames if spec.frames is not None else FrameNames()
    required = spec.frames is not None
    foot = spec.foot
    out: dict[str, dict[str, str]] = {}
    for side in SIDES:
        ankle = model.getJointId(f"{side}_ankle_roll")
        toe = model.getJointId(f"{side}_toe") if has_toes else None
        an, af, tl = foot.ankle_height, foot.ankle_to_toe_joint, foot.toe_length
        # Where each frame goes when created: (parent joint, translation in that joint's frame).
        if toe is not None:
            places = {
                "sole": (ankle, (0.0, 0.0, -an)),
                "heel": (ankle, (-foot.ankle_to_heel, 0.0, -an)),
                "toe": (toe, (tl / 2, 0.0, 0.0)),
                "tip": (toe, (tl, 0.0, 0.0)),
                "toe_joint": (toe, (0.0, 0.0, 0.0)),
            }
        else:
            places = {
                "sole": (ankle, (0.0, 0.0, -an)),
                "heel": (ankle, (-foot.ankle_to_heel, 0.0, -an)),
                "toe": (ankle, (af + tl / 2, 0.0, -an)),
                "tip": (ankle, (af + tl, 0.0, -an)),
                "toe_joint": (ankle, (af, 0.0, -an)),
            }
        frames: dict[str, str] = {}
        for key in ("sole", "toe", "heel", "tip"):
            name = getattr(names, key).format(side=side)
            if not model.existFrame(name):
                if required:
                    have = sorted({f.name for f in model.frames if f.name.startswith(side)})
                    raise ModelError(
                        f"{spec.name}: frame {name!r} (frames.{key}) is not in {urdf_path}; "
                        f"frames there: {', '.join(have)}; add a fixed link or fix frames.{key}"
                    )
                parent, xyz = places[key]
                placement = pin.SE3(np.eye(3), np.array(xyz))
                model.addFrame(pin.Frame(name, parent, placement, pin.FrameType.OP_FRAME), False)
                logger.info("created frame %s from the foot geometry", name)
            frames[key] = name
        toe_joint_frame = f"{side}_toe_joint_axis"
        parent, xyz = places["toe_joint"]
        model.addFrame(
            pin.Frame(
                toe_joint_frame, parent, pin.SE3(np.eye(3), np.array(xyz)), pin.FrameType.OP_FRAME
            ),
            False,
        )
        frames["toe_joint"] = toe_joint_frame
        frames["ankle"] = f"{side}_ankle_roll"
        out[side] = frames
    check_frame_placements(model, out, foot, urdf_path)
    return out


def check_frame_placements(
    model: pin.Model, frames: dict[str, dict[str, str]], foot: FootGeometry, urdf_path: Path
) -> None:
    """Check the contact frames sit where the foot geometry says, aligned with the foot.

    Raises:
        ModelError: A frame off its place by more than 1 mm, rotated, or carried by a
            link other than the foot (sole, heel) or the foot or toe (toe, tip).
    """
    import pinocchio as pin

    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    an = foot.ankle_height
    expected = {
        "sole": (0.0, -an),
        "heel": (-foot.ankle_to_heel, -an),
        "toe": (foot.ankle_to_toe_joint + foot.toe_length / 2, -an),
        "tip": (foot.ankle_to_tip, -an),
    }
    for side, names in frames.items():
        ankle = data.oMi[model.getJointId(f"{side}_ankle_roll")]
        for key, (ex, ez) in expected.items():
            fid = model.getFrameId(names[key])
            rel = ankle.actInv(data.oMf[fid])
            x, y, z = np.asarray(rel.translation)
            off = max(abs(x - ex), abs(y), abs(z - ez))
            if off > GEOMETRY_TOL or not np.allclose(rel.rotation, np.eye(3), atol=1e-6):
                raise ModelError(
                    f"{urdf_path}: frame {names[key]!r} sits at ({x:.4f}, {y:.4f}, {z:.4f}) m "
                    f"from the ankle; the robot file's foot geometry puts the {key} at "
                    f"({ex:.4f}, 0, {ez:.4f}) m, aligned with the foot; "
                    "make the URDF and foot.* agree"
                )
            parent = model.names[model.frames[fid].parentJoint]
            allowed = {f"{side}_ankle_roll", f"{side}_toe"}
            if key in ("sole", "heel"):
                allowed = {f"{side}_ankle_roll"}
            if parent not in allowed:
                raise ModelError(
                    f"{urdf_path}: frame {names[key]!r} is carried by joint {parent!r}; it "
                    f"must be on the foot ({side}_ankle_roll) or toe ({side}_toe) link"
                )


def check_toe_placement(model: pin.Model, foot: FootGeometry, urdf_path: Path) -> None:
    """Check each toe axis lies at (L_af, 0, −L_an) from the ankle (Eqs. 3–4).

    Raises:
        ModelError: The URDF and ``foot:`` disagree by more than 1 mm.
    """
    for side in SIDES:
        jid = model.getJointId(f"{side}_toe")
        x, y, z = np.asarray(model.jointPlacements[jid].translation)
        ex, ez = foot.ankle_to_toe_joint, -foot.ankle_height
        if max(abs(x - ex), abs(y), abs(z - ez)) > GEOMETRY_TOL:
            raise ModelError(
                f"{urdf_path}: joint {side}_toe is at ({x:.4f}, {y:.4f}, {z:.4f}) m from the "
                f"ankle; the robot file says foot.ankle_to_toe_joint = {ex} and "
                f"foot.ankle_height = {-ez} (toe axis on the sole plane); make them agree"
            )


def leg_geometry(
    model: pin.Model, side: str, frames: dict[str, str], urdf_path: Path
) -> LegGeometry:
    """Hip offset, thigh and shank of one leg, checking the analytic IK applies.

    Raises:
        ModelError: Hip axes that do not cross on the yaw axis, a bent thigh or shank, or
            ankle axes that do not cross, at the neutral pose.
    """
    import pinocchio as pin

    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))

    def pos(joint: str) -> NDArray[np.float64]:
        return np.asarray(data.oMi[model.getJointId(f"{side}_{joint}")].translation).copy()

    yaw, roll, pitch = pos("hip_yaw"), pos("hip_roll"), pos("hip_pitch")
    knee, ankle_p, ankle_r = pos("knee"), pos("ankle_pitch"), pos("ankle_roll")
    tol = 1e-9
    checks = [
        (np.allclose(roll, pitch, atol=tol), "the hip roll and pitch axes must cross"),
        (np.allclose(yaw[:2], roll[:2], atol=tol), "the hip centre must lie on the yaw axis"),
        (np.allclose(knee[:2], pitch[:2], atol=tol), "the knee must be straight below the hip"),
        (np.allclose(ankle_p[:2], knee[:2], atol=tol), "the ankle must be straight below the knee"),
        (np.allclose(ankle_p, ankle_r, atol=tol), "the ankle pitch and roll axes must cross"),
    ]
    for ok, what in checks:
        if not ok:
            raise ModelError(
                f"{urdf_path}: {side} leg: the analytic leg IK (Kajita §2.5) needs a leg whose "
                f"axes meet like SURENA's: {what} at the neutral pose"
            )
    sole = np.asarray(data.oMf[model.getFrameId(frames["sole"])].translation) - ankle_r
    return LegGeometry(
        hip_offset=pitch,
        thigh=float(pitch[2] - knee[2]),
        shank=float(knee[2] - ankle_p[2]),
        sole_offset=sole,
    )


def toe_link_inertia(model: pin.Model, joint: str) -> ToeLink:
    """Mass, COM and moments (about the joint axis and the COM) of a toe link."""
    inertia = model.inertias[model.getJointId(joint)]
    com = np.asarray(inertia.lever, dtype=np.float64).copy()
    ic = np.asarray(inertia.inertia, dtype=np.float64)
    axis = np.array(JOINT_AXES["toe"])
    about_com = float(axis @ ic @ axis)
    about_joint = about_com + float(inertia.mass) * float(com @ com - (axis @ com) ** 2)
    return ToeLink(float(inertia.mass), com, about_joint, about_com)
