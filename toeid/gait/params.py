"""Gait file (schema ``toeid/gait/1``): the paper's Table I parameters plus sampling.

Angles are written in degrees in the file (``*_deg`` keys) and exposed in radians;
everything else is SI. Times ``heel_rotation_end`` (T_dm1), ``toe_rotation_start``
(T_dm2) are measured from the start of a double support, ``swing_peak_time`` (T_sm)
from the start of the single support, as in Eqs. 2–7.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path

from toeid.errors import ParameterError
from toeid.io.paramfile import read_param_file

__all__ = [
    "BYTES_PER_SAMPLE",
    "DEFAULT_GAIT",
    "GAIT_SCHEMA",
    "MAX_MEMORY",
    "MAX_SAMPLES",
    "MEMORY_NOTE",
    "GaitParams",
    "available_memory",
    "memory_bound",
    "physical_memory",
    "read_gait_file",
]

logger = logging.getLogger(__name__)

GAIT_SCHEMA = "toeid/gait/1"
DEFAULT_GAIT = Path(__file__).resolve().parents[2] / "data" / "gaits" / "paper_experiment.yaml"

MAX_SAMPLES = 10_000_000
"""Most samples of one walk (duration / dt)."""
BYTES_PER_SAMPLE = 8_000
"""Memory one sample of a planned walk takes, in [bytes] (measured: ``toeid gait`` peaks
at 250 MB for 9,041 samples and 530 MB for 45,201, i.e. ~7.7 kB a sample)."""
MAX_MEMORY = 4_000_000_000
"""Most memory a walk may need without ``force`` [bytes], and at most a quarter of the
machine's RAM (:func:`memory_bound`): the shipped walk needs 72 MB at its 1 ms step, a
0.1 ms step 720 MB; a 10 µs step (7 GB) is a mistyped option more often than a need."""
MEMORY_NOTE = 1_000_000_000
"""A walk needing more memory than this [bytes] is announced (a warning) before it starts."""

# What a walk can mean: (key, lower, upper, unit); lower bounds are exclusive for 0.
_RANGES: tuple[tuple[str, float, float, str], ...] = (
    ("stride_length", 0.0, 5.0, "m"),
    ("cycle_time", 0.0, 20.0, "s"),
    ("double_support_time", 0.0, 20.0, "s"),
    ("ankle_lift", 0.0, 2.0, "m"),
    ("pelvis_behind_at_ss_start", -2.0, 2.0, "m"),
    ("pelvis_ahead_at_ss_end", -2.0, 2.0, "m"),
    ("pelvis_sway_max", -2.0, 2.0, "m"),
    ("pelvis_sway_ds", -2.0, 2.0, "m"),
    ("pelvis_height_max", 0.0, 5.0, "m"),
    ("pelvis_height_min", 0.0, 5.0, "m"),
    ("ankle_spacing", 0.0, 2.0, "m"),
    ("start_time", 0.0, 60.0, "s"),
    ("stop_time", 0.0, 60.0, "s"),
)
_MIN_DT = 1e-5  # [s]: 100 kHz, far finer than any joint log
_MAX_STEPS = 1000


def _check(ok: bool, key: str, message: str) -> None:
    if not ok:
        raise ParameterError(message, key=key)


@dataclass(frozen=True)
class GaitParams:
    """Gait parameters of Table I (sagittal Fig. 5, coronal Fig. 6) and sampling.

    Attributes:
        name: A label for summaries.
        stride_length: D_c, the distance between successive footholds [m]; a foot
            travels 2·D_c in a steady step (Eq. 3).
        cycle_time: T_c, the time of one step (DS + SS) [s].
        double_support_time: T_d [s].
        swing_peak_time: T_sm, time after the start of SS at which the swing ankle is
            highest [s].
        heel_rotation_end: T_dm1, time after the start of DS at which the leading
            foot's rotation about its heel ends [s].
        toe_rotation_start: T_dm2, time after the start of DS at which the trailing
            foot's rotation about its toe (heel-off) starts [s].
        ankle_lift: Z_am, swing ankle height above its standing height at T_sm [m].
        swing_pitch_deg: Q_fm, swing foot pitch at T_sm [deg] (positive toe down).
        heel_off_deg: Q_fb, heel-off angle at the end of DS [deg] (positive heel up).
        heel_strike_deg: Q_ff, heel-strike angle at the start of DS [deg] (positive
            toe up; applied as a pitch of −Q_ff, see Eq. 2–4 notes in the README).
        pelvis_behind_at_ss_start: X_sd, pelvis behind the stance ankle at the start of
            SS [m].
        pelvis_ahead_at_ss_end: X_ed, pelvis ahead of the stance ankle at the end of
            SS [m].
        pelvis_sway_max: Y_pl,max, lateral pelvis offset from the walking line at the
            middle of SS [m].
        pelvis_sway_ds: Y_pl,d, lateral pelvis offset at the start/end of DS [m].
        pelvis_height_max: Z_pl,max, pelvis height at the middle of SS [m].
        pelvis_height_min: Z_pl,min, pelvis height at the middle of DS [m].
        ankle_spacing: L_pl, constant lateral distance between the ankles [m].
        steps: Number of swing phases of the walk (start and stop steps included).
        start_time: Initial double support from standing still [s].
        stop_time: Final double support back to standing still [s].
        dt: Sampling step of the output [s].
    """

    stride_length: float
    cycle_time: float
    double_support_time: float
    swing_peak_time: float
    heel_rotation_end: float
    toe_rotation_start: float
    ankle_lift: float
    swing_pitch_deg: float
    heel_off_deg: float
    heel_strike_deg: float
    pelvis_behind_at_ss_start: float
    pelvis_ahead_at_ss_end: float
    pelvis_sway_max: float
    pelvis_sway_ds: float
    pelvis_height_max: float
    pelvis_height_min: float
    ankle_spacing: float
    steps: int = 4
    start_time: float = 1.0
    stop_time: float = 1.0
    dt: float = 1e-3
    name: str = "gait"

    def __post_init__(self) -> None:
        for key, lo, hi, unit in _RANGES:
            value = getattr(self, key)
            _check(lo <= value <= hi, key, f"must lie in [{lo:g}, {hi:g}] {unit}, got {value:.6g}")
        _check(
            2 <= self.steps <= _MAX_STEPS,
            "steps",
            f"must lie in [2, {_MAX_STEPS}] (a start and a stop step at least), got {self.steps}",
        )
        _check(
            self.dt >= _MIN_DT,
            "dt",
            f"must lie in [{_MIN_DT:g}, cycle_time / 20] s, got {self.dt:.6g}",
        )
        for key in (
            "stride_length",
            "cycle_time",
            "double_support_time",
            "pelvis_height_max",
            "pelvis_height_min",
            "ankle_spacing",
            "start_time",
            "stop_time",
            "dt",
        ):
            value = getattr(self, key)
            _check(value > 0, key, f"must be > 0, got {value}")
        ts = self.single_support_time
        _check(
            ts > 0,
            "double_support_time",
            f"{self.double_support_time} s must be shorter than cycle_time "
            f"{self.cycle_time} s (single support would be {ts:.3g} s)",
        )
        _check(
            0 < self.swing_peak_time < ts,
            "swing_peak_time",
            f"must lie inside the single support (0, {ts:.6g}) s, got {self.swing_peak_time}",
        )
        td = self.double_support_time
        _check(
            0 < self.heel_rotation_end <= td,
            "heel_rotation_end",
            f"must lie in (0, double_support_time = {td}] s, got {self.heel_rotation_end}",
        )
        _check(
            0 <= self.toe_rotation_start < td,
            "toe_rotation_start",
            f"must lie in [0, double_support_time = {td}) s, got {self.toe_rotation_start}",
        )
        for key in ("heel_off_deg", "heel_strike_deg"):
            value = getattr(self, key)
            _check(0 <= value < 60, key, f"must lie in [0, 60) deg, got {value}")
        _check(
            abs(self.swing_pitch_deg) < 60,
            "swing_pitch_deg",
            f"must lie in (-60, 60) deg, got {self.swing_pitch_deg}",
        )
        _check(self.ankle_lift >= 0, "ankle_lift", f"must be >= 0, got {self.ankle_lift}")
        _check(
            self.pelvis_height_max >= self.pelvis_height_min,
            "pelvis_height_max",
            f"{self.pelvis_height_max} m must be >= pelvis_height_min {self.pelvis_height_min} m",
        )
        _check(
            self.dt <= self.cycle_time / 20,
            "dt",
            f"{self.dt} s is too coarse for cycle_time {self.cycle_time} s; use <= "
            f"{self.cycle_time / 20:.3g} s",
        )
        n = self.samples()
        _check(
            n <= MAX_SAMPLES,
            "dt",
            f"{self.dt:.6g} s over the {self.duration:.6g} s walk gives {n:,} samples, more "
            f"than {MAX_SAMPLES:,}; use a dt of at least {self.duration / MAX_SAMPLES:.3g} s "
            "or fewer steps",
        )

    def samples(self) -> int:
        """Number of samples of the walk at :attr:`dt`."""
        return round(self.duration / self.dt) + 1

    def sampled(
        self,
        dt: float | None,
        *,
        bytes_per_sample: float = BYTES_PER_SAMPLE,
        force: bool = False,
    ) -> GaitParams:
        """These parameters at another sampling step, checked, with their memory estimated.

        The one check of a sampling step before a walk is planned (``toeid gait``,
        ``toeid predict``): its range, and the memory the run will need, which is
        announced above :data:`MEMORY_NOTE`.

        Args:
            dt: Sampling step [s]; ``None`` keeps :attr:`dt`.
            bytes_per_sample: Memory the run needs per sample of the walk [bytes]
                (:data:`BYTES_PER_SAMPLE` for planning alone; more for a prediction).
            force: Run above :func:`memory_bound` (never above 80 % of the memory
                available).

        Returns:
            The parameters with ``dt`` replaced.

        Raises:
            ParameterError: ``dt`` is outside its range, or the walk would need more
                memory than :func:`memory_bound` (without ``force``) or than is
                available (``key`` is ``dt``).
        """
        out = self if dt is None else dataclasses.replace(self, dt=dt)
        n = out.samples()
        need = n * bytes_per_sample
        what = f"{n:,} samples (dt {out.dt:.6g} s over {out.duration:.6g} s) need about "
        have = available_memory()
        if have is not None and need > 0.8 * have:
            raise ParameterError(
                f"{what}{need / 1e9:.3g} GB, more than the {have / 1e9:.3g} GB available; "
                "use a coarser dt or fewer steps",
                key="dt",
            )
        bound = memory_bound()
        if need > bound and not force:
            raise ParameterError(
                f"{what}{need / 1e9:.3g} GB, more than the {bound / 1e9:.3g} GB run without "
                "force=True; use a coarser dt or fewer steps, or add force=True",
                key="dt",
            )
        if need > MEMORY_NOTE:
            logger.warning("%s%.3g GB of memory", what, need / 1e9)
        return out

    @property
    def single_support_time(self) -> float:
        """T_s = T_c − T_d [s]."""
        return self.cycle_time - self.double_support_time

    @property
    def heel_off(self) -> float:
        """Q_fb [rad]."""
        return math.radians(self.heel_off_deg)

    @property
    def heel_strike(self) -> float:
        """Q_ff [rad] (magnitude; the foot pitches toe up)."""
        return math.radians(self.heel_strike_deg)

    @property
    def swing_pitch(self) -> float:
        """Q_fm [rad]."""
        return math.radians(self.swing_pitch_deg)

    @property
    def duration(self) -> float:
        """Whole walk: start, ``steps`` cycles, final DS, stop [s]."""
        return (
            self.start_time
            + self.steps * self.cycle_time
            + self.double_support_time
            + self.stop_time
        )

    def summary(self) -> str:
        """One line describing the gait."""
        return (
            f"gait {self.name}: {self.steps} steps, D_c {self.stride_length:.3g} m, "
            f"T_c {self.cycle_time:.3g} s, T_d {self.double_support_time:.3g} s, "
            f"heel-off {self.heel_off_deg:.3g} deg, heel-strike {self.heel_strike_deg:.3g} deg"
        )


def available_memory() -> int | None:
    """Memory the system can still give [bytes] (``MemAvailable``), or ``None`` if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def physical_memory() -> int | None:
    """The machine's RAM [bytes], or ``None`` if unknown."""
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def memory_bound() -> int:
    """Most memory a run may need without ``force`` [bytes].

    :data:`MAX_MEMORY`, and at most a quarter of the machine's RAM.
    """
    ram = physical_memory()
    return MAX_MEMORY if ram is None else min(MAX_MEMORY, ram // 4)


def read_gait_file(path: str | os.PathLike[str] | None = None) -> GaitParams:
    """Read a gait file (schema ``toeid/gait/1``).

    Args:
        path: The YAML file; ``None`` reads the shipped ``paper_experiment.yaml``.

    Returns:
        The validated parameters.

    Raises:
        ParameterError: Wrong schema, unknown or missing key, wrong type or value.
    """
    return read_param_file(DEFAULT_GAIT if path is None else path, GaitParams, schema=GAIT_SCHEMA)
