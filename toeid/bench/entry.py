"""A transmission fit as its entry in ``transmission.yaml`` (schema ``toeid/transmission/1``)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, TypeVar, cast

import numpy as np

from toeid.params.transmission import JointTransmission, TransmissionUnits

if TYPE_CHECKING:
    from toeid.bench.results import TransmissionFit, TrialFit

__all__ = ["PARAM_KEYS", "transmission_entry", "trial_entry"]

PARAM_KEYS = {
    "J": "inertia",
    "C": "viscous",
    "B": "coulomb",
    "B+": "coulomb_positive",
    "B-": "coulomb_negative",
    "I0": "offset",
}
"""Parameter symbol of Eq. 12 → its key in ``transmission.yaml``."""


def transmission_entry(fit: TransmissionFit) -> JointTransmission:
    """The joint's entry of ``transmission.yaml`` (schema ``toeid/transmission/1``).

    Args:
        fit: The identified transmission.

    Returns:
        The entry, with NaN (not identified) written as ``None``.
    """
    p = fit.params
    raw = fit.current_unit == "raw"
    units = TransmissionUnits(
        current="raw" if raw else "A",
        torque_constant="N·m/raw" if raw else "N·m/A",
        inertia=fit.param_units()["J"],
        viscous=fit.param_units()["C"],
        coulomb=fit.param_units()["B"],
    )
    asym = "B+" in p
    coulomb = 0.5 * (p["B+"] + p["B-"]) if asym else p["B"]
    spread = {
        "statistic": "sample sd over trials (n - 1 denominator); consistency = sd/|mean|",
        "n_trials": fit.spread_trials(),
        **{
            PARAM_KEYS[k]: {
                "mean": s.mean,
                "sd": s.sd,
                "sd_population": s.sd_population,
                "consistency_percent": s.consistency,
                "median_covariance_sd": s.covariance_sd,
                "sd_over_covariance_sd": s.ratio,
            }
            for k, s in fit.spread.items()
        },
    }
    method = {
        "headline": fit.headline,
        "model": "I = J*qdd + C*qd + B*sgn(qd)"
        + (" with B+ / B- " if asym else "")
        + (" + I0" if "I0" in p else "")
        + (" with J fixed (not fitted)" if fit.inertia_fixed is not None else ""),
        "inertia_fixed": fit.inertia_fixed is not None,
        "inertia_source": (fit.inertia_source or "not stated")
        if fit.inertia_fixed is not None
        else None,
        "pooled": {PARAM_KEYS[k]: v for k, v in fit.pooled.items()},
        "pooled_covariance_sd": {PARAM_KEYS[k]: v for k, v in fit.pooled_sd.items()},
        "pooled_nrmse": fit.pooled_nrmse,
        "pooled_residual_lag1_autocorrelation": fit.pooled_rho1,
        "estimate_correlation": dict(fit.correlation),
        "condition_number": fit.condition_number,
        "condition_number_note": "2-norm, regressor columns scaled to unit norm",
        "leave_one_trial_out_nrmse": dict(fit.loto_nrmse),
        "estimator": fit.estimator,
        "instrument_cutoff_hz": fit.instrument_cutoff,
        "filter": fit.filter,
        "cutoff_hz": fit.cutoff,
        "cutoff_auto": fit.cutoff_auto,
        "dead_zone_rad_s": fit.dead_zone,
        "dead_zone_auto": fit.dead_zone_auto,
        "fraction_kept": fit.kept,
        "nrmse_definition": "RMS(residual) / RMS(filtered current)",
    }
    sensitivity = [
        {
            "cutoff_hz": r.cutoff,
            "dead_zone_rad_s": r.dead_zone,
            **{PARAM_KEYS[k]: v for k, v in r.params.items()},
        }
        for r in fit.sensitivity
    ]
    return JointTransmission(
        torque_constant=fit.torque_constant,
        inertia=p["J"],
        viscous=p["C"],
        coulomb=coulomb,
        coulomb_positive=p.get("B+"),
        coulomb_negative=p.get("B-"),
        offset=p.get("I0"),
        units=units,
        trials=[_finite(trial_entry(t)) for t in fit.trials],
        spread=_finite(spread),
        fit=_finite(method),
        sensitivity=_finite(sensitivity),
        warnings=[*fit.warnings, *(f"not identified: {w}" for w in fit.problems)],
    )


def trial_entry(trial: TrialFit) -> dict[str, Any]:
    """One trial's mapping in the ``trials`` list of ``transmission.yaml``.

    Args:
        trial: The trial's fit.

    Returns:
        Plain values, keyed as the file names them.
    """
    return {
        "name": trial.name,
        "file": trial.path,
        "sha256": trial.sha256,
        "columns": dict(trial.columns),
        "dropped_rows": trial.dropped_rows,
        "duration_s": trial.duration,
        **{PARAM_KEYS[k]: v for k, v in trial.params.items()},
        "covariance_sd": {PARAM_KEYS[k]: v for k, v in trial.sd.items()},
        "estimate_correlation": dict(trial.correlation),
        "nrmse": trial.nrmse,
        "residual_lag1_autocorrelation": trial.rho1,
        "samples_used": trial.samples,
        "fraction_kept": trial.kept,
        "reversals": trial.reversals,
    }


_Tree = TypeVar("_Tree", dict[str, Any], list[dict[str, Any]])


def _finite(tree: _Tree) -> _Tree:
    """Replace NaN by None so the YAML stays readable and loadable."""
    return cast(_Tree, _none_for_nan(tree))


def _none_for_nan(value: object) -> object:
    if isinstance(value, dict):
        return {k: _none_for_nan(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_none_for_nan(v) for v in value]
    if isinstance(value, float | np.floating) and not math.isfinite(float(value)):
        return None
    return value
