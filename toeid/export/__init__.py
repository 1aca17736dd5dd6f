"""Identified parameters into simulator models: MJCF, URDF and one merged YAML file."""

from toeid.export.merged import MODEL_SCHEMA, ModelFile, RobotSummary, SimJoint, read_model_file
from toeid.export.mjcf import ROOT_JOINT, build_mjcf, mujoco_qpos, urdf_spec
from toeid.export.plan import DriveValues, ExportPlan, InputFile, ToeValues, plan_export
from toeid.export.provenance import header_lines
from toeid.export.run import FORMATS, ExportResult, export_model
from toeid.export.urdf import build_urdf

__all__ = [
    "FORMATS",
    "MODEL_SCHEMA",
    "ROOT_JOINT",
    "DriveValues",
    "ExportPlan",
    "ExportResult",
    "InputFile",
    "ModelFile",
    "RobotSummary",
    "SimJoint",
    "ToeValues",
    "build_mjcf",
    "build_urdf",
    "export_model",
    "header_lines",
    "mujoco_qpos",
    "plan_export",
    "read_model_file",
    "urdf_spec",
]
