"""The free run on film: MuJoCo's offscreen renderer, H.264 in an MP4.

MuJoCo picks its OpenGL backend once per process, from ``MUJOCO_GL``, when it is first
imported, and the simulation has imported it long before a film is asked for. So the
frames are rendered in a child interpreter started with ``MUJOCO_GL`` set: the one the
caller's environment names, or else EGL (a GPU, or Mesa's software EGL) and then OSMesa.
A child that finds no working backend exits with :data:`NO_BACKEND` and its reason;
:func:`film_run` then returns the reasons, and the caller writes everything else.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError, ToeidError
from toeid.io.paths import check_file_ending
from toeid.simulate.model import SimModel
from toeid.simulate.render import NO_BACKEND
from toeid.simulate.rollout import Run

__all__ = ["BACKEND_ENV", "NO_BACKEND", "FilmSettings", "check_film_path", "film_run"]

F64 = NDArray[np.float64]

#: MuJoCo's environment variable that names the OpenGL backend.
BACKEND_ENV = "MUJOCO_GL"
#: The child's script.
RENDERER = str(Path(__file__).with_name("render.py"))


@dataclass(frozen=True)
class FilmSettings:
    """How the walk is filmed.

    Attributes:
        fps: Frames per second [Hz]; 25 shows a 0.6 Hz step and a 10 Hz toe ring as motion.
        width: Frame width [px] (even: H.264's 4:2:0 chroma).
        height: Frame height [px] (even).
        distance: Camera distance from the pelvis, which it tracks [m]; 3.2 m frames a
            1.2 m tall robot with a stride of floor ahead of it.
        azimuth: Camera azimuth [deg]; 120° is a three-quarter view from the robot's left
            front, where both legs show.
        elevation: Camera elevation [deg] (negative: from above).
        shadow_size: Shadow map size [px]; MuJoCo's default 4096 costs four times the
            frame in software rendering, 1024 keeps the feet's shadows readable.
        backends: Backends tried in order when ``MUJOCO_GL`` is not set.
        crf: H.264 constant rate factor (23: libx264's default quality).
    """

    fps: int = 25
    width: int = 640
    height: int = 480
    distance: float = 3.2
    azimuth: float = 120.0
    elevation: float = -12.0
    shadow_size: int = 1024
    backends: tuple[str, ...] = ("egl", "osmesa")
    crf: int = 23

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 16 <= value <= 4096 and value % 2 == 0):
                raise ParameterError(
                    f"{name}={value!r}: expected an even number of pixels from 16 to 4096",
                    key=name,
                )
        if not (isinstance(self.fps, int) and 1 <= self.fps <= 240):
            raise ParameterError(f"fps={self.fps!r}: expected 1 to 240 frames per second")


def check_film_path(path: str | os.PathLike[str]) -> None:
    """Refuse a film path that is not an ``.mp4`` file name, before any work.

    Raises:
        ParameterError: Another suffix (the container is MP4 whatever the name says).
    """
    check_file_ending(path, ".mp4", key="video", kind="the film is an MP4")


def frame_states(run: Run, fps: int) -> F64:
    """``qpos`` of the run at each frame time (F, nq): the step at or before it."""
    if not len(run):
        return np.zeros((0, run.qpos.shape[1]))
    times = np.arange(run.t[0], run.t[-1] + 1e-9, 1.0 / fps)
    idx = np.clip(np.searchsorted(run.t, times + 1e-9, side="right") - 1, 0, len(run) - 1)
    out: F64 = run.qpos[idx]
    return out


def film_run(
    sim: SimModel, run: Run, *, settings: FilmSettings | None = None
) -> tuple[bytes | None, str]:
    """Render ``run`` from a camera tracking the pelvis, encoded as an H.264 MP4.

    Args:
        sim: The simulation model.
        run: The run to film (every frame is the state at or before the frame's time).
        settings: Frame rate, size, camera.

    Returns:
        (the MP4's bytes, the backend that rendered it), or (``None``, why no backend
        could: each backend tried and its error).

    Raises:
        ToeidError: A backend rendered, but the film could not be encoded.
    """
    s = settings or FilmSettings()
    given = os.environ.get(BACKEND_ENV, "").strip()
    backends = (given,) if given else s.backends
    reasons = []
    with tempfile.TemporaryDirectory(prefix="toeid-film-") as tmp:
        states = Path(tmp) / "states.npy"
        model = Path(tmp) / "simulation.xml"
        out = Path(tmp) / "walk.mp4"
        np.save(states, frame_states(run, s.fps))
        model.write_text(sim.sim_xml, encoding="utf-8")
        for backend in backends:
            argv = [sys.executable, RENDERER, str(model), str(states), str(out)]
            argv += [
                str(v)
                for v in (
                    s.fps,
                    s.width,
                    s.height,
                    s.distance,
                    s.azimuth,
                    s.elevation,
                    s.shadow_size,
                    s.crf,
                    sim.root_body,
                )
            ]
            env = {**os.environ, BACKEND_ENV: backend}
            proc = subprocess.run(argv, env=env, capture_output=True, text=True, check=False)
            said = (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
            if proc.returncode == 0:
                return out.read_bytes(), backend
            if proc.returncode != NO_BACKEND:
                raise ToeidError(
                    f"the film could not be made with {BACKEND_ENV}={backend} ({said})"
                )
            reasons.append(f"{backend}: {said}")
    return None, "; ".join(reasons)
