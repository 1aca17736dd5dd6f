"""Where points run: in this process, on a local Dask cluster, or on the user's cluster.

:class:`Engine` is a context manager around a ``dask.distributed`` client:

- by default it starts an in-process :class:`~distributed.LocalCluster` with one
  single-threaded worker process per core (nothing for the user to start);
- ``scheduler="tcp://host:8786"`` (or the ``TOEID_SCHEDULER`` environment variable)
  connects to a running cluster (``dask scheduler`` + ``dask worker``, dask-jobqueue,
  Kubernetes…); the cluster is the user's and is left running. The address is checked
  before anything starts, and the scheduler must answer within Dask's connect timeout
  (:mod:`toeid.parallel.scheduler`);
- ``workers=1`` without a scheduler runs the points here, serially, through the same
  batching (no Dask at all).

An explicit ``workers`` means the local cluster: it overrides ``TOEID_SCHEDULER`` (a
default from the environment), and together with ``scheduler`` it is refused (the
user's cluster has its own workers). The local cluster never gets more workers than
there are cores or points to run at once.

The shared inputs are shipped once (``Client.scatter``, broadcast to every worker), so the
workers never open the user's files. Points are grouped into tasks of a few seconds each
(the scheduler's cost is of the order of a millisecond a task, Dask best practices), and
results are handed to a callback as each task finishes (the checkpoint writer). A worker
that dies has its tasks re-run elsewhere by the scheduler; a task that still fails (its
workers died ``distributed.scheduler.allowed-failures`` times) becomes one failure per
point, never a gap. On ``KeyboardInterrupt`` the futures are cancelled and a cluster the
engine started is closed with its worker processes before the interrupt propagates.
"""

from __future__ import annotations

import contextlib
import copy
import importlib
import logging
import math
import os
import pickle
import signal
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import TYPE_CHECKING, Any, Generic, NoReturn, TypeVar, cast

from toeid.errors import ParameterError, ToeidError
from toeid.parallel.scheduler import SCHEDULER_ENV, check_address, connect_timeout, probe_scheduler

if TYPE_CHECKING:
    from distributed import Client

__all__ = [
    "QUIET_CONFIG",
    "SCHEDULER_ENV",
    "Engine",
    "EngineOptions",
    "Progress",
    "batch_size",
    "local_workers",
]

logger = logging.getLogger(__name__)

R = TypeVar("R")
Item = tuple[int, Any]


def _reraise(item: object, err: BaseException) -> NoReturn:
    """The default failure: the task's exception fails the run."""
    raise err


@dataclass(frozen=True)
class EngineOptions:
    """How to run the points.

    Attributes:
        scheduler: Address of a running Dask scheduler (``tcp://host:8786``); ``None``
            reads ``TOEID_SCHEDULER`` (unless ``workers`` is given), and without it a
            local cluster is started.
        workers: Worker processes of the local cluster (``None``: one per core); 1 runs
            in this process without Dask. Given, it overrides ``TOEID_SCHEDULER``; it
            cannot be combined with ``scheduler``.
        task_seconds: Target duration of one task [s].
        batch: Points per task (``None``: from ``task_seconds``).
    """

    scheduler: str | None = None
    workers: int | None = None
    task_seconds: float = 3.0
    batch: int | None = None

    def __post_init__(self) -> None:
        if self.workers is not None and self.workers < 1:
            raise ParameterError(f"workers must be >= 1, got {self.workers}", key="workers")
        if self.scheduler is not None and self.workers is not None:
            raise ParameterError(
                f"workers={self.workers} sizes the local cluster, and scheduler="
                f"{self.scheduler!r} runs on that cluster's own workers; give one of them",
                key="workers",
            )
        if self.scheduler is not None:
            check_address(self.scheduler)
        elif self.workers is None and os.environ.get(SCHEDULER_ENV):
            check_address(os.environ[SCHEDULER_ENV], source=SCHEDULER_ENV)
        if self.batch is not None and self.batch < 1:
            raise ParameterError(f"batch must be >= 1, got {self.batch}", key="batch")
        if not self.task_seconds > 0:
            raise ParameterError(
                f"task_seconds must be > 0, got {self.task_seconds}", key="task_seconds"
            )

    def address(self) -> str | None:
        """The scheduler to connect to, if any.

        The option first; then ``TOEID_SCHEDULER``, unless ``workers`` asks for the
        local cluster.
        """
        if self.scheduler is not None:
            return self.scheduler
        if self.workers is not None:
            return None
        return os.environ.get(SCHEDULER_ENV) or None

    def address_source(self) -> str | None:
        """Where :meth:`address` came from, for messages (``None``: the option)."""
        return None if self.scheduler is not None else SCHEDULER_ENV


