"""Synthetic clips of hanging pendula with a still dot at each pivot, for tests.

A phone filming clock pendula side by side sees, for each, a coloured dot on the
fixed suspension (it never moves) and one on the bob, joined by a thin rod. Each
pendulum is held deflected, released at its ``hold_s`` and rings down as a viscously
damped oscillator about the vertical (:func:`toeid.video.synth.free_decay_angle`).
Dots are rendered by supersampling, the rod with a one-pixel edge ramp; the clip is
coded with libx264 as a phone writes it.

Image coordinates: pixel centres at integer (x, y), x to the right, y down. A
pendulum's angle φ is counter-clockwise as seen from the downward vertical, so the
bob sits at pivot + length·(sin φ, cos φ) and the line pivot → bob has the
image angle φ − π/2.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError
from toeid.io.h264 import ClipWriter
from toeid.video.scene import disk_coverage
from toeid.video.style import MARKER_RGB
from toeid.video.synth import free_decay_angle

__all__ = ["Pendulum", "make_pendulum_clip"]

_CLOCK = 90000  # time stamp ticks per second


@dataclass(frozen=True)
class Pendulum:
    """One pendulum of a generated clip.

    Attributes:
        pivot: Suspension point (x, y) [px].
        length: Pivot to bob-dot distance [px].
        omega_n: Natural frequency ωn [rad/s].
        zeta: Damping ratio ζ.
        release_deg: Deflection held before release [deg].
        hold_s: Release time [s].
        dot_offset: Where the still dot sits from the pivot (dx, dy) [px]: (0, 0) on it.
    """

    pivot: tuple[float, float]
    length: float
    omega_n: float
    zeta: float = 0.01
    release_deg: float = 12.0
    hold_s: float = 0.4
    dot_offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        """Check the values."""
        if not (self.length > 0 and self.omega_n > 0 and 0 <= self.zeta < 1):
            raise ParameterError(
                "a pendulum needs length > 0 px, omega_n > 0 rad/s and 0 <= zeta < 1; got "
                f"{self.length}, {self.omega_n}, {self.zeta}"
            )

    def angle(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """φ(t) from the downward vertical [rad] at times ``t`` [s]."""
        return free_decay_angle(
            t,
            omega_n=self.omega_n,
            zeta=self.zeta,
            rest_angle=0.0,
            release_angle=math.radians(self.release_deg),
            hold_s=self.hold_s,
        )

    def bob(self, phi: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Bob-dot position (x, y) [px] at angles ``phi`` [rad]."""
        return (
            self.pivot[0] + self.length * np.sin(phi),
            self.pivot[1] + self.length * np.cos(phi),
        )


def _rod(
    img: NDArray[np.float32],
    a: tuple[float, float],
    b: tuple[float, float],
    width: float,
    rgb: NDArray[np.float32],
) -> None:
    """Draw a straight rod from a to b [px] of ``width`` [px] into ``img`` in place."""
    h, w = img.shape[:2]
    x0 = max(0, math.floor(min(a[0], b[0]) - width - 2))
    x1 = min(w, math.ceil(max(a[0], b[0]) + width + 3))
    y0 = max(0, math.floor(min(a[1], b[1]) - width - 2))
    y1 = min(h, math.ceil(max(a[1], b[1]) + width + 3))
    ys, xs = np.mgrid[y0:y1, x0:x1].astype(np.float64)
    dx, dy = b[0] - a[0], b[1] - a[1]
    n2 = dx * dx + dy * dy
    s = np.clip(((xs - a[0]) * dx + (ys - a[1]) * dy) / n2, 0.0, 1.0)
    d = np.hypot(xs - (a[0] + s * dx), ys - (a[1] + s * dy))
    cov = np.clip(width / 2 - d + 0.5, 0.0, 1.0).astype(np.float32)[..., None]
    img[y0:y1, x0:x1] = img[y0:y1, x0:x1] * (1 - cov) + rgb * cov


def _dot(
    img: NDArray[np.float32], x: float, y: float, r: float, rgb: NDArray[np.float32], ss: int
) -> None:
    """Draw a round dot of radius ``r`` [px] centred at (x, y) into ``img`` in place."""
    h, w = img.shape[:2]
    x0, y0 = max(0, math.floor(x - r - 2)), max(0, math.floor(y - r - 2))
    x1, y1 = min(w, math.ceil(x + r + 3)), min(h, math.ceil(y + r + 3))
    cov = disk_coverage(np.array([x]), np.array([y]), r, x0, y0, x1 - x0, y1 - y0, ss)
    img[y0:y1, x0:x1] = img[y0:y1, x0:x1] * (1 - cov[..., None]) + rgb * cov[..., None]


