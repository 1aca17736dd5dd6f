"""Input files for the export tests: toe.yaml, transmission.yaml and robot variants."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import yaml

ROBOTS = Path(__file__).resolve().parents[1] / "data" / "robots"

# The paper's toe (§2): ωn, ζ and J; K and C follow exactly (K = J·ωn², C = 2ζ·√(K·J)).
OMEGA_N, ZETA, TOE_J = 60.3324, 0.0181, 1.906e-4
TOE_K = TOE_J * OMEGA_N**2
TOE_C = 2 * ZETA * math.sqrt(TOE_K * TOE_J)

# Table III knee means and a made-up ankle, Ki = Kt × gear ratio (data/bench/README.md).
KNEE = {"torque_constant": 5.904, "inertia": 0.787, "viscous": 5.375, "coulomb": 2.852}
ANKLE = {"torque_constant": 4.428, "inertia": 0.52, "viscous": 3.9, "coulomb": 2.1}


def write_toe(folder: Path, *, drop: str | None = None, name: str = "toe.yaml") -> Path:
    """A ``toe.yaml`` of the paper's toe; ``drop`` leaves one key out."""
    joint = {
        "stiffness": TOE_K,
        "damping": TOE_C,
        "inertia": TOE_J,
        "natural_frequency": OMEGA_N,
        "damping_ratio": ZETA,
    }
    if drop:
        joint.pop(drop)
    path = folder / name
    path.write_text(yaml.safe_dump({"schema": "toeid/toe/1", "toe_joint": joint}), "utf-8")
    return path


def write_transmission(folder: Path, joints: dict | None = None, name: str = "tr.yaml") -> Path:
    """A ``transmission.yaml``; default: generic knee and ankle_pitch entries."""
    body = {
        "schema": "toeid/transmission/1",
        "joints": joints or {"knee": KNEE, "ankle_pitch": ANKLE},
    }
    path = folder / name
    path.write_text(yaml.safe_dump(body, allow_unicode=True), "utf-8")
    return path


def write_robot(folder: Path, *, rest_angle: float | None = None, rigid: bool = False) -> Path:
    """A copy of the shipped robot file (and URDF), with another toe rest angle or no toes."""
    spec = yaml.safe_load((ROBOTS / "surena3_like.yaml").read_text("utf-8"))
    urdf = ROBOTS / "surena3_like.urdf"
    if rigid:
        root = ET.parse(urdf).getroot()
        for joint in root.iter("joint"):
            if joint.get("name", "").endswith("_toe"):
                joint.set("type", "fixed")
                limit = joint.find("limit")
                if limit is not None:
                    joint.remove(limit)
        urdf = folder / "rigid.urdf"
        ET.ElementTree(root).write(urdf)
        spec["limits"].pop("toe")
    spec["urdf"] = str(urdf)
    if rest_angle is not None:
        spec["toe"]["rest_angle"] = rest_angle
    path = folder / "robot.yaml"
    path.write_text(yaml.safe_dump(spec, allow_unicode=True), "utf-8")
    return path
