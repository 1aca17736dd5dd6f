"""Ctrl-C during a sweep on a local cluster: exit 130, no output, no process left behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import psutil
import pytest
from test_sweep_design import write_design

TOEID = [sys.executable, "-c", "from toeid_cli.main import main; main()"]


def _start(args, cwd):
    return subprocess.Popen(
        [*TOEID, *map(str, args)],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group, as a shell job
        env={**os.environ, "TOEID_SCHEDULER": ""},
    )


def _wait_for_workers(proc, n, *, cpu=3.0, timeout=120.0):
    """The parent's descendants once the cluster's n worker processes run."""
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = parent.children(recursive=True)
        workers = [k for k in kids if "spawn_main" in " ".join(_cmdline(k))]
        if len(workers) >= n and min(_cpu(w) for w in workers) > cpu:
            # Past their start-up (imports, connection): the workers are computing.
            return parent.children(recursive=True)
        if proc.poll() is not None:
            break
        time.sleep(0.2)
    _, err = proc.communicate(timeout=30)
    pytest.fail(f"no {n} workers appeared (exit {proc.returncode}):\n{err.decode()}")


def _cpu(p):
    try:
        t = p.cpu_times()
        return t.user + t.system
    except psutil.Error:
        return 0.0


def _cmdline(p):
    try:
        return p.cmdline()
    except psutil.Error:
        return []


def _sigint_shielded(pid):
    """Whether SIGINT is blocked or ignored in process ``pid`` (Linux /proc)."""
    with open(f"/proc/{pid}/status") as f:
        fields = dict(line.split(":\t", 1) for line in f if ":\t" in line)
    mask = int(fields["SigBlk"], 16) | int(fields["SigIgn"], 16)
    return bool(mask & (1 << (signal.SIGINT - 1)))


def _alive(procs):
    out = []
    for p in procs:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p.pid)
        except psutil.NoSuchProcess:
            pass
    return out


def _interrupt(proc, kids, *, group):
    if group:
        os.killpg(proc.pid, signal.SIGINT)
    else:
        os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    deadline = time.monotonic() + 15
    while _alive(kids) and time.monotonic() < deadline:
        time.sleep(0.2)
    return proc.returncode, err.decode(), _alive(kids)


@pytest.mark.parametrize("group", [False, True], ids=["parent", "process-group"])
def test_ctrl_c_during_a_sweep_exits_130_and_leaves_nothing(tmp_path, group):
    # Points that take a while (stiff toes, 1 kHz), one per task.
    design = write_design(tmp_path, {"stiffness": "log:50:300:8"}, options={"dt": 0.002})
    out = tmp_path / "out"
    proc = _start(["sweep", design, "-o", out, "--workers", "2", "--batch", "1"], tmp_path)
    kids = _wait_for_workers(proc, 2)
    if sys.platform == "linux":
        # Deterministically, not only when the timing is right: a Ctrl-C sent to the
        # process group cannot reach a worker.
        workers = [k.pid for k in kids if "spawn_main" in " ".join(_cmdline(k))]
        assert all(_sigint_shielded(pid) for pid in workers), workers
    code, err, alive = _interrupt(proc, kids, group=group)
    assert code == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("interrupted: "), err
    assert alive == [], f"left running: {alive}"
    # No output folder; at most the finished tasks' checkpoints beside it, as the line says.
    assert not out.exists()
    partial = tmp_path / "out.partial"
    if partial.exists():
        assert all(p.suffix == ".json" for p in partial.iterdir())
        n = len(list(partial.glob("task-*.json")))
        assert f"{n} of 8 points checkpointed in {partial}" in last, last
        assert "--resume" in last
    else:
        assert "no point had finished" in last, last


def test_ctrl_c_during_a_predict_sweep_exits_130(tmp_path):
    design = write_design(tmp_path, {"stiffness": "1,2"})  # for its toe, transmission, gait
    del design
    out = tmp_path / "pred"
    proc = _start(
        [
            "predict",
            "--toe",
            tmp_path / "toe.yaml",
            "--transmission",
            tmp_path / "transmission.yaml",
            # The shipped 4-step walk at 1 kHz, 480 points: enough that both workers are
            # still computing when they are seen busy (48 points, about 4 s of work, can
            # end first); the run is interrupted then, so the grid's size costs nothing.
            "--sweep-stiffness",
            "log:50:300:120",
            "--sweep-damping",
            "0.0004,0.001,0.002,0.004",
            "--workers",
            "2",
            "-o",
            out,
        ],
        tmp_path,
    )
    kids = _wait_for_workers(proc, 2, cpu=2.0)
    code, err, alive = _interrupt(proc, kids, group=True)
    assert code == 130, err
    assert "Traceback" not in err, err
    assert alive == [], f"left running: {alive}"
    assert not out.exists()
