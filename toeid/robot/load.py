"""Load a toed biped (robot file + URDF) into a validated :class:`~toeid.robot.model.Robot`."""

from __future__ import annotations

import contextlib
import hashlib
import logging
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from toeid.errors import ModelError, ParameterError
from toeid.io.paths import check_input_file
from toeid.params.toe import ToeJointParams
from toeid.robot.checks import (
    apply_limits,
    check_joints,
    check_model_inertias,
    check_urdf_file,
    joint_limits,
)
from toeid.robot.feet import check_toe_placement, contact_frames, leg_geometry, toe_link_inertia
from toeid.robot.model import DEFAULT_ROBOT, LEG_JOINTS, SIDES, TOE_JOINT, Robot, ToeLink
from toeid.robot.params import read_robot_file

__all__ = ["load_robot"]

logger = logging.getLogger(__name__)


def load_robot(
    robot_yaml: Path | str | None = None,
    *,
    rigid_feet: bool = False,
    toe: ToeJointParams | None = None,
) -> Robot:
    """Load and validate a robot file and its URDF.

    Args:
        robot_yaml: Robot file (schema ``toeid/robot/1``); ``None`` loads the shipped
            SURENA-III-class robot ``data/robots/surena3_like.yaml``.
        rigid_feet: Lock each toe joint at its rest angle and merge the toe link into the
            foot (same total mass). A URDF without toe joints needs this.
        toe: Identified toe joint (``toe.yaml``); its stiffness and damping replace the
            robot file's. The rest angle stays the robot file's (the clip's angle is in
            the camera frame).

    Returns:
        The validated robot.

    Raises:
        ParameterError: The robot file is invalid, or ``rigid_feet`` is asked for with a
            ``toe`` whose K and C it would not use.
        ModelError: The URDF is missing, unreadable, misses a needed joint or frame, has
            a joint axis or placement the analytic IK cannot use, disagrees with the foot
            geometry, or has invalid masses or inertias.
    """
    import pinocchio as pin

    if rigid_feet and toe is not None:
        raise ParameterError(
            "rigid_feet=True locks the toe joints, so the identified toe's K and C (toe=) "
            "would not be used; drop one of them",
            key="rigid_feet",
        )
    yaml_path = Path(robot_yaml) if robot_yaml is not None else DEFAULT_ROBOT
    spec = read_robot_file(yaml_path)
    urdf_path = Path(spec.urdf)
    if not urdf_path.is_absolute():
        urdf_path = yaml_path.parent / urdf_path
    if not urdf_path.exists():
        raise ModelError(f"{yaml_path}:urdf: {urdf_path} not found; check the path")
    try:
        check_input_file(urdf_path)
    except ParameterError as err:
        raise ModelError(f"{yaml_path}:urdf: {err}") from err
    check_urdf_file(urdf_path)
    error: RuntimeError | ValueError | None = None
    with _stderr_captured() as parser_said:
        try:
            model = pin.buildModelFromUrdf(str(urdf_path), pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as err:
            error = err
    if error is not None:
        said = parser_said()
        lines = [line.strip().removeprefix("Error:").strip() for line in said.splitlines()]
        first = next((line for line in lines if line), str(error))
        raise ModelError(
            f"{urdf_path}: Pinocchio cannot read it ({first}); fix the URDF"
        ) from error
    if parser_said().strip():
        logger.debug("URDF parser on %s: %s", urdf_path, parser_said().strip())

    toe_names = tuple(f"{s}_{TOE_JOINT}" for s in SIDES)
    has_toes = check_joints(model, urdf_path, rigid_feet)
    if has_toes:
        check_toe_placement(model, spec.foot, urdf_path)
    frames = contact_frames(model, spec, urdf_path, has_toes)
    legs = {side: leg_geometry(model, side, frames[side], urdf_path) for side in SIDES}
    if has_toes:
        toe_link = toe_link_inertia(model, "r_toe")
    else:
        toe_link = ToeLink(0.0, np.zeros(3), 0.0, 0.0)
    limits = joint_limits(model, spec, yaml_path, has_toes)

    stiffness, damping = spec.toe.stiffness, spec.toe.damping
    if toe is not None:
        stiffness, damping = toe.stiffness, toe.damping
        if has_toes and not math.isclose(toe.inertia, toe_link.inertia_about_joint, rel_tol=0.1):
            logger.warning(
                "toe.yaml inertia %.4g kg·m² differs from the model's toe link inertia about "
                "its joint %.4g kg·m² by more than 10 %%; K = J·ωn² assumes the same link",
                toe.inertia,
                toe_link.inertia_about_joint,
            )

    if has_toes and rigid_feet:
        ids = [model.getJointId(n) for n in toe_names]
        q_ref = pin.neutral(model)
        for n in toe_names:
            q_ref[model.joints[model.getJointId(n)].idx_q] = spec.toe.rest_angle
        model = pin.buildReducedModel(model, ids, q_ref)
    check_model_inertias(model, urdf_path)
    apply_limits(model, limits)

    actuated = tuple(f"{s}_{j}" for s in SIDES for j in LEG_JOINTS)
    return Robot(
        model=model,
        name=spec.name,
        mass=float(pin.computeTotalMass(model)),
        actuated_joints=actuated,
        toe_joints=() if rigid_feet else toe_names,
        toe_stiffness=stiffness,
        toe_damping=damping,
        toe_rest_angle=spec.toe.rest_angle,
        foot=spec.foot,
        frames=frames,
        limits={k: v for k, v in limits.items() if not (rigid_feet and k in toe_names)},
        legs=legs,
        toe_link=toe_link,
        rigid_feet=rigid_feet,
        source={
            "robot_file": str(yaml_path),
            "robot_file_sha256": _sha256(yaml_path),
            "urdf": str(urdf_path),
            "urdf_sha256": _sha256(urdf_path),
        },
    )


@contextlib.contextmanager
def _stderr_captured() -> Iterator[Callable[[], str]]:
    """Redirect file descriptor 2 to a temporary file while Pinocchio parses a URDF.

    Its C++ URDF parser writes every complaint straight to the process's stderr, several
    lines per problem; the caller reports one line instead.

    Yields:
        A function returning what was written there (empty before the block ends).
    """
    if sys.stderr is not None:
        sys.stderr.flush()
    said: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:  # no stderr to protect (a daemon with fd 2 closed)
        yield lambda: "".join(said)
        return
    with tempfile.TemporaryFile() as tmp:
        try:
            os.dup2(tmp.fileno(), 2)
            yield lambda: "".join(said)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            said.append(tmp.read(64 * 1024).decode("utf-8", errors="replace"))


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()
