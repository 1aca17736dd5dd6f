"""The optimum's saving against the identified toe, over the parameter files' uncertainty.

A design's ``uncertainty: N`` draws N parameter sets from what ``toe.yaml`` and
``transmission.yaml`` state about themselves (:mod:`toeid.dynamics.draws`, as
``toeid predict --uncertainty N``). Each draw is a pair of full points on the engine:
the identified toe with the draw's K and C, and the optimum (its K and C are the design's
choice, not drawn; an axis the design does not vary takes the draw's value), both with
the draw's transmission. The saving is computed per pair, so the transmissions'
uncertainty, common to both walks, cancels from it (paired draws).

Only the optimum and the identified toe are drawn, 2·N points after the search: a
designer asks whether the chosen toe beats the identified one by more than the
identification allows, and N draws at every candidate would multiply the search's cost
by N.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from toeid.errors import DataError
from toeid.sweep.evaluate import SweepInputs, evaluate_point
from toeid.sweep.objectives import objective_value, saving_pct
from toeid.sweep.row import SweepRow

if TYPE_CHECKING:
    from toeid.params import ToeJointParams, TransmissionFile

__all__ = [
    "SavingInterval",
    "pair_batch",
    "paired_savings",
    "saving_draws",
    "saving_interval",
]

#: A draw's pair of points: (identified toe's values, optimum's values, transmission map).
DrawPair = tuple[dict[str, float], dict[str, float], dict[str, Any]]


@dataclass(frozen=True)
class SavingInterval:
    """The objective saving of the optimum against the identified toe, over N draws [%].

    Attributes:
        draws: N.
        mean: Mean saving over the draws [%] (positive: the optimum is lower).
        sd: Its sd over the draws [%] (n − 1).
        low: The draws' 2.5 percentile [%].
        high: Their 97.5 percentile [%].
        drawn: The parameters drawn (``toe.K``, ``knee.J``, …).
        seed: Seed of the draws' generator.
    """

    draws: int
    mean: float
    sd: float
    low: float
    high: float
    drawn: tuple[str, ...]
    seed: int

    def to_dict(self) -> dict[str, Any]:
        """Plain content for ``summary.yaml``."""
        return {
            "draws": self.draws,
            "mean_pct": self.mean,
            "sd_pct": self.sd,
            "interval_95_pct": [self.low, self.high],
            "paired": "the same transmission draw for the optimum and the identified toe",
            "drawn": list(self.drawn),
            "seed": self.seed,
        }

    def statement(self) -> str:
        """One line for the terminal."""
        return (
            f"saving against the identified toe over {self.draws} paired draws of the "
            f"parameter files: {self.mean:+.3f} % (sd {self.sd:.3f} %, 95 % interval "
            f"{self.low:+.3f} … {self.high:+.3f} %)"
        )


def saving_draws(
    inputs: SweepInputs,
    *,
    optimum: dict[str, float],
    base: dict[str, float],
    draws: int,
    seed: int,
    toe: ToeJointParams | None,
    transmission: TransmissionFile | None,
    transmission_path: str,
) -> tuple[list[DrawPair], tuple[str, ...]]:
    """The N point pairs to evaluate, drawn here from one generator (reproducible by seed).

    Args:
        inputs: The prepared design.
        optimum: The optimum's axis values.
        base: The identified toe's axis values.
        draws: N.
        seed: Seed of ``numpy.random.default_rng``.
        toe: The identified toe (``None``: K and C not drawn).
        transmission: The transmission file (``None``: none).
        transmission_path: Its name, for messages.

    Returns:
        The pairs, and the drawn parameters' names.
    """
    from toeid.dynamics import map_transmission
    from toeid.dynamics.draws import parameter_distribution
    from toeid.dynamics.uncertainty import quiet_warnings

    dist = parameter_distribution(toe, transmission)
    x = dist.draw(draws, np.random.default_rng(seed))
    robot = inputs.robot
    pairs: list[DrawPair] = []
    for row in x:
        drawn_toe = dist.toe_at(row)
        tfile = None if transmission is None else dist.transmission_at(row, transmission)
        with quiet_warnings():  # the design's own inputs gave them
            mapping = (
                inputs.transmission_map
                if tfile is None
                else map_transmission(
                    tfile, robot.actuated_joints, passive=robot.toe_joints, path=transmission_path
                )
            )
        toe_values = {}
        if drawn_toe is not None:
            toe_values = {"stiffness": drawn_toe[0], "damping": drawn_toe[1]}
        pairs.append(({**base, **toe_values}, {**toe_values, **optimum}, mapping))
    return pairs, tuple(dist.names)


def paired_savings(rows: Sequence[tuple[SweepRow, SweepRow]], objective: str) -> list[float]:
    """Each draw's saving of the optimum against the identified toe [%] (positive: lower).

    Args:
        rows: Per draw, the identified toe's and the optimum's rows.
        objective: The objective (:data:`toeid.sweep.objectives.OBJECTIVES`).

    Raises:
        DataError: A draw whose point has no numbers (unreachable or failed at the
            drawn parameters): an interval over the rest would not be the files'.
    """
    out = []
    for k, (base, optimum) in enumerate(rows):
        saving = saving_pct(objective_value(base, objective), objective_value(optimum, objective))
        if saving is None:
            failed = base if base.measures is None else optimum
            raise DataError(
                f"draw {k + 1} of {len(rows)} gives no saving: at the drawn parameters a "
                f"point is {failed.status.value} ({failed.message or 'no numbers'}); the "
                "parameter files' stated uncertainty reaches outside what the design can "
                "walk (narrow the sd, or drop uncertainty:)"
            )
        out.append(saving)
    return out


def pair_batch(
    inputs: SweepInputs, batch: Sequence[tuple[int, DrawPair]]
) -> list[tuple[int, tuple[SweepRow, SweepRow]]]:
    """Engine task: the identified toe's and the optimum's rows of each draw."""
    out = []
    for i, (base, optimum, mapping) in batch:
        drawn = dataclasses.replace(inputs, transmission_map=mapping)
        out.append((i, (evaluate_point(drawn, base), evaluate_point(drawn, optimum))))
    return out


def saving_interval(
    rows: Sequence[tuple[SweepRow, SweepRow]],
    objective: str,
    *,
    drawn: tuple[str, ...],
    seed: int,
) -> SavingInterval:
    """Mean, sd and 95 % interval of the paired savings.

    Args:
        rows: Per draw, the identified toe's and the optimum's rows.
        objective: The objective (:data:`toeid.sweep.objectives.OBJECTIVES`).
        drawn: The drawn parameters.
        seed: The draws' seed.
    """
    savings = np.array(paired_savings(rows, objective))
    n = len(savings)
    low, high = (float(v) for v in np.percentile(savings, [2.5, 97.5]))
    return SavingInterval(
        draws=n,
        mean=float(np.mean(savings)),
        sd=float(np.std(savings, ddof=1)) if n > 1 else math.nan,
        low=low,
        high=high,
        drawn=drawn,
        seed=seed,
    )
