"""Ctrl-C during ``toeid simulate``: exit 130, and nothing half-written.

The command runs in a child process with one library function swapped for a gate that
reports it was reached (a file) and then waits for ever, so the signal is sent on an
event the run reported, on any machine, however fast. Two places: as the free run's
simulation starts (the assisted run done), and inside the output folder's writing, after
the summary and the time series are already in its temporary folder.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import gate
import pytest
from test_sweep_design import write_design

#: Only for a run that never reaches the awaited event: a failure, not a time bound [s].
GIVE_UP = 600.0

_GATED = """
import pathlib, sys, time
import {module} as target
def gated(*args, **kwargs):
    if {only_free} and kwargs.get("assisted", False):
        return real(*args, **kwargs)
    pathlib.Path({flag!r}).touch()
    while True:
        time.sleep(0.05)
real = target.{name}
target.{name} = gated
from toeid_cli.main import main
main()
"""


def _command(flag, where):
    if where == "simulation":
        code = _GATED.format(
            module="toeid.simulate.rollout",
            name="simulate_run",
            only_free=True,
            flag=str(flag),
        )
    else:
        code = _GATED.format(
            module="toeid.simulate.plots",
            name="draw_simulation",
            only_free=False,
            flag=str(flag),
        )
    return [sys.executable, "-c", code]


@pytest.mark.parametrize("where", ["simulation", "writing"])
def test_ctrl_c_exits_130_and_leaves_no_output(tmp_path, where):
    write_design(tmp_path, {"stiffness": "0.7"})
    out = tmp_path / "out"
    flag = tmp_path / "reached"
    args = [
        "simulate",
        "--toe",
        tmp_path / "toe.yaml",
        "--transmission",
        tmp_path / "transmission.yaml",
        "--gait",
        tmp_path / "gait.yaml",
        "-o",
        out,
    ]
    before = sorted(p.name for p in tmp_path.iterdir())
    proc = subprocess.Popen(
        [*_command(flag, where), *map(str, args)],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    if not gate.wait_for(proc, flag.exists):
        _, err = proc.communicate()
        pytest.fail(f"the run ended before the {where} (exit {proc.returncode}):\n{err.decode()}")
    if where == "writing":
        partial = [p for p in tmp_path.iterdir() if p.name not in before and p != flag]
        assert partial, "the writer had not started its temporary folder"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=GIVE_UP)
    assert proc.returncode == 130, err.decode()
    assert "Traceback" not in err.decode()
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir() if p != flag) == before
