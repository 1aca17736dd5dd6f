"""The output folder of ``toeid simulate``, written atomically.

- ``summary.yaml`` (schema ``toeid/simulation/1``);
- ``timeseries_assisted.csv`` and ``timeseries_free.csv``: every simulation step (the
  free run up to its fall);
- ``simulation.xml``: the simulation model's MJCF (mocap target and weld
  included), to replay or inspect;
- plots: ``simulate.png`` (pelvis height, swing toe against Eq. 9, the weld's help, ZMP).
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
    with atomic_output_dir(out_dir) as tmp:
        write_yaml(tmp / "summary.yaml", report.to_dict())
        names.append("summary.yaml")
        for name, run in (("assisted", report.assisted), ("free", report.free)):
            write_csv(run.columns(report.sim), tmp / f"timeseries_{name}.csv")
            names.append(f"timeseries_{name}.csv")
        (tmp / "simulation.xml").write_text(report.sim.sim_xml, encoding="utf-8")
        names.append("simulation.xml")
        if plots:
            from toeid.simulate.plots import draw_simulation

            (tmp / "simulate.png").write_bytes(draw_simulation(report))
            names.append("simulate.png")
    return [Path(out_dir) / n for n in names]