@dataclass(frozen=True)
class Progress:
    """Where a run stands.

    Attributes:
        done: Points finished (failed ones included).
        failed: Points whose row is not ``ok``.
        total: Points of the run.
        elapsed: Seconds since the run started [s].
    """

    done: int
    failed: int
    total: int
    elapsed: float

    @property
    def eta(self) -> float | None:
        """Seconds left at the rate so far [s] (``None`` before the first point)."""
        if self.done == 0:
            return None
        return self.elapsed * (self.total - self.done) / self.done


def batch_size(n_points: int, n_workers: int, point_seconds: float, task_seconds: float) -> int:
    """Points per task: tasks of about ``task_seconds``, at least 4 tasks per worker.

    Args:
        n_points: Points to run.
        n_workers: Workers that run them.
        point_seconds: Estimated cost of one point [s].
        task_seconds: Target task duration [s].

    Returns:
        The batch size (≥ 1).
    """
    by_time = max(1, round(task_seconds / max(point_seconds, 1e-6)))
    by_balance = max(1, math.ceil(n_points / (4 * max(n_workers, 1))))
    return int(min(by_time, by_balance))


def local_workers(requested: int | None, points: int | None) -> int:
    """Worker processes of the local cluster: as asked, at most one per core and per point.

    A worker more than the cores only competes for them, and one more than the points
    to run at once has nothing to do; each costs a process, its nanny and their start.

    Args:
        requested: ``workers`` as given (``None``: one per core).
        points: The most points one :meth:`Engine.run` will get (``None``: unknown).

    Returns:
        The number of workers (≥ 1; 1 runs serially).
    """
    cores = os.cpu_count() or 1
    n = min(requested or cores, cores)
    if points is not None:
        n = min(n, max(points, 1))
    if requested is not None and n < requested and points != 0:
        logger.warning(
            "%d workers asked for, %d started (%s)",
            requested,
            n,
            f"{cores} cores" if n == cores else f"{points} point{'s' * (points != 1)} to run",
        )
    return n


@contextlib.contextmanager
def _sigint_held() -> Iterator[None]:
    """Hold SIGINT back from the threads and processes started inside this block.

    A blocked signal stays blocked in every thread created meanwhile (the cluster's
    event loop, which later spawns the workers) and across fork and exec, so a Ctrl-C
    sent to the whole process group never reaches a worker. This thread's mask is
    restored on leaving, and a Ctrl-C that came meanwhile is delivered then: none is lost.
    """
    if not hasattr(signal, "pthread_sigmask"):  # no POSIX signal masks here
        yield
        return
    # multiprocessing starts its resource tracker with SIGINT blocked and then unblocks
    # it in the calling thread, which would undo the block in the cluster's loop thread:
    # start the tracker first, so that later calls find it running and leave masks be.
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


#: Dask settings of the local cluster the engine starts (scheduler, nannies, workers).
#: Dask's defaults serve an interactive cluster watched on its dashboard: each server
#: wakes every 20 ms to time its event loop, samples system counters every 0.5 s and
#: its worker's memory every 0.1 s, and each worker samples its task thread's stack
#: every 10 ms for the profile page. Measured with ``benchmarks/bench_sweep.py`` (CPU
#: time, so whatever the other load): an idle 2-worker cluster then burns about 9 % of
#: one core, and a busy worker spends 10–18 % more CPU than its task thread. Nobody
#: watches this in-process cluster's dashboard, so the profiler is off and the
#: housekeeping is slower (idle: under 2 %, busy workers: about 2 %). Memory limits
#: are still enforced, within a second. A user's own cluster keeps its configuration.
#: The nannies no longer give their workers ``MALLOC_TRIM_THRESHOLD_=65536``: setting it
#: turns off glibc's adaptive mmap threshold, so every array over 128 kB (a walk's
#: 9,041-sample columns) is mapped and unmapped afresh; a draw of ``predict
#: --uncertainty`` then spent 15 times the system time and ran 1.5–2 times slower than
#: in this process (``benchmarks/bench_uncertainty.py``).
QUIET_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
}


