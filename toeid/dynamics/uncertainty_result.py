"""What ``toeid predict --uncertainty N`` found: each headline number's spread over the draws.

For every headline number (:func:`toeid.dynamics.uncertainty.headline_numbers`) over N
draws: the mean, the sd (n − 1), the 95 % interval mean ± 1.96 sd (normal; the draws'
2.5 and 97.5 percentiles beside it), the Monte Carlo error of the sd, sd/√(2(N − 1)),
and each parameter's first-order share of the variance: the R² of a linear fit of the
number on that parameter alone over the draws, corr(p, y)². For a response linear in
independent parameters the shares add up to 1; parameters correlated in the files (a
transmission's C and B) each carry their partner's share too. ``linear_r2`` is the R² of
the fit on all parameters at once (how linear the response is), given when N exceeds the
number of parameters + 1.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.draws import ParameterDistribution
from toeid.dynamics.energy import PHASES
from toeid.io.aligned import aligned

__all__ = ["Spread", "UncertaintyResult"]

F64 = NDArray[np.float64]

#: Normal quantile of the two-sided 95 % interval.
Z95 = 1.959963984540054


@dataclass(frozen=True)
class Spread:
    """One number over the draws.

    Attributes:
        nominal: The deterministic prediction's value.
        mean: Mean over the draws.
        sd: Sample sd (n − 1).
        interval_95: mean ± 1.96 sd.
        percentiles_95: The draws' 2.5 and 97.5 percentiles.
        sd_mc_error: Monte Carlo standard error of ``sd``, sd/√(2(N − 1)).
        shares: Parameter key → first-order variance share (``None`` if sd is 0).
        linear_r2: R² of the linear fit on every varied parameter (``None``: too few draws).
        unpaired_sd: For a difference of paired draws, the sd it would have with the two
            walks drawn independently, √(var a + var b).
    """

    nominal: float
    mean: float
    sd: float
    interval_95: tuple[float, float]
    percentiles_95: tuple[float, float]
    sd_mc_error: float
    shares: dict[str, float | None]
    linear_r2: float | None
    unpaired_sd: float | None = None

    @classmethod
    def of(cls, nominal: float, y: F64, x: F64, names: Sequence[str]) -> Spread:
        """The spread of draws ``y`` (N,) of parameter sets ``x`` (N, p) named ``names``."""
        n = len(y)
        same = bool(np.ptp(y) == 0)  # no spread: exactly the common value, not its rounding
        mean = float(y[0]) if same else float(np.mean(y))
        sd = 0.0 if same else float(np.std(y, ddof=1))
        lo, hi = np.percentile(y, [2.5, 97.5])
        varied = [k for k in range(x.shape[1]) if np.ptp(x[:, k]) > 0]
        shares: dict[str, float | None] = dict.fromkeys(names)
        r2 = None
        if sd > 0:
            for k in varied:
                r = np.corrcoef(x[:, k], y)[0, 1]
                shares[names[k]] = float(r * r) if math.isfinite(r) else None
            if varied and n > len(varied) + 1:
                design = np.column_stack([np.ones(n), x[:, varied]])
                coef, *_ = np.linalg.lstsq(design, y, rcond=None)
                resid = y - design @ coef
                r2 = float(1.0 - resid @ resid / ((y - mean) @ (y - mean)))
        return cls(
            nominal=float(nominal),
            mean=mean,
            sd=sd,
            interval_95=(mean - Z95 * sd, mean + Z95 * sd),
            percentiles_95=(float(lo), float(hi)),
            sd_mc_error=sd / math.sqrt(2.0 * (n - 1)),
            shares=shares,
            linear_r2=r2,
        )

    @property
    def dominant(self) -> str | None:
        """The parameter with the largest share (``None`` when nothing varies)."""
        known = {k: v for k, v in self.shares.items() if v is not None}
        return max(known, key=lambda k: known[k]) if known else None

    def to_dict(self) -> dict[str, Any]:
        """Plain content for ``summary.yaml``."""
        out: dict[str, Any] = {
            "nominal": self.nominal,
            "mean": self.mean,
            "sd": self.sd,
            "interval_95": list(self.interval_95),
            "percentiles_95": list(self.percentiles_95),
            "sd_mc_error": self.sd_mc_error,
            "variance_share": {k: v for k, v in self.shares.items() if v is not None},
            "dominant": self.dominant,
            "linear_r2": self.linear_r2,
        }
        if self.unpaired_sd is not None:
            out["unpaired_sd"] = self.unpaired_sd
        return out


@dataclass(frozen=True, eq=False)
class UncertaintyResult:
    """The headline numbers' spread over N parameter draws.

    Attributes:
        distribution: What was drawn.
        draws: (N, p) the parameter sets, in the files' units.
        toes: Number → spread, of the main (toed) walk.
        rigid: Number → spread, of the rigid walk (with ``compare_rigid``).
        difference: Number → spread of toed − rigid on paired draws (``unpaired_sd``
            given); ``change_pct`` → spread of 100·(toed − rigid)/rigid of the total.
        seed: Seed of the generator (``None``: the caller's generator).
        toes_draws: Each draw's numbers of the toed walk, in draw order.
        rigid_draws: Each draw's numbers of the rigid walk (paired), if compared.
        seconds: Wall time of the draws [s].
        where: Where they ran (``serial``, ``local cluster (N workers)``, an address).
    """

    distribution: ParameterDistribution
    draws: F64
    toes: dict[str, Spread]
    rigid: dict[str, Spread] | None
    difference: dict[str, Spread] | None
    seed: int | None
    toes_draws: tuple[dict[str, float], ...]
    rigid_draws: tuple[dict[str, float], ...] | None
    seconds: float
    where: str

    @classmethod
    def from_draws(
        cls,
        distribution: ParameterDistribution,
        x: F64,
        toes: Sequence[dict[str, float]],
        rigid: Sequence[dict[str, float]] | None,
        *,
        nominal: dict[str, float],
        nominal_rigid: dict[str, float] | None,
        seed: int | None,
        seconds: float,
        where: str,
    ) -> UncertaintyResult:
        """Summarise the draws' numbers (one mapping per draw, in draw order)."""
        names = distribution.names

        def spreads(rows: Sequence[dict[str, float]], nom: dict[str, float]) -> dict[str, Spread]:
            return {k: Spread.of(nom[k], np.array([r[k] for r in rows]), x, names) for k in nom}

        a = spreads(toes, nominal)
        b = diff = None
        if rigid is not None and nominal_rigid is not None:
            b = spreads(rigid, nominal_rigid)
            diff = {}
            for k in nominal:
                if k not in nominal_rigid:
                    continue
                d = np.array([t[k] - r[k] for t, r in zip(toes, rigid, strict=True)])
                s = Spread.of(nominal[k] - nominal_rigid[k], d, x, names)
                unpaired = math.hypot(a[k].sd, b[k].sd)
                diff[k] = dataclasses.replace(s, unpaired_sd=unpaired)
            pct = np.array(
                [_pct(t["energy"], r["energy"]) for t, r in zip(toes, rigid, strict=True)]
            )
            nom_pct = _pct(nominal["energy"], nominal_rigid["energy"])
            diff["change_pct"] = Spread.of(nom_pct, pct, x, names)
        return cls(
            distribution,
            x,
            a,
            b,
            diff,
            seed,
            tuple(toes),
            None if rigid is None else tuple(rigid),
            seconds,
            where,
        )

    def to_dict(self) -> dict[str, Any]:
        """The ``uncertainty:`` section of ``summary.yaml``."""
        out: dict[str, Any] = {
            "draws": len(self.draws),
            "seed": self.seed,
            "method": "Monte Carlo: each draw a full plan, toe ODE, inverse dynamics and "
            "energy; rigid feet (no toe parameter) re-evaluate only their transmission, "
            "with the toed walk's transmission draw",
            "interval": "interval_95 = mean ± 1.96 sd (normal); percentiles_95 = the draws' "
            "2.5 and 97.5 percentiles",
            "variance_share": "first order: R² of a linear fit on each parameter alone, "
            "corr(p, y)²; correlated parameters each include their partner's share",
            **self.distribution.to_dict(),
            "toes": {k: v.to_dict() for k, v in self.toes.items()},
        }
        if self.rigid is not None:
            out["rigid"] = {k: v.to_dict() for k, v in self.rigid.items()}
        if self.difference is not None:
            out["difference_toes_minus_rigid"] = {
                k: v.to_dict() for k, v in self.difference.items()
            }
        out["run"] = {"seconds": self.seconds, "where": self.where}
        return out

    def summary(self) -> str:
        """Terminal tables: the headline numbers with their intervals."""
        n = len(self.draws)
        seed = f"seed {self.seed}" if self.seed is not None else "the caller's generator"
        lines = [
            f"uncertainty: {n} draws of the parameter files' stated uncertainty ({seed}; "
            f"{self.seconds:.0f} s on {self.where}); 95 % interval = mean ± 1.96 sd",
        ]
        for group, source in self.distribution.sources.items():
            lines.append(f"  {group}: {source}")
        head = ["quantity", "nominal", "mean", "sd", "95 % interval", "dominant (share)"]
        rows = [self._cells(k, s) for k, s in self.toes.items() if _printed(k)]
        if self.rigid is not None and "energy" in self.rigid:
            rigid = self._cells("energy", self.rigid["energy"])
            rows.append(["rigid feet: energy [J]", *rigid[1:]])
        lines += ["", *aligned([head, *rows], left=(0, 5))]
        if self.difference is not None:
            rows = [
                [
                    *self._cells(k, s),
                    "" if s.unpaired_sd is None else f"{_scale(k) * s.unpaired_sd:.3g}",
                ]
                for k, s in self.difference.items()
                if _printed(k) and not k.startswith("peak")
            ]
            lines += [
                "",
                "toed − rigid on paired draws (the same transmission draw for both walks):",
                *aligned([[*head, "unpaired sd"], *rows], left=(0, 5)),
            ]
        return "\n".join(lines)

    def _cells(self, key: str, s: Spread) -> list[str]:
        f = _scale(key)
        dom = s.dominant
        share = s.shares.get(dom) if dom is not None else None
        who = "–"
        if dom is not None and share is not None:
            who = f"{self.distribution.label(dom)} ({share:.2f})"
        lo, hi = s.interval_95
        return [
            _name(key),
            f"{f * s.nominal:.6g}",
            f"{f * s.mean:.6g}",
            f"{f * s.sd:.2g}",
            f"[{f * lo:.6g}, {f * hi:.6g}]",
            who,
        ]


def _pct(new: float, old: float) -> float:
    return 100.0 * (new - old) / old if old else math.nan


def _printed(key: str) -> bool:
    """Terminal rows: all but the per-group phase energies (those are in summary.yaml)."""
    if key.startswith("energy_"):
        rest = key[len("energy_") :]
        return rest in PHASES or not any(rest.endswith(f"_{ph}") for ph in PHASES)
    return True


def _scale(key: str) -> float:
    return 1e3 if key.endswith("_m") else 1.0


def _name(key: str) -> str:
    if key == "min_zmp_margin_m":
        return "min ZMP margin [mm]"
    if key == "change_pct":
        return "total energy change [%]"
    for prefix, unit in (("energy", "J"), ("peak_torque", "N·m"), ("peak_power", "W")):
        if key == prefix:
            return f"{prefix} [{unit}]"
        if key.startswith(prefix + "_"):
            return f"{prefix} {key[len(prefix) + 1 :]} [{unit}]"
    return key
