"""Design-space sweeps and toe optimisation on Dask (``toeid sweep``, ``toeid optimize``)."""

from toeid.sweep.axes import GAIT_AXES, TOE_AXES, Axis, parse_axis_values
from toeid.sweep.design import DESIGN_SCHEMA, Design, gait_at, read_design
from toeid.sweep.evaluate import SweepInputs, evaluate_point, prepare_inputs
from toeid.sweep.outputs import SWEEP_RESULT_SCHEMA, write_sweep
from toeid.sweep.pareto import pareto_front
from toeid.sweep.run import SweepRun, run_sweep

__all__ = [
    "DESIGN_SCHEMA",
    "GAIT_AXES",
    "SWEEP_RESULT_SCHEMA",
    "TOE_AXES",
    "Axis",
    "Design",
    "SweepInputs",
    "SweepRun",
    "evaluate_point",
    "gait_at",
    "pareto_front",
    "parse_axis_values",
    "prepare_inputs",
    "read_design",
    "run_sweep",
    "write_sweep",
]
