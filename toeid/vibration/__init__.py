"""Toe stiffness and damping from a free-vibration angle signal (paper §2, Eq. 1)."""

# The names load on first use, so a module that needs one of them (the command line's
# option parsing, the tracker's time base) does not import every fit, the track-file
# reader and the figure.

from __future__ import annotations

from typing import TYPE_CHECKING

from toeid.lazy import lazy_names

if TYPE_CHECKING:
    from toeid.vibration.damping import (
        DampingDiagnosis,
        diagnose_damping,
        fit_coulomb_viscous,
    )
    from toeid.vibration.decay import DecayFit, cramer_rao_long_decay, fit_free_decay
    from toeid.vibration.decrement import LogDecrement, find_extrema, log_decrement
    from toeid.vibration.identify import identify_toe
    from toeid.vibration.pipeline import (
        identify_track,
        track_provenance,
        write_toe_file,
        write_track_csv,
    )
    from toeid.vibration.plot import plot_identification
    from toeid.vibration.result import ToeIdentification
    from toeid.vibration.segment import find_release
    from toeid.vibration.synth import free_decay_signal
    from toeid.vibration.trackcsv import TrackSeries, read_track_csv
    from toeid.vibration.uncertainty import stiffness_and_damping

__all__ = [
    "DampingDiagnosis",
    "DecayFit",
    "LogDecrement",
    "ToeIdentification",
    "TrackSeries",
    "cramer_rao_long_decay",
    "diagnose_damping",
    "find_extrema",
    "find_release",
    "fit_coulomb_viscous",
    "fit_free_decay",
    "free_decay_signal",
    "identify_toe",
    "identify_track",
    "log_decrement",
    "plot_identification",
    "read_track_csv",
    "stiffness_and_damping",
    "track_provenance",
    "write_toe_file",
    "write_track_csv",
]

_HOME = {
    "DampingDiagnosis": "damping",
    "DecayFit": "decay",
    "LogDecrement": "decrement",
    "ToeIdentification": "result",
    "TrackSeries": "trackcsv",
    "cramer_rao_long_decay": "decay",
    "diagnose_damping": "damping",
    "find_extrema": "decrement",
    "find_release": "segment",
    "fit_coulomb_viscous": "damping",
    "fit_free_decay": "decay",
    "free_decay_signal": "synth",
    "identify_toe": "identify",
    "identify_track": "pipeline",
    "log_decrement": "decrement",
    "plot_identification": "plot",
    "read_track_csv": "trackcsv",
    "stiffness_and_damping": "uncertainty",
    "track_provenance": "pipeline",
    "write_toe_file": "pipeline",
    "write_track_csv": "pipeline",
}

__getattr__, __dir__ = lazy_names(__name__, _HOME)
