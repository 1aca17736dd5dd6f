"""Run one job in a forked child process while the caller goes on (the second core).

Callers fork only when :func:`spare_core` says a core is idle; otherwise the job runs
inline, which costs less CPU in all.

The child inherits the caller's memory (nothing is pickled on the way in); its result
comes back pickled through a pipe. Where ``fork`` is unavailable, with one core, or in a
daemonic process (a pool worker, which may not have children), the job runs inline when
its result is asked for.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import threading
import time
import traceback
from collections.abc import Callable
from multiprocessing.reduction import ForkingPickler
from typing import Generic, TypeVar

from toeid.errors import ToeidError

__all__ = ["Background", "Waiting", "spare_core"]

T = TypeVar("T")
A = TypeVar("A")

logger = logging.getLogger(__name__)

#: Process ids of the children this module started (the dead are dropped when counted).
_STARTED: set[int] = set()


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
        if parallel and _can_fork():
            ctx = mp.get_context("fork")
            parent, child = ctx.Pipe(duplex=False)
            self._proc = ctx.Process(target=_child, args=(job, child), daemon=True)
            self._proc.start()
            _started(self._proc)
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
        return _collect(self._proc, self._conn)  # type: ignore[return-value]

    def cancel(self) -> None:
        """Stop the child (when the caller fails and no longer needs the result)."""
        _stop(self._proc, self._conn)
        self._proc = None


def spare_core() -> bool:
    """Whether a child process would get a core of its own now.

    A child pays for itself only on an idle core: it duplicates some start-up work and
    the copy-on-write of the parent's memory (~0.2 s of CPU for ``toeid predict``'s
    children), which on a machine already busy on every core is time taken from the
    caller. On Linux the test is the number of tasks running right now (the fourth
    field of ``/proc/loadavg``, this process included; the largest of three reads
    1 ms apart): true when it leaves a core idle. The 1-minute load average is not
    used there, since it still counts the commands that finished a minute ago (the
    previous ``toeid`` run among them). Elsewhere: true when the 1-minute load average
    leaves at least 1.5 cores besides this process. Callers pass it as ``parallel=``.

    The children this module started and that are running are not counted: they are
    part of the same command, and their start-up work (``toeid predict``'s plotting
    child imports matplotlib and lays out its figures) ends soon, so a second child
    shares the cores with them for a while (measured faster than running its job
    after everything else, as the command otherwise would).
    """
    cores = os.cpu_count() or 1
    running = _running_tasks()
    if running is not None:
        return cores - (running - _own_running()) >= 1
    try:
        load = os.getloadavg()[0]
    except OSError:  # no load average on this platform
        return True
    return cores - load >= 1.5


def _running_tasks(reads: int = 3) -> int | None:
    """Tasks running now, this one included (Linux ``/proc/loadavg``), or ``None``."""
    most = 0
    for k in range(reads):
        try:
            with open("/proc/loadavg", encoding="ascii") as fh:
                most = max(most, int(fh.read().split()[3].split("/")[0]))
        except (OSError, IndexError, ValueError):
            return None
        if k + 1 < reads:
            time.sleep(0.001)
    return most


def _started(proc: mp.process.BaseProcess) -> None:
    if proc.pid is not None:
        _STARTED.add(proc.pid)


def _own_running() -> int:
    """How many of this module's children are running now (Linux ``/proc``; else 0)."""
    running = 0
    for pid in list(_STARTED):
        try:
            with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
                # "pid (name) state ...": the state follows the last parenthesis
                state = fh.read().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            _STARTED.discard(pid)  # gone (or no /proc here)
            continue
        if state in "ZX":
            _STARTED.discard(pid)
        elif state == "R":
            running += 1
    return running


def _can_fork() -> bool:
    """A second core, ``fork``, and not a daemonic process (which may not have children)."""
    return (
        (os.cpu_count() or 1) > 1
        and "fork" in mp.get_all_start_methods()
        and not mp.current_process().daemon
    )


def _collect(proc: mp.process.BaseProcess, conn: mp.connection.Connection) -> object:
    """The child's result, or its error raised here."""
    try:
        ok, value = conn.recv()
    except EOFError:
        value = None
        ok = False
    finally:
        conn.close()
        proc.join()
    if ok:
        return value
    if isinstance(value, ToeidError):
        raise value
    raise RuntimeError(f"background job failed: {value or 'the child process died'}")


def _stop(proc: mp.process.BaseProcess | None, conn: mp.connection.Connection | None) -> None:
    if proc is not None and proc.is_alive():
        proc.terminate()
        proc.join()
    if conn is not None:
        conn.close()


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


class Waiting(Generic[A, T]):
    """A child started now that runs ``job(value)`` once :meth:`send` gives it the value.

    It lets a child do its slow start-up (imports, caches) while the caller computes the
    value; the value is pickled to the child, the result pickled back.

    Args:
        job: The function to run on the value.
        warm: Run in the child before it waits (e.g. imports); ``None`` for nothing.
        parallel: Use a child process (``False``: run inline in :meth:`result`).
    """

    def __init__(
        self,
        job: Callable[[A], T],
        *,
        warm: Callable[[], object] | None = None,
        parallel: bool = True,
    ) -> None:
        self._job = job
        self._sent = False
        self._writer: threading.Thread | None = None
        self._value: tuple[A] | None = None
        self._proc: mp.process.BaseProcess | None = None
        self._conn: mp.connection.Connection | None = None
        if parallel and _can_fork():
            ctx = mp.get_context("fork")
            parent, child = ctx.Pipe(duplex=True)
            self._proc = ctx.Process(target=_waiting_child, args=(job, warm, child), daemon=True)
            self._proc.start()
            _started(self._proc)
            child.close()
            self._conn = parent

    def send(self, value: A) -> None:
        """Hand the value to the job (it starts now in the child); once only.

        Raises:
            RuntimeError: A value was sent already.
        """
        if self._sent:
            raise RuntimeError("the job's value was sent already")
        self._sent = True
        if self._conn is None:
            self._value = (value,)
            return
        # Pickled here, written by a thread: the caller goes on while the child, which
        # may still be warming up, has yet to read it (a pipe holds 64 kB).
        data = bytes(ForkingPickler.dumps(value))
        self._writer = threading.Thread(target=_write, args=(self._conn, data), daemon=True)
        self._writer.start()

    @property
    def sent(self) -> bool:
        """Whether :meth:`send` gave the job its value."""
        return self._sent

    def result(self) -> T:
        """The job's result (see :meth:`Background.result`)."""
        if self._proc is None or self._conn is None:
            if self._value is None:
                raise RuntimeError("send() the job's value before asking for its result")
            return self._job(self._value[0])
        if self._writer is not None:
            self._writer.join()
        return _collect(self._proc, self._conn)  # type: ignore[return-value]

    def cancel(self) -> None:
        """Stop the child (the caller failed or no longer needs the result)."""
        _stop(self._proc, self._conn)
        self._proc = None
        if self._writer is not None:
            self._writer.join()


def _write(conn: mp.connection.Connection, data: bytes) -> None:
    """Write a pickled value to the child; a child that is gone is reported by result()."""
    try:
        conn.send_bytes(data)
    except (OSError, ValueError):  # broken pipe, or the connection closed by cancel()
        pass


def _waiting_child(
    job: Callable[[object], object],
    warm: Callable[[], object] | None,
    conn: mp.connection.Connection,
) -> None:
    try:
        if warm is not None:
            warm()
        value = conn.recv()
    except (EOFError, KeyboardInterrupt):
        conn.close()
        return
    _child(lambda: job(value), conn)
