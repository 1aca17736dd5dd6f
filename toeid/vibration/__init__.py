"""Toe stiffness and damping from a free-vibration angle signal (paper §2, Eq. 1)."""

from toeid.vibration.damping import DampingDiagnosis, diagnose_damping, fit_coulomb_viscous
from toeid.vibration.decay import DecayFit, cramer_rao_long_decay, fit_free_decay
from toeid.vibration.decrement import LogDecrement, find_extrema, log_decrement
from toeid.vibration.identify import ToeIdentification, identify_toe, stiffness_and_damping
from toeid.vibration.segment import find_release

__all__ = [
    "DampingDiagnosis",
    "DecayFit",
    "LogDecrement",
    "ToeIdentification",
    "cramer_rao_long_decay",
    "diagnose_damping",
    "find_extrema",
    "find_release",
    "fit_coulomb_viscous",
    "fit_free_decay",
    "identify_toe",
    "log_decrement",
    "stiffness_and_damping",
]
