"""Parameter draws for ``toeid predict --uncertainty``: what the toe and transmission files state.

The identified parameters are drawn from a normal distribution whose covariance the
parameter files state:

- the toe's K and C (``toe.yaml``) from ``stiffness_sd`` and ``damping_sd``, correlated by
  ``stiffness_damping_correlation`` when the file gives it, else independent;
- each transmission entry's J, C, B (``transmission.yaml``, Eq. 12) from the pooled fit's
  covariance (``fit.pooled_covariance_sd`` and ``fit.estimate_correlation``), or, where
  the trials disagree more (a trial-to-trial sd above the fit's sd for any of J, C, B,
  the sign of correlated residuals), from the trials' own sample covariance (n − 1).

Groups (the toe, each transmission entry) are independent of each other. A draw outside
a parameter's physical range (K ≤ 0, C, J or B < 0) is drawn again.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError

if TYPE_CHECKING:
    from toeid.params.toe import ToeJointParams
    from toeid.params.transmission import JointTransmission, TransmissionFile

__all__ = ["SYMBOLS", "ParameterDistribution", "parameter_distribution"]

F64 = NDArray[np.float64]

#: Field of a transmission entry → the paper's symbol (Eq. 12).
SYMBOLS = {"inertia": "J", "viscous": "C", "coulomb": "B"}
_TOE_SYMBOLS = {"stiffness": "K", "damping": "C"}
#: Draws of one batch redrawn at most this often before the sd is called too large.
_MAX_REDRAWS = 100
#: Share of a parameter's normal draws outside its physical range above which the
#: truncation is said: the draws then follow a normal cut there, not the stated one.
_TRUNCATION_NOTE = 0.01

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class ParameterDistribution:
    """A normal distribution over the identified parameters of a prediction.

    Attributes:
        names: Parameter keys, ``toe.stiffness``, ``toe.damping``, ``<entry>.inertia``,
            ``<entry>.viscous``, ``<entry>.coulomb`` (entry as in ``transmission.yaml``).
        mean: (p,) the files' values, in the files' units.
        covariance: (p, p) covariance, in the files' units squared.
        sources: Group (``toe`` or an entry name) → how its covariance was obtained.
        units: Parameter key → unit.
    """

    names: tuple[str, ...]
    mean: F64
    covariance: F64
    sources: dict[str, str] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        p = len(self.names)
        if self.mean.shape != (p,) or self.covariance.shape != (p, p):
            raise ParameterError(
                f"a distribution over {p} parameters needs a ({p},) mean and a ({p}, {p}) "
                f"covariance, got {self.mean.shape} and {self.covariance.shape}"
            )

    @property
    def sd(self) -> F64:
        """(p,) standard deviations."""
        return np.sqrt(np.clip(np.diag(self.covariance), 0.0, None))

    def label(self, name: str) -> str:
        """Short label of a parameter: ``toe K``, ``knee J``."""
        group, what = name.split(".", 1)
        symbol = _TOE_SYMBOLS[what] if group == "toe" else SYMBOLS[what]
        return f"{group} {symbol}"

    def draw(self, n: int, rng: np.random.Generator) -> F64:
        """Draw ``n`` parameter sets (n, p); a parameter with sd 0 keeps its value exactly.

        Args:
            n: Number of draws.
            rng: The random generator (``numpy.random.default_rng(seed)``).

        Returns:
            (n, p) draws, each inside its parameter's physical range.

        Raises:
            ParameterError: The sd is so large that draws keep leaving the physical range.
        """
        self._note_truncation()
        root = self._root()
        out = np.empty((n, len(self.names)))
        todo = np.arange(n)
        for _ in range(_MAX_REDRAWS):
            z = rng.standard_normal((len(todo), len(self.names)))
            out[todo] = self.mean + z @ root.T
            todo = todo[~self._physical(out[todo])]
            if not len(todo):
                return out
        bad = [self.label(n) for n, ok in zip(self.names, self._physical(out).T, strict=True)]
        raise ParameterError(
            f"the parameter files' sd of {', '.join(bad)} is so large against the value that "
            "draws keep leaving the physical range (K > 0; C, J, B >= 0); check the sd"
        )

    def _note_truncation(self) -> None:
        """Say which parameters' normal draws leave their physical range often (the sd ≈ value)."""
        cut = []
        for name, mean, sd in zip(self.names, self.mean, self.sd, strict=True):
            outside = 0.5 * math.erfc(mean / (sd * math.sqrt(2))) if sd > 0 else 0.0
            if outside > _TRUNCATION_NOTE:
                cut.append(f"{self.label(name)} {100 * outside:.0f} % (sd {sd:.3g} on {mean:.4g})")
        if cut:
            log.warning(
                "the normal draws of %s fall outside the physical range (K > 0; C, J, B >= 0) "
                "and are drawn again: the interval is of that normal cut at the range, whose "
                "mean and sd differ from the files'",
                ", ".join(cut),
            )

    def _physical(self, x: F64) -> NDArray[np.bool_]:
        ok = np.ones(len(x), dtype=bool)
        for k, name in enumerate(self.names):
            ok &= x[:, k] > 0 if name == "toe.stiffness" else x[:, k] >= 0
        return ok

    def _root(self) -> F64:
        """L with L·Lᵀ = covariance, zero outside the parameters that vary."""
        p = len(self.names)
        root = np.zeros((p, p))
        on = np.flatnonzero(np.diag(self.covariance) > 0)
        if len(on):
            sub = self.covariance[np.ix_(on, on)]
            try:
                root[np.ix_(on, on)] = np.linalg.cholesky(sub)
            except np.linalg.LinAlgError:  # semi-definite (e.g. |ρ| = 1): a symmetric root
                w, v = np.linalg.eigh(sub)
                root[np.ix_(on, on)] = v * np.sqrt(np.clip(w, 0.0, None))
        return root

    def toe_at(self, x: F64) -> tuple[float, float] | None:
        """The toe's (K [N·m/rad], C [N·m·s/rad]) of a draw, ``None`` without toe parameters."""
        if "toe.stiffness" not in self.names:
            return None
        return (
            float(x[self.names.index("toe.stiffness")]),
            float(x[self.names.index("toe.damping")]),
        )

    def transmission_at(self, x: F64, tfile: TransmissionFile) -> TransmissionFile:
        """``tfile`` with each entry's J, C, B replaced by the draw's (B± shift with B)."""
        joints = dict(tfile.joints)
        for name, entry in tfile.joints.items():
            keys = [f"{name}.{f}" for f in SYMBOLS]
            if keys[0] not in self.names:
                continue
            values = {f: float(x[self.names.index(k)]) for f, k in zip(SYMBOLS, keys, strict=True)}
            change: dict[str, Any] = dict(values)
            if entry.coulomb_positive is not None and entry.coulomb_negative is not None:
                shift = values["coulomb"] - entry.coulomb
                change["coulomb_positive"] = max(entry.coulomb_positive + shift, 0.0)
                change["coulomb_negative"] = max(entry.coulomb_negative + shift, 0.0)
            joints[name] = dataclasses.replace(entry, **change)
        return dataclasses.replace(tfile, joints=joints)

    def to_dict(self) -> dict[str, Any]:
        """Plain content for ``summary.yaml``: value, sd, unit per parameter; sources."""
        sd = self.sd
        corr = _correlation(self.covariance)
        return {
            "parameters": {
                name: {
                    "label": self.label(name),
                    "value": float(self.mean[k]),
                    "sd": float(sd[k]),
                    "unit": self.units.get(name, ""),
                }
                for k, name in enumerate(self.names)
            },
            "correlation": {
                f"{a}~{b}": float(corr[i, j])
                for i, a in enumerate(self.names)
                for j, b in enumerate(self.names)
                if j > i and corr[i, j] != 0.0
            },
            "sources": dict(self.sources),
        }


