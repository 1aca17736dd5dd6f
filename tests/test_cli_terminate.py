"""SIGTERM (``kill``, a batch scheduler's time limit) unwinds like Ctrl-C, exit 143.

Sent on an event the run reported (a task started and waits, tests/gate.py), never
after a guessed delay.
"""

from __future__ import annotations

import os
import signal
import subprocess

import gate
import psutil
import pytest
from test_sweep_design import write_design

# Only for a run that never reaches the awaited event: a failure, not a time bound.
GIVE_UP = 600.0


@pytest.mark.parametrize("group", [False, True], ids=["parent", "group"])
def test_sigterm_during_a_sweep_exits_143_and_leaves_nothing(tmp_path, group):
    design = write_design(tmp_path, {"stiffness": "log:50:300:4"})
    out = tmp_path / "out"
    folder = tmp_path / "gate"
    folder.mkdir()
    env = {**os.environ, "TOEID_SCHEDULER": "", "TOEID_TEST_GATE": str(folder)}
    args = ["sweep", design, "-o", out, "--workers", "2", "--batch", "1"]
    proc = subprocess.Popen(
        [*gate.gated_command(), *map(str, args)],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
        env=env,
    )
    if not gate.wait_for(proc, lambda: bool(gate.started(folder))):
        _, err = proc.communicate()
        pytest.fail(f"the run ended before a task started (exit {proc.returncode}):\n{err}")
    kids = psutil.Process(proc.pid).children(recursive=True)
    if group:
        os.killpg(proc.pid, signal.SIGTERM)
    else:
        os.kill(proc.pid, signal.SIGTERM)
    _, err_b = proc.communicate(timeout=GIVE_UP)
    err = err_b.decode()
    _, alive = psutil.wait_procs(kids, timeout=GIVE_UP)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines()[-1].startswith("interrupted"), err
    assert [p.pid for p in alive] == []
    assert not out.exists()
    partial = tmp_path / "out.partial"
    assert not partial.exists() or not list(partial.glob("task-*.json"))


def test_sigterm_after_the_outputs_are_written_is_ignored(tmp_path):
    from toeid_cli import common, main

    common._DONE[0] = True
    try:
        main._on_interrupt(signal.SIGTERM, None)  # returns: the run has finished
    finally:
        common._DONE[0] = False
    assert common.interrupted_exit_code() == 130  # the SIGTERM was not taken
