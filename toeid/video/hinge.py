"""The fixed hinge one moving marker turns about, and how it swings.

A marker on a link that turns about a fixed hinge runs on a circle about it; a
circle fitted to its track gives the hinge and how well the track fixes it. A
still marker that lies on that hinge (a dot on a clock's suspension, a sticker
on a toe's joint) is the link's fixed end: the line through it and the moving
marker turns with the link, and in one-marker mode it is the pivot.
:func:`swing_of` gives the rough frequency and amplitude of a track, for naming
the oscillators in view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "HingeFit",
    "Swing",
    "fit_hinge",
    "principal_displacement",
    "spectral_omega",
    "still_at_hinge",
    "swing_of",
]

#: Fewest located frames a hinge is fitted from.
MIN_FRAMES = 16
#: Least turn [rad] (2nd to 98th percentile of the marker's angle about the fitted
#: hinge) for the hinge to be fitted: a shorter arc is nearly straight, and its
#: centre is not fixed by it.
MIN_TURN_RAD = 0.05
#: Largest standard error of the hinge [share of the circle's radius]: beyond it
#: the track fixes no hinge (a marker moving on a line, or on grain).
MAX_HINGE_SD = 0.05
#: Standard errors a still marker may lie from the fitted hinge, beyond its own radius.
HINGE_SIGMAS = 3.0
#: Centroid bias that moves with the marker [px]: lossy coding shifts centroids in
#: step with the motion (≈ 0.04 px rms on phone-like H.264; colour centroids more,
#: from subsampled chroma). It bends a short arc, so it is what fixes the hinge's
#: distance along the arm: a bias b moves the hinge by b/(1 − cos(turn/2)) there
#: (a 16° swing: 0.1 px → 10 px), and by about b across it.
CENTROID_BIAS_PX = 0.1


@dataclass(frozen=True)
class HingeFit:
    """A circle fitted to one marker's track: the hinge it turns about.

    Attributes:
        centre: Fitted hinge (x, y) [px].
        radius: Marker-to-hinge distance [px].
        cov: (2, 2) covariance of ``centre`` [px²]: the fit's, from its residuals,
            plus the hinge shift a :data:`CENTROID_BIAS_PX` bias causes.
        residual_px: RMS distance of the track from the circle [px].
        turn_rad: Range of the marker's angle about the hinge (2nd to 98th
            percentile) [rad].
        frames: Located frames fitted.
    """

    centre: tuple[float, float]
    radius: float
    cov: tuple[tuple[float, float], tuple[float, float]]
    residual_px: float
    turn_rad: float
    frames: int

    def sd_towards(self, x: float, y: float) -> float:
        """Standard error of the hinge [px] along the direction to (x, y) [px]."""
        dx, dy = x - self.centre[0], y - self.centre[1]
        n = math.hypot(dx, dy)
        (cxx, cxy), (_, cyy) = self.cov
        if n == 0:
            return math.sqrt(max(cxx, cyy))
        ux, uy = dx / n, dy / n
        return math.sqrt(max(ux * ux * cxx + 2 * ux * uy * cxy + uy * uy * cyy, 0.0))


def fit_hinge(track: NDArray[np.float64]) -> HingeFit | None:
    """Fit the circle a marker runs on: Kåsa's algebraic fit, then Gauss–Newton on distances.

    Args:
        track: (N, 2) positions [px], NaN where lost.

    Returns:
        The fit, or None when the track fixes no hinge: fewer than
        :data:`MIN_FRAMES` located frames, a turn under :data:`MIN_TURN_RAD`, or a
        hinge standard error above :data:`MAX_HINGE_SD` of the radius.
    """
    p = track[np.isfinite(track).all(axis=1)]
    if p.shape[0] < MIN_FRAMES:
        return None
    mean = p.mean(axis=0)
    q = p - mean
    a = np.column_stack([2 * q[:, 0], 2 * q[:, 1], np.ones(q.shape[0])])
    sol, *_ = np.linalg.lstsq(a, (q * q).sum(axis=1), rcond=None)
    c = sol[:2]
    r = math.sqrt(max(float(sol[2] + c @ c), 0.0))
    if not (math.isfinite(r) and r > 0):
        return None
    for _ in range(10):
        d = q - c
        dist = np.hypot(d[:, 0], d[:, 1])
        if not np.all(dist > 0):
            return None
        jac = np.column_stack([-d[:, 0] / dist, -d[:, 1] / dist, -np.ones(dist.size)])
        step, *_ = np.linalg.lstsq(jac, -(dist - r), rcond=None)
        c, r = c + step[:2], r + float(step[2])
        if float(np.abs(step).max()) < 1e-9 * max(r, 1.0):
            break
    d = q - c
    dist = np.hypot(d[:, 0], d[:, 1])
    res = dist - r
    jac = np.column_stack([-d[:, 0] / dist, -d[:, 1] / dist, -np.ones(dist.size)])
    dof = max(dist.size - 3, 1)
    s2 = float(res @ res) / dof
    try:
        cov = s2 * np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        return None
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    lo, hi = np.percentile(ang, [2, 98])
    turn = float(hi - lo)
    sd = math.sqrt(max(float(cov[0, 0]), float(cov[1, 1]), 0.0))
    if turn < MIN_TURN_RAD or not sd <= MAX_HINGE_SD * r:
        return None
    mid = 0.5 * float(lo + hi)
    arm = np.array([math.cos(mid), math.sin(mid)])
    across = np.array([-arm[1], arm[0]])
    b = CENTROID_BIAS_PX
    along_sd = b / (1.0 - math.cos(0.5 * turn))
    cov = cov[:2, :2] + along_sd**2 * np.outer(arm, arm) + b * b * np.outer(across, across)
    return HingeFit(
        centre=(float(c[0] + mean[0]), float(c[1] + mean[1])),
        radius=float(r),
        cov=((float(cov[0, 0]), float(cov[0, 1])), (float(cov[1, 0]), float(cov[1, 1]))),
        residual_px=float(np.sqrt(s2)),
        turn_rad=turn,
        frames=int(dist.size),
    )


def still_at_hinge(fit: HingeFit, stills: list[tuple[float, float, float]]) -> int | None:
    """The still marker that lies on the fitted hinge, if one does.

    A still marker (x, y, radius) lies on the hinge when the hinge is within
    :data:`HINGE_SIGMAS` standard errors of the fit plus the marker's own radius
    of its centre: the dot covers the point the link turns about.

    Args:
        fit: The moving marker's hinge.
        stills: (x, y, radius) [px] of the still candidates.

    Returns:
        The index of the nearest one that does, or None.
    """
    best: tuple[float, int] | None = None
    for k, (x, y, rad) in enumerate(stills):
        off = math.hypot(x - fit.centre[0], y - fit.centre[1])
        if off <= HINGE_SIGMAS * fit.sd_towards(x, y) + rad and (best is None or off < best[0]):
            best = (off, k)
    return None if best is None else best[1]


@dataclass(frozen=True)
class Swing:
    """How one track swings, roughly: enough to tell oscillators apart.

    Attributes:
        omega: Angular frequency of the strongest spectral peak [rad/s].
        amplitude_px: Half the robust range (2nd to 98th percentile) of the motion
            along its main axis [px].
        centre: Mean position (x, y) [px].
    """

    omega: float
    amplitude_px: float
    centre: tuple[float, float]


def principal_displacement(
    track: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """A track's displacement along its main direction, lost frames interpolated.

    Args:
        track: (N, 2) positions [px], NaN where lost.

    Returns:
        (displacement [px] from the first to the last located frame, mean position),
        or None with fewer than 16 located frames.
    """
    ok = np.asarray(np.isfinite(track).all(axis=1), dtype=bool)
    if ok.sum() < MIN_FRAMES:
        return None
    k = np.arange(track.shape[0])
    first, last = int(np.argmax(ok)), int(track.shape[0] - np.argmax(ok[::-1]))
    p = np.column_stack([np.interp(k, k[ok], track[ok, j]) for j in (0, 1)])[first:last]
    centre = p.mean(axis=0)
    q = p - centre
    _, _, vt = np.linalg.svd(q, full_matrices=False)
    return q @ vt[0], centre


def spectral_omega(x: NDArray[np.float64], fps: float) -> float:
    """The angular frequency [rad/s] of a signal's highest spectral peak (0 for none).

    Hann-windowed, zero-padded 8 times, the peak refined by a parabola through the
    log magnitudes of its bin and its neighbours.
    """
    n = x.size
    size = 8 * (1 << math.ceil(math.log2(n)))
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(n), size))
    spec[0] = 0.0
    i = int(np.argmax(spec))
    shift = 0.0
    if 0 < i < spec.size - 1:
        a, b, c = np.log(spec[i - 1 : i + 2] + 1e-300)
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den != 0 else 0.0
    return 2 * math.pi * (i + shift) * fps / size


def swing_of(track: NDArray[np.float64], fps: float) -> Swing | None:
    """The frequency and amplitude of a track, from its displacement's spectrum.

    Args:
        track: (N, 2) positions [px], NaN where lost.
        fps: Frame rate [1/s].

    Returns:
        The swing, or None with fewer than 16 located frames.
    """
    found = principal_displacement(track)
    if found is None:
        return None
    disp, centre = found
    lo, hi = np.percentile(disp, [2, 98])
    return Swing(
        omega=float(spectral_omega(disp, fps)),
        amplitude_px=float(hi - lo) / 2,
        centre=(float(centre[0]), float(centre[1])),
    )
