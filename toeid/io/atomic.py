"""Atomic file output: a failed run leaves no half-written file behind."""

from __future__ import annotations

import contextlib
import errno
import hashlib
import os
import shutil
import tempfile
from collections.abc import Collection, Iterable, Iterator, Mapping
from pathlib import Path

from toeid.errors import OutputError, ParameterError
from toeid.io.paths import check_input_file, describe_os_error, kind_of
from toeid.io.staged import current_outputs, staged_outputs

__all__ = [
    "OUTPUT_MARKER",
    "atomic_output_dir",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_inputs_outside",
    "check_output_paths",
    "check_written_by_toeid",
    "sha256_file",
]

#: Errors of a file system that cannot take an output (rather than of the program).
_FULL_OR_REFUSED = frozenset(
    {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.ENAMETOOLONG, errno.EIO}
)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    A symbolic link is followed: the file it names is replaced and the link kept. Inside
    a :func:`~toeid.io.staged.staged_outputs` block the rename waits for the block's end,
    with the block's other outputs.

    Args:
        path: Destination file; its folder must exist.
        data: The whole content.

    Returns:
        The destination path.

    Raises:
        OutputError: The file cannot be written there, or ``path`` exists as something
            other than a regular file (a folder, a device, a pipe).
    """
    dest = Path(path)
    real = _real_file(dest)
    try:
        fd, name = tempfile.mkstemp(prefix=f".{real.name}.", suffix=".tmp", dir=real.parent)
    except OSError as err:
        raise _cannot_write(dest, err) from err
    tmp = Path(name)
    try:
        # mkstemp creates 0600; give the file the permissions a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        staged = current_outputs()
        if staged is not None:
            staged.add(real, tmp)
            return dest
        os.replace(tmp, real)
    except BaseException as err:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(err, OSError):
            raise _cannot_write(dest, err) from err
        raise
    return dest


def _real_file(dest: Path) -> Path:
    """The file ``dest`` names (links followed); refused if it is no regular file."""
    try:
        real = Path(os.path.realpath(dest))
        loop = real.is_symlink()  # realpath stops at a link it cannot follow
    except OSError as err:
        raise _cannot_write(dest, err) from err
    if loop:
        raise OutputError(f"{dest} is a symbolic link loop; fix the link or name a file")
    kind = kind_of(real)
    if kind is not None:
        regular = "" if kind == "a folder" else "regular "
        raise OutputError(f"{dest} is {kind}, not a {regular}file; name a file")
    return real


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
    existing folder is refused, so user files are never deleted. Inside a
    :func:`~toeid.io.staged.staged_outputs` block the rename waits for the block's end.

    Args:
        path: The output folder.

    Yields:
        The temporary folder to write into.

    Raises:
        OutputError: ``path`` cannot be written (a full disk, a name too long), or is a
            file, or a folder of other files.
    """
    dest = Path(path)
    _check_replaceable(dest, OUT_DIR)
    with staged_outputs() as staged:
        try:
            dest.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", suffix=".new", dir=dest.parent))
        except OSError as err:
            raise _cannot_write(dest, err, OUT_DIR) from err
        try:
            yield tmp
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes 0700; an output folder is plain
            (tmp / OUTPUT_MARKER).touch()
            staged.add(dest, tmp, folder=True, check=lambda: _check_replaceable(dest, OUT_DIR))
        except BaseException as err:
            shutil.rmtree(tmp, ignore_errors=True)
            if isinstance(err, OSError) and err.errno in _FULL_OR_REFUSED:
                raise _cannot_write(dest, err, OUT_DIR) from err
            raise


def _check_replaceable(folder: Path, option: str) -> None:
    """Refuse an output folder that exists as something toeid may not replace whole."""
    try:
        os.lstat(folder)
    except FileNotFoundError:
        _check_creatable(folder, option)
        return
    except OSError as err:  # a name too long, a file where a folder should be
        raise _cannot_write(folder, err, option) from err
    if folder.is_symlink():
        raise OutputError(
            f"{option} {folder} is a symbolic link; name the folder itself or a new folder"
        )
    if not folder.is_dir():
        what = kind_of(folder) or "a file"
        raise OutputError(f"{option} {folder} is {what}, not a folder; name a folder")
    if (folder / OUTPUT_MARKER).is_file():
        return
    entries = sorted(p.name for p in folder.iterdir() if p.name not in WORK_ENTRIES)
    if entries:
        raise OutputError(
            f"{option} {folder} already holds files toeid did not write ({_names(entries)}) "
            "and an output folder is replaced whole; choose a new folder or empty it"
        )


