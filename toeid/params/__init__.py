"""The parameter files that flow between commands: toe.yaml and transmission.yaml."""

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
