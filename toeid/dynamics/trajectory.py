"""The motion to analyse: from the gait planner, or from a joint-angle CSV file.

A CSV trajectory (``--trajectory joints.csv``) has one row per sample and the columns

- ``t_s``: time [s], strictly increasing (need not be uniform), at least
  :data:`toeid.dynamics.noise.MIN_ROWS` rows; a standing or squatting log (no foot
  lifting) is a motion like a walk;
- ``base_x_m, base_y_m, base_z_m, base_roll_rad, base_pitch_rad, base_yaw_rad``: pelvis pose;
- one column per joint of the robot, ``<joint>_rad`` (e.g. ``r_knee_rad``);
- ``r_contact, l_contact``: ``sole``, ``toe``, ``heel``, ``tip`` or ``swing``;
- optionally ``r_toe_state, l_toe_state``: ``ground``, ``tip`` or ``free`` (a passive toe
  resting on its tip adds a normal force there).

Velocities and accelerations come from a C² cubic spline through each column
(optionally after a Savitzky–Golay smoothing of noisy, uniformly sampled data); the
pelvis angular rates use the roll–pitch–yaw Jacobian and its time derivative, so the
Pinocchio ``v`` and ``a`` are consistent with ``q`` (no finite-difference lag).

A joints file is read through :func:`toeid.io.read_table` (a header line required); the
checks on its time, base and joint columns name a bad value's file line.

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
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.contacts import CONTACT_LABELS
from toeid.dynamics.derivatives import derivatives
from toeid.dynamics.noise import MIN_ROWS, check_noise
from toeid.errors import DataError
from toeid.gait.support import phase_labels
from toeid.gait.toe_step import check_log_step, toe_step_limit
from toeid.io.table import Table, read_table
from toeid.io.timestamps import checked_times

if TYPE_CHECKING:
    import pandas as pd

    from toeid.gait.result import GaitResult
    from toeid.robot import Robot

__all__ = [
    "BASE_COLUMNS",
    "Trajectory",
    "read_joint_trajectory",
    "trajectory_columns",
    "trajectory_frame",
]

logger = logging.getLogger(__name__)

F64 = NDArray[np.float64]
#: Where a motion came from: kind, path, SHA-256, smoothing window [s].
Provenance = dict[str, str | float | None]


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
    source: Provenance = field(default_factory=dict)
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
    def from_gait(cls, result: GaitResult) -> Trajectory:
        """Wrap a :class:`toeid.gait.GaitResult` (``plan_walk``).

        Args:
            result: The planner's output.

        Returns:
            The trajectory.
        """
        return cls(
            t=np.asarray(result.t, dtype=float),
            q=np.asarray(result.q, dtype=float),
            v=np.asarray(result.v, dtype=float),
            a=np.asarray(result.a, dtype=float),
            contact={s: np.asarray(result.contact[s]).astype(str) for s in ("r", "l")},
            phase=np.asarray(result.phase).astype(str),
            zmp=np.asarray(result.zmp, dtype=float),
            stability_margin=np.asarray(result.margin, dtype=float),
            source={"kind": "planner"},
            toe_state={s: np.asarray(v).astype(str) for s, v in result.toe_state.items()},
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


def read_joint_trajectory(
    path: str | os.PathLike[str], robot: Robot, *, smooth: float | None = None
) -> Trajectory:
    """Read a joint-angle CSV file (see the module docstring) for a robot.

    The file is read by :func:`toeid.io.read_table` (any delimiter, decimal commas,
    preamble lines); a column may name its own unit (``r_knee [deg]``, ``t/ms``,
    ``base_z (mm)``) and is converted to SI.

    Args:
        path: The CSV file.
        robot: The robot the angles belong to.
        smooth: Savitzky–Golay window in [s] applied before differentiation (noisy,
            uniformly sampled logs); ``None`` for none.

    Returns:
        The trajectory with spline-derived velocities and accelerations.

    Raises:
        DataError: Missing columns, bad times, unknown contact labels, non-finite values.
    """
    import pinocchio as pin

    p = Path(path)
    table = read_joints_table(p)
    joints = list(robot.joint_names)
    if table.lookup("base_qw") is not None and table.lookup(f"{joints[0]}_q_rad") is not None:
        return _read_gait_table(table, robot)
    columns = [*BASE_COLUMNS, *(f"{j}_rad" for j in joints)]
    needed = ["t_s", *columns, "r_contact", "l_contact"]
    missing = table.missing(needed)
    if missing:
        raise DataError(
            f"{p}: missing column(s) {', '.join(missing)}; a joints file needs {', '.join(needed)}"
            " (units may differ, e.g. 'r_knee [deg]', 't/ms')"
        )
    t = times(table, robot, at_least=MIN_ROWS, needs="a joints file (its noise check)")
    numeric = table.si_columns(columns)
    check_finite(table, numeric, columns)
    check_base(table, numeric[:, :6], t)
    check_ranges(table, robot, joints, numeric[:, 6:], t)
    with np.errstate(all="ignore"):
        pos, vel, acc = derivatives(numeric, t, smooth)
    if not (np.isfinite(vel).all() and np.isfinite(acc).all()):
        raise DataError(
            f"{p}: the rates or accelerations of its columns are not finite (a jump over a "
            "tiny time step?); check t_s and the values"
        )
    contact = labels(table, ("r_contact", "l_contact"))
    check_noise(
        [table.label(_index(table, c)) for c in columns],
        ["m" if c.endswith("_m") else "rad" for c in columns],
        numeric,
        acc,
        t,
        smooth,
        path=str(p),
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
    from toeid.io import sha256_file

    return Trajectory(
        t=t,
        q=q,
        v=v,
        a=a,
        contact=contact,
        phase=phase_labels(contact["r"], contact["l"]),
        source={"kind": "csv", "path": str(p), "sha256": sha256_file(p), "smooth_s": smooth},
        toe_state=toe_states(table),
    )


_GAIT_BASE = (
    ("q", ("x_m", "y_m", "z_m", "qx", "qy", "qz", "qw")),
    ("v", ("vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s")),
    ("a", ("ax_m_s2", "ay_m_s2", "az_m_s2", "dwx_rad_s2", "dwy_rad_s2", "dwz_rad_s2")),
)
_GAIT_JOINT = {"q": "q_rad", "v": "v_rad_s", "a": "a_rad_s2"}


def _read_gait_table(table: Table, robot: Robot) -> Trajectory:
    """A ``toeid gait`` joints.csv: q, v, a as written, contacts from zmp.csv beside it."""
    from toeid.io import sha256_file

    p = table.path
    needed = ["t_s"]
    for kind, names in _GAIT_BASE:
        needed += [f"base_{n}" for n in names]
        needed += [f"{j}_{_GAIT_JOINT[kind]}" for j in robot.joint_names]
    missing = table.missing(needed)
    if missing:
        raise DataError(
            f"{p}: missing column(s) {', '.join(missing[:6])}{' …' if len(missing) > 6 else ''}"
            f"; is it from toeid gait for robot {robot.name!r} (rigid feet vs passive toes)?"
        )
    t = times(table, robot, at_least=2, needs="a trajectory")
    arrays = {}
    for kind, names in _GAIT_BASE:
        cols = [f"base_{n}" for n in names]
        cols += [f"{j}_{_GAIT_JOINT[kind]}" for j in robot.joint_names]
        arrays[kind] = table.si_columns(cols)
        check_finite(table, arrays[kind], cols)
    check_ranges(table, robot, list(robot.joint_names), arrays["q"][:, 7:], t)
    q, v, a = arrays["q"], arrays["v"], arrays["a"]
    # Column order above is the robot's joint order; put it in Pinocchio index order.
    for kind, arr in (("q", q), ("v", v), ("a", a)):
        ordered = arr.copy()
        offset = 7 if kind == "q" else 6
        for k, j in enumerate(robot.joint_names):
            idx = robot.q_index(j) if kind == "q" else robot.v_index(j)
            ordered[:, idx] = arr[:, offset + k]
        arr[:] = ordered
    source: Provenance = {"kind": "toeid gait joints.csv", "path": str(p), "sha256": sha256_file(p)}
    zmp = margin = None
    if not table.missing(("r_contact", "l_contact")):
        side_table = table
    else:
        beside = p.parent / "zmp.csv"
        if not beside.is_file():
            raise DataError(
                f"{p}: no r_contact/l_contact columns and no zmp.csv beside it; add the "
                "contact columns (sole, toe, heel, tip, swing)"
            )
        side_table = read_joints_table(beside)
        lacking = side_table.missing(("t_s", "r_contact", "l_contact"))
        if lacking:
            raise DataError(
                f"{beside}: missing column(s) {', '.join(lacking)}; is it the zmp.csv of the "
                f"toeid gait run that wrote {p.name}?"
            )
        t_side = side_table.si_columns(["t_s"])[:, 0]
        if len(side_table) != len(table) or not np.allclose(t_side, t):
            raise DataError(f"{beside}: its times do not match {p}; use files of one run")
        source["contacts_file"] = str(beside)
        if not side_table.missing(("zmp_x_m", "zmp_y_m")):
            zmp = side_table.si_columns(["zmp_x_m", "zmp_y_m"])
        if side_table.lookup("margin_m") is not None:
            margin = side_table.si_columns(["margin_m"])[:, 0]
    contact = labels(side_table, ("r_contact", "l_contact"))
    phase_col = side_table.lookup("phase")
    phase = (
        side_table.text(phase_col[0])
        if phase_col is not None
        else phase_labels(contact["r"], contact["l"])
    )
    toe_state = toe_states(side_table)
    return Trajectory(t, q, v, a, contact, phase, zmp, margin, source, toe_state)


def trajectory_frame(traj: Trajectory, robot: Robot) -> pd.DataFrame:
    """The trajectory as a joints-file table (the format :func:`read_joint_trajectory` reads).

    Args:
        traj: The trajectory.
        robot: Its robot.

    Returns:
        A ``pandas.DataFrame``.
    """
    import pandas as pd

    return pd.DataFrame(trajectory_columns(traj, robot))


def trajectory_columns(
    traj: Trajectory, robot: Robot
) -> dict[str, NDArray[np.float64] | NDArray[np.str_]]:
    """The :func:`trajectory_frame` table as named (N,) columns (no pandas needed)."""
    import pinocchio as pin

    cols: dict[str, NDArray[np.float64] | NDArray[np.str_]] = {"t_s": traj.t}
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


# The joints file: its table, the checks on its columns, and their derivatives.

BASE_COLUMNS = (
    "base_x_m",
    "base_y_m",
    "base_z_m",
    "base_roll_rad",
    "base_pitch_rad",
    "base_yaw_rad",
)


#: Columns of words: read as written, so a label such as ``none`` is named, not missing.
_LABEL_COLUMNS = ("r_contact", "l_contact", "r_toe_state", "l_toe_state", "phase")


def read_joints_table(p: Path) -> Table:
    """The table of a joints or zmp file; a file without a line of column names is refused."""
    table = read_table(p, kind="joints CSV", text_columns=_LABEL_COLUMNS)
    for note in table.notes:
        logger.info("%s", note)
    if not table.header:
        raise DataError(
            f"{p}: not a CSV table of named columns (no header line above its numbers); "
            "pass a joints CSV with a header such as t_s,base_x_m,…"
        )
    return table


def labels(table: Table, names: tuple[str, str]) -> dict[str, NDArray[np.str_]]:
    """Side → (N,) labels of the ``r_…``/``l_…`` contact columns (both present), checked."""
    out = {}
    for side, name in zip(("r", "l"), names, strict=True):
        k = _index(table, name)
        words = table.text(k)
        bad = np.flatnonzero(~np.isin(words, CONTACT_LABELS))
        if bad.size:
            i = int(bad[0])
            raise DataError(
                f"{table.path}: column {table.label(k)!r}, line {table.line_of(i)}: unknown "
                f"contact label {str(words[i])!r} ({bad.size} such cell(s)); use "
                f"{', '.join(CONTACT_LABELS)} (swing for a foot in the air)"
            )
        out[side] = words
    return out


def _index(table: Table, name: str) -> int:
    hit = table.lookup(name)
    assert hit is not None  # checked by the caller
    return hit[0]


#: A single step up to this many toe step limits (:func:`toe_step_limit`) is a logger's
#: stall, not a gap: one step of 11, 21 or 52 ms in the shipped walk's 1 ms joints file,
#: in the toe's swing, moved ∫|P| by 0.01, 0.04 and 0.03 % (1313.98 J); a fifth of the
#: toe's period (20.8 ms) keeps its swing followed.
STALL_STEPS = 2.0


def times(table: Table, robot: Robot, *, at_least: int, needs: str) -> F64:
    """The time column in [s]: enough rows, numbers, finite, strictly increasing, whole.

    The rules are :func:`toeid.io.timestamps.checked_times`' (a repeated time is a clock
    coarser than the sampling); a bad value's file line is named. A step up to
    :data:`STALL_STEPS` toe step limits is a logger's stall, not a gap; the median step
    must show the robot's passive toe (:func:`toeid.gait.toe_step.check_log_step`).
    """
    p = table.path
    t = table.si_columns(["t_s"])[:, 0]
    with np.errstate(invalid="ignore"):
        big = np.flatnonzero(np.abs(t) > 1e7)
    if big.size:
        i = int(big[0])
        raise DataError(
            f"{p}: t_s = {t[i]:.4g} s at line {table.line_of(i)} is beyond ±1e7 s; times in s"
        )
    limit = toe_step_limit(robot)
    t = checked_times(
        t,
        path=p,
        line_of=table.line_of,
        at_least=at_least,
        needs=needs,
        min_gap=0.0 if limit is None else STALL_STEPS * limit,
    )
    check_log_step(robot, float(np.median(np.diff(t))), path=str(p))
    return t


_MAX_BASE = (1e4, 1e4, 1e4, 100.0, 100.0, 100.0)  # [m] and [rad]: far beyond any walk


def check_base(table: Table, base: F64, t: F64) -> None:
    """Refuse pelvis poses no walk reaches (they overflow the derivatives)."""
    for k, name in enumerate(BASE_COLUMNS):
        bad = np.flatnonzero(np.abs(base[:, k]) > _MAX_BASE[k])
        if bad.size:
            i = int(bad[0])
            unit = "m" if k < 3 else "rad"
            raise DataError(
                f"{table.path}: {name} = {base[i, k]:.4g} {unit} at line {table.line_of(i)} "
                f"(t = {t[i]:.4g} s) is beyond ±{_MAX_BASE[k]:g} {unit}; check the column's unit"
            )


def check_finite(table: Table, values: F64, columns: list[str]) -> None:
    """Refuse an empty or non-finite cell, naming its column and file line."""
    bad = ~np.isfinite(values)
    if bad.any():
        i, k = (int(x[0]) for x in np.nonzero(bad))
        raise DataError(
            f"{table.path}: column {columns[k]!r} is empty or not finite at line "
            f"{table.line_of(i)} ({int(bad.sum())} such cell(s)); fill or drop the gaps before "
            "predicting"
        )


def check_ranges(table: Table, robot: Robot, joints: list[str], angles: F64, t: F64) -> None:
    """Refuse joint angles outside the robot's ranges, as the planner's own angles are."""
    for k, name in enumerate(joints):
        lim = robot.limits.get(name)
        if lim is None:
            continue
        col = angles[:, k]
        bad = np.flatnonzero((col < lim.lower - 1e-9) | (col > lim.upper + 1e-9))
        if bad.size:
            i = int(bad[0])
            raise DataError(
                f"{table.path}: {name} = {col[i]:.4g} rad at sample {i} (t = {t[i]:.4f} s, line "
                f"{table.line_of(i)}) is outside its range [{lim.lower:.4f}, {lim.upper:.4f}] "
                f"rad ({bad.size} sample(s) outside); fix the trajectory or the robot file's limits"
            )


def toe_states(table: Table) -> dict[str, NDArray[np.str_]]:
    """Side → (N,) passive toe states of the optional ``r_toe_state``/``l_toe_state``."""
    out = {}
    for side in ("r", "l"):
        hit = table.lookup(f"{side}_toe_state")
        if hit is not None:
            out[side] = table.text(hit[0])
    return out
