"""The toeid exception family.

Every error a user can cause derives from :class:`ToeidError`; each subclass also
inherits the builtin it refines so callers may catch either. Messages say what was
wrong, the offending value, and how to fix it.
"""

from __future__ import annotations

__all__ = [
    "DataError",
    "IdentificationError",
    "InfeasibleError",
    "KinematicsError",
    "ModelError",
    "OutputError",
    "ParameterError",
    "SimulationError",
    "ToeidError",
    "TrackingError",
    "VideoError",
]


class ToeidError(Exception):
    """Base class of every error toeid raises on purpose."""


class ParameterError(ToeidError, ValueError):
    """A parameter file or option is invalid.

    Attributes:
        path: The file that holds the bad value, if any.
        key: The dotted key of the bad value, if any.
    """

    def __init__(self, message: str, *, path: str | None = None, key: str | None = None):
        super().__init__(message)
        self.path = path
        self.key = key


class DataError(ToeidError, ValueError):
    """Input data (a log, a track file) cannot be used as given."""


class VideoError(ToeidError, OSError):
    """A video cannot be opened or decoded."""


class OutputError(ToeidError, OSError):
    """An output file or folder cannot be written where the user asked."""


class TrackingError(ToeidError, RuntimeError):
    """Markers cannot be found or followed.

    Attributes:
        frame_range: First and last frame index of the failure, if known.
    """

    def __init__(self, message: str, *, frame_range: tuple[int, int] | None = None):
        super().__init__(message)
        self.frame_range = frame_range


class IdentificationError(ToeidError, RuntimeError):
    """A model cannot be identified from the data (no oscillation, no excitation)."""


class InfeasibleError(ToeidError, RuntimeError):
    """No candidate of a search meets its constraints: there is no answer to report.

    Attributes:
        row: The candidate nearest to feasible, if any (a sweep row).
    """

    def __init__(self, message: str, *, row: object = None):
        super().__init__(message)
        self.row = row


class SimulationError(ToeidError, RuntimeError):
    """A forward simulation diverged: a state or a control stopped being a number.

    Attributes:
        time: Simulated time of the first bad step in [s], if known.
        joint: The joint (or actuator) MuJoCo flagged, if known.
    """

    def __init__(self, message: str, *, time: float | None = None, joint: str | None = None):
        super().__init__(message)
        self.time = time
        self.joint = joint


class ModelError(ToeidError, ValueError):
    """A robot model is missing something toeid needs, or is physically invalid."""


class KinematicsError(ToeidError, ValueError):
    """A pose is unreachable, singular, or outside a joint's range.

    Attributes:
        time: Time of the offending sample in [s], if known.
        leg: ``"r"`` or ``"l"``, if known.
        joint: Name of the offending joint, if known.
        value: The offending value (angle in [rad], distance in [m]), if known.
        limit: The limit it broke, in the same unit, if known.
    """

    def __init__(
        self,
        message: str,
        *,
        time: float | None = None,
        leg: str | None = None,
        joint: str | None = None,
        value: float | None = None,
        limit: float | None = None,
    ):
        super().__init__(message)
        self.time = time
        self.leg = leg
        self.joint = joint
        self.value = value
        self.limit = limit
