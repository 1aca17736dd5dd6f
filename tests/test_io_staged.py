"""Staged outputs and the merge lock (toeid.io.staged, toeid.io.lock)."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest

from toeid.errors import OutputError
from toeid.io import (
    OUTPUT_MARKER,
    atomic_output_dir,
    atomic_write_text,
    committed_count,
    exclusive_lock,
    staged_outputs,
)
from toeid.io.lock import lock_path


def test_staged_files_appear_only_when_the_block_ends(tmp_path: Path) -> None:
    a, b = tmp_path / "a.yaml", tmp_path / "b.csv"
    with staged_outputs() as staged:
        atomic_write_text(a, "new a")
        atomic_write_text(b, "new b")
        assert not a.exists() and not b.exists()
        assert staged.destinations == [a, b]
    assert (a.read_text(), b.read_text()) == ("new a", "new b")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.yaml", "b.csv"]


def test_a_failed_block_leaves_the_old_outputs_and_no_temporaries(tmp_path: Path) -> None:
    a = tmp_path / "a.yaml"
    a.write_text("old a")
    with pytest.raises(RuntimeError), staged_outputs():
        atomic_write_text(a, "new a")
        with atomic_output_dir(tmp_path / "plots") as tmp:
            (tmp / "p.png").write_text("png")
        raise RuntimeError("the third output failed")
    assert a.read_text() == "old a"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.yaml"]


def test_a_rename_that_fails_puts_back_the_earlier_ones(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text("old a")
    b.write_text("old b")
    replace, calls = os.replace, []

    def second_fails(src: str, dst: str) -> None:
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        replace(src, dst)

    before = committed_count()
    with pytest.raises(OutputError, match=r"b\.yaml: cannot write here: no space left"):
        with staged_outputs():
            atomic_write_text(a, "new a")
            atomic_write_text(b, "new b")
            monkeypatch.setattr(os, "replace", second_fails)
    monkeypatch.undo()
    assert (a.read_text(), b.read_text()) == ("old a", "old b")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.yaml", "b.yaml"]
    assert committed_count() == before


def test_a_replaced_output_folder_is_restored_when_a_later_rename_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    with atomic_output_dir(out) as tmp:
        (tmp / "old.csv").write_text("old")
    b = tmp_path / "b.yaml"
    b.write_text("old b")

    def refuse(src: str, dst: str) -> None:
        raise OSError(30, "Read-only file system")

    with pytest.raises(OutputError, match="read-only"), staged_outputs():
        with atomic_output_dir(out) as tmp:
            (tmp / "new.csv").write_text("new")
        atomic_write_text(b, "b")
        monkeypatch.setattr(os, "replace", refuse)
    monkeypatch.undo()
    assert sorted(p.name for p in out.iterdir()) == [OUTPUT_MARKER, "old.csv"]
    assert b.read_text() == "old b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.yaml", "run"]


def test_a_block_inside_another_commits_with_it(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    with staged_outputs() as outer:
        with staged_outputs() as inner:
            atomic_write_text(a, "a")
        assert inner is outer and not a.exists()
        atomic_write_text(b, "b")
    assert a.read_text() == "a" and b.read_text() == "b"


def test_a_link_is_written_through_and_kept(tmp_path: Path) -> None:
    real, link = tmp_path / "real.yaml", tmp_path / "link.yaml"
    real.write_text("old")
    link.symlink_to(real.name)
    atomic_write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"


def test_a_link_loop_is_refused(tmp_path: Path) -> None:
    loop = tmp_path / "loop"
    loop.symlink_to(loop.name)
    with pytest.raises(OutputError, match="link"):
        atomic_write_text(loop, "x")
    assert loop.is_symlink()


def test_the_lock_leaves_no_file_and_is_one_per_real_file(tmp_path: Path) -> None:
    real, link = tmp_path / "t.yaml", tmp_path / "link.yaml"
    link.symlink_to(real.name)
    assert lock_path(link) == lock_path(real)
    with exclusive_lock(real, timeout=0) as lock:
        assert lock.is_file()
        with pytest.raises(OutputError, match="another toeid run has held its lock"):
            with exclusive_lock(link, timeout=0):
                pass
    assert list(tmp_path.iterdir()) == [link]


def test_a_waiting_run_gets_the_lock_only_after_the_holder_and_no_file_remains(
    tmp_path: Path,
) -> None:
    path = tmp_path / "t.yaml"
    inside: list[str] = []
    held, go = threading.Event(), threading.Event()

    def first() -> None:
        with exclusive_lock(path, timeout=60):
            inside.append("first")
            held.set()
            go.wait()
            inside.append("first done")

    def second() -> None:
        with exclusive_lock(path, timeout=60):
            inside.append("second")

    a = threading.Thread(target=first)
    a.start()
    held.wait()
    b = threading.Thread(target=second)
    b.start()
    go.set()
    a.join()
    b.join()
    assert inside == ["first", "first done", "second"]
    assert list(tmp_path.iterdir()) == []
