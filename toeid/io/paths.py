"""What a path names, in words: a file, a folder, a device, a pipe, a name too long.

Readers and output checks use these words, so a folder given where a file is expected
is called a folder (not "not found"), and an operating-system error about a path becomes
one sentence with its fix.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from toeid.errors import ParameterError

__all__ = ["check_file_ending", "check_input_file", "describe_os_error", "kind_of", "name_too_long"]

_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)

NAME_MAX = 255
"""Longest name of one path part on common file systems [bytes], when the system cannot say."""


def kind_of(path: str | os.PathLike[str]) -> str | None:
    """What an existing path that is not a regular file is.

    Args:
        path: The path (symbolic links followed).

    Returns:
        ``"a folder"``, ``"a named pipe (FIFO)"``, ``"a character device"``, ``"a block
        device"`` or ``"a socket"``; ``None`` for a regular file or a path that does not
        exist (or cannot be looked at: see :func:`describe_os_error`).
    """
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return None
    for test, name in _KINDS:
        if test(mode):
            return name
    return None


def name_too_long(path: str | os.PathLike[str]) -> str:
    """Which part of ``path`` is longer than its file system allows, in words."""
    p = Path(path)
    parts = [part for part in p.parts if part != p.anchor]
    longest = max(parts, key=lambda s: len(os.fsencode(s)), default="")
    limit = NAME_MAX
    folder = p.parent
    while not folder.is_dir() and folder != folder.parent:
        folder = folder.parent
    try:
        limit = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        pass
    size = len(os.fsencode(longest))
    if size <= limit:
        return f"the path is too long for the file system ({len(os.fsencode(str(p)))} bytes)"
    return (
        f"a name in it is too long for the file system ({size} bytes, at most {limit}: "
        f"'{longest[:20]}…')"
    )


_REASONS = {
    errno.ENAMETOOLONG: None,  # see name_too_long
    errno.ENOSPC: "no space left on the device; free some space or choose another folder",
    errno.EDQUOT: "the disk quota is used up; free some space or choose another folder",
    errno.EFBIG: "the file would be larger than the file system allows; choose another folder",
    errno.EROFS: "the file system is read-only; choose a writable folder",
    errno.EACCES: "permission denied; choose a folder you may write to",
    errno.EPERM: "the operation is not permitted here; choose another folder",
    errno.ELOOP: "a symbolic link in it points back to itself; fix the link",
    errno.ENOTDIR: "a part of the path is a file, not a folder; check the path",
    errno.EIO: "input/output error from the device; check the disk or choose another folder",
    errno.EBUSY: "the path is in use by the system (a mount point?); choose another name",
}


def describe_os_error(path: str | os.PathLike[str], err: OSError) -> str | None:
    """One sentence (without the path) for an operating-system error about ``path``.

    Args:
        path: The path the error is about.
        err: The error.

    Returns:
        What went wrong and how to fix it, e.g. "no space left on the device; free some
        space or choose another folder"; ``None`` for an error without a known fix (the
        caller then shows the system's own words).
    """
    if err.errno == errno.ENAMETOOLONG:
        return f"{name_too_long(path)}; choose a shorter name"
    return _REASONS.get(err.errno) if err.errno is not None else None


def check_input_file(
    path: str | os.PathLike[str], *, option: str | None = None, missing_ok: bool = False
) -> None:
    """Refuse, in words that say what it is, an input that is not a readable regular file.

    Args:
        path: The input.
        option: The option that gave it, to start the message with (``toe``,
            ``--gait``); ``None`` starts with the path.
        missing_ok: Let a path that does not exist pass (its reader says what file it
            expected there).

    Raises:
        ParameterError: The path is missing, a folder, a device, a pipe or a socket,
            has a name too long for the file system, or cannot be looked at.
    """
    p = Path(path)
    given = f"{option} {p}" if option else str(p)
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        if missing_ok:
            return
        raise ParameterError(
            f"{given}: file not found; check the path", path=str(p), key=option
        ) from None
    except (OSError, ValueError) as err:
        reason = describe_os_error(p, err) if isinstance(err, OSError) else None
        reason = reason or f"{getattr(err, 'strerror', None) or err}; check the path"
        raise ParameterError(f"{given}: cannot be read: {reason}", path=str(p), key=option) from err
    if not stat.S_ISREG(mode):
        what = kind_of(p) or "a special file"
        raise ParameterError(
            f"{given} is {what}, not a file; pass a regular file", path=str(p), key=option
        )


def check_file_ending(path: str | os.PathLike[str], ending: str, *, key: str, kind: str) -> None:
    """Refuse an output name that does not end in ``ending``, the format written there.

    Args:
        path: The output file.
        ending: Its one ending, e.g. ``".png"`` (any letter case passes).
        key: The option, for the message (``plot``).
        kind: What is written there, e.g. ``"the figure is a PNG"``.

    Raises:
        ParameterError: Another ending, or none.
    """
    p = Path(path)
    if p.suffix.lower() == ending:
        return
    said = f"ends in {p.suffix}" if p.suffix else "has no file ending"
    raise ParameterError(
        f"{key}={str(path)!r} {said}, but {kind}; name it {p.with_suffix(ending).name!r}",
        key=key,
    )
