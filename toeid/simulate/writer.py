"""The output folder of ``toeid simulate``, written atomically.

- ``summary.yaml`` (schema ``toeid/simulation/1``);
- ``timeseries_assisted.csv`` and ``timeseries_free.csv``: every simulation step (the
  free run up to its fall);
- ``simulation.xml``: the simulation model's MJCF (mocap target and weld
  included), to replay or inspect;
- plots: ``simulate.png`` (pelvis height, swing toe against Eq. 9, the weld's help, ZMP);
- with the rigid-foot comparison, ``timeseries_rigid_assisted.csv``,
  ``timeseries_rigid_free.csv``, ``simulation_rigid.xml`` and ``simulate_rigid.png``.
"""

from __future__ import annotations

import os
from pathlib import Path

from toeid.simulate.report import SimulationReport

__all__ = ["write_simulation"]


def write_simulation(
    out_dir: str | os.PathLike[str], report: SimulationReport, *, plots: bool = True
) -> list[Path]:
    """Write the output folder atomically (nothing appears if any part fails).

    Args:
        out_dir: The folder.
        report: What :func:`toeid.simulate.simulate_walk` returned.
        plots: Also write the PNG plot.

    Returns:
        The written files (final paths).
    """
    from toeid.dynamics.writer import write_csv
    from toeid.io import atomic_output_dir, write_yaml

    names: list[str] = []
    walks = [("", report)] + ([("_rigid", report.rigid)] if report.rigid is not None else [])
    with atomic_output_dir(out_dir) as tmp:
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
    return [Path(out_dir) / n for n in names]
