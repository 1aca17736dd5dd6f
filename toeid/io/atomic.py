"""Atomic file output: a failed run leaves no half-written file behind."""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import tempfile
from collections.abc import Collection, Iterable, Iterator, Mapping
from pathlib import Path

from toeid.errors import OutputError, ParameterError

__all__ = [
    "OUTPUT_MARKER",
    "atomic_output_dir",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_inputs_outside",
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


WORK_ENTRIES = frozenset({".partial"})
"""Entries toeid itself makes in an output folder while a run goes (sweep checkpoints)."""
OUT_DIR = "out_dir"
"""How messages name the output folder: the keyword of the writers that fill one."""
OUTPUT_MARKER = ".toeid-output"
"""Empty file in every folder :func:`atomic_output_dir` writes: it may be replaced whole."""


@contextlib.contextmanager
def atomic_output_dir(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Fill an output folder that appears, whole, only if the block succeeds.

    Files are written into a temporary sibling folder. On success an existing ``path``
    is renamed aside, the new folder renamed in, and the old one deleted: the result
    holds exactly what this run wrote (nothing stale from an earlier run). On failure
    the temporary folder is removed and ``path`` is untouched. Only a folder toeid
    wrote (it holds :data:`OUTPUT_MARKER`) or an empty one is replaced; any other
    existing folder is refused, so user files are never deleted.

    Args:
        path: The output folder.

    Yields:
        The temporary folder to write into.

    Raises:
        OutputError: ``path`` cannot be written, or is a file, or a folder of other files.
    """
    dest = Path(path)
    _check_replaceable(dest, OUT_DIR)
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", suffix=".new", dir=dest.parent))
    except OSError as err:
        raise _cannot_write(dest, err, OUT_DIR) from err
    try:
        yield tmp
        try:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes 0700; an output folder is plain
            (tmp / OUTPUT_MARKER).touch()
            _swap_in(tmp, dest)
        except OSError as err:
            raise _cannot_write(dest, err, OUT_DIR) from err
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _swap_in(new: Path, dest: Path) -> None:
    """Rename ``new`` to ``dest``; an existing ``dest`` is renamed aside, then deleted."""
    if not (dest.exists() or dest.is_symlink()):
        os.rename(new, dest)
        return
    _check_replaceable(dest, OUT_DIR)
    aside = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", suffix=".old", dir=dest.parent))
    os.rmdir(aside)  # a unique free name for the old folder
    os.rename(dest, aside)
    try:
        os.rename(new, dest)
    except OSError:
        os.rename(aside, dest)  # put the old folder back
        raise
    shutil.rmtree(aside, ignore_errors=True)


def _check_replaceable(folder: Path, option: str) -> None:
    """Refuse an output folder that exists as something toeid may not replace whole."""
    if folder.is_symlink():
        raise OutputError(
            f"{option} {folder} is a symbolic link; name the folder itself or a new folder"
        )
    if not folder.exists():
        return
    if not folder.is_dir():
        raise OutputError(f"{option} {folder} is a file, not a folder; name a folder")
    if (folder / OUTPUT_MARKER).is_file():
        return
    entries = sorted(p.name for p in folder.iterdir() if p.name not in WORK_ENTRIES)
    if entries:
        raise OutputError(
            f"{option} {folder} already holds files toeid did not write ({_names(entries)}) "
            "and an output folder is replaced whole; choose a new folder or empty it"
        )


def _names(entries: list[str]) -> str:
    shown = ", ".join(entries[:3])
    return shown + (f" and {len(entries) - 3} more" if len(entries) > 3 else "")


def check_inputs_outside(
    folder: Path,
    inputs: Mapping[str, Path | None] | Iterable[Path | None],
    *,
    option: str = OUT_DIR,
) -> None:
    """Refuse inputs that lie inside an output folder (it is replaced whole).

    Args:
        folder: The output folder.
        inputs: Input files (``None`` entries ignored), or option name → input file, so
            the message names the option that gave the input.
        option: The option that names ``folder``, for the message (the library's
            keyword ``out_dir`` unless a caller names its own).

    Raises:
        ParameterError: An input is ``folder`` or lies below it.
    """
    named = inputs.items() if isinstance(inputs, Mapping) else ((None, p) for p in inputs)
    root = folder.resolve()
    for flag, inp in named:
        if inp is None:
            continue
        real = inp.resolve()
        if real == root or root in real.parents:
            given = f"{flag} {inp}" if flag else str(inp)
            raise ParameterError(
                f"{option} {folder} holds the input {given} (inside the output folder "
                f"{option}, which is replaced whole); write to another folder or move the "
                "input out",
                key=option,
            )


def check_output_paths(
    outputs: dict[str, Path | None],
    inputs: Mapping[str, Path | None] | list[Path | None],
    *,
    inputs_are: str = "files",
    folders: Collection[str] = (),
    files: Collection[str] = (),
) -> None:
    """Fail before any work when an output cannot be written or would replace an input.

    Args:
        outputs: Option name (a keyword such as ``"output"``, or a command's flag) → the
            file (or folder) it names, or ``None`` when unused. Each error carries the
            option it is about as ``key``.
        inputs: The input files (``None`` entries ignored), or option name → input file.
        inputs_are: What the inputs are called in the message (``files``, ``logs``).
        folders: The options of ``outputs`` that name a folder (written with
            :func:`atomic_output_dir`).
        files: The options of ``outputs`` that name a file: an existing folder there is
            refused. Options in neither are only checked for a parent folder and
            against the inputs.

    Raises:
        ParameterError: An output's folder is missing, an output is one of the inputs
            (or, for a folder, holds one), two outputs name the same path or one lies
            inside an output folder, or an existing output is a folder where a file is
            meant (or a file, or a folder of other files, where a folder is meant).
    """
    paths = list(inputs.values()) if isinstance(inputs, Mapping) else inputs
    given = {p.resolve() for p in paths if p is not None}
    used = {name: out for name, out in outputs.items() if out is not None}
    for name, out in used.items():
        if name in folders:
            # an input inside is named first: it is the reason the folder cannot be replaced
            check_inputs_outside(out, inputs, option=name)
            try:
                _check_replaceable(out, name)
            except OutputError as err:
                raise ParameterError(str(err), key=name) from err
            continue
        if not out.parent.is_dir():
            raise ParameterError(
                f"{name} {out}: folder {out.parent} does not exist; create it", key=name
            )
        if not os.access(out.parent, os.W_OK | os.X_OK):
            raise ParameterError(
                f"{name} {out}: folder {out.parent} is not writable; choose another {name}",
                key=name,
            )
        if name in files and out.is_dir():
            raise ParameterError(f"{name} {out} is a folder, not a file; name a file", key=name)
        if name in files and out.exists() and not out.is_file():
            raise ParameterError(f"{name} {out} is not a regular file; name a file", key=name)
        if out.resolve() in given:
            raise ParameterError(
                f"{name} {out} is one of the input {inputs_are}; choose another name", key=name
            )
    names = list(used)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            pa, pb = used[a].resolve(), used[b].resolve()
            if pa == pb:
                raise ParameterError(
                    f"{a} and {b} both name {used[b]}; give each output its own name", key=a
                )
            for f, d, pf, pd in ((a, b, pa, pb), (b, a, pb, pa)):
                if d in folders and pd in pf.parents:
                    raise ParameterError(
                        f"{f} {used[f]} lies inside {d} {used[d]}, which is replaced whole; "
                        "put it elsewhere",
                        key=f,
                    )


def _cannot_write(dest: Path, err: OSError, option: str | None = None) -> OutputError:
    reason = err.strerror or str(err)
    named = f"{option} {dest}" if option else str(dest)
    return OutputError(f"{named}: cannot write here ({reason}); choose a writable folder")


def sha256_file(path: str | os.PathLike[str]) -> str:
    """Return the hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
