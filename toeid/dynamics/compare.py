"""With vs without passive toes: % change of peak torque, peak power and energy (§6.4, Fig. 14).

The paper's figures are printed beside ours for reference only: our robot is not
SURENA III, and the paper does not say whether its per-joint numbers are one leg or both.
Here a joint group (``knee``, ``ankle_pitch``, ...) sums the energy of both legs and takes
the larger peak of the two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from toeid.dynamics.energy import PHASES
from toeid.dynamics.prediction import Prediction
from toeid.dynamics.rigid import ankle_lift

if TYPE_CHECKING:
    from toeid.robot import FootGeometry

__all__ = ["PAPER_CHANGES", "Comparison", "compare_predictions", "same_lift_heel_off"]

#: The paper's reported changes with passive toes [%] (§6.4).
PAPER_CHANGES: dict[str, dict[str, float]] = {
    "ankle_pitch": {"energy": -15.3, "peak_power": -16.6},
    "knee": {"energy": -9.0, "peak_power": -11.4},
}
#: The paper's reported energy changes by phase [%] (§6.4: SS swing −10.8 %, DS −4.9 %).
PAPER_PHASE_CHANGES: dict[str, float] = {"SS_swing": -10.8, "DS": -4.9}

_MEASURES = ("peak_torque", "peak_power", "energy", "energy_multibody")


def _pct(new: float, old: float) -> float | None:
    return None if old == 0 else 100.0 * (new - old) / old


@dataclass(frozen=True)
class Comparison:
    """Passive toes vs rigid feet on the same gait parameters.

    Attributes:
        joints: Joint → measure → {``toes``, ``rigid``, ``change_pct``}.
        groups: Generic joint (both legs) → measure → {``toes``, ``rigid``,
            ``change_pct``, ``paper_pct``}.
        phases: Phase → {``toes``, ``rigid``, ``change_pct``, ``paper_pct``} of the
            whole-robot energy ∫|P| dt [J].
        totals: Whole-robot energy measures → {``toes``, ``rigid``, ``change_pct``}.
        heel_off_deg: Heel-off angle Q_fb of the toed and of the rigid-foot walk [deg].
        pivot_m: Heel-off pivot ahead of the ankle, toed (toe axis) and rigid foot [m]:
            the centre-of-pressure lever of the trailing foot in heel-off.
        ankle_lift_m: Ankle rise at the end of heel-off, toed and rigid foot [m].
    """

    joints: dict[str, dict[str, dict[str, float | None]]]
    groups: dict[str, dict[str, dict[str, float | None]]]
    phases: dict[str, dict[str, float | None]]
    totals: dict[str, dict[str, float | None]]
    heel_off_deg: tuple[float, float] | None = None
    pivot_m: tuple[float, float] | None = None
    ankle_lift_m: tuple[float, float] | None = None

    def difference(self) -> str:
        """One line: what differs between the two walks (CoP lever, ankle lift)."""
        if self.pivot_m is None or self.ankle_lift_m is None:
            return ""
        (pt, pr), (lt, lr) = self.pivot_m, self.ankle_lift_m
        return (
            f"what differs: in heel-off the trailing foot's CoP sits on its pivot, "
            f"{pt * 1e3:.0f} mm (toe axis) vs {pr * 1e3:.0f} mm (rigid sole edge) ahead of "
            f"the ankle ({(pr - pt) * 1e3:+.0f} mm lever); the ankle lifts {lt * 1e3:.1f} vs "
            f"{lr * 1e3:.1f} mm ({(lr - lt) * 1e3:+.1f} mm); both follow from the rigid "
            "foot's pivot and heel-off angle (rigid_pivot, rigid_heel_off)"
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain content for ``summary.yaml``."""
        return {
            "joints": self.joints,
            "groups": self.groups,
            "phases": self.phases,
            "totals": self.totals,
            "paper_note": "paper figures are SURENA III's (§6.4), shown for reference only",
            "heel_off_deg": _pair(self.heel_off_deg),
            "heel_off_pivot_m": _pair(self.pivot_m),
            "ankle_lift_m": _pair(self.ankle_lift_m),
        }

    def summary(self) -> str:
        """Table: per joint group the % change of peak torque, peak power, energy vs paper."""

        def fmt(v: float | None) -> str:
            return "     –" if v is None else f"{v:+6.1f}"

        lines = [
            "passive toes vs rigid feet (% change; paper's SURENA III figures for reference)",
            *(
                []
                if self.heel_off_deg is None
                else [
                    f"heel-off {self.heel_off_deg[0]:g}° about the toe axis vs "
                    f"{self.heel_off_deg[1]:.3g}° about the rigid sole's edge"
                    + (
                        " (the paper's comparison: same angle)"
                        if self.heel_off_deg[0] == self.heel_off_deg[1]
                        else ""
                    )
                ]
            ),
            f"{'joint (both legs)':<18}{'peak τ':>8}{'peak P':>8}{'paper':>7}"
            f"{'energy':>8}{'mb only':>8}{'paper':>7}{'E toes [J]':>12}{'E rigid [J]':>12}",
        ]
        for group, row in self.groups.items():
            lines.append(
                f"{group:<18}{fmt(row['peak_torque']['change_pct']):>8}"
                f"{fmt(row['peak_power']['change_pct']):>8}"
                f"{fmt(row['peak_power']['paper_pct']):>7}"
                f"{fmt(row['energy']['change_pct']):>8}"
                f"{fmt(row['energy_multibody']['change_pct']):>8}"
                f"{fmt(row['energy']['paper_pct']):>7}"
                f"{row['energy']['toes'] or 0.0:>12.2f}{row['energy']['rigid'] or 0.0:>12.2f}"
            )
        for phase, prow in self.phases.items():
            lines.append(
                f"phase {phase:<12}{'':>16}{'':>7}{fmt(prow['change_pct']):>8}{'':>8}"
                f"{fmt(prow['paper_pct']):>7}{prow['toes'] or 0.0:>12.2f}"
                f"{prow['rigid'] or 0.0:>12.2f}"
            )
        tot, mb = self.totals["energy"], self.totals["energy_multibody"]
        lines.append(
            f"{'total':<18}{'':>16}{'':>7}{fmt(tot['change_pct']):>8}"
            f"{fmt(mb['change_pct']):>8}{'':>7}"
            f"{tot['toes'] or 0.0:>12.2f}{tot['rigid'] or 0.0:>12.2f}"
        )
        lines.append(
            "energy = ∫|P| dt with the transmission (Eq. 12); mb only = the multibody part "
            "∫|τ_multibody·θ̇| dt alone"
        )
        diff = self.difference()
        if diff:
            lines.append(diff)
        return "\n".join(lines)


