"""The motion to analyse: from the gait planner, or from a joint-angle CSV file.

A CSV trajectory (``--trajectory joints.csv``) has one row per sample and the columns

- ``t_s``: time [s], strictly increasing (need not be uniform);
- ``base_x_m, base_y_m, base_z_m, base_roll_rad, base_pitch_rad, base_yaw_rad``: pelvis pose;
- one column per joint of the robot, ``<joint>_rad`` (e.g. ``r_knee_rad``);
- ``r_contact, l_contact``: ``sole``, ``toe``, ``heel``, ``tip`` or ``swing``;
- optionally ``r_toe_state, l_toe_state``: ``ground``, ``tip`` or ``free`` (a passive toe
  resting on its tip adds a normal force there).

Velocities and accelerations come from a C² cubic spline through each column
(optionally after a Savitzky–Golay smoothing of noisy, uniformly sampled data); the
pelvis angular rates use the roll–pitch–yaw Jacobian and its time derivative, so the
Pinocchio ``v`` and ``a`` are consistent with ``q`` (no finite-difference lag).

The ``joints.csv`` that ``toeid gait`` writes (``base_x_m … base_qw``, base twist and
acceleration, ``<joint>_q_rad``, ``_v_rad_s``, ``_a_rad_s2``) is read as is, without
differentiation; its contacts (and the Eq. 8 ZMP and stability margin) come from the
``zmp.csv`` beside it when the file itself has no ``r_contact``/``l_contact`` columns.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.contacts import CONTACT_LABELS
from toeid.errors import DataError
from toeid.gait.support import phase_labels
from toeid.io.table import numeric_columns, read_csv_table

__all__ = [
    "BASE_COLUMNS",
    "Trajectory",
    "read_joint_trajectory",
    "trajectory_columns",
    "trajectory_frame",
]

logger = logging.getLogger(__name__)

BASE_COLUMNS = (
    "base_x_m",
    "base_y_m",
    "base_z_m",
    "base_roll_rad",
    "base_pitch_rad",
    "base_yaw_rad",
)

F64 = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A sampled motion in Pinocchio order, with the contact state of each foot.

    Attributes:
        t: Time (N,) [s].
        q: Configurations (N, nq).
        v: Velocities (N, nv).
        a: Accelerations (N, nv).
        contact: ``r``/``l`` → (N,) contact label.
        phase: (N,) phase label (the gait's Table II labels, or derived).
        zmp: Eq. 8 ZMP from kinematics (N, 2) [m], if known.
        stability_margin: Distance of the ZMP inside the support polygon (N,) [m]
            (negative outside), if known.
        source: Where the motion came from.
        toe_state: ``r``/``l`` → (N,) passive toe state from the planner: ``ground``,
            ``tip`` (toe tip resting on the ground) or ``free``; empty when unknown.
    """

    t: F64
    q: F64
    v: F64
    a: F64
    contact: dict[str, NDArray[np.str_]]
    phase: NDArray[np.str_]
    zmp: F64 | None = None
    stability_margin: F64 | None = None
    source: dict[str, Any] = field(default_factory=dict)
    toe_state: dict[str, NDArray[np.str_]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.t)
        for name in ("q", "v", "a"):
            if len(getattr(self, name)) != n:
                raise DataError(f"trajectory {name} has {len(getattr(self, name))} rows, t has {n}")
        for side in ("r", "l"):
            if side not in self.contact or len(self.contact[side]) != n:
                raise DataError(f"trajectory needs {n} contact labels for side {side!r}")
            bad = sorted(set(self.contact[side].tolist()) - set(CONTACT_LABELS))
            if bad:
                raise DataError(
                    f"unknown contact label(s) {bad} for side {side!r}; "
                    f"use {', '.join(CONTACT_LABELS)}"
                )
        if n < 2 or not np.all(np.diff(self.t) > 0):
            raise DataError("trajectory time must hold at least 2 strictly increasing samples")

    @classmethod
    def from_gait(cls, result: Any) -> Trajectory:
        """Wrap a :class:`toeid.gait.GaitResult` (``plan_walk``).

        Args:
            result: The planner's output.

        Returns:
            The trajectory.
        """
        margin = getattr(result, "stability_margin", None)
        if margin is None:
            margin = getattr(result, "margin", None)
        contact = {s: np.asarray(result.contact[s]).astype(str) for s in ("r", "l")}
        phase = getattr(result, "phase", None)
        return cls(
            t=np.asarray(result.t, dtype=float),
            q=np.asarray(result.q, dtype=float),
            v=np.asarray(result.v, dtype=float),
            a=np.asarray(result.a, dtype=float),
            contact=contact,
            phase=np.asarray(phase).astype(str)
            if phase is not None
            else phase_labels(contact["r"], contact["l"]),
            zmp=None
            if getattr(result, "zmp", None) is None
            else np.asarray(result.zmp, dtype=float),
            stability_margin=None if margin is None else np.asarray(margin, dtype=float),
            source={"kind": "planner"},
            toe_state={
                s: np.asarray(v).astype(str)
                for s, v in (getattr(result, "toe_state", None) or {}).items()
            },
        )

    def __len__(self) -> int:
        return len(self.t)

    def solver_contact(self) -> dict[str, NDArray[np.str_]]:
        """Contact labels for Eq. 11: ``swing``/``heel`` + ``+tip`` where a toe rests on its tip.

        Returns:
            Side → (N,) labels (the energy phases keep :attr:`contact`).
        """
        out = {}
        for side in ("r", "l"):
            labels = np.asarray(self.contact[side]).astype("<U16")
            state = self.toe_state.get(side)
            if state is not None and len(state) == len(labels):
                on_tip = (np.asarray(state) == "tip") & np.isin(labels, ("swing", "heel"))
                labels = np.where(on_tip, np.char.add(labels, "+tip"), labels)
            out[side] = labels
        return out


