"""Options of a forward simulation, validated before any work.

Messages name an option by its field name (``kp_scale``) and carry it as the error's
``key``; the command line maps keys to its flags.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from toeid.dynamics.model import DS_SPLITS
from toeid.errors import ParameterError

__all__ = ["MAX_BANDWIDTH", "FallCriteria", "SimulateOptions"]

#: Fastest PD loop [Hz], of ``bandwidth`` and of ``bandwidth·√kp_scale`` alike (a Kp
#: ``kp_scale`` times larger, with Kd by its square root, is the loop of a bandwidth
#: √kp_scale times higher). MuJoCo applies Kp explicitly at the 1 ms step: at 100 Hz
#: ω·dt = 0.63 against the explicit limit of 2, the margin the coupled joints need, whose
#: fastest modes are faster than each joint's own loop.
MAX_BANDWIDTH = 100.0


def _positive(name: str, value: float, *, upper: float = math.inf) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and 0 < value <= upper):
        bound = "" if math.isinf(upper) else f" and at most {upper:g}"
        raise ParameterError(f"{name}={value!r}: expected a number above 0{bound}", key=name)


@dataclass(frozen=True)
class FallCriteria:
    """When the free run has fallen: the first step that meets any criterion.

    Attributes:
        height_drop: The pelvis this far below its planned height [m]. 0.15 m is a knee
            bent ~35° beyond the plan: no walking controller recovers from it.
        tilt_deg: The pelvis this far from its planned orientation [deg]; 30° puts the
            trunk's centre of mass ~0.3 m outside the soles.
        horizontal: The pelvis this far from its planned position in the floor plane [m];
            0.25 m is more than half a stride.
    """

    height_drop: float = 0.15
    tilt_deg: float = 30.0
    horizontal: float = 0.25

    def __post_init__(self) -> None:
        _positive("height_drop", self.height_drop)
        _positive("tilt_deg", self.tilt_deg, upper=180.0)
        _positive("horizontal", self.horizontal)


@dataclass(frozen=True)
class SimulateOptions:
    """Options of ``toeid simulate``.

    Attributes:
        bandwidth: Closed-loop bandwidth of each joint's PD [Hz]: Kp = I·ω², Kd = 2ζ·I·ω
            with ω = 2π·bandwidth and I the joint's reflected inertia
            (:func:`toeid.simulate.gains.drive_gains`). 4 Hz sits below the toe's 9.6 Hz
            vibration and above the 0.6 Hz step rate.
        damping_ratio: ζ of the PD.
        kp_scale: Factor on every Kp; Kd scales with its square root (ζ is kept), so the
            loop's bandwidth is ``bandwidth·√kp_scale``, bounded like ``bandwidth`` by
            :data:`MAX_BANDWIDTH`.
        weld_timeconst: Time constant of the assisted run's soft weld [s] (MuJoCo
            ``solref``); 0.02 s is MuJoCo's default for a soft constraint.
        settle: Time the first pose settles on the floor before the walk starts [s]
            (the soft contacts' static penetration; 0.5 s is 10 contact time constants).
        ds_split: Double-support split of the prediction the feedforward comes from.
        friction: Friction coefficient μ of the prediction's checks and of the slip ratio.
        dt: Planner step [s] (``None``: the gait file's); the simulation steps at the
            export's 1 ms and interpolates the plan between samples.
        fall: When the free run counts as fallen.
        compare_rigid: Also simulate the same gait on the rigid-foot robot.
        force: Plan a walk that needs more memory than toeid's bound.
        plots: Write the PNG plots.
    """

    bandwidth: float = 4.0
    damping_ratio: float = 1.0
    kp_scale: float = 1.0
    weld_timeconst: float = 0.02
    settle: float = 0.5
    ds_split: str = "pinv"
    friction: float = 0.6
    dt: float | None = None
    fall: FallCriteria = FallCriteria()
    compare_rigid: bool = False
    force: bool = False
    plots: bool = True

    def __post_init__(self) -> None:
        _positive("bandwidth", self.bandwidth, upper=MAX_BANDWIDTH)
        _positive("damping_ratio", self.damping_ratio, upper=10.0)
        if not (math.isfinite(self.kp_scale) and self.kp_scale >= 0):
            raise ParameterError(
                f"kp_scale={self.kp_scale!r}: expected a number >= 0 (0 turns the PD off)",
                key="kp_scale",
            )
        if self.bandwidth * math.sqrt(self.kp_scale) > MAX_BANDWIDTH:
            raise ParameterError(
                f"kp_scale={self.kp_scale:g} at bandwidth={self.bandwidth:g} Hz makes the PD a "
                f"{self.bandwidth * math.sqrt(self.kp_scale):.4g} Hz loop (a Kp "
                f"{self.kp_scale:g} times larger is a bandwidth {math.sqrt(self.kp_scale):.4g} "
                f"times higher), above the {MAX_BANDWIDTH:g} Hz bound of both; expected "
                f"kp_scale at most {(MAX_BANDWIDTH / self.bandwidth) ** 2:.4g}",
                key="kp_scale",
            )
        _positive("weld_timeconst", self.weld_timeconst, upper=10.0)
        if self.weld_timeconst < 0.002:
            raise ParameterError(
                f"weld_timeconst={self.weld_timeconst!r}: MuJoCo needs at least 2 timesteps "
                "(0.002 s)",
                key="weld_timeconst",
            )
        if not (math.isfinite(self.settle) and 0 <= self.settle <= 10.0):
            raise ParameterError(
                f"settle={self.settle!r}: expected a time from 0 to 10 s", key="settle"
            )
        if self.ds_split not in DS_SPLITS:
            raise ParameterError(
                f"ds_split={self.ds_split!r} is not one of {', '.join(DS_SPLITS)}",
                key="ds_split",
            )
        _positive("friction", self.friction, upper=10.0)
        if self.dt is not None:
            _positive("dt", self.dt, upper=0.1)
