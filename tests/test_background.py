"""A job in a forked child gives the inline result, and the inline job's errors."""

from __future__ import annotations

import multiprocessing
import os

import numpy as np
import pytest

from toeid.background import Background, Waiting
from toeid.errors import DataError


def test_background_result_equals_the_inline_result():
    values = np.random.default_rng(1).normal(size=(200, 7))
    job = Background(lambda: np.linalg.svd(values)[1])
    np.testing.assert_array_equal(job.result(), np.linalg.svd(values)[1])
    inline = Background(lambda: values.sum(), parallel=False)
    assert inline.result() == values.sum()


def test_a_toeid_error_in_the_child_is_raised_in_the_caller():
    def fail() -> None:
        raise DataError("sample 3: bad contact label 'fly'")

    with pytest.raises(DataError, match="sample 3: bad contact label"):
        Background(fail).result()
    with pytest.raises(RuntimeError, match="ZeroDivisionError"):
        Background(lambda: 1 / 0).result()


def test_a_cancelled_job_leaves_no_child():
    import time

    job = Background(lambda: time.sleep(30))
    job.cancel()
    assert job._proc is None


def test_a_waiting_child_warms_up_then_runs_on_the_value_it_is_sent():
    from toeid.background import Waiting

    values = np.arange(12.0).reshape(3, 4)
    job = Waiting(lambda x: (x * 2).sum(), warm=lambda: np.linalg.inv(np.eye(3)))
    job.send(values)
    assert job.result() == 2 * values.sum()
    inline = Waiting(lambda x: x + 1, parallel=False)
    with pytest.raises(RuntimeError, match="send"):
        inline.result()
    inline.send(1)
    assert inline.result() == 2
    failing = Waiting(lambda x: (_ for _ in ()).throw(DataError(f"bad {x}")))
    failing.send("row 7")
    with pytest.raises(DataError, match="bad row 7"):
        failing.result()
    idle = Waiting(lambda x: x)
    idle.cancel()  # never sent: the child is stopped, nothing hangs


def test_a_child_is_started_only_when_a_core_is_idle_now(monkeypatch):
    import toeid.background as bg

    monkeypatch.setattr("os.cpu_count", lambda: 2)
    monkeypatch.setattr(bg, "_running_tasks", lambda: 1)  # only this process runs
    assert bg.spare_core()
    monkeypatch.setattr(bg, "_running_tasks", lambda: 2)  # both cores busy
    assert not bg.spare_core()
    monkeypatch.setattr("os.cpu_count", lambda: 8)
    assert bg.spare_core()


def _spin() -> None:
    while True:  # until cancelled
        pass


@pytest.mark.skipif(not os.path.exists("/proc/loadavg"), reason="Linux /proc only")
def test_a_running_child_of_this_command_leaves_its_core_to_the_next_child(monkeypatch):
    import time

    import toeid.background as bg

    monkeypatch.setattr("os.cpu_count", lambda: 2)
    monkeypatch.setattr(bg, "_running_tasks", lambda: 2)  # this process and one more
    assert bg._own_running() == 0
    assert not bg.spare_core()  # the other task is not ours: no core to spare
    busy = bg.Background(_spin)
    try:
        deadline = time.perf_counter() + 300.0  # only for a child that never starts
        while bg._own_running() == 0 and time.perf_counter() < deadline:
            time.sleep(0.01)
        assert bg._own_running() == 1
        assert bg.spare_core()  # the other task is our own child
    finally:
        busy.cancel()
    assert bg._own_running() == 0
    assert not bg.spare_core()


def test_without_a_running_count_the_load_average_decides(monkeypatch):
    import toeid.background as bg

    monkeypatch.setattr(bg, "_running_tasks", lambda: None)
    monkeypatch.setattr("os.cpu_count", lambda: 2)
    monkeypatch.setattr("os.getloadavg", lambda: (0.3, 0.3, 0.3))
    assert bg.spare_core()
    monkeypatch.setattr("os.getloadavg", lambda: (0.9, 0.3, 0.3))
    assert not bg.spare_core()
    monkeypatch.setattr("os.cpu_count", lambda: 8)
    assert bg.spare_core()


@pytest.mark.skipif(not os.path.exists("/proc/loadavg"), reason="Linux /proc only")
def test_the_running_count_includes_this_process():
    from toeid.background import _running_tasks

    assert (_running_tasks() or 0) >= 1


def test_a_sent_value_does_not_wait_for_the_child_to_read_it(tmp_path):
    import threading

    gate = tmp_path / "release"

    def warm_up_until_released():
        import time

        while not gate.exists():
            time.sleep(0.01)

    job = Waiting(lambda x: float(x.sum()), warm=warm_up_until_released)
    big = np.ones(2_000_000)  # 16 MB: far more than a pipe holds
    sender = threading.Thread(target=job.send, args=(big,))
    sender.start()
    # The child cannot read before the gate opens: a send that waits for it never returns.
    sender.join(timeout=120)
    returned = not sender.is_alive()
    gate.touch()
    sender.join()
    assert returned, "send waited for the child to read the value"
    assert job.result() == 2_000_000.0
    assert not multiprocessing.active_children()
