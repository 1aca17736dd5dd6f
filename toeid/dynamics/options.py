"""Options of a prediction run, validated before any work, and the sweep value grammar.

Messages name the option by its field name (``ds_split``) and carry it as the error's
``key``; the command line maps keys to its flags.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from toeid.dynamics.model import DS_SPLITS
from toeid.errors import ParameterError

__all__ = [
    "BYTES_PER_SAMPLE",
    "MAX_DRAWS",
    "MAX_SWEEP_POINTS",
    "PIVOTS",
    "SECONDS_PER_SAMPLE",
    "PredictOptions",
    "walk_seconds",
]

#: Sweep grids above this many (K, C) points need ``force=True``.
MAX_SWEEP_POINTS = 100_000
#: Most parameter draws of one uncertainty run. Each draw is a whole walk (about 1 s of CPU
#: at the 1 ms step), so 100,000 take about a core-day, and the Monte Carlo error of an sd
#: is then 0.2 %; 10⁸ draws exhausted memory before the first walk.
MAX_DRAWS = 100_000
#: Named heel-off pivots of the rigid-foot walk (or a distance ahead of the ankle [m]).
PIVOTS = ("tip", "toe-axis")
#: Savitzky–Golay windows above this are not smoothing a gait log any more [s].
MAX_SMOOTH_S = 2.0
#: Memory a prediction needs per sample of each walk it holds at once [bytes] (measured:
#: ``toeid predict`` peaks at 300 MB for 9,041 samples and 730 MB for 45,201, ~12 kB a
#: sample; the planner alone takes ~8 kB, :data:`toeid.gait.params.BYTES_PER_SAMPLE`).
BYTES_PER_SAMPLE = 12_000
#: CPU time a walk costs per planner sample on one core [s]: plan, toe ODE (Eq. 9), ZMP
#: check, inverse dynamics (Eq. 11) and energy, ~0.16 ms a sample. Only for grouping
#: points into engine tasks of a few seconds; no result depends on it.
SECONDS_PER_SAMPLE = 1.6e-4


def walk_seconds(duration: float, dt: float) -> float:
    """Rough CPU time of one walk planned and predicted on one core [s] (for batching).

    Args:
        duration: The walk's length [s].
        dt: The planner step [s].
    """
    return SECONDS_PER_SAMPLE * duration / dt


@dataclass(frozen=True)
class PredictOptions:
    """Options of a prediction run.

    Attributes:
        ds_split: ``pinv`` (paper), ``zmp`` or ``qp``.
        friction: Friction coefficient μ.
        compare_rigid: Also predict the same gait with rigid feet.
        sweep_stiffness: K values [N·m/rad] of a sweep (with ``sweep_damping``).
        sweep_damping: C values [N·m·s/rad] of a sweep.
        dt: Sampling step of the planner [s] (``None``: the gait file's).
        smooth: Savitzky–Golay window for a given trajectory [s].
        workers: Processes for the sweep (``None``: all cores).
        rigid_feet: Predict with the toes locked into the feet (``toe.yaml`` unused).
        rigid_heel_off: Heel-off angle of the rigid-foot walk of ``compare_rigid``:
            ``None`` the gait file's (the paper's comparison), a number [deg], or
            ``"same-lift"`` (the angle that lifts the ankle as much as the toed foot's
            heel-off, see :func:`toeid.dynamics.compare.same_lift_heel_off`).
        rigid_pivot: Where the rigid foot rotates in heel-off (its sole's front edge):
            ``"tip"`` (the toed foot's tip, the default), ``"toe-axis"`` (the toe joint
            axis: a foot as long as the toed foot's sole) or a distance ahead of the
            ankle [m].
        max_points: Largest sweep grid run without ``force``.
        force: Run a sweep grid larger than ``max_points``, or a walk that needs more
            memory than :func:`toeid.gait.params.memory_bound`.
        trajectory_given: The motion is read from a file (no planner): options that
            re-plan the walk do not apply, ``smooth`` does.
        uncertainty: Number of parameter draws N (≥ 2) to carry the files' stated
            uncertainty through the prediction (``None``: none;
            :func:`toeid.dynamics.uncertainty.propagate_uncertainty`).
        seed: Seed of the draws' generator (``None``: a fresh one, recorded).
        scheduler: Dask scheduler address for the draws (``None``: ``TOEID_SCHEDULER``,
            else a local cluster of ``workers``).
    """

    ds_split: str = "pinv"
    friction: float = 0.6
    compare_rigid: bool = False
    sweep_stiffness: tuple[float, ...] = ()
    sweep_damping: tuple[float, ...] = ()
    dt: float | None = None
    smooth: float | None = None
    workers: int | None = None
    rigid_feet: bool = False
    rigid_heel_off: float | str | None = None
    rigid_pivot: float | str | None = None
    max_points: int = MAX_SWEEP_POINTS
    force: bool = False
    trajectory_given: bool = False
    uncertainty: int | None = None
    seed: int | None = None
    scheduler: str | None = None

    @property
    def sweeping(self) -> bool:
        """True when a K–C sweep is asked for."""
        return bool(self.sweep_stiffness or self.sweep_damping)

    def __post_init__(self) -> None:
        if self.ds_split not in DS_SPLITS:
            _fail("ds_split", f"{self.ds_split!r} is not one of {', '.join(DS_SPLITS)}")
        if not (math.isfinite(self.friction) and self.friction > 0):
            _fail("friction", f"must be a finite number > 0, got {self.friction}")
        if self.rigid_feet and (self.compare_rigid or self.sweeping):
            _fail("rigid_feet", "cannot be combined with compare_rigid=True or a toe sweep")
        if self.trajectory_given and (self.compare_rigid or self.sweeping):
            raise ParameterError(
                "compare_rigid=True and the sweeps re-plan the walk; they cannot analyse "
                "trajectory_csv=FILE (drop one of them)",
                key="trajectory_csv",
            )
        if self.smooth is not None:
            if not self.trajectory_given:
                _fail("smooth", "applies to trajectory_csv=FILE; the planned walk needs none")
            if not (math.isfinite(self.smooth) and 0 < self.smooth <= MAX_SMOOTH_S):
                _fail("smooth", f"must lie in (0, {MAX_SMOOTH_S:g}] s, got {self.smooth}")
        if self.dt is not None and not (math.isfinite(self.dt) and self.dt > 0):
            _fail("dt", f"must be a finite number > 0, got {self.dt}")
        if self.dt is not None and self.trajectory_given:
            _fail(
                "dt",
                "sets the planner's step; trajectory_csv=FILE is analysed at its own times "
                "(drop one)",
            )
        if self.workers is not None and self.workers < 1:
            _fail("workers", f"must be >= 1 (or left out for all cores), got {self.workers}")
        self._check_rigid()
        self._check_sweep()
        self._check_uncertainty()

    def _check_rigid(self) -> None:
        for key in ("rigid_heel_off", "rigid_pivot"):
            if getattr(self, key) is not None and not self.compare_rigid:
                _fail(key, "needs compare_rigid")
        heel = self.rigid_heel_off
        if isinstance(heel, str) and heel != "same-lift":
            _fail("rigid_heel_off", f"{heel!r}: give an angle in degrees or same-lift")
        if heel is not None and not isinstance(heel, str) and not 0 <= heel < 60:
            _fail("rigid_heel_off", f"must lie in [0, 60) deg, got {heel}")
        pivot = self.rigid_pivot
        if isinstance(pivot, str) and pivot not in PIVOTS:
            _fail(
                "rigid_pivot",
                f"{pivot!r}: give {' or '.join(PIVOTS)} or a distance ahead of the ankle in m",
            )
        if pivot is not None and not isinstance(pivot, str) and not 0.01 <= pivot <= 0.5:
            _fail("rigid_pivot", f"must lie in [0.01, 0.5] m ahead of the ankle, got {pivot}")

    def _check_sweep(self) -> None:
        for key in ("sweep_stiffness", "sweep_damping"):
            bad = [v for v in getattr(self, key) if not math.isfinite(v)]
            if bad:
                _fail(key, f"values must be finite numbers, got {bad[0]}")
        points = max(len(set(self.sweep_stiffness)), 1) * max(len(set(self.sweep_damping)), 1)
        if self.sweeping and points > self.max_points and not self.force:
            _fail(
                "max_points",
                f"{self.max_points:,}: a sweep grid of {points:,} (K, C) points is over "
                "this limit; use fewer values, raise max_points=N or add force=True",
            )

    def _check_uncertainty(self) -> None:
        n = self.uncertainty
        if n is not None and n < 2:
            _fail("uncertainty", f"must be a number of draws >= 2 (one has no spread), got {n}")
        if n is not None and n > MAX_DRAWS:
            _fail(
                "uncertainty",
                f"{n:,} draws is more than {MAX_DRAWS:,} (each draw is a whole walk; 200 give "
                "an interval to about 5 %); use fewer draws",
            )
        if self.seed is not None and self.seed < 0:
            _fail("seed", f"must be a non-negative integer, got {self.seed}")
        if n is None:
            for key in ("seed", "scheduler"):
                if getattr(self, key) is not None:
                    _fail(key, "applies to the uncertainty draws; give uncertainty=N")
            return
        from toeid.parallel.engine import EngineOptions

        EngineOptions(scheduler=self.scheduler, workers=self.workers)  # refused before any work
        if self.trajectory_given:
            raise ParameterError(
                "uncertainty=N re-plans the walk with each draw's K and C; it cannot analyse "
                "trajectory_csv=FILE (drop one of them)",
                key="trajectory_csv",
            )
        if self.sweeping:
            _fail("uncertainty", "draws the files' parameters; a K–C sweep sets them (drop one)")


def _fail(key: str, message: str) -> None:
    raise ParameterError(f"{key} {message}", key=key)
