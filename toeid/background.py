"""Run one job in a forked child process while the caller goes on (the second core).

The child inherits the caller's memory (nothing is pickled on the way in); its result
comes back pickled through a pipe. Where ``fork`` is unavailable, with one core, or in a
daemonic process (a pool worker, which may not have children), the job runs inline when
its result is asked for.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import traceback
from collections.abc import Callable
from typing import Generic, TypeVar

from toeid.errors import ToeidError

__all__ = ["Background"]

T = TypeVar("T")

logger = logging.getLogger(__name__)


class Background(Generic[T]):
    """A job started now, whose result :meth:`result` waits for.

    Args:
        job: The function to run; it takes no argument.
        parallel: Run it in a child process (``False`` runs it inline in :meth:`result`).
    """

    def __init__(self, job: Callable[[], T], *, parallel: bool = True) -> None:
        self._job = job
        self._proc: mp.process.BaseProcess | None = None
        self._conn: mp.connection.Connection | None = None
        if (
            parallel
            and (os.cpu_count() or 1) > 1
            and "fork" in mp.get_all_start_methods()
            and not mp.current_process().daemon
        ):
            ctx = mp.get_context("fork")
            parent, child = ctx.Pipe(duplex=False)
            self._proc = ctx.Process(target=_child, args=(job, child), daemon=True)
            self._proc.start()
            child.close()
            self._conn = parent

    def result(self) -> T:
        """The job's result; an error raised by the job is raised here.

        Raises:
            ToeidError: What the job raised (re-raised as is when it is a toeid error).
            RuntimeError: The child died without a result.
        """
        if self._proc is None or self._conn is None:
            return self._job()
        try:
            ok, value = self._conn.recv()
        except EOFError:
            value = None
            ok = False
        finally:
            self._conn.close()
            self._proc.join()
        if ok:
            return value  # type: ignore[no-any-return]
        if isinstance(value, ToeidError):
            raise value
        raise RuntimeError(f"background job failed: {value or 'the child process died'}")

    def cancel(self) -> None:
        """Stop the child (when the caller fails and no longer needs the result)."""
        if self._proc is not None and self._proc.is_alive():
            self._proc.terminate()
            self._proc.join()
        if self._conn is not None:
            self._conn.close()
        self._proc = None


def _child(job: Callable[[], object], conn: mp.connection.Connection) -> None:
    try:
        out: tuple[bool, object] = (True, job())
    except ToeidError as err:
        out = (False, err)
    except BaseException:  # report anything else as text: it may not pickle
        out = (False, traceback.format_exc(limit=5))
    try:
        conn.send(out)
    finally:
        conn.close()
