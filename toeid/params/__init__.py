"""The parameter files that flow between commands: toe.yaml and transmission.yaml.

Each name loads its module on first use: the video command writes a toe file and
never reads a transmission.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from toeid.lazy import lazy_names

if TYPE_CHECKING:
    from toeid.params.toe import TOE_SCHEMA, ToeFile, ToeJointParams, read_toe_file
    from toeid.params.transmission import (
        TRANSMISSION_SCHEMA,
        JointTransmission,
        TransmissionFile,
        read_transmission_file,
    )

__all__ = [
    "TOE_SCHEMA",
    "TRANSMISSION_SCHEMA",
    "JointTransmission",
    "ToeFile",
    "ToeJointParams",
    "TransmissionFile",
    "read_toe_file",
    "read_transmission_file",
]

_HOME = {
    "TOE_SCHEMA": "toe",
    "ToeFile": "toe",
    "ToeJointParams": "toe",
    "read_toe_file": "toe",
    "TRANSMISSION_SCHEMA": "transmission",
    "JointTransmission": "transmission",
    "TransmissionFile": "transmission",
    "read_transmission_file": "transmission",
}

__getattr__, __dir__ = lazy_names(__name__, _HOME)
