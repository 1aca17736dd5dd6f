"""Atomic file output: a failed run leaves no half-written file behind."""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from toeid.errors import OutputError, ParameterError

__all__ = [
    "atomic_output_dir",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_output_paths",
    "sha256_file",
]


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    Args:
        path: Destination file; its folder must exist.
        data: The whole content.

    Returns:
        The destination path.
    """
    dest = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent or ".")
    except OSError as err:
        raise _cannot_write(dest, err) from err
    try:
        # mkstemp creates 0600; give the file the permissions a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, dest)
    except BaseException as err:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(err, OSError):
            raise _cannot_write(dest, err) from err
        raise
    return dest


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`atomic_write_bytes`)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


@contextlib.contextmanager
def atomic_output_dir(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Fill an output folder that appears only if the block succeeds.

    Files are written into a temporary sibling folder; on success its content is
    moved into ``path`` (created if needed, existing files of the same name
    replaced). On failure the temporary folder is removed and ``path`` is untouched.

    Args:
        path: The output folder.

    Yields:
        The temporary folder to write into.
    """
    dest = Path(path)
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", dir=dest.parent))
    except OSError as err:
        raise _cannot_write(dest, err) from err
    try:
        yield tmp
        try:
            dest.mkdir(exist_ok=True)
            for item in tmp.iterdir():
                target = dest / item.name
                if target.is_dir() and not target.is_symlink():
                    shutil.rmtree(target)
                os.replace(item, target)
        except OSError as err:
            raise _cannot_write(dest, err) from err
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def check_output_paths(
    outputs: dict[str, Path | None], inputs: list[Path | None], *, inputs_are: str = "files"
) -> None:
    """Fail before any work when an output cannot be written or would replace an input.

    Args:
        outputs: Option name (e.g. ``"-o"``) → the file it names, or ``None`` when unused.
        inputs: The input files (``None`` entries ignored).
        inputs_are: What the inputs are called in the message (``files``, ``logs``).

    Raises:
        ParameterError: An output's folder is missing, or an output is one of the inputs.
    """
    given = {p.resolve() for p in inputs if p is not None}
    for name, out in outputs.items():
        if out is None:
            continue
        if not out.parent.is_dir():
            raise ParameterError(f"{name} {out}: folder {out.parent} does not exist; create it")
        if out.resolve() in given:
            raise ParameterError(
                f"{name} {out} is one of the input {inputs_are}; choose another name"
            )


def _cannot_write(dest: Path, err: OSError) -> OutputError:
    reason = err.strerror or str(err)
    return OutputError(f"{dest}: cannot write here ({reason}); choose a writable folder with -o")


def sha256_file(path: str | os.PathLike[str]) -> str:
    """Return the hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
