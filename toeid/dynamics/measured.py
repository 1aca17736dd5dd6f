"""Predicted vs measured joint energy (paper §6.3: 3.5 % total error).

``currents.csv`` holds ``t_s`` and, per joint, the motor current ``<joint>_A`` (converted
with the joint's Ki from ``transmission.yaml``) or the joint torque ``<joint>_Nm``. The
measured power is τ_measured·θ̇ with θ̇ from the trajectory, both on the log's time base.
The log is read by :func:`toeid.io.read_table`: any delimiter, decimal commas, preamble
lines, and units in the names (``t/ms``, ``r_knee [mA]``, ``l_knee (N·m)``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.energy import sample_weights
from toeid.dynamics.prediction import Prediction
from toeid.errors import DataError
from toeid.gait.toe_step import SAMPLES_PER_PERIOD
from toeid.io.table import read_table
from toeid.io.timestamps import checked_times

__all__ = [
    "MIN_SAMPLES",
    "OPPOSITE_CORRELATION",
    "MeasuredComparison",
    "compare_measured",
    "motion_step",
]

#: Fewest log rows within the prediction's span: an energy ∫|τ·θ̇| dt from fewer is not an
#: integral over the motion (two rows gave "error +1384 %" between 0.00 J and 0.00 J).
MIN_SAMPLES = 20


@dataclass(frozen=True)
class MeasuredComparison:
    """Energy ∫|P| dt per joint, predicted and measured, over the log's time span.

    Attributes:
        joints: Joint → ``predicted`` [J], ``measured`` [J], ``error_pct``, and
            ``torque_correlation`` of the measured with the predicted torque.
        total: Sum over the logged joints, same keys.
        window: (start, end) of the compared span [s].
        source: The log's path and SHA-256.
    """

    joints: dict[str, dict[str, float | None]]
    total: dict[str, float | None]
    window: tuple[float, float]
    source: dict[str, str]

    def to_dict(self) -> dict[str, Any]:
        """Plain content for ``summary.yaml``."""
        return {
            "joints": self.joints,
            "total": self.total,
            "window_s": list(self.window),
            "paper_total_error_pct": 3.5,
            "source": self.source,
        }

    def summary(self) -> str:
        """Per joint predicted vs measured energy."""
        lines = [
            f"predicted vs measured energy over {self.window[0]:.3f}–{self.window[1]:.3f} s "
            "(paper: 3.5 % total error)",
        ]
        for j, row in {**self.joints, "total": self.total}.items():
            err = row["error_pct"]
            lines.append(
                f"  {j:<14} predicted {row['predicted']:8.2f} J  measured {row['measured']:8.2f} J"
                f"  error {'–' if err is None else f'{err:+.1f} %'}"
            )
        unrelated = []
        for j, row in self.joints.items():
            r = row.get("torque_correlation")
            if r is not None and r < OPPOSITE_CORRELATION:
                lines.append(
                    f"  warning: {j}'s measured torque runs against the predicted one "
                    f"(correlation {r:+.2f}; its energy cannot show it): the log's sign "
                    "convention is the other one; negate its column"
                )
            elif r is not None and r < UNRELATED_CORRELATION:
                unrelated.append(f"{j} {r:+.2f}")
        if unrelated:
            lines.append(
                f"  warning: the measured torque does not follow the predicted one "
                f"(correlation {', '.join(unrelated)}), so the energies above are no check of "
                "the prediction: is the log of this walk, and does its time column run at "
                "the logger's rate (its unit, its start)?"
            )
        return "\n".join(lines)


#: A measured torque whose correlation with the predicted one is below this runs against
#: it: the log's sign convention is the other one (∫|τ·θ̇| cannot tell).
OPPOSITE_CORRELATION = -0.5
#: Below this (and above :data:`OPPOSITE_CORRELATION`) the measured torque does not follow
#: the predicted one at all: a log of another run, or one whose clock runs off.
UNRELATED_CORRELATION = 0.5


def _correlation(a: NDArray[np.float64], b: NDArray[np.float64]) -> float | None:
    """Pearson correlation of two torque series, None if either is constant."""
    da, db = a - a.mean(), b - b.mean()
    norm = float(np.sqrt((da @ da) * (db @ db)))
    return None if norm == 0 else float(da @ db) / norm


def motion_step(pred: Prediction) -> float:
    """A tenth of the period of the prediction's fastest joint motion [s].

    A joint's motion has the time scale RMS(θ̇)/RMS(θ̈) (1/ω for a sine of ω); a log step
    up to a tenth of its period 2π/ω, the toe's rule
    (:data:`toeid.gait.toe_step.SAMPLES_PER_PERIOD`), loses none of its energy.

    Args:
        pred: The prediction.

    Returns:
        The step [s]; 0 for a motion without accelerations.
    """
    rate = np.sqrt(np.mean(pred.qd**2, axis=0))
    acc = np.sqrt(np.mean(pred.qdd**2, axis=0))
    moving = acc > 0
    if not moving.any():
        return 0.0
    scale = float(np.min(rate[moving] / acc[moving]))
    return 2.0 * np.pi * scale / SAMPLES_PER_PERIOD


def compare_measured(
    pred: Prediction,
    path: str | os.PathLike[str],
    torque_constants: dict[str, float | None],
) -> MeasuredComparison:
    """Compare the prediction's joint energy with a current (or torque) log.

    Args:
        pred: The prediction (its motion must be the logged one).
        path: ``currents.csv``.
        torque_constants: Joint → Ki [N·m/A] (from ``transmission.yaml``), or ``None``.

    Returns:
        The comparison.

    Raises:
        DataError: Unreadable file, times that repeat, go backwards or leave a gap
            (:mod:`toeid.io.timestamps`; a step up to :func:`motion_step` is no gap), no
            usable column, no time overlap or fewer than
            :data:`MIN_SAMPLES` rows in it, or a current column for a joint without Ki.
    """
    from toeid.io import sha256_file

    p = Path(path)
    table = read_table(p, kind="current or torque log")
    if not table.header or table.lookup("t_s") is None:
        raise DataError(
            f"{p}: needs a t_s column (time [s]; or 't [ms]', 'time (s)'); columns are "
            f"{list(table.names) if table.header else 'unnamed (no header line)'}"
        )
    t = checked_times(
        table.si_columns(["t_s"])[:, 0],
        path=p,
        line_of=table.line_of,
        at_least=2,
        needs="t_s",
        min_gap=motion_step(pred),
    )
    lo, hi = max(t[0], pred.t[0]), min(t[-1], pred.t[-1])
    inside = (t >= lo) & (t <= hi)
    if inside.sum() < 2:
        raise DataError(
            f"{p}: its times {t[0]:.3f}–{t[-1]:.3f} s do not overlap the prediction "
            f"{pred.t[0]:.3f}–{pred.t[-1]:.3f} s"
        )
    if inside.sum() < MIN_SAMPLES:
        raise DataError(
            f"{p}: only {int(inside.sum())} of its rows fall within the prediction's "
            f"{pred.t[0]:.3f}–{pred.t[-1]:.3f} s (at {lo:.3f}–{hi:.3f} s); an energy "
            f"comparison needs at least {MIN_SAMPLES}: log the walk, at a rate that "
            "follows its motion"
        )
    t = t[inside]
    w_meas = sample_weights(t)
    w_pred = sample_weights(pred.t) * ((pred.t >= lo) & (pred.t <= hi))
    power, all_tau = pred.power, pred.tau
    joints: dict[str, dict[str, float | None]] = {}
    for k, joint in enumerate(pred.joints):
        hit = table.find((joint,), ("torque", "current"))
        if hit is None:
            continue
        col, unit = hit
        tau = table.si(col, unit)[inside]
        if unit.quantity == "current":
            ki = torque_constants.get(joint)
            if ki is None:
                raise DataError(
                    f"{p}: column {table.names[col]} needs the joint's torque constant; add "
                    f"{joint} to transmission.yaml or log torque as {joint}_Nm"
                )
            tau = ki * tau
        if not np.isfinite(tau).all():
            raise DataError(f"{p}: non-finite values for {joint}; fill or drop the gaps")
        qd = np.interp(t, pred.t, pred.qd[:, k])
        measured = float(w_meas @ np.abs(tau * qd))
        predicted = float(w_pred @ np.abs(power[:, k]))
        joints[joint] = {
            "predicted": predicted,
            "measured": measured,
            "error_pct": None if measured == 0 else 100.0 * (predicted - measured) / measured,
            "torque_correlation": _correlation(np.interp(t, pred.t, all_tau[:, k]), tau),
        }
    if not joints:
        raise DataError(
            f"{p}: no <joint>_A or <joint>_Nm column for any of {', '.join(pred.joints)}"
        )
    tp = sum(float(v["predicted"] or 0.0) for v in joints.values())
    tm = sum(float(v["measured"] or 0.0) for v in joints.values())
    total: dict[str, float | None] = {
        "predicted": tp,
        "measured": tm,
        "error_pct": None if tm == 0 else 100.0 * (tp - tm) / tm,
    }
    return MeasuredComparison(
        joints, total, (float(lo), float(hi)), {"path": str(p), "sha256": sha256_file(p)}
    )
