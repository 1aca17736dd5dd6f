"""How the pooled fit moves with the filter cut-off and the velocity dead zone."""

from __future__ import annotations

import math
from collections.abc import Sequence

from toeid.bench.lsq import solve_parts
from toeid.bench.options import FitOptions
from toeid.bench.regressor import make_parts
from toeid.bench.results import SensitivityRow
from toeid.bench.signals import TrialRows, UniformTrial, build_rows
from toeid.errors import DataError, IdentificationError, ParameterError

__all__ = ["CUTOFF_FACTORS", "DEAD_ZONE_FACTORS", "sensitivity_table"]

CUTOFF_FACTORS = (0.5, 0.7, 1.4, 2.0)
DEAD_ZONE_FACTORS = (0.0, 0.5, 2.0, 4.0)


def sensitivity_table(
    trials: Sequence[UniformTrial],
    rows: Sequence[TrialRows],
    opts: FitOptions,
    *,
    cutoff: float,
    dead_zone: float,
    base: dict[str, float],
    zrows: Sequence[TrialRows] | None,
) -> list[SensitivityRow]:
    """Pooled fits over cut-offs (×0.5…×2) and dead zones (0…×4) around the chosen ones.

    With instrumental variables the instruments stay those of the chosen cut-off, so the
    table shows how the regression cut-off moves the result.

    Args:
        trials: The resampled trials.
        rows: Their rows filtered at ``cutoff``.
        opts: Fit options.
        cutoff: Chosen cut-off in [Hz].
        dead_zone: Chosen dead zone in [rad/s].
        base: Pooled parameters at the chosen setting.
        zrows: Instrument rows, or ``None`` for least squares.

    Returns:
        Rows by cut-off, then by dead zone.
    """
    names = opts.param_names()
    nyquist = min(0.5 / r.dt for r in rows)

    def row(fc: float, dz: float, rr: Sequence[TrialRows]) -> SensitivityRow | None:
        try:
            sol = solve_parts(make_parts(rr, dz, opts, zrows)[0], names)
        except IdentificationError:
            return None
        params = dict(zip(names, sol.params.tolist(), strict=True))
        change = {
            n: 100.0 * (params[n] - base[n]) / abs(base[n]) if base[n] != 0 else math.nan
            for n in names
        }
        return SensitivityRow(cutoff=fc, dead_zone=dz, params=params, change=change)

    out: list[SensitivityRow | None] = [row(cutoff, dead_zone, rows)]
    for f in CUTOFF_FACTORS:
        fc = cutoff * f
        if fc >= 0.8 * nyquist:
            continue
        try:
            # One cut-off at a time, so only one extra set of filtered rows is alive.
            refiltered = [build_rows(t, cutoff=fc, kind=opts.filter) for t in trials]
        except (DataError, ParameterError):
            continue
        out.append(row(fc, dead_zone, refiltered))
        del refiltered
    by_cutoff = sorted((r for r in out if r is not None), key=lambda r: r.cutoff)
    zones = [row(cutoff, dead_zone * f, rows) for f in DEAD_ZONE_FACTORS if dead_zone > 0 or f == 0]
    return by_cutoff + [r for r in zones if r is not None]
