"""The noise floor of a free decay, measured where the motion has died out.

The end of the decay window and the amplitudes that count as signal are judged against
this floor. It is measured on the data, not taken from a decay fit's residual: a model
that does not match the damping (dry friction, air drag) leaves its own error in the
residual, which then hides the later, smaller cycles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

__all__ = ["NoiseFloor", "measure_noise_floor"]

FloatArray = NDArray[np.float64]
Source = Literal["still tail", "record end", "hold", "fit residual", "resolution"]

#: Samples the tail estimate uses at least (it fits 6 local terms).
MIN_TAIL_SAMPLES = 24
#: Fewest it makes do with on a short record (10 degrees of freedom: the sd to ~20 %).
SHORTEST_TAIL = 16
#: Periods of the record's end the shortest tail covers.
TAIL_PERIODS = 2.0


@dataclass(frozen=True)
class NoiseFloor:
    """Standard deviation of the measurement noise, and where it was measured.

    Attributes:
        sd: Noise standard deviation (signal unit).
        source: ``still tail`` (the end of the record, where the swing has died out),
            ``record end`` (the end still rings; the local oscillation is removed),
            ``hold`` (the held toe before the release), ``resolution`` (the tail is
            exactly still: the noise is below the signal's step q, taken as q/√12) or
            ``fit residual`` (no stretch to measure it on: the viscous fit's residual sd).
        t_start: First time of the stretch in [s].
        t_end: Last time of the stretch in [s].
        n_samples: Samples in the stretch.
    """

    sd: float
    source: Source
    t_start: float
    t_end: float
    n_samples: int

    def to_dict(self) -> dict[str, float | int | str]:
        """Plain mapping for YAML."""
        return {
            "sd": self.sd,
            "source": self.source,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "n_samples": self.n_samples,
        }


def _local_sd(tt: FloatArray, xx: FloatArray, omega: float) -> tuple[float, float]:
    """Residual sd about a local, slowly changing sinusoid, and that sinusoid's amplitude."""
    m = tt.size
    tau = tt - float(tt.mean())
    c, s = np.cos(omega * tau), np.sin(omega * tau)
    design = np.column_stack([np.ones(m), tau, c, s, tau * c, tau * s])
    scale = np.abs(design).max(axis=0)
    y = xx - float(np.median(xx))
    coef, *_ = np.linalg.lstsq(design / scale, y, rcond=None)
    resid = y - (design / scale) @ coef
    sd = math.sqrt(float(resid @ resid) / (m - design.shape[1]))
    coef = coef / scale
    return sd, math.hypot(float(coef[2]), float(coef[3]))


def _tail(t: FloatArray, x: FloatArray, omega: float) -> NoiseFloor | None:
    """Noise of the record's end about a local, slowly changing sinusoid.

    The model θ_eq + a·τ + (b + c·τ)·cos ωτ + (d + e·τ)·sin ωτ absorbs what is left of
    the swing (and its decay over the stretch), so its residual is the noise whether
    the toe has come to rest or still rings a little. Tails of 24 samples (at least two
    periods; a third of a shorter record, down to 16 samples), twice and four times that
    (at most a third of the record) are tried; the longest whose sd is within 30 % of the
    shortest's is used, so that a long tail does not reach back into swings the local
    model cannot follow (a joint stopping).
    """
    n = t.size
    fs = 1.0 / float(np.median(np.diff(t)))
    m0 = max(MIN_TAIL_SAMPLES, round(TAIL_PERIODS * 2 * math.pi / omega * fs))
    if 3 * m0 > n:
        m0 = n // 3
        if m0 < SHORTEST_TAIL:
            return None
    best: tuple[float, float, int] | None = None
    for m in (m0, 2 * m0, 4 * m0):
        if m > max(n // 3, m0):
            break
        sd, swing = _local_sd(t[-m:], x[-m:], omega)
        if best is None:
            best = (sd, swing, m)
        elif sd <= 1.3 * best[0]:
            best = (sd, swing, m)
        else:
            break
    assert best is not None
    sd, swing, m = best
    # Still: the local swing is within what noise alone gives (~1.25σ·√(2/m) on average).
    source: Source = "still tail" if swing <= 4.0 * sd * math.sqrt(2.0 / m) else "record end"
    return NoiseFloor(sd, source, float(t[-m]), float(t[-1]), m)


def measure_noise_floor(
    t: FloatArray,
    x: FloatArray,
    *,
    omega: float,
    hold: tuple[float, float, float] | None = None,
) -> NoiseFloor | None:
    """Measure the noise where the motion has died out: the still tail, else the hold.

    Args:
        t: Sample times of the free decay in [s], shape (N,), increasing.
        x: Its samples (signal unit), shape (N,), finite.
        omega: Oscillation frequency ωd in [rad/s] (from a first fit).
        hold: (noise sd, first time [s], last time [s]) of the hold before the release,
            if there was one.

    Returns:
        The floor, or None when the record has neither a tail of 16 samples (a third of
        the decay at most) nor a hold.
    """
    x = np.asarray(x, dtype=float)
    tail = _tail(np.asarray(t, dtype=float), x, omega)
    if tail is not None and tail.sd <= 1e-12 * float(np.max(np.abs(x))):
        # Exactly still (a quantised track, a rounded export): no noise was measured,
        # only that it is below the signal's smallest step.
        steps = np.abs(np.diff(x))
        steps = steps[steps > 1e-12 * float(np.max(np.abs(x)))]
        if steps.size == 0:
            return None
        sd = float(steps.min()) / math.sqrt(12.0)
        return NoiseFloor(sd, "resolution", tail.t_start, tail.t_end, tail.n_samples)
    if tail is not None:
        return tail
    if hold is not None and math.isfinite(hold[0]):
        return NoiseFloor(float(hold[0]), "hold", float(hold[1]), float(hold[2]), 0)
    return None
