"""Forward simulation of a planned walk in MuJoCo: assisted, free, against the prediction."""

from toeid.simulate.compare import JOINT_PHASES, SAMPLE_PHASES, compare_run
from toeid.simulate.fall import Fall, check_fall
from toeid.simulate.film import FilmSettings, check_film_path, film_run
from toeid.simulate.gains import DriveGains, drive_gains, reflected_inertia
from toeid.simulate.model import SimModel, build_sim_model
from toeid.simulate.options import FallCriteria, SimulateOptions
from toeid.simulate.reference import Reference, build_reference
from toeid.simulate.report import SIMULATION_SCHEMA, SimulationReport
from toeid.simulate.rollout import Run, simulate_run
from toeid.simulate.run import simulate_walk
from toeid.simulate.versus import toes_vs_rigid
from toeid.simulate.writer import write_simulation

__all__ = [
    "JOINT_PHASES",
    "SAMPLE_PHASES",
    "SIMULATION_SCHEMA",
    "DriveGains",
    "Fall",
    "FallCriteria",
    "FilmSettings",
    "Reference",
    "Run",
    "SimModel",
    "SimulateOptions",
    "SimulationReport",
    "build_reference",
    "build_sim_model",
    "check_fall",
    "check_film_path",
    "compare_run",
    "drive_gains",
    "film_run",
    "reflected_inertia",
    "simulate_run",
    "simulate_walk",
    "toes_vs_rigid",
    "write_simulation",
]