def _check_creatable(folder: Path, option: str) -> None:
    """Refuse a new output folder whose nearest existing parent cannot take it.

    The folder (and its missing parents) is made only when the run ends; without this
    check a read-only place is found after all the work.
    """
    parent = Path(os.path.realpath(folder)).parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if parent.is_dir() and not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(
            f"{option} {folder}: folder {parent} is not writable; choose another folder"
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
    root = Path(os.path.realpath(folder))
    for flag, inp in named:
        if inp is None:
            continue
        real = Path(os.path.realpath(inp))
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
    """Fail before any work when an input cannot be read or an output cannot be written.

    Args:
        outputs: Option name (a keyword such as ``"output"``, or a command's flag) → the
            file (or folder) it names, or ``None`` when unused. Each error carries the
            option it is about as ``key``.
        inputs: The input files (``None`` entries ignored), or option name → input file.
        inputs_are: What the inputs are called in the message (``files``, ``logs``).
        folders: The options of ``outputs`` that name a folder (written with
            :func:`atomic_output_dir`).
        files: The options of ``outputs`` that name a file, where an empty name (the
            current folder) is refused as such. Every option not in ``folders`` is
            checked as a file: its folder must exist and be writable, and an existing
            folder, device, pipe or socket there is refused. A symbolic link is checked
            as the file it names (that file is the one written).

    Raises:
        ParameterError: An input exists but is not a regular file (the message says what
            it is) or cannot be looked at (a name too long); an output's folder is
            missing, an output is one of the inputs (or, for a folder, holds one), two
            outputs name the same path or one lies inside an output folder, an output's
            name is too long, or an existing output is not a regular file where a file
            is meant (or a file, or a folder of other files, where a folder is meant).
    """
    named = inputs.items() if isinstance(inputs, Mapping) else ((None, p) for p in inputs)
    for flag, inp in named:
        if inp is not None:
            check_input_file(inp, option=flag, missing_ok=True)  # its reader names it
    paths = list(inputs.values()) if isinstance(inputs, Mapping) else inputs
    given = {_real(p) for p in paths if p is not None}
    used = {name: out for name, out in outputs.items() if out is not None}
    for name, out in used.items():
        if str(out) == "-":
            # Read as the usual "standard output" it would be a file named '-' here.
            raise ParameterError(
                f"{name} - names a file called '-', not the standard output (toeid writes "
                "files only); give a file name",
                key=name,
            )
    # outputs against each other first: a file inside an output folder that does not exist
    # yet is named as lying inside it, not as lacking its folder
    names = list(used)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            pa, pb = _real(used[a]), _real(used[b])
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
    for name, out in used.items():
        if name in folders:
            # an input inside is named first: it is the reason the folder cannot be replaced
            check_inputs_outside(out, inputs, option=name)
            try:
                _check_replaceable(out, name)
            except OutputError as err:
                raise ParameterError(str(err), key=name) from err
            continue
        _check_output_file(name, out, strict=name in files)
        if _real(out) in given:
            raise ParameterError(
                f"{name} {out} is one of the input {inputs_are}; choose another name", key=name
            )


def _real(path: Path) -> Path:
    return Path(os.path.realpath(path))


def _check_output_file(name: str, out: Path, *, strict: bool) -> None:
    """Refuse an output file that cannot be written where it is named."""
    if strict and str(out) == ".":
        raise ParameterError(
            f"{name} names the current folder ('.' or an empty name), not a file; name a file",
            key=name,
        )
    try:
        os.lstat(out)
    except FileNotFoundError:
        pass
    except OSError as err:
        raise ParameterError(str(_cannot_write(out, err, name)), key=name) from err
    try:
        real = _real_file(out)
    except OutputError as err:
        raise ParameterError(f"{name} {err}", key=name) from err
    if not real.parent.is_dir():
        raise ParameterError(
            f"{name} {out}: folder {real.parent} does not exist; create it", key=name
        )
    if not os.access(real.parent, os.W_OK | os.X_OK):
        raise ParameterError(
            f"{name} {out}: folder {real.parent} is not writable; choose another {name}",
            key=name,
        )


def check_written_by_toeid(
    path: str | os.PathLike[str],
    *,
    option: str,
    mark: str | bytes,
    force: bool = False,
    kind: str | None = None,
) -> None:
    """Refuse to replace an existing file that toeid did not write, unless ``force``.

    toeid's outputs start with a header that says so; a file without it is the user's
    own (notes, a hand-made model) and is not overwritten by a mistyped name.

    Args:
        path: The output file.
        option: The option that names it, for the message.
        mark: Text every file toeid wrote there has in its first 4 KiB, or the bytes
            it starts with (a format's signature, for files without a header of ours).
        force: Replace the file all the same.
        kind: What such a file is, for the message (``a PNG image``).

    Raises:
        ParameterError: ``path`` is an existing regular file without ``mark``.
    """
    p = Path(path)
    if force or not p.is_file():
        return
    try:
        with open(p, "rb") as fh:
            head = fh.read(4096)
    except OSError as err:
        raise ParameterError(str(_cannot_write(p, err, option)), key=option) from err
    found = head.startswith(mark) if isinstance(mark, bytes) else mark.encode("utf-8") in head
    if not found:
        why = f"is not {kind}" if kind else f"toeid did not write it (it has no '{mark!s}' header)"
        raise ParameterError(
            f"{option} {p} exists and {why}; choose another name, or pass force=True to replace it",
            key=option,
        )


def _cannot_write(dest: Path, err: OSError, option: str | None = None) -> OutputError:
    named = f"{option} {dest}" if option else str(dest)
    reason = describe_os_error(dest, err)
    if reason is None:
        return OutputError(
            f"{named}: cannot write here ({err.strerror or err}); choose a writable folder"
        )
    return OutputError(f"{named}: cannot write here: {reason}")


def sha256_file(path: str | os.PathLike[str]) -> str:
    """Return the hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
