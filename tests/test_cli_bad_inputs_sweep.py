"""A catalogue of bad inputs to ``toeid sweep`` and ``toeid optimize`` and their Dask engine.

Refusals are checked as tests/refusal.py says: exit 2, one ``error:`` line naming the
option, the value or the file, no traceback, nothing created or changed. The groups follow
the hardening catalogue: tracebacks (scheduler addresses, optimiser settings), hangs (a
peer that is not a Dask scheduler, more workers than points), checkpoints a resume must not
trust, and messages that named the wrong cause.

Peers are real servers on loopback (a silent listener, Python's HTTP server, a listener
that answers with bytes Dask reads as a message length, a port nobody listens on, an
in-process Dask worker), and the engine waits for them as long as Dask's connect timeout,
which these tests set small. Should that timeout not be honoured, each peer closes its
connection by itself after a grace period: a hang becomes a failed message check, never a
test that passes or one that waits for ever.
"""

from __future__ import annotations

import contextlib
import functools
import http.server
import json
import os
import shutil
import signal
import socket
import subprocess
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import dask
import distributed  # noqa: F401  (its config defaults, before dask.config.set below)
import gate
import pandas as pd
import pytest
from refusal import assert_refused
from test_sweep_design import write_design
from typer.testing import CliRunner

from toeid.parallel import EngineOptions
from toeid.parallel.scheduler import SCHEDULER_ENV
from toeid.sweep import read_design, run_sweep
from toeid.sweep.checkpoint import Checkpoint
from toeid_cli.main import app

#: How long a test peer keeps a connection it never answers before closing it [s]: a
#: guard against a hang only, far above the timeout the tests set.
GRACE = 60.0
#: Only for a subprocess that never reaches the awaited event: a failure, not a time bound [s].
GIVE_UP = 600.0
#: Dask's connect timeout in these tests (``distributed.comm.timeouts.connect``).
CONNECT_TIMEOUT = "1s"

AXES_2 = {"stiffness": "0.7,0.75", "damping": "0.0004"}  # the 10 ms step shows K <= 0.7525
AXES_4 = {"stiffness": "0.7,0.75", "damping": "0.0004,0.004"}


# -- peers on loopback ---------------------------------------------------------------------


class _Listener:
    """A TCP listener on 127.0.0.1 that accepts, sends ``greeting`` (if any), then waits."""

    def __init__(self, greeting: bytes = b"") -> None:
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.sock.settimeout(0.1)
        self.port = self.sock.getsockname()[1]
        self.greeting = greeting
        self.conns: list[socket.socket] = []
        self.guards: list[threading.Timer] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            self.conns.append(conn)
            if self.greeting:
                conn.sendall(self.greeting)
            guard = threading.Timer(GRACE, conn.close)
            guard.daemon = True
            guard.start()
            self.guards.append(guard)

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        for guard in self.guards:
            guard.cancel()
        for conn in self.conns:
            conn.close()
        self.sock.close()


@contextlib.contextmanager
def _listener(greeting: bytes = b"") -> Iterator[str]:
    peer = _Listener(greeting)
    try:
        yield f"tcp://127.0.0.1:{peer.port}"
    finally:
        peer.close()


class _PatientHandler(http.server.SimpleHTTPRequestHandler):
    timeout = GRACE  # drops a client that sends no request line in that time

    def log_message(self, format: str, *args: Any) -> None:
        pass


@contextlib.contextmanager
def _http_server(folder: Path) -> Iterator[str]:
    """``python -m http.server`` on 127.0.0.1, in a thread of this process."""
    handler = functools.partial(_PatientHandler, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join()


@contextlib.contextmanager
def _closed_port() -> Iterator[str]:
    """A port bound on 127.0.0.1 that nobody listens on (connections are refused)."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    try:
        yield f"tcp://127.0.0.1:{sock.getsockname()[1]}"
    finally:
        sock.close()


@contextlib.contextmanager
def _dask_worker() -> Iterator[str]:
    """The address of a real Dask worker (not its scheduler), in-process."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=":0",
    ) as cluster:
        yield next(iter(cluster.scheduler_info["workers"]))