def _derivatives(values: F64, t: F64, window: float | None) -> tuple[F64, F64, F64]:
    """Position, rate and acceleration of each column.

    Without a window: a C² cubic spline (exact for smooth planned data, any sampling).
    With one: a cubic Savitzky–Golay fit over ``window`` seconds and its own derivatives
    (uniform sampling only), so noise is not re-amplified by a spline through it.
    """
    if not window:
        from scipy.interpolate import CubicSpline

        spline = CubicSpline(t, values, axis=0)
        return spline(t), spline(t, 1), spline(t, 2)
    from scipy.signal import savgol_filter

    dt = np.diff(t)
    step = float(np.median(dt))
    if np.ptp(dt) > 0.01 * step:
        raise DataError(
            "smoothing needs uniformly sampled data; the time steps vary from "
            f"{dt.min():.6g} to {dt.max():.6g} s; drop --smooth or resample"
        )
    n = round(window / step) | 1
    if n < 5 or n > len(t):
        raise DataError(
            f"--smooth {window} s spans {n} samples at {step:.6g} s; use a window of 5 "
            f"samples ({5 * step:.3g} s) up to the record length"
        )
    out = [np.asarray(savgol_filter(values, n, 3, deriv=k, delta=step, axis=0)) for k in range(3)]
    return out[0], out[1], out[2]


