"""The output folder of ``toeid simulate``, written atomically.

- ``summary.yaml`` (schema ``toeid/simulation/1``);
- ``timeseries_assisted.csv`` and ``timeseries_free.csv``: every simulation step (the
  free run up to its fall);
- ``simulation.xml``: the simulation model's MJCF (mocap target and weld
  included), to replay or inspect;
- plots: ``simulate.png`` (pelvis height, swing toe against Eq. 9, the weld's help, ZMP);
- with the rigid-foot comparison, ``timeseries_rigid_assisted.csv``,
  ``timeseries_rigid_free.csv``, ``simulation_rigid.xml`` and ``simulate_rigid.png``;
- with ``video``, the free run filmed as an MP4 at that path, which appears with the
  folder (one :func:`~toeid.io.staged_outputs` block) or, without OpenGL, not at all.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

from toeid.simulate.report import SimulationReport

__all__ = ["write_simulation"]

logger = logging.getLogger(__name__)


def write_simulation(
    out_dir: str | os.PathLike[str],
    report: SimulationReport,
    *,
    plots: bool = True,
    video: str | os.PathLike[str] | None = None,
) -> list[Path]:
    """Write the output folder and the film, all or nothing.

    Args:
        out_dir: The folder.
        report: What :func:`toeid.simulate.simulate_walk` returned.
        plots: Also write the PNG plots.
        video: Film the free run into this MP4 (:func:`toeid.simulate.film.film_run`).
            Without a working OpenGL backend a warning says so and the rest is written.

    Returns:
        The written files (final paths): the folder's, then the film's.

    Raises:
        ToeidError: A backend rendered but the film could not be encoded.
    """
    from toeid.dynamics.writer import write_csv
    from toeid.io import atomic_output_dir, atomic_write_bytes, staged_outputs, write_yaml

    film = None
    if video is not None:
        from toeid.simulate.film import film_run

        film, said = film_run(report.sim, report.free)
        if film is None:
            logger.warning("no OpenGL backend to film the walk (%s); %s not written", said, video)
        else:
            logger.info("filmed the free run with MUJOCO_GL=%s", said)
    names: list[str] = []
    walks = [("", report)] + ([("_rigid", report.rigid)] if report.rigid is not None else [])
    with staged_outputs(), atomic_output_dir(out_dir) as tmp:
        write_yaml(tmp / "summary.yaml", report.to_dict())
        names.append("summary.yaml")
        for suffix, walk in walks:
            for name, run in (("assisted", walk.assisted), ("free", walk.free)):
                names.append(f"timeseries{suffix}_{name}.csv")
                write_csv(run.columns(walk.sim), tmp / names[-1])
            names.append(f"simulation{suffix}.xml")
            (tmp / names[-1]).write_text(walk.sim.sim_xml, encoding="utf-8")
        if plots:
            from toeid.simulate.plots import draw_simulation

            for suffix, walk in walks:
                names.append(f"simulate{suffix}.png")
                (tmp / names[-1]).write_bytes(draw_simulation(walk))
        if film is not None and video is not None:
            atomic_write_bytes(video, film)
    written = [Path(out_dir) / n for n in names]
    return written + ([Path(video)] if film is not None and video is not None else [])
