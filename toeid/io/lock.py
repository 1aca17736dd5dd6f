"""An exclusive lock on a file that several runs merge into, leaving no lock file behind.

The lock is taken on a sidecar ``.<name>.lock`` beside the real file (symbolic links
resolved, so two names of one file share one lock). Its holder deletes the sidecar
before releasing it; a run that was waiting on the deleted file notices (the path no
longer names the file it locked) and locks the new one instead. So no lock file is
left after a run, failed or not, and two runs never hold the lock at once.
"""

from __future__ import annotations

import contextlib
import errno
import os
import time
from collections.abc import Iterator
from pathlib import Path

from toeid.errors import OutputError
from toeid.io.paths import describe_os_error

__all__ = ["POLL_INTERVAL", "exclusive_lock", "lock_path"]

POLL_INTERVAL = 0.05
"""Time between two tries for a lock another run holds [s]."""


def lock_path(path: str | os.PathLike[str]) -> Path:
    """The sidecar lock of ``path``: ``.<name>.lock`` beside the file it really names."""
    real = Path(os.path.realpath(path))
    return real.with_name(f".{real.name}.lock")


@contextlib.contextmanager
def exclusive_lock(path: str | os.PathLike[str], *, timeout: float) -> Iterator[Path]:
    """Hold the exclusive lock of ``path`` for the block.

    Args:
        path: The file to be read, merged and replaced under the lock.
        timeout: Longest wait for another run's lock [s].

    Yields:
        The lock file.

    Raises:
        OutputError: The lock is not free within ``timeout``, or the lock file cannot be
            created.
    """
    lock = lock_path(path)
    deadline = time.monotonic() + timeout
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as err:
            reason = describe_os_error(lock, err) or f"({err.strerror}); choose a writable folder"
            raise OutputError(f"{path}: cannot write here: {reason}") from err
        try:
            if not _wait(fd, deadline):
                raise OutputError(
                    f"{path}: another toeid run has held its lock {lock} for {timeout:.0f} s; "
                    "wait for it, or delete the lock file if no run is writing"
                )
            if _same_file(fd, lock):
                break
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)  # its last holder deleted it meanwhile: lock the new one
    try:
        yield lock
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock)  # still held: a waiter on this file will see it gone
        os.close(fd)


def _wait(fd: int, deadline: float) -> bool:
    """Take the lock on ``fd``; False if another run still holds it at ``deadline``."""
    import fcntl

    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except OSError as err:
            if err.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise
        if time.monotonic() >= deadline:
            return False
        time.sleep(POLL_INTERVAL)


def _same_file(fd: int, lock: Path) -> bool:
    held = os.fstat(fd)
    try:
        now = os.stat(lock)
    except FileNotFoundError:
        return False
    return (held.st_dev, held.st_ino) == (now.st_dev, now.st_ino)
