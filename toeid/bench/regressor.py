"""The regressor of Eq. 12 per trial: columns, usable rows, least-squares parts."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from toeid.bench.lsq import Part, part_of
from toeid.bench.options import FitOptions
from toeid.bench.signals import TrialRows

__all__ = [
    "auto_dead_zone",
    "count_reversals",
    "fitted_current",
    "make_parts",
    "regressor_columns",
    "usable",
]


def regressor_columns(rows: TrialRows, options: FitOptions) -> list[NDArray[np.float64]]:
    """Regressor columns of Eq. 12 in parameter order (see FitOptions.param_names)."""
    cols = ([] if options.inertia is not None else [rows.qdd]) + [rows.qd]
    cols += [rows.sign_pos, -rows.sign_neg] if options.asymmetric else [rows.sign]
    if options.offset:
        cols.append(np.ones_like(rows.qd))
    return cols


def fitted_current(rows: TrialRows, options: FitOptions) -> NDArray[np.float64]:
    """The current the fitted columns explain: I − J·θ̈ when J is fixed, else I."""
    if options.inertia is None:
        return rows.current
    return rows.current - options.inertia * rows.qdd


def usable(rows: TrialRows, dead_zone: float) -> NDArray[np.bool_]:
    """(M,) samples outside the velocity dead zone and the filter edges."""
    return (np.abs(rows.qd) >= dead_zone) & ~rows.edge


def make_parts(
    rows: Sequence[TrialRows],
    dead_zone: float,
    options: FitOptions,
    instruments: Sequence[TrialRows] | None = None,
) -> tuple[list[Part], list[NDArray[np.bool_]]]:
    """Each trial's usable rows as a least-squares part (with instruments for ``iv``).

    Args:
        rows: Filtered rows of each trial.
        dead_zone: Velocity dead zone in [rad/s].
        options: Model columns (asymmetric Coulomb, offset).
        instruments: The same trials filtered at the instrument cut-off, or ``None``.

    Returns:
        The parts and the mask of rows each uses.
    """
    masks = [usable(r, dead_zone) for r in rows]
    if instruments is None:
        parts = [
            part_of(
                np.stack([c[m] for c in regressor_columns(r, options)]),
                fitted_current(r, options)[m],
            )
            for r, m in zip(rows, masks, strict=True)
        ]
        return parts, masks
    masks = [m & ~z.edge for m, z in zip(masks, instruments, strict=True)]
    parts = [
        part_of(
            np.stack([c[m] for c in regressor_columns(r, options)]),
            fitted_current(r, options)[m],
            np.stack([c[m] for c in regressor_columns(z, options)]),
        )
        for r, z, m in zip(rows, instruments, masks, strict=True)
    ]
    return parts, masks


def count_reversals(rows: TrialRows, mask: NDArray[np.bool_]) -> int:
    """Velocity sign changes among the masked samples."""
    s = np.sign(rows.qd[mask])
    return int(np.count_nonzero(s[1:] != s[:-1]))


def auto_dead_zone(rows: Sequence[TrialRows]) -> float:
    """Default dead zone [rad/s]: 2 % of the 99th-percentile speed over all trials."""
    speeds = np.concatenate([np.abs(r.qd[~r.edge]) for r in rows])
    return 0.02 * float(np.percentile(speeds, 99))