def read_joint_trajectory(
    path: str | os.PathLike[str], robot: Any, *, smooth: float | None = None
) -> Trajectory:
    """Read a joint-angle CSV file (see the module docstring) for a robot.

    Args:
        path: The CSV file.
        robot: The :class:`toeid.robot.Robot` the angles belong to.
        smooth: Savitzky–Golay window in [s] applied before differentiation (noisy,
            uniformly sampled logs); ``None`` for none.

    Returns:
        The trajectory with spline-derived velocities and accelerations.

    Raises:
        DataError: Missing columns, bad times, unknown contact labels, non-finite values.
    """
    import pinocchio as pin

    p = Path(path)
    frame = read_csv_table(p)
    joints = list(robot.joint_names)
    if "base_qw" in frame.columns and f"{joints[0]}_q_rad" in frame.columns:
        return _read_gait_table(p, frame, robot)
    needed = ["t_s", *BASE_COLUMNS, *(f"{j}_rad" for j in joints), "r_contact", "l_contact"]
    missing = [c for c in needed if c not in frame.columns]
    if missing:
        raise DataError(
            f"{p}: missing column(s) {', '.join(missing)}; a joints file needs {', '.join(needed)}"
        )
    t = _times(p, frame, at_least=4)
    columns = [*BASE_COLUMNS, *(f"{j}_rad" for j in joints)]
    numeric = numeric_columns(frame, columns, p)
    _check_finite(p, numeric, columns)
    _check_base(p, numeric[:, :6], t)
    _check_ranges(p, robot, joints, numeric[:, 6:], t)
    with np.errstate(all="ignore"):
        pos, vel, acc = _derivatives(numeric, t, smooth)
    if not (np.isfinite(vel).all() and np.isfinite(acc).all()):
        raise DataError(
            f"{p}: the rates or accelerations of its columns are not finite (a jump over a "
            "tiny time step?); check t_s and the values"
        )
    model = robot.model
    n = len(t)
    q = np.zeros((n, model.nq))
    v = np.zeros((n, model.nv))
    a = np.zeros((n, model.nv))
    for i in range(n):
        rpy, rpyd, rpydd = pos[i, 3:6], vel[i, 3:6], acc[i, 3:6]
        rot = pin.rpy.rpyToMatrix(rpy)
        jac = pin.rpy.computeRpyJacobian(rpy, pin.LOCAL)
        jac_dot = pin.rpy.computeRpyJacobianTimeDerivative(rpy, rpyd, pin.LOCAL)
        omega = jac @ rpyd
        v_lin = rot.T @ vel[i, :3]
        q[i, :3] = pos[i, :3]
        q[i, 3:7] = pin.Quaternion(rot).coeffs()
        v[i, :3], v[i, 3:6] = v_lin, omega
        a[i, :3] = rot.T @ acc[i, :3] - np.cross(omega, v_lin)
        a[i, 3:6] = jac_dot @ rpyd + jac @ rpydd
    for k, name in enumerate(joints):
        q[:, robot.q_index(name)] = pos[:, 6 + k]
        v[:, robot.v_index(name)] = vel[:, 6 + k]
        a[:, robot.v_index(name)] = acc[:, 6 + k]
    contact = {
        s: np.asarray(frame[f"{s}_contact"].astype(str).str.strip().to_numpy(), dtype=str)
        for s in ("r", "l")
    }
    from toeid.io import sha256_file

    return Trajectory(
        t=t,
        q=q,
        v=v,
        a=a,
        contact=contact,
        phase=phase_labels(contact["r"], contact["l"]),
        source={"kind": "csv", "path": str(p), "sha256": sha256_file(p), "smooth_s": smooth},
        toe_state=_toe_states(frame),
    )


_GAIT_BASE = (
    ("q", ("x_m", "y_m", "z_m", "qx", "qy", "qz", "qw")),
    ("v", ("vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s")),
    ("a", ("ax_m_s2", "ay_m_s2", "az_m_s2", "dwx_rad_s2", "dwy_rad_s2", "dwz_rad_s2")),
)
_GAIT_JOINT = {"q": "q_rad", "v": "v_rad_s", "a": "a_rad_s2"}


