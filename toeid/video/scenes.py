"""Scenes unlike the sample clip: a seeded random matrix, and the scenes users filmed.

:func:`scene_matrix` draws clip settings for :func:`toeid.video.make_vibration_clip`
that cross every factor a camera set-up varies in: the link lighter, darker or the
same shade as the background; a fixed foot lighter or darker; dark, light or
coloured markers of 3 to 60 px radius; frames from 320×240 to 1920×1080; flat,
gradient, vignetted and textured backgrounds; static look-alikes; 30 to 240 fps
with and without a hold; MPEG-4 Part 2 and H.264 at CRF 18–28. Each factor's levels
are spread evenly over the matrix and shuffled, so every level is tried about
equally often. :data:`NAMED_SCENES` are the set-ups in which users first met a
failure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from toeid.video.style import MARKER_RGB, SceneStyle, luma

if TYPE_CHECKING:
    from toeid.video.synth import ClipTruth

__all__ = [
    "FACTORS",
    "NAMED_SCENES",
    "ClipOutcome",
    "MatrixClip",
    "right_markers",
    "run_clip",
    "scene_matrix",
]

SIZES = ((320, 240), (480, 360), (640, 480), (800, 600), (960, 540), (1280, 720), (1920, 1080))

#: Factor name → its levels.
FACTORS: dict[str, tuple[str, ...]] = {
    "link": ("lighter", "darker", "same"),
    "foot": ("lighter", "darker"),
    "marker": ("dark", "light", "color"),
    "radius": ("3-6", "6-15", "15-30", "30-60"),
    "size": tuple(f"{w}x{h}" for w, h in SIZES),
    "backdrop": ("flat", "gradient", "vignette", "textured"),
    "lookalikes": ("no", "yes"),
    "fps": ("30", "60", "120", "240"),
    "hold": ("no", "yes"),
    "codec": ("mp4v", "h264-crf18-22", "h264-crf23-28"),
}

_RADII = {"3-6": (3.0, 6.0), "6-15": (6.0, 15.0), "15-30": (15.0, 30.0), "30-60": (30.0, 60.0)}


@dataclass(frozen=True)
class MatrixClip:
    """One clip of the scene matrix.

    Attributes:
        name: A short label (``m017``).
        factors: Factor name → level, as in :data:`FACTORS` (``radius`` holds the
            band drawn; a frame too small for it gets the largest radius it holds,
            1/8 of its shorter side, and ``radius_px`` says which).
        kwargs: Keyword arguments for :func:`toeid.video.make_vibration_clip`.
    """

    name: str
    factors: dict[str, str]
    kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def fps(self) -> float:
        """Capture rate [1/s]."""
        return float(self.kwargs["fps"])


def _levels(n: int, levels: tuple[str, ...], rng: np.random.Generator) -> list[str]:
    reps = [levels[i % len(levels)] for i in range(n)]
    rng.shuffle(reps)
    return reps


def _grey(v: float) -> tuple[int, int, int]:
    g = int(np.clip(round(v), 0, 255))
    return (g, g, g)


def _style(f: dict[str, str], rng: np.random.Generator, seed: int) -> SceneStyle:
    """Shades that realise the factors, with the marker clearly off the link."""
    mk = f["marker"]
    if mk == "dark":
        link = rng.uniform(100, 225)
    elif mk == "light":
        link = rng.uniform(30, 150)
    else:
        link = rng.uniform(40, 215)
    gap = rng.uniform(40, 80)
    if f["link"] == "lighter":
        bg = link - gap if link - gap >= 15 else None
        if bg is None:
            link, bg = 15 + gap, 15.0
    elif f["link"] == "darker":
        bg = link + gap if link + gap <= 240 else None
        if bg is None:
            link, bg = 240 - gap, 240.0
    else:
        bg = link + rng.uniform(-6, 6)
    foot = bg + rng.uniform(30, 70) * (1 if f["foot"] == "lighter" else -1)
    if not 5 <= foot <= 250:  # no room on that side: as far as the range allows
        foot = 250.0 if f["foot"] == "lighter" else 5.0
    if mk == "dark":
        marker = _grey(max(5.0, link - rng.uniform(60, 110)))
    elif mk == "light":
        marker = _grey(min(250.0, link + rng.uniform(60, 110)))
    else:
        far = [n for n, rgb in MARKER_RGB.items() if abs(luma(rgb) - link) >= 45]
        name = str(rng.choice(far)) if far else "yellow" if link < 128 else "blue"
        marker = MARKER_RGB[name]
    return SceneStyle(
        background=_grey(bg),
        link=_grey(link),
        foot=_grey(foot),
        marker=marker,
        backdrop=f["backdrop"],
        lookalikes=f["lookalikes"] == "yes",
        texture_seed=seed,
    )


def scene_matrix(n: int, seed: int = 0, *, small: bool = False) -> list[MatrixClip]:
    """Draw ``n`` clips crossing every factor of :data:`FACTORS`.

    Clips are 1.5–3 s long (1.5 s at 1280×720 and above), released from 6–14° at
    ωn 35–65 rad/s (the paper's toe rings at 60 rad/s; at most 50 rad/s at 30 fps,
    3.8 frames a cycle) and ζ 0.01–0.05,
    with 1–3 grey levels of sensor noise and an exposure of up to 20 % of the frame
    interval.

    Args:
        n: Number of clips.
        seed: Seed of the draw; the same seed gives the same matrix.
        small: Frames of at most 480×360 and 0.8 s (a quick subset for tests); the
            ``size`` factor then crosses only those.

    Returns:
        The clips, named ``m000`` on.
    """
    rng = np.random.default_rng(seed)
    factors = dict(FACTORS)
    if small:
        factors["size"] = tuple(f"{w}x{h}" for w, h in SIZES if w <= 480)
    cols = {k: _levels(n, v, rng) for k, v in factors.items()}
    out = []
    for i in range(n):
        f = {k: cols[k][i] for k in FACTORS}
        w, h = (int(v) for v in f["size"].split("x"))
        lo, hi = _RADII[f["radius"]]
        rmax = min(hi, min(w, h) / 8.0)
        radius = math.exp(rng.uniform(math.log(min(lo, rmax)), math.log(rmax)))
        fps = float(f["fps"])
        duration = 1.5 if w >= 1280 else float(rng.uniform(1.5, 3.0))
        if small:
            duration = 0.8
        codec, crf = "h264", 18
        if f["codec"] == "mp4v":
            codec = "mp4v"
        elif f["codec"] == "h264-crf18-22":
            crf = int(rng.integers(18, 23))
        else:
            crf = int(rng.integers(23, 29))
        kwargs: dict[str, Any] = {
            "omega_n": float(rng.uniform(35.0, 50.0 if fps < 60 else 65.0)),
            "zeta": float(rng.uniform(0.01, 0.05)),
            "fps": fps,
            "duration": duration,
            "rest_angle_deg": float(rng.uniform(-5.0, 8.0)),
            "release_deg": float(rng.uniform(6.0, 14.0)),
            "hold_s": float(rng.uniform(0.2, 0.5)) if f["hold"] == "yes" else 0.0,
            "noise": float(rng.uniform(1.0, 3.0)),
            "blur": float(rng.uniform(0.0, 0.2)),
            "codec": codec,
            "crf": crf,
            "size": (w, h),
            "marker_radius": float(radius),
            "style": _style(f, rng, seed * 100_003 + i),
            "rng": int(rng.integers(2**31)),
            "supersample": 3 if radius > 8 else 5,
        }
        f["radius_px"] = f"{radius:.1f}"
        out.append(MatrixClip(f"m{i:03d}", f, kwargs))
    return out


def _lab(**kw: Any) -> dict[str, Any]:
    """The common lab shot: dark 18-px markers on a mid-grey link, lighter background."""
    base: dict[str, Any] = {
        "size": (640, 480),
        "fps": 240.0,
        "duration": 2.0,
        "hold_s": 0.3,
        "marker_radius": 9.0,
        "noise": 2.0,
        "style": SceneStyle(
            background=(190, 190, 190), link=(125, 125, 125), foot=(80, 80, 80), marker=(20, 20, 20)
        ),
        "rng": 8,
    }
    base.update(kw)
    return base


#: Scene name → settings for :func:`toeid.video.make_vibration_clip`.
NAMED_SCENES: dict[str, dict[str, Any]] = {
    "lab-240fps": _lab(),
    "lab-30fps-webcam": _lab(fps=30.0, duration=3.0, crf=23, blur=0.3),
    "lab-800x600-hold": _lab(size=(800, 600), hold_s=1.0, duration=2.5),
    "lab-36hz-toe": _lab(omega_n=2 * math.pi * 36.0, zeta=0.01, duration=1.5, release_deg=6.0),
    "lab-20s": _lab(duration=20.0, zeta=0.004),
    "red-stickers-textured": {
        "size": (960, 540),
        "fps": 60.0,
        "duration": 3.0,
        "hold_s": 0.3,
        "marker_radius": 10.0,
        "noise": 2.0,
        "crf": 23,
        "style": SceneStyle(
            background=(120, 110, 100),
            link=(200, 200, 200),
            foot=(70, 70, 70),
            marker=MARKER_RGB["red"],
            backdrop="textured",
            lookalikes=True,
            texture_seed=5,
        ),
        "rng": 5,
    },
    "two-tone-ball-shadow": {
        "size": (640, 360),
        "fps": 60.0,
        "omega_n": 2 * math.pi * 1.2,  # a ball on a string swings slowly
        "zeta": 0.01,
        "duration": 8.0,
        "hold_s": 0.3,
        "marker_radius": 18.0,
        "release_deg": 12.0,
        "noise": 2.0,
        "crf": 23,
        "style": SceneStyle(
            background=(215, 215, 215),
            link=(205, 205, 205),
            foot=(170, 170, 170),
            marker=MARKER_RGB["blue"],
            marker_alt=MARKER_RGB["orange"],
            markers=1,
            highlight=True,
            shadow=0.45,
        ),
        "supersample": 4,
        "rng": 6,
    },
}


@dataclass(frozen=True)
class ClipOutcome:
    """What auto mode made of one generated clip.

    Attributes:
        name: The clip's name.
        status: ``ok`` (right markers), ``error`` (a clear ToeidError), ``wrong``
            (markers other than the true ones, without an error) or ``crash`` (any
            other exception).
        message: The error's message, if any.
        marker_err_px: Largest median distance of a chosen marker from its true
            centroid [px].
        omega_n_err: Relative error of the identified ωn, if identified.
        zeta_err: Relative error of the identified ζ, if identified.
        seconds: Time to track and identify [s].
    """

    name: str
    status: str
    message: str = ""
    marker_err_px: float = math.nan
    omega_n_err: float = math.nan
    zeta_err: float = math.nan
    seconds: float = 0.0


def right_markers(positions: np.ndarray, true: np.ndarray) -> float:
    """Largest median distance [px] of tracked markers from the true ones, in order.

    Args:
        positions: (N, M, 2) tracked marker positions [px].
        true: (N, M', 2) true positions in the same frames [px].

    Returns:
        The distance, or infinity when M ≠ M'.
    """
    if positions.shape[1] != true.shape[1]:
        return math.inf
    return max(
        float(np.nanmedian(np.hypot(*(positions[:, k] - true[:, k]).T)))
        for k in range(true.shape[1])
    )


def run_clip(path: Any, truth: ClipTruth, name: str, *, inertia: float = 1.906e-4) -> ClipOutcome:
    """Track a generated clip in auto mode, identify it, and compare with its truth.

    Args:
        path: The clip.
        truth: What :func:`toeid.video.make_vibration_clip` returned for it.
        name: Label for the outcome.
        inertia: J [kg·m²] handed to the identification.

    Returns:
        The outcome; the right markers are those within max(2 px, r/2) of the truth
        (median over the frames).
    """
    import time

    from toeid.errors import ToeidError
    from toeid.vibration import identify_track
    from toeid.video.track import track_video

    t0 = time.perf_counter()
    markers = truth.markers
    try:
        track = track_video(path, markers=markers)
    except ToeidError as err:
        return ClipOutcome(name, "error", str(err), seconds=time.perf_counter() - t0)
    except Exception as err:  # a crash is what this looks for
        return ClipOutcome(name, "crash", repr(err), seconds=time.perf_counter() - t0)
    err_px = right_markers(track.positions, truth.positions_px[track.frame_index])
    if not err_px <= max(2.0, 0.5 * truth.marker_radius_px):
        return ClipOutcome(name, "wrong", "", err_px, seconds=time.perf_counter() - t0)
    try:
        ident = identify_track(track, inertia=inertia)
    except ToeidError as err:
        return ClipOutcome(name, "ok", f"fit: {err}", err_px, seconds=time.perf_counter() - t0)
    except Exception as err:  # likewise
        return ClipOutcome(name, "crash", repr(err), err_px, seconds=time.perf_counter() - t0)
    return ClipOutcome(
        name,
        "ok",
        "",
        err_px,
        ident.omega_n / truth.omega_n - 1.0,
        ident.zeta / truth.zeta - 1.0,
        time.perf_counter() - t0,
    )