def parameter_distribution(
    toe: ToeJointParams | None, transmission: TransmissionFile | None
) -> ParameterDistribution:
    """The distribution the toe and transmission files state (see the module docstring).

    Args:
        toe: The identified toe (``None``: rigid feet, no toe parameters).
        transmission: The transmission file (``None``: none).

    Returns:
        The distribution, in the files' units.
    """
    names: list[str] = []
    means: list[float] = []
    blocks: list[F64] = []
    sources: dict[str, str] = {}
    units: dict[str, str] = {}
    if toe is not None:
        cov, sources["toe"] = _toe_covariance(toe)
        names += ["toe.stiffness", "toe.damping"]
        means += [toe.stiffness, toe.damping]
        units.update({"toe.stiffness": "N·m/rad", "toe.damping": "N·m·s/rad"})
        blocks.append(cov)
    for entry_name, entry in (transmission.joints if transmission is not None else {}).items():
        cov, sources[entry_name] = _transmission_covariance(entry)
        for f in SYMBOLS:
            names.append(f"{entry_name}.{f}")
            means.append(float(getattr(entry, f)))
            units[f"{entry_name}.{f}"] = getattr(entry.units, f)
        blocks.append(cov)
    p = len(names)
    covariance = np.zeros((p, p))
    at = 0
    for block in blocks:
        m = len(block)
        covariance[at : at + m, at : at + m] = block
        at += m
    return ParameterDistribution(
        tuple(names), np.asarray(means, dtype=float), covariance, sources, units
    )