def _read_gait_table(p: Path, frame: Any, robot: Any) -> Trajectory:
    """A ``toeid gait`` joints.csv: q, v, a as written, contacts from zmp.csv beside it."""
    from toeid.io import sha256_file

    needed = ["t_s"]
    for kind, names in _GAIT_BASE:
        needed += [f"base_{n}" for n in names]
        needed += [f"{j}_{_GAIT_JOINT[kind]}" for j in robot.joint_names]
    missing = [c for c in needed if c not in frame.columns]
    if missing:
        raise DataError(
            f"{p}: missing column(s) {', '.join(missing[:6])}{' …' if len(missing) > 6 else ''}"
            f"; is it from toeid gait for robot {robot.name!r} (rigid feet vs passive toes)?"
        )
    t = _times(p, frame, at_least=2)
    arrays = {}
    for kind, names in _GAIT_BASE:
        cols = [f"base_{n}" for n in names]
        cols += [f"{j}_{_GAIT_JOINT[kind]}" for j in robot.joint_names]
        arrays[kind] = numeric_columns(frame, cols, p)
        _check_finite(p, arrays[kind], cols)
    _check_ranges(p, robot, list(robot.joint_names), arrays["q"][:, 7:], t)
    q, v, a = arrays["q"], arrays["v"], arrays["a"]
    # Column order above is the robot's joint order; put it in Pinocchio index order.
    for kind, arr in (("q", q), ("v", v), ("a", a)):
        ordered = arr.copy()
        offset = 7 if kind == "q" else 6
        for k, j in enumerate(robot.joint_names):
            idx = robot.q_index(j) if kind == "q" else robot.v_index(j)
            ordered[:, idx] = arr[:, offset + k]
        arr[:] = ordered
    source = {"kind": "toeid gait joints.csv", "path": str(p), "sha256": sha256_file(p)}
    zmp = margin = None
    if {"r_contact", "l_contact"} <= set(frame.columns):
        side_table = frame
    else:
        beside = p.parent / "zmp.csv"
        if not beside.is_file():
            raise DataError(
                f"{p}: no r_contact/l_contact columns and no zmp.csv beside it; add the "
                "contact columns (sole, toe, heel, tip, swing)"
            )
        side_table = read_csv_table(beside)
        lacking = [c for c in ("t_s", "r_contact", "l_contact") if c not in side_table.columns]
        if lacking:
            raise DataError(
                f"{beside}: missing column(s) {', '.join(lacking)}; is it the zmp.csv of the "
                f"toeid gait run that wrote {p.name}?"
            )
        t_side = numeric_columns(side_table, ["t_s"], beside)[:, 0]
        if len(side_table) != len(frame) or not np.allclose(t_side, t):
            raise DataError(f"{beside}: its times do not match {p}; use files of one run")
        source["contacts_file"] = str(beside)
        if {"zmp_x_m", "zmp_y_m"} <= set(side_table.columns):
            zmp = numeric_columns(side_table, ["zmp_x_m", "zmp_y_m"], beside)
        if "margin_m" in side_table.columns:
            margin = numeric_columns(side_table, ["margin_m"], beside)[:, 0]
    contact = {
        s: np.asarray(side_table[f"{s}_contact"].astype(str).str.strip().to_numpy(), dtype=str)
        for s in ("r", "l")
    }
    phase = (
        np.asarray(side_table["phase"].astype(str).to_numpy(), dtype=str)
        if "phase" in side_table.columns
        else phase_labels(contact["r"], contact["l"])
    )
    toe_state = _toe_states(side_table)
    return Trajectory(t, q, v, a, contact, phase, zmp, margin, source, toe_state)


def _times(p: Path, frame: Any, *, at_least: int) -> F64:
    """The ``t_s`` column: numbers, finite, strictly increasing (else the row is named)."""
    t = numeric_columns(frame, ["t_s"], p)[:, 0]
    if len(t) < at_least:
        raise DataError(f"{p}: {len(t)} rows; a trajectory needs at least {at_least} samples")
    if not np.isfinite(t).all():
        i = int(np.flatnonzero(~np.isfinite(t))[0])
        raise DataError(f"{p}: t_s is empty or not finite at line {i + 2}; fill or drop the row")
    if np.abs(t).max() > 1e7:
        i = int(np.argmax(np.abs(t)))
        raise DataError(f"{p}: t_s = {t[i]:.4g} s at line {i + 2} is beyond ±1e7 s; times in s")
    back = np.flatnonzero(np.diff(t) < 1e-9)
    if back.size:
        i = int(back[0]) + 1
        raise DataError(
            f"{p}: t_s must increase strictly (by at least 1 ns); line {i + 2} has "
            f"t = {t[i]:.9g} s after {t[i - 1]:.9g} s ({back.size} such step(s)); sort or drop "
            "the rows"
        )
    return np.asarray(t, dtype=np.float64)


