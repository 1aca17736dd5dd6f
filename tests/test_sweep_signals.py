"""Ctrl-C during a sweep on a local cluster: exit 130, no output, no process left behind.

The runs go through tests/gate.py: their tasks report that they started and then wait,
so the signal is sent on an event the run reported, on any machine, however fast.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import gate
import psutil
import pytest
from test_sweep_design import write_design

# Only for a run that never reaches the awaited event: a failure, not a time bound.
GIVE_UP = 600.0


def _start(args, cwd, *, passing=()):
    folder = cwd / "gate"
    folder.mkdir()
    env = {
        **os.environ,
        "TOEID_SCHEDULER": "",
        "TOEID_TEST_GATE": str(folder),
        "TOEID_TEST_PASS": ",".join(map(str, passing)),
    }
    proc = subprocess.Popen(
        [*gate.gated_command(), *map(str, args)],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group, as a shell job
        env=env,
    )
    return proc, folder


def _wait_until(proc, ready, what):
    """The parent's descendants once ``ready()`` holds (the run reported it)."""
    if gate.wait_for(proc, ready):
        return psutil.Process(proc.pid).children(recursive=True)
    _, err = proc.communicate()
    pytest.fail(f"the run ended before {what} (exit {proc.returncode}):\n{err.decode()}")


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
    _, err = proc.communicate(timeout=GIVE_UP)
    psutil.wait_procs(kids, timeout=GIVE_UP)  # each worker's end, however long it takes
    return proc.returncode, err.decode(), _alive(kids)


@pytest.mark.parametrize(
    ("group", "finished"),
    [(False, 0), (True, 0), (False, 1), (True, 1)],
    ids=[
        "parent-none-finished",
        "group-none-finished",
        "parent-one-finished",
        "group-one-finished",
    ],
)
def test_ctrl_c_during_a_sweep_exits_130_and_leaves_nothing(tmp_path, group, finished):
    design = write_design(tmp_path, {"stiffness": "log:50:300:8"})
    out = tmp_path / "out"
    partial = tmp_path / "out.partial"
    proc, folder = _start(
        ["sweep", design, "-o", out, "--workers", "2", "--batch", "1"],
        tmp_path,
        passing=range(finished),
    )

    def ready():
        blocked = [pid for pid, first in gate.started(folder) if first >= finished]
        done = len(list(partial.glob("task-*.json"))) if partial.is_dir() else 0
        return bool(blocked) and done == finished

    kids = _wait_until(proc, ready, f"a waiting task with {finished} point(s) checkpointed")
    if sys.platform == "linux":
        # A Ctrl-C sent to the process group cannot reach a worker.
        workers = {pid for pid, _ in gate.started(folder)}
        assert all(_sigint_shielded(pid) for pid in workers), workers
    code, err, alive = _interrupt(proc, kids, group=group)
    assert code == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("interrupted: "), err
    assert alive == [], f"left running: {alive}"
    assert not out.exists()
    if finished:
        assert len(list(partial.glob("task-*.json"))) == finished
        assert all(p.suffix == ".json" for p in partial.iterdir())
        assert f"{finished} of 8 points checkpointed in {partial}" in last, last
        assert "--resume" in last
    else:
        assert not partial.exists() or not list(partial.glob("task-*.json"))
        assert "no point had finished" in last, last


def test_ctrl_c_during_a_predict_sweep_exits_130(tmp_path):
    write_design(tmp_path, {"stiffness": "1,2"})  # for its toe, transmission and gait
    out = tmp_path / "pred"
    proc, folder = _start(
        [
            "predict",
            "--toe",
            tmp_path / "toe.yaml",
            "--transmission",
            tmp_path / "transmission.yaml",
            "--gait",
            tmp_path / "gait.yaml",
            "--sweep-stiffness",
            "0.5,0.7",  # the 10 ms step shows K up to 0.7525
            "--sweep-damping",
            "0.001,0.004",
            "--workers",
            "2",
            "-o",
            out,
        ],
        tmp_path,
    )
    kids = _wait_until(proc, lambda: bool(gate.started(folder)), "a started planning task")
    code, err, alive = _interrupt(proc, kids, group=True)
    assert code == 130, err
    assert "Traceback" not in err, err
    assert alive == [], f"left running: {alive}"
    assert not out.exists()
