"""Joint torque, power and energy of a gait with passive toes (paper §5–6)."""

from toeid.dynamics.balance import EnergyBalance, Impact, energy_balance
from toeid.dynamics.compare import PAPER_CHANGES, Comparison, compare_predictions
from toeid.dynamics.contacts import CONTACT_LABELS, ContactPatch, FootContacts, wrench_basis
from toeid.dynamics.measured import MeasuredComparison, compare_measured
from toeid.dynamics.model import DS_SPLITS, ContactModel
from toeid.dynamics.multibody import MultibodySolution, solve_trajectory
from toeid.dynamics.options import PredictOptions, parse_range
from toeid.dynamics.prediction import Prediction, predict
from toeid.dynamics.report import PREDICTION_SCHEMA, PredictionReport
from toeid.dynamics.rigid import with_heel_off_pivot
from toeid.dynamics.robot_contacts import foot_contacts, robot_dynamics
from toeid.dynamics.run import run_prediction
from toeid.dynamics.solver import SampleSolution, Solution, solve, solve_sample
from toeid.dynamics.sweep import SweepPoint, SweepResult, sweep_toe
from toeid.dynamics.trajectory import Trajectory, read_joint_trajectory, trajectory_frame
from toeid.dynamics.transmission import map_transmission, transmission_torques
from toeid.dynamics.writer import write_prediction

__all__ = [
    "CONTACT_LABELS",
    "DS_SPLITS",
    "PAPER_CHANGES",
    "PREDICTION_SCHEMA",
    "Comparison",
    "ContactModel",
    "ContactPatch",
    "EnergyBalance",
    "FootContacts",
    "Impact",
    "MeasuredComparison",
    "MultibodySolution",
    "PredictOptions",
    "Prediction",
    "PredictionReport",
    "SampleSolution",
    "Solution",
    "SweepPoint",
    "SweepResult",
    "Trajectory",
    "compare_measured",
    "compare_predictions",
    "energy_balance",
    "foot_contacts",
    "map_transmission",
    "parse_range",
    "predict",
    "read_joint_trajectory",
    "robot_dynamics",
    "run_prediction",
    "solve",
    "solve_sample",
    "solve_trajectory",
    "sweep_toe",
    "trajectory_frame",
    "transmission_torques",
    "with_heel_off_pivot",
    "wrench_basis",
    "write_prediction",
]
