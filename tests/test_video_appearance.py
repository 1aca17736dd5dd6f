"""Following a marker by its appearance: a two-tone glittery ball on a string.

The scene is what a phone filmed (550×310, 60 fps, 30 s): one ball on a string,
its lower half blue, its upper half glittery (multicoloured flakes that flash as it
swings), a specular glint that moves across it, a soft shadow that follows it on a
beige textured wall, coded with H.264 at a low bitrate. To a threshold the ball is
several blobs that change from frame to frame; to a template it is one object.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from toeid.io.h264 import ClipWriter
from toeid.params import read_toe_file
from toeid.video.synth import free_decay_angle
from toeid_cli.main import app

J = 1.906e-4
runner = CliRunner()

#: The ball's swing: ~0.62 Hz, lightly damped, as the phone clip's.
OMEGA_N = 3.9238
ZETA = 0.004


def _wall(w: int, h: int, rng: np.random.Generator) -> np.ndarray:
    """A beige wall: a lighting gradient, a soft mottle and a fine grain, (H, W, 3) RGB."""
    import cv2

    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    light = 0.88 + 0.16 * (1 - xs / w) * (1 - 0.4 * ys / h)
    coarse = cv2.resize(
        rng.normal(0, 1, (h // 12 + 2, w // 12 + 2)).astype(np.float32),
        (12 * (w // 12 + 2), 12 * (h // 12 + 2)),
        interpolation=cv2.INTER_CUBIC,
    )[:h, :w]
    fine = cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), 0.8)
    beige = np.array([214.0, 197.0, 166.0], np.float32)
    wall = beige * light[..., None] + (5.0 * coarse + 6.0 * fine)[..., None]
    return wall.astype(np.float32)


class _Ball:
    """The ball's look in its own frame: halves, flakes, shading, glint and shadow."""

    def __init__(self, radius: float, rng: np.random.Generator) -> None:
        self.r = radius
        n = 24
        self.cell = 2.0 * radius / n  # flakes of ~1.2 px
        hue = rng.uniform(0, 1, (n, n))
        # Saturated flakes of every hue, some white.
        rgb = np.stack(
            [np.clip(np.abs(((hue * 6 + k) % 6) - 3) - 1, 0, 1) for k in (0, 4, 2)], axis=-1
        )
        white = rng.uniform(0, 1, (n, n)) < 0.2
        rgb[white] = 1.0
        self.flake_rgb = (60 + 190 * rgb).astype(np.float32)
        self.flake_phase = rng.uniform(0, 2 * math.pi, (n, n)).astype(np.float32)
        self.blue = np.array([35.0, 70.0, 215.0], np.float32)
        self.light = np.array([-0.45, -0.55, 0.70], np.float32)
        self.light /= np.linalg.norm(self.light)

    def paint(
        self, dx: np.ndarray, dy: np.ndarray, theta: float, spin: float, lamp_dx: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Colour and coverage at offsets (dx, dy) [px] from the centre.

        The ball is tilted by ``theta`` [rad] with its string and turned about the
        string by ``spin`` [rad]; ``lamp_dx`` is its offset from under the lamp
        (−1..1).
        """
        r = self.r
        d2 = (dx * dx + dy * dy) / (r * r)
        inside = d2 <= 1.0
        nz = np.sqrt(np.clip(1.0 - d2, 0.0, 1.0))
        nx, ny = dx / r, dy / r
        shade = 0.15 + 0.85 * np.clip(
            nx * self.light[0] + ny * self.light[1] + nz * self.light[2], 0, 1
        )
        # Along the string (away from the pivot) and across it, in the ball's frame.
        c, s = math.cos(theta), math.sin(theta)
        u = dx * s + dy * c
        v = dx * c - dy * s
        n = self.flake_rgb.shape[0]
        iu = np.clip(((u + r) / self.cell).astype(int), 0, n - 1)
        # Turning about the string moves the flakes across the face (wrapped round).
        lon = np.arcsin(np.clip(v / np.sqrt(np.maximum(r * r - u * u, 1e-6)), -1, 1)) + spin
        iv = ((lon / math.pi + 0.5) * n).astype(int) % n
        flash = np.cos(self.flake_phase[iu, iv] + 45.0 * theta + 7.0 * spin) ** 8
        glitter = self.flake_rgb[iu, iv] * (0.35 + 0.9 * flash)[..., None]
        col = np.where((u > 0)[..., None], self.blue * shade[..., None], glitter * shade[..., None])
        # The lamp's glint: where the sphere's normal halves lamp and camera; it
        # slides across the ball as the ball swings under the lamp.
        gx, gy = -0.6 * r * np.clip(lamp_dx, -1, 1) - 0.1 * r, -0.35 * r
        glint = 255.0 * np.exp(-((dx - gx) ** 2 + (dy - gy) ** 2) / (2 * (0.16 * r) ** 2))
        # A window's broad reflection low on the other side.
        wx, wy = 0.45 * r - 0.3 * r * np.clip(lamp_dx, -1, 1), 0.45 * r
        glint += 120.0 * np.exp(-((dx - wx) ** 2 + (dy - wy) ** 2) / (2 * (0.25 * r) ** 2))
        col = col + glint[..., None]
        return col.astype(np.float32), inside.astype(np.float32)


def make_glitter_ball_clip(
    path: str | os.PathLike[str],
    *,
    duration: float = 30.0,
    fps: float = 60.0,
    size: tuple[int, int] = (550, 310),
    radius: float = 22.0,
    release_deg: float = 14.0,
    bitrate: int = 300_000,
    shadow_offset: tuple[float, float] = (34.0, 21.0),
    rng: int = 4,
) -> dict[str, Any]:
    """Render and encode the glittery two-tone ball on a string; return its truth.

    Args:
        path: Output clip (.mp4).
        duration: Clip length [s].
        fps: Frame rate [1/s].
        size: (width, height) [px].
        radius: Ball radius [px].
        release_deg: Swing at the release [deg].
        bitrate: H.264 bitrate [bit/s].
        shadow_offset: Where the shadow falls from the ball at rest (x, y) [px].
        rng: Seed of the wall, the flakes and the sensor noise.

    Returns:
        ``omega_n``, ``zeta``, ``period`` [s], ``t`` [s] and ``positions_px`` (N, 2).
    """

    gen = np.random.default_rng(rng)
    w, h = size
    wall = _wall(w, h, gen)
    ball = _Ball(radius, gen)
    pivot = (0.5 * w, -0.45 * h)
    length = 0.58 * h - pivot[1]
    shadow_off = shadow_offset
    rest = (pivot[0], pivot[1] + length)
    # The lamp is near: the shadow swings further than the ball, its edge soft.
    shadow_r, shadow_soft, shadow_depth, shadow_gain = radius * 1.15, 8.0, 0.3, 1.3
    lamp_x = 0.5 * w
    bank = [gen.normal(0.0, 2.0, (h, w, 3)).astype(np.float32) for _ in range(8)]
    n = round(duration * fps)
    t = np.arange(n) / fps
    hold = 0.3
    exposure = 0.8 / fps
    sub = (np.arange(3) + 0.5) / 3 - 0.5

    def theta(tt: np.ndarray) -> np.ndarray:
        return free_decay_angle(
            tt,
            omega_n=OMEGA_N,
            zeta=ZETA,
            rest_angle=0.0,
            release_angle=math.radians(release_deg),
            hold_s=hold,
        )

    def centre(th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return pivot[0] + length * np.sin(th), pivot[1] + length * np.cos(th)

    ss = 3
    off = (np.arange(ss) + 0.5) / ss - 0.5
    options = {"preset": "veryfast", "bf": "2", "g": str(round(fps))}
    positions = np.zeros((n, 2))
    with ClipWriter(path, rate=round(fps), size=(w, h), options=options, bit_rate=bitrate) as out:
        for j, tj in enumerate(t):
            ths = theta(tj + sub * exposure)
            bx, by = centre(ths)
            positions[j] = bx.mean(), by.mean()
            spin = 0.8 * math.sin(2 * math.pi * 0.23 * tj) + 0.05 * tj
            shx = rest[0] + shadow_gain * (float(bx.mean()) - rest[0]) + shadow_off[0]
            shy = rest[1] + shadow_gain * (float(by.mean()) - rest[1]) + shadow_off[1]
            img = wall.copy()
            # The soft shadow on the wall, offset from the ball: darker, blurred edge.
            reach = shadow_r + 4 * shadow_soft
            sx0, sx1 = math.floor(shx - reach), math.ceil(shx + reach)
            sy0, sy1 = math.floor(shy - reach), math.ceil(shy + reach)
            sx0, sy0, sx1, sy1 = max(sx0, 0), max(sy0, 0), min(sx1, w), min(sy1, h)
            yy, xx = np.mgrid[sy0:sy1, sx0:sx1].astype(np.float32)
            dist = np.hypot(xx - shx, yy - shy)
            alpha = 0.5 * (1 - np.tanh((dist - shadow_r) / shadow_soft))
            img[sy0:sy1, sx0:sx1] *= (1 - shadow_depth * alpha)[..., None]
            # The string, from the top of the frame to the ball.
            th0 = float(ths.mean())
            top_x = pivot[0] + (-pivot[1]) * math.tan(th0)
            end_x, end_y = float(bx.mean()), float(by.mean())
            gx0, gx1 = (
                max(0, math.floor(min(top_x, end_x)) - 2),
                min(w, math.ceil(max(top_x, end_x)) + 3),
            )
            gy1 = min(h, math.ceil(end_y))
            yy, xx = np.mgrid[0:gy1, gx0:gx1].astype(np.float32)
            ex, ey = math.sin(th0), math.cos(th0)
            across = np.abs((xx - pivot[0]) * ey - (yy - pivot[1]) * ex)
            a_str = np.clip(1.0 - across / 0.9, 0, 1) * 0.7
            img[0:gy1, gx0:gx1] = (
                img[0:gy1, gx0:gx1] * (1 - a_str[..., None]) + 70.0 * a_str[..., None]
            )
            # The ball, supersampled and averaged over the exposure.
            x0 = max(0, math.floor(bx.min() - radius - 2))
            x1 = min(w, math.ceil(bx.max() + radius + 3))
            y0 = max(0, math.floor(by.min() - radius - 2))
            y1 = min(h, math.ceil(by.max() + radius + 3))
            fy = (np.arange(y0, y1)[:, None] + off[None, :]).ravel()
            fx = (np.arange(x0, x1)[:, None] + off[None, :]).ravel()
            acc = np.zeros((fy.size, fx.size, 3), np.float32)
            bg = np.repeat(np.repeat(img[y0:y1, x0:x1], ss, axis=0), ss, axis=1)
            for th, cx, cy in zip(ths, bx, by, strict=True):
                col, ins = ball.paint(
                    fx[None, :] - cx, fy[:, None] - cy, float(th), spin, (cx - lamp_x) / (0.3 * w)
                )
                acc += col * ins[..., None] + bg * (1 - ins[..., None])
            acc /= len(ths)
            img[y0:y1, x0:x1] = acc.reshape(y1 - y0, ss, x1 - x0, ss, 3).mean(axis=(1, 3))
            img += bank[j % len(bank)]
            out.write(np.clip(np.rint(img), 0, 255).astype(np.uint8))
    wd = OMEGA_N * math.sqrt(1 - ZETA * ZETA)
    return {
        "path": str(path),
        "omega_n": OMEGA_N,
        "zeta": ZETA,
        "period": 2 * math.pi / wd,
        "t": t,
        "positions_px": positions,
        "radius_px": radius,
    }


@pytest.fixture(scope="session")
def glitter_ball(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The 30 s clip, made once a session."""
    path = tmp_path_factory.mktemp("appearance") / "glitter_ball.mp4"
    return make_glitter_ball_clip(path)


def _identify(tmp_path: Path, clip: dict[str, Any], *extra: str) -> tuple[str, Any, float]:
    """Run ``toeid video --markers 1``; the output, the joint and the track's distance [px].

    The distance is the median over the frames of the tracked place from the ball's
    true centre.
    """
    out, csv = tmp_path / "toe.yaml", tmp_path / "track.csv"
    args = ["video", clip["path"], "--inertia", str(J), "-o", str(out), "--markers", "1"]
    res = runner.invoke(app, [*args, "--track-csv", str(csv), *extra])
    assert res.exit_code == 0, res.output
    table = np.genfromtxt(csv, delimiter=",", names=True)
    true = clip["positions_px"][table["frame"].astype(int)]
    off = float(np.median(np.hypot(table["x1_px"] - true[:, 0], table["y1_px"] - true[:, 1])))
    return res.output, read_toe_file(out).toe_joint, off


# On main before the look followed the ball, auto mode gave the period (the centroid
# of the ball as a dark blob, 0.46 px rms off its track); --marker color:blue lost the
# blue half, whose colour fades with the shading, for 5 frames at 19 s (frames 1142-1146),
# as in the phone clip (1150-1154).
@pytest.mark.parametrize("extra", [(), ("--marker", "color:blue")], ids=["auto", "color-blue"])
def test_a_glittery_two_tone_ball_gives_its_period_within_01_percent(tmp_path, glitter_ball, extra):
    output, joint, off = _identify(tmp_path, glitter_ball, *extra)
    period = 2 * math.pi / (joint.natural_frequency * math.sqrt(1 - joint.damping_ratio**2))
    assert period == pytest.approx(glitter_ball["period"], rel=1e-3), output
    # On the ball (its shadow falls 40 px away), not necessarily at its centre: a
    # colour marker is the blue part.
    assert off < glitter_ball["radius_px"], output


def test_a_look_finds_a_ball_moved_by_a_fraction_of_a_pixel():
    import cv2

    from toeid.video.appearance import Look

    gen = np.random.default_rng(2)
    wall = _wall(160, 120, gen)
    ball = _Ball(14.0, gen)
    yy, xx = np.mgrid[0:120, 0:160].astype(np.float64)
    col, ins = ball.paint(xx - 80.0, yy - 60.0, 0.1, 0.4, 0.2)
    img = wall * (1 - ins[..., None]) + col * ins[..., None]
    gray = cv2.cvtColor(np.clip(np.rint(img), 0, 255).astype(np.uint8), cv2.COLOR_RGB2GRAY)
    look = Look.take(gray, 80.0, 60.0, 14.0)
    assert look is not None
    for dx, dy in [(0.3, -0.2), (2.6, 1.4), (-5.5, 0.75)]:
        shift = np.float32([[1, 0, dx], [0, 1, dy]])
        moved = cv2.warpAffine(gray, shift, (160, 120), flags=cv2.INTER_CUBIC)
        m = look.match(moved, 80.0, 60.0, 8.0, (0, 0, 160, 120))
        assert m is not None and m.score > 0.95
        assert math.hypot(m.x - 80.0 - dx, m.y - 60.0 - dy) < 0.15, (dx, dy, m)


def test_the_looks_rest_keeps_the_glittery_balls_frequency_and_damping(glitter_ball, monkeypatch):
    """The rest never moves a marker the centroid places, but after it the look may take
    over later where the swing has died down (its comparison spans fewer frames): the
    ball's track may differ there, its frequency and damping must not."""
    import dataclasses

    import toeid.video.placing as placing
    from toeid.vibration import identify_track
    from toeid.video.appearance import LOOK
    from toeid.video.track import track_video

    rested = identify_track(track_video(glitter_ball["path"], markers=1), inertia=1e-4)
    monkeypatch.setattr(placing, "LOOK", dataclasses.replace(LOOK, rest=0))
    always = identify_track(track_video(glitter_ball["path"], markers=1), inertia=1e-4)
    assert abs(rested.omega_n / always.omega_n - 1) < 1e-4
    assert abs(rested.omega_n / OMEGA_N - 1) < 1e-3
    assert abs(rested.zeta / always.zeta - 1) < 0.05