def _pair(values: tuple[float, float] | None) -> dict[str, float] | None:
    return None if values is None else {"toes": values[0], "rigid": values[1]}


def same_lift_heel_off(foot: FootGeometry, heel_off: float, *, pivot: float | None = None) -> float:
    """Rigid-foot heel-off angle that lifts the ankle as much as a toed foot's [rad].

    A toed foot pivots on its toe axis (L_af ahead of the ankle), a rigid one on its sole
    tip (``ankle_to_tip`` ahead), both on the ground plane L_an below the ankle; the ankle
    height after a heel-off q is L_an·cos q + L·sin q. The paper compares equal angles,
    which lift the rigid foot's ankle higher.

    Args:
        foot: The toed foot's geometry (``ankle_height``, ``ankle_to_toe_joint``,
            ``ankle_to_tip``) [m].
        heel_off: The toed foot's heel-off angle Q_fb [rad].
        pivot: The rigid foot's pivot ahead of the ankle [m]; ``None``: ``ankle_to_tip``.

    Returns:
        The rigid foot's angle [rad] (≤ ``heel_off``).
    """
    h, l_toe = foot.ankle_height, foot.ankle_to_toe_joint
    l_tip = foot.ankle_to_tip if pivot is None else pivot
    target = h * math.cos(heel_off) + l_toe * math.sin(heel_off)
    # h·cos q + l·sin q = R·cos(q − φ), R = √(h² + l²), φ = atan2(l, h): rising for q < φ
    r, phi = math.hypot(h, l_tip), math.atan2(l_tip, h)
    return phi - math.acos(min(target / r, 1.0))


