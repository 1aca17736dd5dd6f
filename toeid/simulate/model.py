"""The simulated robot: the export's MJCF with a PD-ready drive and a weld to the plan.

The model is :func:`toeid.export.build_mjcf`'s text (the toes' spring and damper, the
drives' armature, damping and frictionloss, the foot contact boxes, the floor: one code
path with ``toeid export``; its foot boxes carry the floor's friction), compiled again
with these changes:

- each torque motor becomes a general actuator whose force is
  ``ctrl − Kp·q − Kd·q̇`` (``biastype affine``), so feedforward + PD is one actuator
  whose velocity term MuJoCo's ``implicitfast`` integrator treats implicitly; its
  ``forcerange`` stays the robot file's peak torque;
- a mocap body ``base_target`` and a soft weld (``equality`` ``base_help``) from it to
  the pelvis, active in the assisted run only;
- for a rigid-foot robot whose URDF has toe joints (``load_robot(rigid_feet=True)``), each
  such joint is removed and its link fixed to the foot at the toe's rest angle, as
  Pinocchio's reduced model locks it; the sole box then reaches the toe's tip.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ModelError
from toeid.export.mjcf import build_mjcf
from toeid.export.plan import ExportPlan

if TYPE_CHECKING:
    import mujoco

__all__ = ["HELP_WELD", "TARGET_BODY", "SimModel", "build_sim_model"]

TARGET_BODY = "base_target"
HELP_WELD = "base_help"

I64 = NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class SimModel:
    """A compiled simulation model and where each of toeid's joints lives in it.

    Attributes:
        model: The ``mujoco.MjModel``.
        xml: The export's MJCF text it was compiled from (before the changes above).
        sim_xml: The MJCF of the simulation model itself (with the changes).
        plan: The export plan (robot, drives, toes).
        actuated: Actuated joint names, in the robot's order (= actuator order).
        qadr: ``qpos`` address of each actuated joint (n,).
        vadr: ``qvel`` address of each actuated joint (n,).
        toe_qadr: ``qpos`` address of each toe joint (n_toe,).
        toe_vadr: ``qvel`` address of each toe joint (n_toe,).
        foot_of_geom: Per geom, 0 for the right foot's, 1 for the left's, −1 for any other
            (ngeom,).
        weld: Index of the weld equality.
        root_body: Body id of the pelvis.
    """

    model: mujoco.MjModel
    xml: str
    sim_xml: str
    plan: ExportPlan
    actuated: tuple[str, ...]
    qadr: I64
    vadr: I64
    toe_qadr: I64
    toe_vadr: I64
    foot_of_geom: I64
    weld: int
    root_body: int

    @property
    def mass(self) -> float:
        """Total mass of the simulated robot [kg] (the mocap target weighs nothing)."""
        return float(self.model.body_subtreemass[0])


def build_sim_model(plan: ExportPlan, *, weld_timeconst: float = 0.02) -> SimModel:
    """Compile the export of ``plan`` for forward simulation (see the module docstring).

    Args:
        plan: From :func:`toeid.export.plan_export`.
        weld_timeconst: Time constant of the weld to the planned pelvis pose [s].

    Returns:
        The model.

    Raises:
        ModelError: MuJoCo cannot compile it, or an actuator has no joint.
    """
    import mujoco

    xml = build_mjcf(plan)
    spec = mujoco.MjSpec.from_string(xml)
    root = spec.worldbody.first_body()
    for act in spec.actuators:
        # ctrl carries τ_ff + Kp·q_ref + Kd·q̇_ref: only the force is limited
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = 1.0
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    spec.worldbody.add_body(name=TARGET_BODY, mocap=True)
    weld = spec.add_equality(
        name=HELP_WELD,
        type=mujoco.mjtEq.mjEQ_WELD,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        name1=root.name,
        name2=TARGET_BODY,
    )
    # anchor 0, the pelvis frame on the target's (relative pose identity), torque scale 1
    weld.data = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    weld.solref = [weld_timeconst, 1.0]
    weld.active = False
    try:
        model = spec.compile()
    except ValueError as err:
        raise ModelError(f"MuJoCo cannot compile the simulation model ({err})") from err
    if model.neq != 1:  # the weld's rows are then the first of efc_* (rollout reads them so)
        raise ModelError(f"the export has {model.neq - 1} equality constraints of its own")
    robot = plan.robot
    actuated = tuple(model.actuator(i).name for i in range(model.nu))
    if actuated != tuple(robot.actuated_joints):
        raise ModelError(
            f"the export's actuators {actuated} are not the robot's actuated joints "
            f"{tuple(robot.actuated_joints)}"
        )

    def adr(joints: tuple[str, ...], kind: str) -> I64:
        return np.array([getattr(model.joint(j), kind)[0] for j in joints], dtype=np.int64)

    toes = tuple(robot.toe_joints)
    foot_of_geom = np.full(model.ngeom, -1, dtype=np.int64)
    for row, side in enumerate(("r", "l")):
        names = [f"{side}_sole_box"] + ([f"{side}_toe_box"] if toes else [])
        foot_of_geom[[model.geom(n).id for n in names]] = row
    return SimModel(
        model=model,
        xml=xml,
        sim_xml=str(spec.to_xml()),
        plan=plan,
        actuated=actuated,
        qadr=adr(actuated, "qposadr"),
        vadr=adr(actuated, "dofadr"),
        toe_qadr=adr(toes, "qposadr"),
        toe_vadr=adr(toes, "dofadr"),
        foot_of_geom=foot_of_geom,
        weld=model.equality(HELP_WELD).id,
        root_body=model.body(root.name).id,
    )
