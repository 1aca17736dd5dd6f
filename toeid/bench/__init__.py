"""Transmission identification from test-bench logs (Eq. 12, Table III): toeid bench-fit."""

from toeid.bench.fit import FitOptions, fit_transmission
from toeid.bench.logs import BenchTrial, ColumnSpec, bench_trial, read_bench_log
from toeid.bench.plots import plot_transmission_fit
from toeid.bench.results import (
    ParameterSpread,
    SensitivityRow,
    TransmissionFit,
    TrialFit,
    consistency,
)
from toeid.bench.run import BenchFitOptions, BenchFitReport, run_bench_fit, write_bench_fit
from toeid.bench.synthetic import (
    SyntheticTrial,
    make_bench_trial,
    make_plateau_trial,
    sample_times,
)
from toeid.bench.writer import (
    bench_provenance,
    check_merge_target,
    check_transmission_output,
    merge_transmission,
    write_transmission_file,
)

__all__ = [
    "BenchFitOptions",
    "BenchFitReport",
    "BenchTrial",
    "ColumnSpec",
    "FitOptions",
    "ParameterSpread",
    "SensitivityRow",
    "SyntheticTrial",
    "TransmissionFit",
    "TrialFit",
    "bench_provenance",
    "bench_trial",
    "check_merge_target",
    "check_transmission_output",
    "consistency",
    "fit_transmission",
    "make_bench_trial",
    "make_plateau_trial",
    "merge_transmission",
    "plot_transmission_fit",
    "read_bench_log",
    "run_bench_fit",
    "sample_times",
    "write_bench_fit",
    "write_transmission_file",
]