class Engine(Generic[R]):
    """A place to run batches of points (see the module docstring).

    Use as ``with Engine(options) as engine: engine.run(...)``.

    Args:
        options: Where to run.
        points: The most points one :meth:`run` will get, if known: the local cluster
            gets no more workers than that (:func:`local_workers`).
    """

    def __init__(self, options: EngineOptions | None = None, *, points: int | None = None) -> None:
        self.options = options or EngineOptions()
        self._points = points
        # Any: most of distributed.Client's methods carry no annotations (strict mypy)
        self._client: Any = None
        self._cluster: Any = None
        self._workers = 1

    # -- lifecycle -----------------------------------------------------------------------
    def __enter__(self) -> Engine[R]:
        address = self.options.address()
        n = 1 if address is not None else local_workers(self.options.workers, self._points)
        if address is None and n == 1:
            return self  # serial, in this process
        try:
            dist: Any = importlib.import_module("distributed")
        except ImportError as err:  # pragma: no cover - declared dependency
            raise ToeidError(
                "dask.distributed is not installed; pip install 'dask[distributed]'"
            ) from err
        if address is not None:
            source = self.options.address_source()
            timeout = connect_timeout()
            probe_scheduler(address, timeout=timeout, source=source)
            try:
                self._client = dist.Client(address, timeout=timeout)
            except (OSError, TimeoutError) as err:
                raise ToeidError(
                    f"cannot reach the Dask scheduler at {address} ({err}); start it or fix "
                    f"the scheduler address (scheduler=ADDRESS or {SCHEDULER_ENV})"
                ) from err
            self._workers = max(1, len(self._client.scheduler_info()["workers"]))
            return self
        dask: Any = importlib.import_module("dask")
        # Servers read these settings when they are made: the scheduler, the nannies
        # (made by scale) and the client here; the workers get them from their nanny.
        with dask.config.set(QUIET_CONFIG):
            # The cluster's threads start with SIGINT blocked, and so do the worker
            # processes they spawn: only this process answers Ctrl-C, and shuts them down.
            with _sigint_held():
                self._cluster = dist.LocalCluster(
                    n_workers=0,
                    threads_per_worker=1,
                    processes=True,
                    # Any free port: the scheduler's HTTP routes listen even without a
                    # dashboard, and 8787 may belong to another cluster on this machine.
                    dashboard_address=":0",
                    # Dask's own log lines stay off the user's terminal: a point's
                    # failure comes back as its exception (a row with its message), a
                    # worker's death as KilledWorker, while the lines a worker logs when
                    # its scheduler closes first (a heartbeat on a closed stream, at
                    # ERROR) would put a traceback beside "interrupted".
                    silence_logs=logging.CRITICAL,
                    config=copy.deepcopy(dask.config.config),  # for the workers
                )
            try:
                self._cluster.scale(n)
                # Poll rather than block inside Dask, so a Ctrl-C lands here, not mid-call.
                deadline = time.monotonic() + 300
                while len(self._cluster.scheduler_info.get("workers", {})) < n:
                    if time.monotonic() > deadline:
                        raise ToeidError(f"the local cluster's {n} workers did not start in 300 s")
                    time.sleep(0.05)
                self._client = dist.Client(self._cluster)
            except BaseException as err:
                self.__exit__(type(err), err, None)
                raise
        self._workers = n
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt):
            # Operations cut short by the interrupt log their failures while the
            # cluster closes; the user asked for the stop, so keep the terminal quiet.
            for name in ("distributed", "asyncio", "tornado"):
                logging.getLogger(name).setLevel(logging.CRITICAL)
        self.close()

    def close(self) -> None:
        """Close the client, and the cluster if this engine started it (idempotent)."""
        client, cluster = self._client, self._cluster
        self._client = self._cluster = None
        with _sigint_held():
            if client is not None:
                with contextlib.suppress(Exception):
                    client.close(timeout=10)
            if cluster is not None:
                with contextlib.suppress(Exception):
                    cluster.close(timeout=10)

    @property
    def distributed(self) -> bool:
        """Whether the points run on Dask workers."""
        return self._client is not None

    @property
    def where(self) -> str:
        """Where the points run: ``serial``, ``local cluster (N workers)`` or an address."""
        if not self.distributed:
            return "serial"
        return self.options.address() or f"local cluster ({self.n_workers} workers)"

    @property
    def n_workers(self) -> int:
        """Workers available (1 when serial)."""
        return self._workers

    @property
    def client(self) -> Client | None:
        """The Dask client (``None`` when serial)."""
        return cast("Client | None", self._client)

    def worker_pids(self) -> list[int]:
        """Process ids of the workers (empty when serial)."""
        if self._client is None:
            return []
        return sorted(self._client.run(os.getpid).values())

    # -- work ----------------------------------------------------------------------------
    def share(self, obj: object) -> object:
        """Ship ``obj`` to every worker once; pass the handle to :meth:`run`.

        When serial, the object is copied through pickle, so a serial run sees exactly
        what a worker would.
        """
        if self._client is None:
            return pickle.loads(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))
        return self._client.scatter(obj, broadcast=True, hash=False)

    def run(
        self,
        func: Callable[[Any, Sequence[Item]], list[tuple[int, R]]],
        shared: object,
        items: Sequence[Item],
        *,
        point_seconds: float,
        on_failure: Callable[[Item, BaseException], R] | None = None,
        on_task: Callable[[list[tuple[int, R]]], object] | None = None,
        is_failed: Callable[[R], bool] | None = None,
        progress: Callable[[Progress], None] | None = None,
    ) -> dict[int, R]:
        """Run ``func(shared, batch)`` over ``items`` in batches.

        Args:
            func: A module-level function (workers import it) returning (index, result)
                for each item of its batch.
            shared: Handle from :meth:`share`.
            items: (index, payload) pairs; indices are unique.
            point_seconds: Estimated cost of one item [s] (sets the batch size).
            on_failure: Result for an item whose task raised (or whose workers died), from
                the item and the exception; None: the first failure fails the run (its
                exception is raised here, the other tasks cancelled).
            on_task: Called in this process with each finished task's results.
            is_failed: Whether a result counts as failed (for progress).
            progress: Called after each task.

        Returns:
            Index → result for every item, each exactly once.

        Raises:
            KeyboardInterrupt: Re-raised after the futures are cancelled.
        """
        if on_failure is None:
            on_failure = _reraise
        results: dict[int, R] = {}
        if not items:
            return results
        size = self.options.batch or batch_size(
            len(items), self._workers, point_seconds, self.options.task_seconds
        )
        batches = [list(items[i : i + size]) for i in range(0, len(items), size)]
        start = time.perf_counter()
        failed = 0

        def take(task: list[tuple[int, R]]) -> None:
            nonlocal failed
            fresh = [(i, r) for i, r in task if i not in results]
            for i, r in fresh:
                results[i] = r
                if is_failed is not None and is_failed(r):
                    failed += 1
            if on_task is not None and fresh:
                on_task(fresh)
            if progress is not None:
                progress(Progress(len(results), failed, len(items), time.perf_counter() - start))

        if self._client is None:
            for batch in batches:
                try:
                    task = func(shared, batch)
                except Exception as err:
                    task = [(item[0], on_failure(item, err)) for item in batch]
                take(task)
            return results
        as_completed: Any = importlib.import_module("distributed").as_completed
        futures = {self._client.submit(func, shared, batch, pure=False): batch for batch in batches}
        try:
            for future in as_completed(list(futures)):
                batch = futures[future]
                try:
                    task = future.result()
                except Exception as err:  # a lost task becomes results, never a gap
                    logger.warning(
                        "a task of %d points failed on the cluster: %s: %s",
                        len(batch),
                        type(err).__name__,
                        err,
                    )
                    task = [(item[0], on_failure(item, err)) for item in batch]
                take(task)
                future.release()
        except BaseException:
            with contextlib.suppress(Exception):
                self._client.cancel(list(futures), force=True)
            raise
        missing = [item for item in items if item[0] not in results]
        if missing:  # cannot happen with as_completed; kept so a gap is impossible
            lost = RuntimeError("the result never arrived")
            take([(item[0], on_failure(item, lost)) for item in missing])
        return results
