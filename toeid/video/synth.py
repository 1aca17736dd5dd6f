"""Synthetic free-vibration clips with known answers, for tests, samples and benchmarks.

A toe link hinged on a fixed foot is held deflected, released at ``hold_s`` and
rings down as a viscously damped oscillator about a nonzero rest angle. Two round
markers on the link are rendered by supersampling (exact pixel coverage to 1/ss²),
so centroids can be checked to a few hundredths of a pixel; motion blur is the
average over sub-exposures. Clips are encoded with PyAV (libx264 as phones write
it, or with lossless luma), with optional variable frame rate, repeated (duplicated)
and missing (dropped) frames, slow-motion playback rates and occlusions. Time
stamps are written on a 1/90000 s clock (1/60000 s for MPEG-4 Part 2).

Image coordinates: pixel centres at integer (x, y), x to the right, y down. The
ground-truth angle is counter-clockwise as seen, of the line from marker 1 (near
the hinge) to marker 2 (near the tip).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError
from toeid.io.h264 import ClipWriter
from toeid.vibration.relations import damped_omega
from toeid.video.scene import Scene
from toeid.video.style import SceneStyle, preset_style

__all__ = ["ClipTruth", "free_decay_angle", "make_vibration_clip"]

_CODECS = ("h264", "h264-lossless", "mp4v")


def free_decay_angle(
    t: NDArray[np.float64],
    *,
    omega_n: float,
    zeta: float,
    rest_angle: float,
    release_angle: float,
    hold_s: float,
) -> NDArray[np.float64]:
    """Angle of a viscously damped link held still and released from rest.

    θ(t) = θ_eq + θ0 for t < t_r, and for τ = t − t_r ≥ 0
    θ = θ_eq + θ0·e^(−ζωn τ)·(cos ωd τ + ζ/√(1−ζ²)·sin ωd τ), ωd = ωn√(1−ζ²)
    (zero velocity at release).

    Args:
        t: (N,) times [s].
        omega_n: Natural frequency ωn [rad/s].
        zeta: Damping ratio ζ, 0 ≤ ζ < 1.
        rest_angle: Equilibrium angle θ_eq [rad].
        release_angle: Initial deflection θ0 from equilibrium [rad].
        hold_s: Release time t_r [s].

    Returns:
        (N,) angle [rad].
    """
    wd = damped_omega(omega_n, zeta)
    tau = np.maximum(np.asarray(t, dtype=np.float64) - hold_s, 0.0)
    decay = np.exp(-zeta * omega_n * tau) * (
        np.cos(wd * tau) + zeta / math.sqrt(1.0 - zeta * zeta) * np.sin(wd * tau)
    )
    out: NDArray[np.float64] = rest_angle + release_angle * decay
    return out


@dataclass(frozen=True, eq=False)
class ClipTruth:
    """The ground truth of a clip :func:`make_vibration_clip` rendered.

    Times are capture times [s] from the first written frame; per-frame arrays have one
    row per frame in the file (N rows), dropped captures left out.

    Attributes:
        path: The clip.
        omega_n: Natural frequency ωn [rad/s].
        zeta: Damping ratio ζ.
        omega_d: Damped frequency ωd = ωn·√(1 − ζ²) [rad/s].
        fps: Capture rate [1/s].
        stored_fps: Playback rate written in the file [1/s] (``fps`` unless slow motion).
        duration: Clip length asked for [s].
        rest_angle_deg: Equilibrium angle of the marker line [deg].
        rest_angle_rad: The same [rad].
        release_deg: Deflection held before release [deg].
        release_angle_rad: The same [rad].
        hold_s: Release time in capture time [s].
        release_time: Release time from the first written frame [s].
        noise: Sensor noise standard deviation [grey levels].
        blur: Exposure as a fraction of the frame interval.
        blur_px: Largest blur length of marker 2 over the clip [px].
        polarity: ``dark``, ``light`` or ``color``.
        color: Sticker colour for ``polarity="color"``, else ``None``.
        style: How the scene looks.
        markers: Markers drawn on the link (2, or 1 for a one-marker style).
        codec: ``h264``, ``h264-lossless`` or ``mp4v``.
        size: (width, height) [px].
        marker_radius_px: Marker radius [px].
        pivot_px: The hinge (x, y) [px].
        marker_distance_px: Distances of marker 1 and marker 2 from the hinge [px].
        n_frames: Frames in the file (N).
        frame_index: (N,) capture index of each file frame.
        t: (N,) capture time of each file frame [s].
        t_true: (N,) capture time of the image each file frame shows [s] (a repeated
            frame shows the previous capture).
        angle_rad: (N,) true angle of the image each frame shows [rad].
        positions_px: (N, M, 2) blurred-marker centroids [px] (M = ``markers``; a
            one-marker style's marker is the one near the tip).
        duplicated_frames: File-order indices of frames that repeat the previous image.
        dropped_frames: Captures never written.
        occlusions: (marker 0|1, first, last) file-order frame ranges where a marker is
            hidden.
        distractors: (x, y, kind) of the static look-alikes drawn.
    """

    path: str
    omega_n: float
    zeta: float
    omega_d: float
    fps: float
    stored_fps: float
    duration: float
    rest_angle_deg: float
    rest_angle_rad: float
    release_deg: float
    release_angle_rad: float
    hold_s: float
    release_time: float
    noise: float
    blur: float
    blur_px: float
    polarity: str
    color: str | None
    style: SceneStyle
    markers: int
    codec: str
    size: tuple[int, int]
    marker_radius_px: float
    pivot_px: tuple[float, float]
    marker_distance_px: tuple[float, float]
    n_frames: int
    frame_index: NDArray[np.int64]
    t: NDArray[np.float64]
    t_true: NDArray[np.float64]
    angle_rad: NDArray[np.float64]
    positions_px: NDArray[np.float64]
    duplicated_frames: tuple[int, ...]
    dropped_frames: int
    occlusions: tuple[tuple[int, int, int], ...]
    distractors: tuple[tuple[float, float, str], ...]


def _clock(codec: str) -> int:
    """Time stamp ticks per second (MPEG-4 Part 2 allows at most 65535)."""
    return 60000 if codec == "mp4v" else 90000


def _writer(path: Path, codec: str, size: tuple[int, int], rate: float, crf: int) -> ClipWriter:
    mp4v = codec == "mp4v"
    if mp4v:
        # MPEG-4 Part 2 as OpenCV's VideoWriter('mp4v') writes it: fixed quantiser 3.
        options = {"g": str(int(rate))}
    elif codec == "h264-lossless":
        options = {"qp": "0", "preset": "ultrafast"}
    else:
        # Phone-like: High profile, B-frames, CRF rate control, 1 s GOP.
        options = {"crf": str(crf), "preset": "veryfast", "bf": "2", "g": str(int(rate))}
    return ClipWriter(
        path,
        rate=rate,
        size=size,
        options=options,
        codec="mpeg4" if mp4v else "libx264",
        clock=_clock(codec),
        qscale=3 if mp4v else None,
    )


def make_vibration_clip(
    path: str | os.PathLike[str],
    *,
    omega_n: float = 60.3324,
    zeta: float = 0.0181,
    fps: float = 240.0,
    duration: float = 2.0,
    rest_angle_deg: float = 4.0,
    release_deg: float = 10.0,
    hold_s: float = 0.25,
    noise: float = 0.0,
    blur: float = 0.0,
    polarity: str = "dark",
    codec: str = "h264",
    distractors: bool = False,
    rng: np.random.Generator | int | None = None,
    size: tuple[int, int] = (320, 240),
    marker_radius: float | None = None,
    color: str = "red",
    vfr: float = 0.0,
    stored_fps: float | None = None,
    duplicates: tuple[int, ...] = (),
    dropped: tuple[int, ...] = (),
    occlusions: tuple[tuple[int, int, int], ...] = (),
    crf: int = 18,
    supersample: int = 6,
    style: SceneStyle | None = None,
) -> ClipTruth:
    """Render and encode a free-vibration clip; return its ground truth.

    Args:
        path: Output video (.mp4 or .mov).
        omega_n: Natural frequency ωn [rad/s].
        zeta: Damping ratio ζ.
        fps: Capture rate [1/s] (30, 60, 120, 240 ...).
        duration: Clip length [s].
        rest_angle_deg: Equilibrium angle of the marker line [deg].
        release_deg: Deflection held before release [deg].
        hold_s: Time the link is held before release [s].
        noise: Sensor noise standard deviation [grey levels, 0..255].
        blur: Exposure time as a fraction of the frame interval (0 = instantaneous).
        polarity: ``dark`` dots on a light link, ``light`` dots on a dark link, or
            ``color`` stickers (see ``color``).
        codec: ``h264`` (yuv420p, CRF, B-frames, as phones write it),
            ``h264-lossless`` (qp 0: lossless luma, chroma still 4:2:0), or ``mp4v``
            (MPEG-4 Part 2, fixed quantiser, as OpenCV writes it).
        distractors: Add static look-alikes: screw heads and a sticker on the foot,
            a rectangular label, a round blob on the background.
        rng: Seed or generator for noise and timing jitter.
        size: (width, height) [px].
        marker_radius: Marker radius [px]; default 1/40 of the shorter side, ≥ 3.
        color: Sticker colour for ``polarity="color"``.
        vfr: Relative jitter of frame intervals (0.2 → each interval 0.8–1.2 × 1/fps).
        stored_fps: Playback rate written in the file (slow motion), default ``fps``.
        duplicates: Frame indices (in file order) that repeat the previous image.
        dropped: Capture indices that are never written (missing frames).
        occlusions: (marker 0|1, first, last) file-order frame ranges where a marker
            is hidden.
        crf: x264 constant rate factor for ``h264``.
        supersample: Marker supersampling per axis.
        style: How the scene looks (shades, backdrop, look-alikes, one marker, a
            two-tone marker, a shadow); when given, ``polarity``, ``color`` and
            ``distractors`` are not used.

    Returns:
        The clip's ground truth: its parameters, and per file frame the true times,
        angle and marker centroids.

    Raises:
        ParameterError: A value out of range.
    """
    if not (omega_n > 0 and 0 <= zeta < 1 and fps > 0 and duration > 0):
        raise ParameterError(
            f"need omega_n > 0, 0 <= zeta < 1, fps > 0, duration > 0; got "
            f"{omega_n}, {zeta}, {fps}, {duration}"
        )
    if codec not in _CODECS:
        raise ParameterError(f"codec must be one of {', '.join(_CODECS)}, got {codec!r}")
    if not 0 <= blur <= 1:
        raise ParameterError(f"blur is the exposure fraction of a frame interval, 0..1; got {blur}")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    w, h = size
    if w % 2 or h % 2:
        raise ParameterError(f"size must be even for yuv420p, got {w}x{h}")
    radius = float(marker_radius) if marker_radius is not None else max(3.0, min(w, h) / 40.0)
    rest, theta0 = math.radians(rest_angle_deg), math.radians(release_deg)
    if style is None:
        style = preset_style(polarity, color, distractors)
    scene = Scene(size, style, radius, shadow_angle=rest - 0.5 * theta0)

    n_cap = round(duration * fps)
    steps = np.full(n_cap, 1.0 / fps)
    if vfr > 0:
        steps *= gen.uniform(1 - vfr, 1 + vfr, n_cap)
    t_cap = np.concatenate([[0.0], np.cumsum(steps[:-1])])
    drop = set(dropped)
    keep = np.array([i for i in range(n_cap) if i not in drop], dtype=np.int64)
    t_file = t_cap[keep] - t_cap[keep[0]]
    rate_file = stored_fps if stored_fps is not None else fps
    pts_scale = fps / rate_file  # playback time = capture time × fps / stored_fps

    def angle(tt: NDArray[np.float64]) -> NDArray[np.float64]:
        return free_decay_angle(
            tt, omega_n=omega_n, zeta=zeta, rest_angle=rest, release_angle=theta0, hold_s=hold_s
        )

    exposure = blur / fps
    peak_rate = theta0 * omega_n  # largest angular speed [rad/s]
    n_sub = (
        1
        if exposure == 0
        else int(np.clip(math.ceil(peak_rate * exposure * scene.dist[1] / 0.4) + 1, 2, 48))
    )
    sub = (np.arange(n_sub) + 0.5) / n_sub - 0.5 if n_sub > 1 else np.zeros(1)

    lit = scene.static_frame()
    # Noise as small integers, and the lit static scene with each noise frame: only
    # the link's box is redrawn per frame.
    bank = (
        [
            np.rint(gen.normal(0.0, noise, (h, w, 3))).clip(-127, 127).astype(np.int8)
            for _ in range(12)
        ]
        if noise > 0
        else []
    )
    stills = (
        [np.clip(np.rint(lit + b), 0, 255).astype(np.uint8) for b in bank]
        if bank
        else [np.clip(np.rint(lit), 0, 255).astype(np.uint8)]
    )
    out = Path(path)
    ids = scene.marker_ids
    positions = np.zeros((keep.size, len(ids), 2))
    dup = set(duplicates)
    hidden_at: dict[int, set[int]] = {}
    for k, a, b in occlusions:
        for i in range(a, b + 1):
            hidden_at.setdefault(i, set()).add(k)
    last_img: NDArray[np.uint8] | None = None
    last_pos = np.zeros((len(ids), 2))
    shown = t_cap[keep].copy()  # capture time of the image each file frame shows
    blur_px = 0.0
    prev_bank = -1
    with _writer(out, codec, size, rate_file, crf) as writer:
        for j, tc in enumerate(t_cap[keep]):
            if j in dup and last_img is not None:
                img8, pos = last_img, last_pos
                shown[j] = shown[j - 1]
            else:
                thetas = angle(tc + sub * exposure)
                (x0, y0, x1, y1), region = scene.render_box(
                    thetas, hidden_at.get(j, set()), supersample
                )
                b = 0
                if bank:
                    b = int(gen.integers(len(bank) - 1))
                    b = b + 1 if b >= prev_bank else b
                    prev_bank = b
                    region += bank[b][y0:y1, x0:x1]
                img8 = stills[b].copy()
                img8[y0:y1, x0:x1] = np.clip(np.rint(region), 0, 255).astype(np.uint8)
                pos = np.array([np.mean(scene.marker_xy(thetas, k), axis=1) for k in ids])
                mx, my = scene.marker_xy(thetas, 1)
                blur_px = max(
                    blur_px,
                    float(math.hypot(mx[-1] - mx[0], my[-1] - my[0])) * n_sub / max(n_sub - 1, 1)
                    if n_sub > 1
                    else 0.0,
                )
            positions[j] = pos
            last_img, last_pos = img8, pos
            writer.write(img8, pts=round((tc - t_cap[keep[0]]) * pts_scale / writer.time_base))

    # Repeated frames show the previous capture: their true time is the earlier one.
    t_truth = shown - t_cap[keep[0]]
    return ClipTruth(
        path=str(out),
        omega_n=float(omega_n),
        zeta=float(zeta),
        omega_d=float(damped_omega(omega_n, zeta)),
        fps=float(fps),
        stored_fps=float(rate_file),
        duration=float(duration),
        rest_angle_deg=float(rest_angle_deg),
        rest_angle_rad=rest,
        release_deg=float(release_deg),
        release_angle_rad=theta0,
        hold_s=float(hold_s),
        release_time=float(hold_s - t_cap[keep[0]]),
        noise=float(noise),
        blur=float(blur),
        blur_px=float(blur_px),
        polarity=polarity,
        color=color if polarity == "color" else None,
        style=style,
        markers=len(ids),
        codec=codec,
        size=(int(w), int(h)),
        marker_radius_px=radius,
        pivot_px=(float(scene.pivot[0]), float(scene.pivot[1])),
        marker_distance_px=(float(scene.dist[0]), float(scene.dist[1])),
        n_frames=int(keep.size),
        frame_index=keep,
        t=t_file,
        t_true=t_truth,
        angle_rad=angle(shown),
        positions_px=positions,
        duplicated_frames=tuple(sorted(j for j in dup if j > 0)),
        dropped_frames=len(drop),
        occlusions=tuple(occlusions),
        distractors=tuple(scene.distractors),
    )
