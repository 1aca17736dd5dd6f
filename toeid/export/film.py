"""A simulated toe release filmed with MuJoCo's offscreen renderer, for ``toeid video``."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from toeid.export.roundtrip import ToeRecord, isolate_joint

__all__ = ["render_toe_clip"]


def render_toe_clip(
    xml: str,
    record: ToeRecord,
    path: str | os.PathLike[str],
    joint: str = "r_toe",
    *,
    axis_sign: float = 1.0,
    size: tuple[int, int] = (320, 240),
    marker_radius: float = 0.003,
) -> dict[str, Any]:
    """Film a simulated toe release with MuJoCo's offscreen renderer, as ``toeid video`` sees it.

    Two white markers are put on the toe link (at 20 mm and 62 mm from the joint, on its
    side facing the camera); a camera looks along +y at the toe, so the marker line's
    image angle follows the toe angle. Only the markers are drawn, on a black background.
    Needs an OpenGL backend (``MUJOCO_GL=egl`` or ``osmesa``).

    Args:
        xml: Exported MJCF text.
        record: From :func:`release_toe` on the same export and joint.
        path: Output ``.mp4`` (H.264 lossless: qp 0, 4:4:4, at the record's rate).
        joint: The toe joint.
        axis_sign: The toe's joint axis against toeid's +y.
        size: (width, height) [px].
        marker_radius: Marker radius [m].

    Returns:
        ``fps``, ``frames`` and the camera distance [m].
    """
    import mujoco

    from toeid.io.h264 import ClipWriter

    spec = isolate_joint(xml, joint)
    for geom in spec.geoms:
        geom.group = 0
    toe = spec.joint(joint).parent
    group = 5
    for x in (0.020, 0.062):
        toe.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[marker_radius, 0.0, 0.0],
            pos=[x, -0.085, 0.004],
            rgba=[1.0, 1.0, 1.0, 1.0],
            contype=0,
            conaffinity=0,
            group=group,
            mass=0.0,
        )
    model0 = spec.compile()
    data0 = mujoco.MjData(model0)
    mujoco.mj_forward(model0, data0)
    centre = data0.xpos[model0.body(toe.name).id] + np.array([0.035, 0.0, 0.0])
    distance = 0.16
    spec.worldbody.add_camera(
        name="side", pos=list(centre - [0.0, distance, 0.0]), xyaxes=[1, 0, 0, 0, 0, 1], fovy=45
    )
    for light in spec.lights:
        light.active = False
    model = spec.compile()
    model.vis.quality.offsamples = 0  # no multisampling: software GL is slow with it
    model.vis.headlight.ambient = [1.0, 1.0, 1.0]
    model.vis.headlight.diffuse = [0.0, 0.0, 0.0]
    model.vis.headlight.specular = [0.0, 0.0, 0.0]
    data = mujoco.MjData(model)
    option = mujoco.MjvOption()
    option.geomgroup[:] = 0
    option.geomgroup[group] = 1
    w, h = size
    fps = round(1.0 / float(record.t[1] - record.t[0]))
    renderer = mujoco.Renderer(model, height=h, width=w)
    flags = mujoco.mjtRndFlag
    for flag in (flags.mjRND_SHADOW, flags.mjRND_REFLECTION, flags.mjRND_SKYBOX):
        renderer.scene.flags[flag] = False
    try:
        with ClipWriter(
            path, rate=fps, size=size, options={"qp": "0"}, pix_fmt="yuv444p"
        ) as writer:
            for angle in record.angle:
                data.qpos[0] = axis_sign * angle
                mujoco.mj_kinematics(model, data)
                mujoco.mj_camlight(model, data)
                renderer.update_scene(data, camera="side", scene_option=option)
                writer.write(renderer.render())
    finally:
        renderer.close()
    return {"fps": fps, "frames": len(record.angle), "distance_m": distance}
