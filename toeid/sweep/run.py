"""``toeid sweep`` in one call: every grid point of a design, on the engine, checkpointed.

:func:`run_sweep` reads the design's files once, ships them to the workers, runs the
points not yet checkpointed in ``DIR.partial/`` (beside ``DIR``) and returns a :class:`SweepRun`;
:func:`toeid.sweep.outputs.write_sweep` writes the output folder atomically and removes
the checkpoints.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from toeid.errors import ParameterError
from toeid.parallel.engine import Engine, EngineOptions, Progress
from toeid.sweep.checkpoint import Checkpoint, Resumed, fingerprint
from toeid.sweep.design import Design
from toeid.sweep.evaluate import (
    SweepInputs,
    evaluate_batch,
    failure_row,
    prepare_inputs,
    row_columns,
)
from toeid.sweep.row import PointStatus, SweepRow

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SweepRun", "run_sweep"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class SweepRun:
    """A finished sweep.

    Attributes:
        design: The design.
        inputs: The inputs the points ran on (robot, gait, transmission).
        rows: One row per grid point, in grid order.
        columns: Column order of the table.
        computed: Points computed by this run.
        resumed: Points taken from checkpoints.
        seconds: Wall time of the computation [s].
        where: ``serial``, ``local cluster (N workers)`` or the scheduler's address.
        workers: Workers used.
        checkpoint: The checkpoint folder (removed by the writer).
        rejected: Task files a resume did not use, each ``name: why`` (their points
            were computed again).
    """

    design: Design
    inputs: SweepInputs
    rows: tuple[SweepRow, ...]
    columns: tuple[str, ...]
    computed: int
    resumed: int
    seconds: float
    where: str
    workers: int
    checkpoint: Checkpoint | None = field(default=None, repr=False)
    rejected: tuple[str, ...] = ()

    def to_frame(self) -> pd.DataFrame:
        """The table (pandas), one row per point, a ``point`` index column first."""
        import pandas as pd

        frame = pd.DataFrame([r.to_dict() for r in self.rows], columns=list(self.columns))
        frame.insert(0, "point", range(len(frame)))
        return frame

    def status_counts(self) -> dict[str, int]:
        """Status → number of points."""
        out: dict[str, int] = {}
        for row in self.rows:
            out[row.status.value] = out.get(row.status.value, 0) + 1
        return out


def run_key(design: Design, inputs: SweepInputs) -> str:
    """Fingerprint of a run: the axes, the options and the input files' hashes."""
    return fingerprint(
        {
            "axes": {a.name: list(a.values) for a in design.axes},
            "ds_split": design.ds_split,
            "friction": design.friction,
            "dt": design.dt,
            "inputs": sorted(inputs.sources.values()),
        }
    )


def run_sweep(
    design: Design,
    out_dir: str | os.PathLike[str],
    *,
    engine: EngineOptions | None = None,
    resume: bool = False,
    progress: Callable[[Progress], None] | None = None,
) -> SweepRun:
    """Run every grid point of a design (paper §6.5 generalised to any Table I key).

    Args:
        design: The design (:func:`toeid.sweep.read_design`).
        out_dir: The output folder (not created here); ``DIR.partial/`` beside it receives
            one checkpoint per task.
        engine: Where to run (default: a local cluster on every core).
        resume: Continue from ``DIR.partial/``.
        progress: Called after each task.

    Returns:
        The run; write it with :func:`toeid.sweep.outputs.write_sweep`.

    Raises:
        ParameterError: Bad input files, or checkpoints that cannot be used.
        KeyboardInterrupt: After the futures are cancelled and the cluster closed; the
            finished tasks stay in ``DIR.partial/`` (no folder is left behind when
            nothing finished) and ``DIR`` is untouched.
    """
    if design.uncertainty is not None:
        raise ParameterError(
            f"{design.path}:uncertainty: draws the parameter files at toeid optimize's "
            "optimum and the identified toe; a sweep does not draw its points (drop the key, "
            "or draw one point's uncertainty with toeid predict)",
            path=str(design.path),
            key="uncertainty",
        )
    inputs = prepare_inputs(design)
    checkpoint = Checkpoint(out_dir, run_key(design, inputs), resume=resume)
    try:
        grid = design.points()
        resumed = checkpoint.done(grid, inputs.axes, row_columns(inputs)) if resume else Resumed({})
        done = {
            i: SweepRow.from_dict(row, inputs.axes, inputs.joints)
            for i, row in resumed.rows.items()
        }
        for note in resumed.rejected:
            logger.warning(
                "%s/%s; not used, its points are computed again", checkpoint.folder, note
            )
        todo = [(i, values) for i, values in enumerate(grid) if i not in done]
        start = time.perf_counter()
        with Engine[SweepRow](engine, points=len(todo)) as eng:
            shared = eng.share(inputs)
            where = eng.where

            def lost(item: tuple[int, Any], err: BaseException) -> SweepRow:
                return failure_row(inputs, dict(zip(inputs.axes, item[1], strict=True)), err)

            computed = eng.run(
                evaluate_batch,
                shared,
                todo,
                point_seconds=inputs.point_seconds(),
                on_failure=lost,
                on_task=checkpoint.write,
                is_failed=lambda r: r.status is not PointStatus.OK,
                progress=progress,
            )
            workers = eng.n_workers
        seconds = time.perf_counter() - start
    except BaseException:
        checkpoint.abandon()
        raise
    rows = {**done, **computed}
    return SweepRun(
        design=design,
        inputs=inputs,
        rows=tuple(rows[i] for i in range(len(grid))),
        columns=tuple(row_columns(inputs)),
        computed=len(computed),
        resumed=len(done),
        seconds=seconds,
        where=where,
        workers=workers,
        checkpoint=checkpoint,
        rejected=resumed.rejected,
    )