PEERS: dict[str, Callable[[Path], contextlib.AbstractContextManager[str]]] = {
    "silent": lambda d: _listener(),
    "http": _http_server,
    # What an HTTP server answers: Dask reads "HTTP/1.0" as a frame length of 3.0 EiB.
    "http-reply": lambda d: _listener(b"HTTP/1.0 400 Bad request\r\n\r\n"),
    "closed": lambda d: _closed_port(),
    "worker": lambda d: _dask_worker(),
}


# -- the refusals --------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One bad input: the command's options, what the error must name, and its setting.

    ``{d}`` in the options and names is the case's folder, ``{peer}`` the peer's address.
    """

    id: str
    args: tuple[str, ...]
    names: tuple[str, ...]
    command: str = "sweep"
    env: dict[str, str] = field(default_factory=dict)
    peer: str | None = None
    setup: Callable[[Path], object] | None = None


def _partial_file(d: Path) -> None:
    (d / "out.partial").write_text("a note of mine\n", encoding="utf-8")


def _partial_link(d: Path) -> None:
    (d / "elsewhere").mkdir()
    (d / "out.partial").symlink_to(d / "elsewhere")


def _partial_with_notes(d: Path) -> None:
    (d / "out.partial").mkdir()
    (d / "out.partial" / "manifest.json").write_text('{"fingerprint": "x"}\n', encoding="utf-8")
    (d / "out.partial" / "notes.txt").write_text("mine\n", encoding="utf-8")


def _partial_in_use(d: Path) -> Checkpoint:
    # Another run's checkpoints, its lock held (flock is per open file: this process's
    # own second open of the folder is refused as another process's would be).
    return Checkpoint(d / "out", "another run", resume=False)


CATALOGUE = [
    # tracebacks: scheduler addresses Dask cannot dial
    Case("scheduler-garbage", ("--scheduler", "garbage!!"), ("--scheduler 'garbage!!'", "port")),
    Case("scheduler-word", ("--scheduler", "foo"), ("--scheduler foo", "tcp://HOST:PORT")),
    Case(
        "scheduler-http",
        ("--scheduler", "http://127.0.0.1:1"),
        ("'http://127.0.0.1:1'", "scheme 'http'", "tcp://"),
    ),
    Case("scheduler-empty", ("--scheduler", ""), ("--scheduler ''", "empty")),
    Case("scheduler-port", ("--scheduler", "tcp://127.0.0.1:99999"), ("99999", "1-65535")),
    Case(
        "scheduler-garbage-optimize",
        ("--scheduler", "garbage!!"),
        ("--scheduler 'garbage!!'",),
        command="optimize",
    ),
    Case(
        "env-ipv6-bracket",
        (),
        (f"{SCHEDULER_ENV}='tcp://[::1'", "[::1]"),
        env={SCHEDULER_ENV: "tcp://[::1"},
    ),
    Case(
        "env-ipv6-bracket-optimize",
        (),
        (f"{SCHEDULER_ENV}='tcp://[::1'",),
        command="optimize",
        env={SCHEDULER_ENV: "tcp://[::1"},
    ),
    # an explicit flag and a scheduler: the local cluster's size means nothing there
    Case(
        "workers-and-scheduler",
        ("--workers", "1", "--scheduler", "tcp://127.0.0.1:8786"),
        ("--workers 1", "--scheduler 'tcp://127.0.0.1:8786'", "give one of them"),
    ),
    # tracebacks: optimiser settings
    Case("seed-negative", ("--seed", "-1"), ("--seed", "-1", "non-negative"), command="optimize"),
    Case("maxiter-zero", ("--maxiter", "0"), ("--maxiter", "got 0"), command="optimize"),
    Case("popsize-one", ("--popsize", "1"), ("--popsize", "got 1"), command="optimize"),
    # hangs: peers that are not a Dask scheduler
    Case(
        "peer-silent",
        ("--scheduler", "{peer}"),
        ("'{peer}'", "no Dask scheduler answered within 2 s"),
        peer="silent",
    ),
    Case("peer-http-server", ("--scheduler", "{peer}"), ("'{peer}'", "scheduler"), peer="http"),
    Case(
        "peer-http-reply",
        ("--scheduler", "{peer}"),
        ("'{peer}'", "not a Dask scheduler", "MemoryError"),
        peer="http-reply",
    ),
    Case(
        "peer-http-reply-env",
        (),
        (f"{SCHEDULER_ENV}='{{peer}}'", "not a Dask scheduler"),
        env={SCHEDULER_ENV: "{peer}"},
        peer="http-reply",
    ),
    Case(
        "peer-silent-optimize",
        ("--scheduler", "{peer}"),
        ("no Dask scheduler answered",),
        command="optimize",
        peer="silent",
    ),
    Case(
        "peer-refused",
        ("--scheduler", "{peer}"),
        ("'{peer}'", "cannot reach a Dask scheduler"),
        peer="closed",
    ),
    Case(
        "peer-dask-worker",
        ("--scheduler", "{peer}"),
        ("'{peer}'", "is a Worker, not a scheduler"),
        peer="worker",
    ),
    # messages: the checkpoint folder is not one
    Case("partial-is-a-file", (), ("out.partial is a file", "-o"), setup=_partial_file),
    Case(
        "partial-is-a-file-resume",
        ("--resume",),
        ("out.partial is a file", "not a checkpoint folder"),
        setup=_partial_file,
    ),
    Case(
        "partial-is-a-link", ("--resume",), ("out.partial is a symbolic link",), setup=_partial_link
    ),
    Case(
        "partial-holds-user-files",
        ("--resume",),
        ("out.partial holds files toeid did not write (notes.txt)",),
        setup=_partial_with_notes,
    ),
    Case(
        "partial-in-use",
        (),
        ("out.partial", "another toeid sweep is writing"),
        setup=_partial_in_use,
    ),
]


def _command(case: Case, d: Path) -> list[str]:
    base = [case.command, str(d / "design.yaml"), "-o", str(d / "out")]
    if case.command == "sweep":
        base.append("--no-plots")
    return base


@pytest.mark.parametrize("case", CATALOGUE, ids=[c.id for c in CATALOGUE])
def test_a_bad_sweep_input_is_refused_in_one_line_and_changes_nothing(
    tmp_path: Path, case: Case, monkeypatch: pytest.MonkeyPatch
) -> None:
    write_design(tmp_path, AXES_2)
    keep = case.setup(tmp_path) if case.setup is not None else None
    with contextlib.ExitStack() as stack:
        peer = stack.enter_context(PEERS[case.peer](tmp_path)) if case.peer else ""

        def fill(text: str) -> str:
            return text.replace("{d}", str(tmp_path)).replace("{peer}", peer)

        for name, value in case.env.items():
            monkeypatch.setenv(name, fill(value))
        args = [*_command(case, tmp_path), *(fill(a) for a in case.args)]
        with dask.config.set({"distributed.comm.timeouts.connect": CONNECT_TIMEOUT}):
            assert_refused(args, watch=[tmp_path], names=[fill(n) for n in case.names])
    if isinstance(keep, Checkpoint):
        keep.abandon()


def test_the_sweep_catalogue_counts() -> None:
    ids = [c.id for c in CATALOGUE]
    assert len(ids) == len(set(ids)) >= 20


# -- what runs, and runs as asked ----------------------------------------------------------


def _invoke(command: str, d: Path, *options: str) -> Any:
    """``toeid COMMAND d/design.yaml -o d/out OPTIONS``: the result, and how to show it."""
    args = [command, str(d / "design.yaml"), "-o", str(d / "out"), *options]
    result = CliRunner().invoke(app, args, catch_exceptions=True)
    shown = f"toeid {' '.join(args)}\nstdout:\n{result.stdout}\nstderr:\n{result.stderr}"
    assert result.exception is None or isinstance(result.exception, SystemExit), shown
    assert "Traceback" not in result.stdout + result.stderr, shown
    return result, shown


def test_more_workers_than_points_start_only_as_many_as_there_are_points(tmp_path: Path) -> None:
    write_design(tmp_path, AXES_2)
    result, shown = _invoke("sweep", tmp_path, "--workers", "1000", "--no-plots")
    assert result.exit_code == 0, shown
    n = min(2, os.cpu_count() or 1)
    where = f"on local cluster ({n} workers)" if n > 1 else "run here serially"
    assert f"2 points (ok 2), {where}: 2 computed" in result.stdout, shown
    assert f"warning: 1000 workers asked for, {n} started" in result.stderr, shown


def test_an_explicit_workers_flag_wins_over_the_scheduler_variable(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The variable names a port nobody listens on: were it used, the run would fail.
    write_design(tmp_path, AXES_2)
    with _closed_port() as address:
        monkeypatch.setenv(SCHEDULER_ENV, address)
        result, shown = _invoke("sweep", tmp_path, "--workers", "1", "--no-plots")
    assert result.exit_code == 0, shown
    assert "run here serially: 2 computed" in result.stdout, shown


def test_a_rerun_after_sigterm_before_the_first_task_finished_is_not_refused(
    tmp_path: Path,
) -> None:
    # The first task reports that it started, then waits (tests/gate.py): SIGTERM lands
    # while it runs, on an event, whatever the machine's speed.
    write_design(tmp_path, AXES_2)
    gate_folder = tmp_path / "gate"
    gate_folder.mkdir()
    env = {**os.environ, SCHEDULER_ENV: "", "TOEID_TEST_GATE": str(gate_folder)}
    args = ["sweep", "design.yaml", "-o", "out", "--workers", "1", "--batch", "1"]
    proc = subprocess.Popen(
        [*gate.gated_command(), *args],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        started = gate.wait_for(proc, lambda: bool(gate.started(gate_folder)))
        assert started and proc.poll() is None, f"the sweep ended (exit {proc.returncode})"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=GIVE_UP) == 128 + signal.SIGTERM  # unwound like Ctrl-C
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    partial = tmp_path / "out.partial"
    # no task had finished: no checkpoint folder and no output is left (SIGKILL's leftover
    # manifest is the next test's)
    assert not partial.exists() and not (tmp_path / "out").exists()
    result, shown = _invoke("sweep", tmp_path, "--workers", "1", "--no-plots")
    assert result.exit_code == 0, shown
    assert "2 computed, 0 resumed" in result.stdout, shown
    assert not partial.exists()


@pytest.mark.parametrize("resume", [False, True], ids=["plain", "resume"])
def test_a_checkpoint_folder_a_killed_run_left_without_tasks_is_taken_over(
    tmp_path: Path, resume: bool
) -> None:
    # What SIGTERM or SIGKILL before the first finished task leaves: the manifest (of
    # whatever run it was) and, killed mid-write, a task's temporary file.
    write_design(tmp_path, AXES_2)
    partial = tmp_path / "out.partial"
    partial.mkdir()
    (partial / "manifest.json").write_text('{"fingerprint": "killed"}\n', encoding="utf-8")
    (partial / ".task-00000000-1.json.x1y2.tmp").write_text("[[0, {", encoding="utf-8")
    result, shown = _invoke(
        "sweep", tmp_path, "--workers", "1", "--no-plots", *(["--resume"] if resume else [])
    )
    assert result.exit_code == 0, shown
    assert "2 computed, 0 resumed" in result.stdout, shown
    assert (tmp_path / "out" / "points.parquet").is_file()
    assert not partial.exists()


# -- --resume checks what it resumes -------------------------------------------------------


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pd.DataFrame]:
    """A 4-point sweep stopped after 2 points (its folder), and the uninterrupted table."""
    folder = tmp_path_factory.mktemp("interrupted")
    design = read_design(write_design(folder, AXES_4))
    whole = run_sweep(design, folder / "whole", engine=EngineOptions(workers=1, batch=1))

    class Stop(KeyboardInterrupt):
        pass

    def stop_after_two(progress: Any) -> None:
        if progress.done >= 2:
            raise Stop

    with pytest.raises(Stop):
        run_sweep(
            design,
            folder / "out",
            engine=EngineOptions(workers=1, batch=1),
            progress=stop_after_two,
        )
    shutil.rmtree(folder / "whole.partial", ignore_errors=True)
    return folder, whole.to_frame()


def _edit_row(change: Callable[[dict[str, Any]], None]) -> Callable[[Path], None]:
    def edit(task: Path) -> None:
        body = json.loads(task.read_text(encoding="utf-8"))
        change(body["rows"][0][1])
        task.write_text(json.dumps(body), encoding="utf-8")

    return edit


def _set_index(index: int) -> Callable[[Path], None]:
    def edit(task: Path) -> None:
        body = json.loads(task.read_text(encoding="utf-8"))
        body["rows"][0][0] = index
        task.write_text(json.dumps(body), encoding="utf-8")

    return edit


def _write(text: str) -> Callable[[Path], object]:
    return lambda task: task.write_text(text, encoding="utf-8")


TAMPERED = {
    "replaced-by-a-bare-list": (_write('[[999, {"stiffness": 1}]]'), "not a toeid task file"),
    "index-off-the-grid": (_set_index(999), "point 999 is not on the grid of 4 points"),
    "index-negative": (_set_index(-1), "point -1 is not on the grid of 4 points"),
    "stiffness-edited": (
        _edit_row(lambda r: r.update(stiffness=12345.0)),
        "point 0 has stiffness 12345.0, the grid 0.7",
    ),
    "energy-nan": (
        _edit_row(lambda r: r.update(energy=float("nan"))),
        "point 0 is ok with energy nan",
    ),
    "energy-missing": (_edit_row(lambda r: r.pop("energy")), "point 0's row lacks energy"),
    "energy-edited": (_edit_row(lambda r: r.update(energy=1.0)), "SHA-256 differs"),
    "fingerprint-edited": (
        lambda task: task.write_text(
            task.read_text(encoding="utf-8").replace('"fingerprint": "', '"fingerprint": "0'),
            encoding="utf-8",
        ),
        "written for another design",
    ),
    "not-json": (_write("{"), "unreadable"),
}


@pytest.mark.parametrize("case", list(TAMPERED), ids=list(TAMPERED))
def test_a_resume_computes_again_the_points_of_a_checkpoint_that_does_not_check_out(
    tmp_path: Path, interrupted: tuple[Path, pd.DataFrame], case: str
) -> None:
    source, whole = interrupted
    for name in ("design.yaml", "toe.yaml", "transmission.yaml", "gait.yaml"):
        shutil.copy(source / name, tmp_path / name)
    shutil.copytree(source / "out.partial", tmp_path / "out.partial")
    task = tmp_path / "out.partial" / "task-00000000-1.json"
    edit, why = TAMPERED[case]
    edit(task)
    result, shown = _invoke("sweep", tmp_path, "--resume", "--workers", "1", "--no-plots")
    assert result.exit_code == 0, shown
    # The other task file is resumed; the tampered one's point is computed again.
    assert "4 points (ok 4), run here serially: 3 computed, 1 resumed" in result.stdout, shown
    note = "1 checkpoint file not used, its points computed again: task-00000000-1.json: "
    (line,) = [x for x in result.stdout.splitlines() if x.startswith(note)]
    assert why in line, shown
    warned = [x for x in result.stderr.splitlines() if "out.partial/task-00000000-1.json: " in x]
    assert len(warned) == 1 and why in warned[0], shown  # said as the run starts
    table = pd.read_parquet(tmp_path / "out" / "points.parquet")
    pd.testing.assert_frame_equal(table, whole, check_exact=True)


# -- optimize runs the iterations asked for ------------------------------------------------


def test_nelder_mead_runs_at_most_maxiter_iterations(tmp_path: Path) -> None:
    write_design(tmp_path, AXES_2)
    out = tmp_path / "out"
    result, shown = _invoke(
        "optimize", tmp_path, "--method", "nelder-mead", "--maxiter", "2", "--workers", "1"
    )
    assert result.exit_code == 0, shown
    import yaml

    summary = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))
    found = json.dumps(summary)
    assert '"iterations": 2' in found, found
    assert "nelder-mead:" in result.stdout and " 2 iterations" in result.stdout, shown
