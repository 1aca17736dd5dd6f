"""Table II's contact models for a :class:`toeid.robot.Robot`'s feet."""

from __future__ import annotations

from typing import TYPE_CHECKING

from toeid.dynamics.contacts import ContactPatch, FootContacts
from toeid.dynamics.model import ContactModel
from toeid.robot.params import ToeSpring

if TYPE_CHECKING:
    from toeid.robot import Robot

__all__ = ["foot_contacts", "robot_dynamics"]


def foot_contacts(robot: Robot) -> dict[str, FootContacts]:
    """Contact models of both feet from the robot's foot geometry and frames.

    With passive toes (Table II): ``sole`` = sole 6-D wrench + toe link normal force,
    ``toe`` = toe link 6-D wrench (heel-off), ``heel`` = heel line 5-D (heel strike),
    ``tip`` = toe-tip line 5-D, and ``swing+tip`` / ``heel+tip`` add a normal force at the
    toe tip when the plan rests a free toe on it. With rigid feet: ``sole`` = 6-D over the
    whole foot, ``heel`` and ``tip`` lines; no ``toe`` state.

    Args:
        robot: A :class:`toeid.robot.Robot`.

    Returns:
        Side → its contact models.
    """
    foot = robot.foot
    half = 0.5 * foot.sole_width
    width = (-half, half)
    out: dict[str, FootContacts] = {}
    for side, frames in robot.frames.items():
        heel = ContactPatch(f"{side}_heel", frames["heel"], "line", (0.0, 0.0), width)
        tip = ContactPatch(f"{side}_tip", frames["tip"], "line", (0.0, 0.0), width)
        if robot.rigid_feet:
            sole = ContactPatch(
                f"{side}_sole",
                frames["sole"],
                "surface",
                (-foot.ankle_to_heel, foot.ankle_to_toe_joint + foot.toe_length),
                width,
            )
            states: dict[str, tuple[ContactPatch, ...]] = {
                "sole": (sole,),
                "heel": (heel,),
                "tip": (tip,),
            }
        else:
            sole = ContactPatch(
                f"{side}_sole",
                frames["sole"],
                "surface",
                (-foot.ankle_to_heel, foot.ankle_to_toe_joint),
                width,
            )
            toe_point = ContactPatch(f"{side}_toe_fz", frames["toe"], "point")
            toe = ContactPatch(
                f"{side}_toe",
                frames["toe"],
                "surface",
                (-0.5 * foot.toe_length, 0.5 * foot.toe_length),
                width,
            )
            tip_point = ContactPatch(f"{side}_tip_fz", frames["tip"], "point")
            states = {
                "sole": (sole, toe_point),
                "toe": (toe,),
                "heel": (heel,),
                "tip": (tip,),
                # The passive toe's tip resting on the ground (toe_state "tip" in the plan)
                # while the foot swings or lands on its heel: a frictionless normal force.
                "swing+tip": (tip_point,),
                "heel+tip": (heel, tip_point),
            }
        # With the toe flat the whole foot supports, as a rigid foot of the same size.
        centre = 0.5 * (foot.ankle_to_toe_joint + foot.toe_length - foot.ankle_to_heel)
        out[side] = FootContacts(side, states, {"sole": (centre, 0.0)})
    return out


def robot_dynamics(robot: Robot, *, ds_split: str = "pinv", friction: float = 0.6) -> ContactModel:
    """Prepare Eq. 11 for a robot: actuated legs, passive toes from its K, C, q0.

    Args:
        robot: A :class:`toeid.robot.Robot`.
        ds_split: ``pinv``, ``zmp`` or ``qp``.
        friction: Friction coefficient μ.

    Returns:
        The prepared model.
    """
    passive = {
        name: ToeSpring(robot.toe_stiffness, robot.toe_damping, robot.toe_rest_angle)
        for name in robot.toe_joints
    }
    return ContactModel.build(
        robot.model,
        actuated=robot.actuated_joints,
        passive=passive,
        feet=foot_contacts(robot),
        ds_split=ds_split,
        friction=friction,
    )
