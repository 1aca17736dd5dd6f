"""Joint torque, power and energy of a gait with passive toes (paper §5–6)."""

from toeid.dynamics.contacts import CONTACT_LABELS, ContactPatch, FootContacts, wrench_basis
from toeid.dynamics.inverse import DS_SPLITS, ContactDynamics, PassiveJoint, SampleSolution

__all__ = [
    "CONTACT_LABELS",
    "DS_SPLITS",
    "ContactDynamics",
    "ContactPatch",
    "FootContacts",
    "PassiveJoint",
    "SampleSolution",
    "wrench_basis",
]