def compare_predictions(
    toes: Prediction,
    rigid: Prediction,
    *,
    heel_off_deg: tuple[float, float] | None = None,
    foot: FootGeometry | None = None,
    pivot_m: float | None = None,
) -> Comparison:
    """Compare a passive-toe prediction with a rigid-foot one.

    Args:
        toes: Prediction with passive toes.
        rigid: Prediction with rigid feet, same gait parameters.
        heel_off_deg: Heel-off angles of the two walks [deg], for the summary.
        foot: The toed foot's geometry; with ``heel_off_deg``, the summary says how the
            heel-off levers and ankle lifts differ.
        pivot_m: The rigid foot's heel-off pivot ahead of the ankle [m] (``None``: the
            toed foot's tip).

    Returns:
        The comparison.
    """
    a, b = toes.joint_table(), rigid.joint_table()
    joints = {
        j: {
            m: {"toes": a[j][m], "rigid": b[j][m], "change_pct": _pct(a[j][m], b[j][m])}
            for m in _MEASURES
        }
        for j in toes.joints
        if j in b
    }
    groups: dict[str, dict[str, dict[str, float | None]]] = {}
    generic = sorted({j.split("_", 1)[1] for j in joints}, key=lambda g: _order(toes, g))
    for g in generic:
        members = [j for j in joints if j.split("_", 1)[1] == g]
        row: dict[str, dict[str, float | None]] = {}
        for m in _MEASURES:
            if m.startswith("energy"):
                va = sum(a[j][m] for j in members)
                vb = sum(b[j][m] for j in members)
            else:
                va = max(a[j][m] for j in members)
                vb = max(b[j][m] for j in members)
            row[m] = {
                "toes": va,
                "rigid": vb,
                "change_pct": _pct(va, vb),
                "paper_pct": PAPER_CHANGES.get(g, {}).get(m),
            }
        groups[g] = row
    ta, tb = toes.totals(), rigid.totals()
    phases = {
        ph: {
            "toes": ta[f"energy_{ph}"],
            "rigid": tb[f"energy_{ph}"],
            "change_pct": _pct(ta[f"energy_{ph}"], tb[f"energy_{ph}"]),
            "paper_pct": PAPER_PHASE_CHANGES.get(ph),
        }
        for ph in PHASES
    }
    totals = {
        k: {"toes": ta[k], "rigid": tb[k], "change_pct": _pct(ta[k], tb[k])}
        for k in (
            "energy",
            "energy_multibody",
            "positive_work",
            "net_work",
            "bus_energy_regenerative",
        )
    }
    pivots = lifts = None
    if foot is not None and heel_off_deg is not None:
        rigid_pivot = foot.ankle_to_tip if pivot_m is None else pivot_m
        pivots = (float(foot.ankle_to_toe_joint), float(rigid_pivot))
        lifts = (
            ankle_lift(foot, pivots[0], math.radians(heel_off_deg[0])),
            ankle_lift(foot, pivots[1], math.radians(heel_off_deg[1])),
        )
    return Comparison(joints, groups, phases, totals, heel_off_deg, pivots, lifts)


def _order(pred: Prediction, generic: str) -> int:
    for k, j in enumerate(pred.joints):
        if j.endswith(generic):
            return k
    return len(pred.joints)
