"""Point functions for interrupt tests: each task reports that it started, then waits.

A test starts a command through :func:`gated_command`, which swaps the engine's point
functions for these before the CLI runs. Dask's workers are spawned with the parent's
``sys.path`` and environment, so they import this module and find the gate folder in
``TOEID_TEST_GATE``. Every task writes ``started-<pid>-<first index>`` there; tasks whose
first index is in ``TOEID_TEST_PASS`` then run as usual, the others wait for a
``release`` file that the test never writes. A test so interrupts the run on an event
the run itself reported (tasks started, a task checkpointed), never on a guess at how
long the machine takes.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any

from toeid.dynamics.sweep import plan_batch as _plan_batch
from toeid.dynamics.sweep import point_batch as _point_batch
from toeid.sweep import evaluate

HERE = Path(__file__).resolve().parent


def _gate(batch: Any) -> None:
    folder = Path(os.environ["TOEID_TEST_GATE"])
    first = int(batch[0][0])
    (folder / f"started-{os.getpid()}-{first}").touch()
    passing = {int(i) for i in os.environ.get("TOEID_TEST_PASS", "").split(",") if i}
    if first in passing:
        return
    while not (folder / "release").exists():
        time.sleep(0.05)


def sweep_batch(inputs: Any, batch: Any) -> Any:
    """``toeid sweep``'s task, behind the gate."""
    _gate(batch)
    return evaluate.evaluate_batch(inputs, batch)


def plan_batch(shared: Any, batch: Any) -> Any:
    """``toeid predict --sweep-*``'s planning task, behind the gate."""
    _gate(batch)
    return _plan_batch(shared, batch)


def point_batch(shared: Any, batch: Any) -> Any:
    """``toeid predict --sweep-*``'s point task, behind the gate."""
    _gate(batch)
    return _point_batch(shared, batch)


def install() -> None:
    """Swap the engine's point functions for the gated ones (in the CLI's process)."""
    from toeid.dynamics import sweep as predict_sweep
    from toeid.sweep import run

    run.evaluate_batch = sweep_batch  # type: ignore[assignment]
    predict_sweep.plan_batch = plan_batch  # type: ignore[assignment]
    predict_sweep.point_batch = point_batch  # type: ignore[assignment]


def gated_command() -> list[str]:
    """The argv prefix that runs the CLI with the gate installed."""
    code = (
        f"import sys; sys.path.insert(0, {str(HERE)!r}); import gate; gate.install(); "
        "from toeid_cli.main import main; main()"
    )
    return [sys.executable, "-c", code]


def started(folder: Path) -> list[tuple[int, int]]:
    """(pid, first index) of every task that has started."""
    out = []
    for p in folder.glob("started-*"):
        _, pid, first = p.name.split("-")
        out.append((int(pid), int(first)))
    return out


def wait_for(proc: Any, ready: Any) -> bool:
    """Poll until ``ready()`` holds (True) or the process has ended (False).

    No clock: the verdict is the event or the exit, on any machine. A gated task
    waits for ever, so a run that reached its task cannot end before the event.
    """
    while not ready():
        if proc.poll() is not None:
            return bool(ready())
        time.sleep(0.05)
    return True
