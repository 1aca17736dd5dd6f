"""All-or-nothing outputs: a run's files staged beside their places, then renamed in together.

A command with several outputs (``toe.yaml``, a plot, a track) writes them inside one
:func:`staged_outputs` block. Every atomic writer of :mod:`toeid.io.atomic` run inside it
writes a complete temporary sibling of its destination and leaves the rename to the end
of the block. There, all of them are renamed in, with Ctrl-C held back across the
renames; if anything failed before (an error, a full disk, an interrupt), every temporary
is removed and no destination has changed. A rename that fails puts back what the
earlier ones replaced.

Resources that must outlive the renames (the lock of a file merged into) are held by
:meth:`StagedOutputs.hold` and released after them. A block opened inside another joins
it, so a library writer that opens its own block commits with the command's outputs.
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
import shutil
import signal
import threading
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any, TypeVar

from toeid.errors import OutputError
from toeid.io.paths import describe_os_error

__all__ = ["StagedOutputs", "committed_count", "current_outputs", "staged_outputs"]

logger = logging.getLogger(__name__)

T = TypeVar("T")

_ACTIVE: ContextVar[StagedOutputs | None] = ContextVar("toeid_staged_outputs", default=None)
_COMMITS = [0]  # blocks committed in this process; see committed_count


@dataclass
class _Staged:
    """One output: its complete temporary, and what its rename replaced."""

    dest: Path
    tmp: Path
    folder: bool
    check: Callable[[], None] | None
    aside: Path | None = None
    existed: bool = False
    placed: bool = False


class StagedOutputs:
    """The outputs of one :func:`staged_outputs` block, renamed in when it ends."""

    def __init__(self) -> None:
        self._items: list[_Staged] = []
        self._held = contextlib.ExitStack()

    @property
    def destinations(self) -> list[Path]:
        """The destinations staged so far, in order."""
        return [item.dest for item in self._items]

    def add(
        self,
        dest: Path,
        tmp: Path,
        *,
        folder: bool = False,
        check: Callable[[], None] | None = None,
    ) -> None:
        """Stage a complete temporary file or folder to be renamed to ``dest``.

        Args:
            dest: The destination (symbolic links already resolved); its folder holds ``tmp``.
            tmp: The complete temporary; removed if the block fails.
            folder: ``tmp`` is a folder; an existing ``dest`` folder is replaced whole.
            check: Called just before ``dest`` is replaced (raises to refuse).
        """
        for item in [i for i in self._items if i.dest == dest]:
            _remove(item.tmp)  # written twice: the last one counts
            self._items.remove(item)
        self._items.append(_Staged(dest, tmp, folder, check))

    def hold(self, resource: contextlib.AbstractContextManager[T]) -> T:
        """Enter ``resource`` now and exit it after the renames (or the clean-up)."""
        return self._held.enter_context(resource)

    def _commit(self) -> None:
        placed: list[_Staged] = []
        with _interrupts_held() as caught:
            try:
                for item in self._items:
                    placed.append(item)
                    _place(item)
            except BaseException as err:
                for item in reversed(placed):
                    _restore(item)
                self._discard()
                if isinstance(err, OSError):
                    reason = describe_os_error(placed[-1].dest, err)
                    reason = reason or f"({err.strerror or err}); choose a writable folder"
                    raise OutputError(
                        f"{placed[-1].dest}: cannot write here: {reason}; nothing was changed"
                    ) from err
                raise
            for item in placed:
                if item.aside is not None:
                    _remove(item.aside)
            _COMMITS[0] += 1
        if caught:
            logger.info("interrupt during the final renames: the outputs are complete")

    def _discard(self) -> None:
        for item in self._items:
            _remove(item.tmp)
        self._items.clear()


def current_outputs() -> StagedOutputs | None:
    """The :func:`staged_outputs` block this code runs in, if any."""
    return _ACTIVE.get()


def committed_count() -> int:
    """How many :func:`staged_outputs` blocks have committed in this process.

    A command compares it before and after a Ctrl-C: an interrupt that comes after its
    outputs were committed does not make the run a failure.
    """
    return _COMMITS[0]


@contextlib.contextmanager
def staged_outputs() -> Iterator[StagedOutputs]:
    """Stage every atomic write inside the block; rename all in when it ends without error.

    Yields:
        The block's outputs (a block opened inside another yields the outer one, and
        its writes commit with the outer block).

    Raises:
        OutputError: A rename failed; the destinations are as they were before.
    """
    outer = _ACTIVE.get()
    if outer is not None:
        yield outer
        return
    outputs = StagedOutputs()
    token = _ACTIVE.set(outputs)
    try:
        try:
            yield outputs
        finally:
            _ACTIVE.reset(token)
        outputs._commit()
    except BaseException:
        outputs._discard()
        raise
    finally:
        outputs._held.close()


def _place(item: _Staged) -> None:
    """Rename one temporary in; what it replaces is kept aside until all are in."""
    if item.check is not None:
        item.check()
    if not os.path.lexists(item.dest):
        os.rename(item.tmp, item.dest)
        item.placed = True
        return
    item.existed = True
    aside = item.dest.with_name(f".{item.dest.name}.{secrets.token_hex(4)}.old")
    if item.folder:
        os.rename(item.dest, aside)
        item.aside = aside
        os.rename(item.tmp, item.dest)
    else:
        try:
            os.link(item.dest, aside)  # the old file stays reachable, for a roll-back
            item.aside = aside
        except OSError:
            pass  # no hard links here: this one file cannot be put back
        os.replace(item.tmp, item.dest)
    item.placed = True


def _restore(item: _Staged) -> None:
    """Undo :func:`_place` as far as it went."""
    with contextlib.suppress(OSError):
        if item.folder:
            if item.placed:
                shutil.rmtree(item.dest)
            if item.aside is not None:
                os.rename(item.aside, item.dest)
        elif item.aside is not None:
            if item.placed:
                os.replace(item.aside, item.dest)
            else:
                os.unlink(item.aside)
        elif item.placed and not item.existed:
            os.unlink(item.dest)
    _remove(item.tmp)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)


@contextlib.contextmanager
def _interrupts_held() -> Iterator[list[int]]:
    """Hold Ctrl-C back while the block runs (main thread only); yields the signals caught."""
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return
    previous = signal.getsignal(signal.SIGINT)
    if not callable(previous):  # ignored, or the system default: nothing to hold back
        yield caught
        return

    def note(signum: int, frame: FrameType | None) -> Any:
        caught.append(signum)

    signal.signal(signal.SIGINT, note)
    try:
        yield caught
    finally:
        signal.signal(signal.SIGINT, previous)