def make_pendulum_clip(
    path: str | os.PathLike[str],
    pendula: tuple[Pendulum, ...],
    *,
    fps: float = 29.97,
    duration: float = 5.0,
    size: tuple[int, int] = (320, 240),
    dot_radius: float = 5.0,
    color: str = "green",
    noise: float = 1.5,
    crf: int = 23,
    rng: np.random.Generator | int | None = None,
    supersample: int = 6,
) -> dict[str, Any]:
    """Render and encode a clip of pendula, each with a still dot at its pivot; return the truth.

    Args:
        path: Output video (.mp4 or .mov).
        pendula: The pendula in view.
        fps: Capture (and playback) rate [1/s].
        duration: Clip length [s].
        size: (width, height) [px], both even.
        dot_radius: Radius of every dot [px].
        color: Dot colour, a name of :data:`toeid.video.style.MARKER_RGB`.
        noise: Sensor noise standard deviation [grey levels].
        crf: x264 constant rate factor (23: a phone's mild compression).
        rng: Seed or generator of the noise.
        supersample: Dot supersampling per axis.

    Returns:
        Ground truth: ``fps``, ``size``, ``dot_radius_px``, ``t`` (N,) frame times [s],
        and ``pendula``: per pendulum ``omega_n``, ``zeta``, ``pivot_px``,
        ``length_px``, ``dot_px`` (the still dot), ``angle_rad`` (N,) from the
        vertical and ``bob_px`` (N, 2).

    Raises:
        ParameterError: A value out of range.
    """
    w, h = size
    if w % 2 or h % 2:
        raise ParameterError(f"size must be even for yuv420p, got {w}x{h}")
    if not (fps > 0 and duration > 0 and pendula):
        raise ParameterError(
            f"need fps > 0, duration > 0 and at least one pendulum; got {fps}, {duration}, "
            f"{len(pendula)}"
        )
    if color not in MARKER_RGB:
        raise ParameterError(f"unknown colour {color!r}; use one of {', '.join(MARKER_RGB)}")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    dot_rgb = np.array(MARKER_RGB[color], np.float32)
    rod_rgb = np.array((185.0, 170.0, 130.0), np.float32)  # brass, a little darker than the wall
    base = np.empty((h, w, 3), np.float32)
    base[:] = np.array((205.0, 195.0, 175.0), np.float32)  # a beige wall
    base *= (0.85 + 0.15 * np.arange(w, dtype=np.float32) / w)[None, :, None]
    t = np.arange(round(duration * fps)) / fps
    angles = [p.angle(t) for p in pendula]

    out = Path(path)
    options = {"crf": str(crf), "preset": "veryfast", "bf": "2", "g": str(round(fps))}
    with ClipWriter(out, rate=fps, size=size, options=options, clock=_CLOCK) as writer:
        for k, tk in enumerate(t):
            img = base.copy()
            for p, phi in zip(pendula, angles, strict=True):
                bx, by = p.bob(phi[k : k + 1])
                _rod(img, p.pivot, (float(bx[0]), float(by[0])), 2.0, rod_rgb)
                _dot(img, float(bx[0]), float(by[0]), dot_radius, dot_rgb, supersample)
                dx, dy = p.dot_offset
                _dot(img, p.pivot[0] + dx, p.pivot[1] + dy, dot_radius, dot_rgb, supersample)
            if noise > 0:
                img += gen.normal(0.0, noise, img.shape).astype(np.float32)
            writer.write(np.clip(np.rint(img), 0, 255).astype(np.uint8), pts=round(tk * _CLOCK))
    return {
        "path": str(out),
        "fps": float(fps),
        "size": (int(w), int(h)),
        "dot_radius_px": float(dot_radius),
        "t": t,
        "pendula": [
            {
                "omega_n": p.omega_n,
                "zeta": p.zeta,
                "pivot_px": p.pivot,
                "length_px": p.length,
                "dot_px": (p.pivot[0] + p.dot_offset[0], p.pivot[1] + p.dot_offset[1]),
                "angle_rad": phi,
                "bob_px": np.stack(p.bob(phi), axis=1),
            }
            for p, phi in zip(pendula, angles, strict=True)
        ],
    }
