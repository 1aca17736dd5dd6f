"""Options of a transmission fit (filter, dead zone, model columns, estimator)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from toeid.bench.signals import FilterKind
from toeid.errors import ParameterError

__all__ = ["IV_CUTOFF_RATIO", "FitOptions"]

# Instrumental variables: the instruments are the regressor filtered at this × cut-off.
IV_CUTOFF_RATIO = 0.5


@dataclass(frozen=True)
class FitOptions:
    """How to fit; ``None`` means choose automatically.

    Attributes:
        cutoff: Low-pass cut-off in [Hz]; default 15× the velocity's 99 % bandwidth.
        filter: ``butter`` (zero-phase Butterworth) or ``savgol`` (Savitzky–Golay).
        dead_zone: Samples with |θ̇| below this [rad/s] are left out; default 2 % of
            the 99th-percentile speed.
        asymmetric: Fit B+ and B− separately instead of one B.
        offset: Fit a constant current offset I0.
        headline: ``pooled`` or ``mean`` (of the per-trial fits): which values the
            joint entry carries.
        sensitivity: Refit over a range of cut-offs and dead zones.
        estimator: ``iv`` (instrumental variables: the regressor filtered at half the
            cut-off as instruments, which removes the downward bias of J from noise in θ̈
            at higher cut-offs) or ``ols`` (least squares).
        inertia: J fixed to this value in [current unit·s²/rad] (e.g. from a datasheet
            or an earlier dynamic test; 0 allowed) so only C and B (and B± / I0) are
            fitted: what constant-speed friction tests need, where J is not
            identifiable. ``None`` fits J.
        inertia_source: Where the fixed J comes from, for the output (free text).
    """

    cutoff: float | None = None
    filter: FilterKind = "butter"
    dead_zone: float | None = None
    asymmetric: bool = False
    offset: bool = False
    headline: Literal["pooled", "mean"] = "pooled"
    sensitivity: bool = True
    estimator: Literal["ols", "iv"] = "iv"
    inertia: float | None = None
    inertia_source: str | None = None

    def __post_init__(self) -> None:
        if self.cutoff is not None and not self.cutoff > 0:
            raise ParameterError(f"cutoff must be > 0 Hz, got {self.cutoff}", key="cutoff")
        if self.dead_zone is not None and not self.dead_zone >= 0:
            raise ParameterError(
                f"dead_zone must be ≥ 0 rad/s, got {self.dead_zone}", key="dead_zone"
            )
        if self.filter not in ("butter", "savgol"):
            raise ParameterError(
                f"filter must be butter or savgol, got {self.filter!r}", key="filter"
            )
        if self.asymmetric and self.offset:
            raise ParameterError(
                "asymmetric=True and offset=True together are not identifiable: B+, B− and a "
                "current offset I0 give only two currents (I0 + B+ for θ̇ > 0, I0 − B− for "
                "θ̇ < 0); choose one (B± = B ± I0)"
            )
        if self.estimator not in ("ols", "iv"):
            raise ParameterError(
                f"estimator must be ols or iv, got {self.estimator!r}", key="estimator"
            )
        if self.headline not in ("pooled", "mean"):
            raise ParameterError(
                f"headline must be pooled or mean, got {self.headline!r}", key="headline"
            )
        if self.inertia is not None and not (math.isfinite(self.inertia) and self.inertia >= 0):
            raise ParameterError(
                f"inertia must be a finite J ≥ 0 [current unit·s²/rad], got {self.inertia}",
                key="inertia",
            )
        if self.inertia_source is not None and self.inertia is None:
            raise ParameterError(
                f"inertia_source={self.inertia_source!r} needs inertia=VALUE (the fixed J)",
                key="inertia_source",
            )

    def param_names(self) -> list[str]:
        """Fitted parameter names in regressor-column order (no ``J`` when it is fixed)."""
        names = [] if self.inertia is not None else ["J"]
        names += ["C"] + (["B+", "B-"] if self.asymmetric else ["B"])
        return names + (["I0"] if self.offset else [])
