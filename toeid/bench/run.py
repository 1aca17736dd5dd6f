"""``toeid bench-fit`` in two calls: fit a joint's transmission to bench logs, write it.

:func:`run_bench_fit` reads the logs, fits J, C and B (Eq. 12) and records where they
came from; :func:`write_bench_fit` adds or replaces the joint in ``transmission.yaml``,
with the plots, all together or none.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from toeid.bench.fit import check_ki, fit_transmission
from toeid.bench.logs import ColumnSpec, read_bench_log
from toeid.bench.options import FitOptions
from toeid.bench.plots import plot_transmission_fit
from toeid.bench.results import TransmissionFit
from toeid.bench.trial import BenchTrial
from toeid.bench.writer import (
    bench_provenance,
    check_transmission_output,
    write_transmission_file,
)
from toeid.errors import ParameterError
from toeid.io import staged_outputs
from toeid.params.transmission import check_joint_name

__all__ = ["BenchFitOptions", "BenchFitReport", "run_bench_fit", "write_bench_fit"]

PathLike = str | os.PathLike[str]


@dataclass(frozen=True)
class BenchFitOptions:
    """What to fit a joint's transmission to, and how.

    Attributes:
        logs: The bench logs, one trial each (or several, split by ``columns.trial``).
        ki: Torque constant Ki = motor torque constant × gear ratio [N·m per current
            unit] (τ = Ki·I).
        joint: Joint name; its entry in ``transmission.yaml`` is added or replaced.
        columns: Which log columns to use and their units.
        fit: Filter, dead zone, estimator and model choices.
    """

    logs: tuple[Path, ...]
    ki: float
    joint: str = "joint"
    columns: ColumnSpec = field(default_factory=ColumnSpec)
    fit: FitOptions = field(default_factory=FitOptions)

    def __post_init__(self) -> None:
        check_joint_name(self.joint)
        check_ki(self.ki)
        if not self.logs:
            raise ParameterError("logs= is empty; give at least one bench log", key="logs")


@dataclass(frozen=True)
class BenchFitReport:
    """A joint's transmission fit and what it was made from.

    Attributes:
        fit: Per-trial and pooled J, C, B with statistics, validation and warnings.
        trials: The trials read from the logs, in order.
        provenance: The logs with their SHA-256, the options, the version
            (``provenance.joints.<joint>`` of ``transmission.yaml``).
        options: The run's options.
    """

    fit: TransmissionFit
    trials: tuple[BenchTrial, ...]
    provenance: dict[str, Any]
    options: BenchFitOptions

    def summary(self) -> str:
        """The fit's lines for people (see :meth:`TransmissionFit.summary`)."""
        return self.fit.summary()


def run_bench_fit(options: BenchFitOptions) -> BenchFitReport:
    """Identify J, C, B of one joint from its bench logs (Eq. 12, Table III).

    Args:
        options: The logs, Ki, the joint and the fit's choices.

    Returns:
        The report.

    Raises:
        DataError: A log that cannot be read, or a trial that does not move.
        ParameterError: Bad Ki, columns or unit options.
        IdentificationError: Too few usable samples, or a regressor column is zero.
    """
    trials = tuple(
        trial for path in options.logs for trial in read_bench_log(path, options.columns)
    )
    fit = fit_transmission(trials, ki=options.ki, joint=options.joint, options=options.fit)
    provenance = bench_provenance(fit, options.logs, trials, options.columns, options.fit)
    return BenchFitReport(fit=fit, trials=trials, provenance=provenance, options=options)


def write_bench_fit(
    report: BenchFitReport,
    output: PathLike,
    *,
    plot: PathLike | None = None,
    force: bool = False,
) -> list[Path]:
    """Add or replace the joint in ``output`` and write the plots, together or none.

    An unidentified fit or an existing ``output`` that is not a transmission file is
    refused before anything is written (:func:`check_merge_target` checks the latter
    before any work too).

    Args:
        report: From :func:`run_bench_fit`.
        output: The ``transmission.yaml`` (schema ``toeid/transmission/1``); its other
            joints are kept.
        plot: Folder for ``<joint>_current.png`` and ``<joint>_parameters.png``.
        force: Write the joint even when the fit has problems (J, C, B not identifiable).

    Returns:
        The files written, ``output`` first.

    Raises:
        IdentificationError: The fit has problems and ``force`` is not set.
        ParameterError: ``output`` is not a transmission file to merge into.
        OutputError: An output cannot be written; none is.
    """
    check_transmission_output(output, report.fit, force=force)
    with staged_outputs():  # the plots and the file appear together, or neither
        plots = (
            plot_transmission_fit(plot, report.fit, report.trials, report.options.fit)
            if plot is not None
            else []
        )
        write_transmission_file(output, report.fit, provenance=report.provenance, force=force)
    return [Path(output), *plots]
