"""Write ``surena3_like.urdf`` from the numbers documented in ``README.md``.

Run from anywhere: ``python data/robots/make_surena3_like.py``. Every number below
carries its source in README.md; inertias come from solid boxes of the stated size
about the link's centre of mass, so they are positive definite and satisfy the
triangle inequality by construction. The toe link's inertia is set so that its
moment about the toe joint axis equals the paper's J = K/ωn² = 1.906e-4 kg·m².
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent

# Whole-robot mass scale: SURENA IV reported ~68 kg, SURENA III quoted ~98 kg.
MASS_SCALE = 98.0 / 68.0
TOTAL_MASS = 98.0

# Leg geometry (SURENA IV URDF; CAST gait code for the foot).
HIP_Y = 0.115  # hip yaw axis lateral offset from the pelvis frame [m]
HIP_DROP = 0.1327  # hip roll/pitch centre below the hip yaw joint, on the yaw axis [m]
THIGH = 0.37  # hip pitch to knee [m]
SHANK = 0.36  # knee to ankle [m]
ANKLE_HEIGHT = 0.112  # ankle centre above the sole plane, L_an [m]
ANKLE_TO_HEEL = 0.10  # L_ab [m]
ANKLE_TO_TIP = 0.15  # ankle to the front edge of the sole/toe [m]
TOE_LENGTH = 0.07  # toe link length along x [m]
ANKLE_TO_TOE_JOINT = ANKLE_TO_TIP - TOE_LENGTH  # L_af [m]
SOLE_WIDTH = 0.16  # [m]

# Toe link: mass, centre of mass in the toe joint frame, inertia about the joint axis.
TOE_MASS = 0.10  # [kg]
TOE_COM = (0.038, 0.0, 0.004)  # [m]
TOE_J = 1.906e-4  # paper: K / ωn² = 0.6938 / 60.3324² [kg·m²]
TOE_THICKNESS = 0.008  # [m]

# (name, SURENA IV mass [kg], COM in link frame [m] (SURENA IV), box size [m] for inertia)
LEG_LINKS = [
    ("hip_yaw_link", 1.29, (-0.067, 0.0, -0.059), (0.18, 0.08, 0.12)),
    ("hip_roll_link", 1.15, (-0.003, 0.0, 0.0), (0.12, 0.10, 0.10)),
    ("thigh", 2.08, (0.002, 0.0, -0.19), (0.10, 0.10, 0.37)),
    ("shank", 4.85, (0.0013, 0.0, -0.09), (0.11, 0.11, 0.36)),
    ("ankle_pitch_link", 2.49, (-0.029, 0.0, 0.057), (0.10, 0.10, 0.22)),
    ("foot", 1.48, (0.0055, 0.0, -0.072), (0.18, 0.16, 0.06)),
]


PELVIS_BOX = (0.20, 0.34, 0.12)
TORSO_OFFSET = 0.05  # torso link origin above the pelvis frame [m]
TORSO_BOX = (0.30, 0.46, 0.60)  # lumped trunk + arms + head, for inertia [m]
TORSO_COM_Z = 0.30  # above the torso link origin [m]
HEAD_TOP = 1.90  # standing height [m]


def scaled(mass: float) -> float:
    """A SURENA IV mass scaled to the SURENA III total, rounded to grams [kg]."""
    return round(mass * MASS_SCALE, 3)


PELVIS_MASS = scaled(2.3)  # SURENA IV pelvis


def box_inertia(mass: float, size: tuple[float, float, float]) -> tuple[float, float, float]:
    """Principal moments of a solid box about its centre [kg·m²]."""
    x, y, z = size
    return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)


def fmt(*values: float) -> str:
    return " ".join(f"{v:.10g}" for v in values)


def inertial(
    mass: float, com: tuple[float, float, float], moments: tuple[float, float, float]
) -> str:
    ixx, iyy, izz = moments
    return (
        "    <inertial>\n"
        f'      <origin xyz="{fmt(*com)}" rpy="0 0 0"/>\n'
        f'      <mass value="{mass:.10g}"/>\n'
        f'      <inertia ixx="{ixx:.10g}" ixy="0" ixz="0"'
        f' iyy="{iyy:.10g}" iyz="0" izz="{izz:.10g}"/>\n'
        "    </inertial>\n"
    )


def box_visual(size: tuple[float, float, float], center: tuple[float, float, float]) -> str:
    return (
        "    <visual>\n"
        f'      <origin xyz="{fmt(*center)}" rpy="0 0 0"/>\n'
        f'      <geometry><box size="{fmt(*size)}"/></geometry>\n'
        "    </visual>\n"
    )


def link(name: str, body: str = "") -> str:
    return f'  <link name="{name}">\n{body}  </link>\n'


def joint(
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz: tuple[float, float, float],
    axis: tuple[int, int, int] | None = None,
    limits: tuple[float, float, float, float] | None = None,
) -> str:
    text = f'  <joint name="{name}" type="{kind}">\n'
    text += f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    text += f'    <origin xyz="{fmt(*xyz)}" rpy="0 0 0"/>\n'
    if axis is not None:
        text += f'    <axis xyz="{fmt(*axis)}"/>\n'
    if limits is not None:
        lo, hi, effort, vel = limits
        text += f'    <limit lower="{lo:.10g}" upper="{hi:.10g}"'
        text += f' effort="{effort:.10g}" velocity="{vel:.10g}"/>\n'
    return text + "  </joint>\n"


# Joint ranges [rad] and actuator limits (peak torque [N·m], speed [rad/s]); see README.md.
LIMITS = {
    "hip_yaw": (-0.7854, 0.7854, 150.0, 6.0),
    "hip_roll": (-0.5236, 0.5236, 300.0, 6.0),
    "hip_pitch": (-1.7453, 0.7854, 300.0, 8.0),
    "knee": (0.0, 2.2689, 350.0, 8.0),
    "ankle_pitch": (-1.0472, 0.8727, 300.0, 8.0),
    "ankle_roll": (-0.5236, 0.5236, 200.0, 6.0),
    "toe": (-0.7854, 0.5236, 0.0, 0.0),  # passive: effort/velocity unused
}


def leg(side: str) -> str:
    s = 1.0 if side == "l" else -1.0
    p = f"{side}_"
    masses = {name: scaled(m) for name, m, _, _ in LEG_LINKS}
    coms = {name: (c[0], s * c[1], c[2]) for name, _, c, _ in LEG_LINKS}
    boxes = {name: b for name, _, _, b in LEG_LINKS}
    out = ""
    chain = [
        ("hip_yaw", "pelvis", "hip_yaw_link", (0.0, s * HIP_Y, 0.0), (0, 0, 1)),
        ("hip_roll", "hip_yaw_link", "hip_roll_link", (0.0, 0.0, -HIP_DROP), (1, 0, 0)),
        ("hip_pitch", "hip_roll_link", "thigh", (0.0, 0.0, 0.0), (0, 1, 0)),
        ("knee", "thigh", "shank", (0.0, 0.0, -THIGH), (0, 1, 0)),
        ("ankle_pitch", "shank", "ankle_pitch_link", (0.0, 0.0, -SHANK), (0, 1, 0)),
        ("ankle_roll", "ankle_pitch_link", "foot", (0.0, 0.0, 0.0), (1, 0, 0)),
    ]
    visual_centres = {
        "hip_yaw_link": (0.0, 0.0, -0.06),
        "hip_roll_link": (0.0, 0.0, 0.0),
        "thigh": (0.0, 0.0, -THIGH / 2),
        "shank": (0.0, 0.0, -SHANK / 2),
        "ankle_pitch_link": (0.0, 0.0, 0.0),
    }
    for jname, parent, child, xyz, axis in chain:
        parent_name = parent if parent == "pelvis" else p + parent
        out += joint(p + jname, "revolute", parent_name, p + child, xyz, axis, LIMITS[jname])
        if child == "foot":
            continue
        m = masses[child]
        body = inertial(m, coms[child], box_inertia(m, boxes[child]))
        box = boxes[child]
        body += box_visual((min(box[0], 0.08), min(box[1], 0.08), box[2]), visual_centres[child])
        out += link(p + child, body)
    # Foot = rigid sole part + passive toe link; the foot's SURENA IV mass is shared.
    sole_mass = masses["foot"] - TOE_MASS
    sole_len = ANKLE_TO_HEEL + ANKLE_TO_TOE_JOINT
    sole_box = (sole_len, SOLE_WIDTH, 0.06)
    body = inertial(sole_mass, coms["foot"], box_inertia(sole_mass, sole_box))
    body += box_visual(
        (sole_len, SOLE_WIDTH, 0.02),
        ((ANKLE_TO_TOE_JOINT - ANKLE_TO_HEEL) / 2, 0.0, -ANKLE_HEIGHT + 0.01),
    )
    body += box_visual((0.06, 0.06, ANKLE_HEIGHT), (0.0, 0.0, -ANKLE_HEIGHT / 2))
    out += link(p + "foot", body)
    # Toe link: inertia about its COM chosen so that the moment about the joint axis is TOE_J.
    cx, _, cz = TOE_COM
    iyy = TOE_J - TOE_MASS * (cx * cx + cz * cz)
    ixx, _, izz = box_inertia(TOE_MASS, (TOE_LENGTH, SOLE_WIDTH, TOE_THICKNESS))
    assert iyy > 0 and ixx + iyy >= izz and ixx + izz >= iyy and iyy + izz >= ixx
    body = inertial(TOE_MASS, (cx, s * TOE_COM[1], cz), (ixx, iyy, izz))
    body += box_visual(
        (TOE_LENGTH, SOLE_WIDTH, TOE_THICKNESS), (TOE_LENGTH / 2, 0.0, TOE_THICKNESS / 2)
    )
    out += joint(
        p + "toe",
        "revolute",
        p + "foot",
        p + "toe_link",
        (ANKLE_TO_TOE_JOINT, 0.0, -ANKLE_HEIGHT),
        (0, 1, 0),
        LIMITS["toe"],
    )
    out += link(p + "toe_link", body)
    # Contact frames on the sole plane (massless fixed links).
    frames = [
        ("sole", p + "foot", (0.0, 0.0, -ANKLE_HEIGHT)),
        ("heel", p + "foot", (-ANKLE_TO_HEEL, 0.0, -ANKLE_HEIGHT)),
        ("toe_contact", p + "toe_link", (TOE_LENGTH / 2, 0.0, 0.0)),
        ("tip", p + "toe_link", (TOE_LENGTH, 0.0, 0.0)),
    ]
    for fname, parent, xyz in frames:
        out += joint(p + fname + "_fixed", "fixed", parent, p + fname, xyz)
        out += link(p + fname)
    return out


def urdf() -> str:
    legs_mass = 2 * sum(scaled(m) for _, m, _, _ in LEG_LINKS)
    torso_mass = round(TOTAL_MASS - legs_mass - PELVIS_MASS, 3)
    standing_pelvis = ANKLE_HEIGHT + SHANK + THIGH + HIP_DROP
    head_top = HEAD_TOP - standing_pelvis - TORSO_OFFSET  # above the torso origin
    text = '<?xml version="1.0"?>\n'
    text += "<!-- Generated by make_surena3_like.py; numbers and sources in README.md. -->\n"
    text += '<robot name="surena3_like">\n'
    body = inertial(PELVIS_MASS, (0.0, 0.0, 0.0), box_inertia(PELVIS_MASS, PELVIS_BOX))
    body += box_visual(PELVIS_BOX, (0.0, 0.0, 0.0))
    text += link("pelvis", body)
    body = inertial(torso_mass, (0.0, 0.0, TORSO_COM_Z), box_inertia(torso_mass, TORSO_BOX))
    body += box_visual(TORSO_BOX, (0.0, 0.0, TORSO_COM_Z))
    body += box_visual(
        (0.18, 0.18, head_top - TORSO_BOX[2]), (0.0, 0.0, (head_top + TORSO_BOX[2]) / 2)
    )
    text += joint("torso_fixed", "fixed", "pelvis", "torso", (0.0, 0.0, TORSO_OFFSET))
    text += link("torso", body)
    text += leg("r") + leg("l")
    return text + "</robot>\n"


if __name__ == "__main__":
    (HERE / "surena3_like.urdf").write_text(urdf(), encoding="utf-8")
