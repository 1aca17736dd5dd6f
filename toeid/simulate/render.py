"""The child process of :func:`toeid.simulate.film.film_run`: states in, MP4 out.

Run as ``python …/toeid/simulate/render.py MODEL STATES OUT FPS W H DIST AZ EL SHADOW CRF
BODY`` with ``MUJOCO_GL`` set (a script, not ``-m``: of toeid it loads only the clip
writer's file beside it, ``../io/h264.py``, so the child starts fast and neither the
parent's package state nor another installed toeid matters); exits 0 with the film
written, or :data:`NO_BACKEND` with the reason on stderr when no OpenGL context opens.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

#: Exit status of a child that could not open any OpenGL context.
NO_BACKEND = 3


def _clip_writer() -> Any:
    """:class:`toeid.io.h264.ClipWriter`, from the file of the toeid this script is in."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "io" / "h264.py"
    spec = importlib.util.spec_from_file_location("_toeid_h264", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ClipWriter


def _render(argv: list[str]) -> int:
    """Render each state and encode the frames (the arguments :func:`film_run` passes)."""
    model_path, states_path, out = argv[:3]
    fps, width, height = (int(v) for v in argv[3:6])
    distance, azimuth, elevation = (float(v) for v in argv[6:9])
    shadow_size, crf, body = (int(v) for v in argv[9:12])
    ClipWriter = _clip_writer()

    try:  # MuJoCo reads MUJOCO_GL on import: a bad value fails here, a missing library below
        import mujoco

        m = mujoco.MjModel.from_xml_path(model_path)
        m.vis.quality.shadowsize = shadow_size
        m.vis.quality.offsamples = 0  # no multisampling: a software renderer's other cost
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, height)
        renderer = mujoco.Renderer(m, height, width)
    except Exception as err:  # whatever the backend raised, it renders nothing here
        sys.stderr.write(f"{type(err).__name__}: {err}".replace("\n", " ") + "\n")
        return NO_BACKEND
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = body
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    d = mujoco.MjData(m)
    with ClipWriter(out, rate=fps, size=(width, height), options={"crf": str(crf)}) as writer:
        for qpos in np.load(states_path):
            d.qpos[:] = qpos
            mujoco.mj_kinematics(m, d)
            mujoco.mj_camlight(m, d)
            renderer.update_scene(d, camera=cam)
            writer.write(renderer.render())
    renderer.close()
    return 0


if __name__ == "__main__":  # the child's own process: its exit status is its answer
    raise SystemExit(_render(sys.argv[1:]))