_MAX_BASE = (1e4, 1e4, 1e4, 100.0, 100.0, 100.0)  # [m] and [rad]: far beyond any walk


def _check_base(p: Path, base: F64, t: F64) -> None:
    """Refuse pelvis poses no walk reaches (they overflow the derivatives)."""
    for k, name in enumerate(BASE_COLUMNS):
        bad = np.flatnonzero(np.abs(base[:, k]) > _MAX_BASE[k])
        if bad.size:
            i = int(bad[0])
            unit = "m" if k < 3 else "rad"
            raise DataError(
                f"{p}: {name} = {base[i, k]:.4g} {unit} at line {i + 2} (t = {t[i]:.4g} s) is "
                f"beyond ±{_MAX_BASE[k]:g} {unit}; check the column's unit"
            )


def _check_finite(p: Path, values: F64, columns: list[str]) -> None:
    bad = ~np.isfinite(values)
    if bad.any():
        i, k = (int(x[0]) for x in np.nonzero(bad))
        raise DataError(
            f"{p}: column {columns[k]!r} is empty or not finite at line {i + 2} "
            f"({int(bad.sum())} such cell(s)); fill or drop the gaps before predicting"
        )


def _check_ranges(p: Path, robot: Any, joints: list[str], angles: F64, t: F64) -> None:
    """Refuse joint angles outside the robot's ranges, as the planner's own angles are."""
    limits = getattr(robot, "limits", {}) or {}
    for k, name in enumerate(joints):
        lim = limits.get(name)
        if lim is None:
            continue
        col = angles[:, k]
        bad = np.flatnonzero((col < lim.lower - 1e-9) | (col > lim.upper + 1e-9))
        if bad.size:
            i = int(bad[0])
            raise DataError(
                f"{p}: {name} = {col[i]:.4g} rad at sample {i} (t = {t[i]:.4f} s, line "
                f"{i + 2}) is outside its range [{lim.lower:.4f}, {lim.upper:.4f}] rad "
                f"({bad.size} sample(s) outside); fix the trajectory or the robot file's limits"
            )


def _toe_states(table: Any) -> dict[str, NDArray[np.str_]]:
    return {
        s: np.asarray(table[f"{s}_toe_state"].astype(str).str.strip().to_numpy(), dtype=str)
        for s in ("r", "l")
        if f"{s}_toe_state" in table.columns
    }


def trajectory_frame(traj: Trajectory, robot: Any) -> Any:
    """The trajectory as a joints-file table (the format :func:`read_joint_trajectory` reads).

    Args:
        traj: The trajectory.
        robot: Its robot.

    Returns:
        A ``pandas.DataFrame``.
    """
    import pandas as pd

    return pd.DataFrame(trajectory_columns(traj, robot))


def trajectory_columns(traj: Trajectory, robot: Any) -> dict[str, NDArray[Any]]:
    """The :func:`trajectory_frame` table as named (N,) columns (no pandas needed)."""
    import pinocchio as pin

    cols: dict[str, Any] = {"t_s": traj.t}
    rpy = np.array(
        [pin.rpy.matrixToRpy(pin.Quaternion(qi[3:7]).toRotationMatrix()) for qi in traj.q]
    )
    rpy = np.unwrap(rpy, axis=0)
    for k, name in enumerate(BASE_COLUMNS):
        cols[name] = traj.q[:, k] if k < 3 else rpy[:, k - 3]
    for name in robot.joint_names:
        cols[f"{name}_rad"] = traj.q[:, robot.q_index(name)]
    cols["r_contact"] = traj.contact["r"]
    cols["l_contact"] = traj.contact["l"]
    for side, state in traj.toe_state.items():
        cols[f"{side}_toe_state"] = state
    return cols