def _toe_covariance(toe: ToeJointParams) -> tuple[F64, str]:
    sd = np.array([toe.stiffness_sd or 0.0, toe.damping_sd or 0.0])
    rho = toe.stiffness_damping_correlation
    if toe.stiffness_sd is None and toe.damping_sd is None:
        source = "toe.yaml states no sd: K and C held at their values"
    elif rho is None:
        source = "toe.yaml stiffness_sd and damping_sd, independent (no correlation stated)"
    else:
        source = f"toe.yaml stiffness_sd, damping_sd and their correlation {rho:+.3f}"
    corr = np.array([[1.0, rho or 0.0], [rho or 0.0, 1.0]])
    return corr * np.outer(sd, sd), source


def _transmission_covariance(entry: JointTransmission) -> tuple[F64, str]:
    """The entry's J, C, B covariance and where it comes from (fit or trial spread)."""
    fields = tuple(SYMBOLS)
    fit_sd_raw = entry.fit.get("pooled_covariance_sd")
    fit_sd = (
        np.array([_number(fit_sd_raw.get(f)) for f in fields])
        if isinstance(fit_sd_raw, dict)
        else None
    )
    trials = np.array(
        [
            [float(t[f]) for f in fields]
            for t in entry.trials
            if all(isinstance(t.get(f), int | float) for f in fields)
        ]
    ).reshape(-1, len(fields))
    spread = np.cov(trials, rowvar=False, ddof=1) if len(trials) >= 2 else None
    if spread is not None:
        trial_sd = np.sqrt(np.clip(np.diag(spread), 0.0, None))
        if fit_sd is None:
            return spread, f"trial spread (sample covariance of {len(trials)} trials; no fit sd)"
        ratio = np.divide(trial_sd, fit_sd, out=np.full(3, np.inf), where=fit_sd > 0)
        worst = int(np.argmax(np.where(trial_sd > 0, ratio, 0.0)))
        if trial_sd[worst] > fit_sd[worst]:
            shown = ", ".join(
                f"{SYMBOLS[f]} {r:.1f}×"
                for f, r in zip(fields, ratio, strict=True)
                if math.isfinite(r)
            )
            return spread, (
                f"trial spread (sample covariance of {len(trials)} trials): the trials disagree "
                f"more than the pooled fit's covariance says (trial sd / fit sd: {shown})"
            )
    if fit_sd is None:
        return np.zeros((3, 3)), "no sd stated (no fit covariance, fewer than 2 trials): held"
    corr = np.eye(3)
    stated = entry.fit.get("estimate_correlation")
    if isinstance(stated, dict):
        for (i, a), (j, b) in ((x, y) for x in enumerate(fields) for y in enumerate(fields)):
            if i < j:
                key = f"{SYMBOLS[a]}~{SYMBOLS[b]}"
                corr[i, j] = corr[j, i] = _number(stated.get(key))
    return corr * np.outer(fit_sd, fit_sd), "pooled fit covariance (its sd and correlations)"


def _number(value: object) -> float:
    """A stated sd or correlation; absent or not a finite number counts as 0."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        return 0.0
    return float(value)


def _correlation(cov: F64) -> F64:
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    scale = np.outer(sd, sd)
    out: F64 = np.divide(cov, scale, out=np.zeros_like(cov), where=scale > 0)
    return out
