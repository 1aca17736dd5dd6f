"""Checkpoints of a sweep in ``DIR.partial/``, beside the output folder: one JSON file per task.

Each file is written atomically as its task finishes, so a run that is interrupted
(Ctrl-C) or killed keeps every finished point, and a run with ``resume`` skips them. The folder
sits next to ``DIR``, not inside it: until a run completes, ``DIR`` is exactly as it was
(absent, or the previous run's complete outputs), so an interrupted run writes nothing
half-done where the results go. The folder holds a ``manifest.json`` with the fingerprint
of the design and its input files: a resume against a different design or changed inputs
is refused rather than mixing results. It is removed once the final outputs are written,
or on an interrupt when no task had finished.

A run holds an exclusive lock on the folder (``flock`` on the folder itself, so nothing
is added to it): a second run on the same output folder is refused while the first goes,
and a folder left by a run that was killed (SIGTERM, SIGKILL: its lock went with it)
and holds no task file is simply taken over.

Every task file carries the run's fingerprint and a SHA-256 of its rows. On resume each
file is checked (readable, this run's fingerprint, its digest, every index on the grid,
every row's axis values those of its grid point, the columns of this run's rows); a file
that fails is not used, its points are computed again, and the run says which file and
why (:class:`Resumed`).

JSON keeps floats exactly (Python writes the shortest repr that reads back to the same
double), so a resumed table equals an uninterrupted one bit for bit.
"""

from __future__ import annotations

import contextlib
import fnmatch
import hashlib
import json
import math
import os
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from toeid.errors import ParameterError
from toeid.io import atomic_write_text
from toeid.sweep.row import PointStatus, SweepRow

try:
    import fcntl
except ImportError:  # pragma: no cover - no flock here: concurrent runs are not detected
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "PARTIAL_SUFFIX",
    "Checkpoint",
    "Resumed",
    "checkpoint_folder",
    "checkpointed_points",
    "fingerprint",
]

PARTIAL_SUFFIX = ".partial"
_MANIFEST = "manifest.json"
_TASKS = "task-*.json"
#: What toeid writes in the folder: the manifest, task files, and the temporary files
#: of their atomic writes (left by a run killed mid-write).
_OURS = (_MANIFEST, _TASKS, ".*.tmp")
#: Values of the ``status`` column a checkpointed row may hold.
_STATUSES = tuple(s.value for s in PointStatus)


def checkpoint_folder(out_dir: str | os.PathLike[str]) -> Path:
    """The checkpoint folder of an output folder: ``DIR.partial`` beside ``DIR``."""
    out = Path(out_dir)
    if not out.name:  # "." or "/": name the folder by its absolute path
        out = Path(os.path.abspath(out))
    return out.with_name(out.name + PARTIAL_SUFFIX)


def checkpointed_points(out_dir: str | os.PathLike[str]) -> int:
    """Points held by the checkpoints of an output folder (0 when there are none)."""
    folder = checkpoint_folder(out_dir)
    if not folder.is_dir():
        return 0
    return sum(len(Checkpoint.read_task(p)) for p in folder.glob(_TASKS))


def fingerprint(content: Mapping[str, Any]) -> str:
    """SHA-256 of a JSON-serialisable description of the run (design, options, inputs)."""
    text = json.dumps(content, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _digest(key: str, rows: object) -> str:
    """SHA-256 of a task file's fingerprint and rows (NaN written as JSON's ``NaN``)."""
    text = json.dumps({"fingerprint": key, "rows": rows}, sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class Resumed:
    """The checkpointed rows a resume may use.

    Attributes:
        rows: Point index → row, from the task files that check out.
        rejected: One note per task file not used (``task-….json: why``); its points
            are computed again.
    """

    rows: dict[int, dict[str, Any]]
    rejected: tuple[str, ...] = ()


def _check_task(
    data: object, key: str, grid: Sequence[Sequence[float]], names: Sequence[str], columns: set[str]
) -> tuple[list[tuple[int, dict[str, Any]]], str | None]:
    """A task file's (index, row) pairs, and why they cannot be used (``None``: they can)."""
    if not isinstance(data, dict) or not isinstance(data.get("rows"), list):
        return [], "not a toeid task file (an object with fingerprint, rows and sha256)"
    raw = data["rows"]
    pairs: list[tuple[int, dict[str, Any]]] = []
    for item in raw:
        if (
            isinstance(item, list)
            and len(item) == 2
            and isinstance(item[0], int)
            and isinstance(item[1], dict)
        ):
            pairs.append((item[0], item[1]))
        else:
            return pairs, f"an entry is not [point, row]: {str(item)[:60]}"
    if data.get("fingerprint") != key:
        return pairs, "written for another design or other input files"
    for i, row in pairs:
        if not 0 <= i < len(grid):
            return pairs, f"point {i} is not on the grid of {len(grid)} points"
        if set(row) != columns:
            missing = sorted(columns - set(row))
            extra = sorted(set(row) - columns)
            return pairs, (
                f"point {i}'s row lacks {', '.join(missing)}"
                if missing
                else f"point {i}'s row has columns this run does not make: {', '.join(extra)}"
            )
        point = dict(zip(names, grid[i], strict=True))
        for name, value in point.items():
            if row[name] != value:
                return pairs, f"point {i} has {name} {row[name]!r}, the grid {value!r}"
        if row["status"] not in _STATUSES:
            return pairs, f"point {i} has status {row['status']!r}"
        energy = row["energy"]
        if row["status"] == "ok" and not (isinstance(energy, float) and math.isfinite(energy)):
            return pairs, f"point {i} is ok with energy {energy!r}"
    if data.get("sha256") != _digest(key, raw):
        return pairs, "its rows are not those toeid wrote (SHA-256 differs)"
    return pairs, None


class Checkpoint:
    """The checkpoint folder of one output folder, locked while the run goes.

    Args:
        out_dir: The sweep's output folder (``DIR``).
        key: The run's :func:`fingerprint`.
        resume: Continue from existing checkpoints (else refuse to overwrite them).

    Raises:
        ParameterError: ``DIR.partial`` is not a folder or holds files toeid did not
            write; another run holds it; it holds task files and ``resume`` is false; or
            they belong to another design or other inputs.
    """

    def __init__(self, out_dir: str | os.PathLike[str], key: str, *, resume: bool) -> None:
        self.out_dir = Path(out_dir)
        self.folder = checkpoint_folder(out_dir)
        self.key = key
        self._lock: int | None = None
        # Folders this run creates above the checkpoints, removed again if nothing finished.
        self._created: list[Path] = []
        parent = self.folder.parent
        while not parent.exists() and parent != parent.parent:
            self._created.append(parent)
            parent = parent.parent
        if os.path.lexists(self.folder) and (self.folder.is_symlink() or not self.folder.is_dir()):
            from toeid.io.paths import kind_of

            what = "a symbolic link" if self.folder.is_symlink() else kind_of(self.folder)
            raise ParameterError(
                f"{self.folder} is {what or 'a file'}, not a checkpoint folder: toeid keeps "
                f"the checkpoints of out_dir={self.out_dir} there; move it away or choose "
                "another out_dir",
                key="out_dir",
            )
        try:
            self.folder.mkdir(parents=True)
        except FileExistsError:
            self._take_over(resume)
        except OSError as err:
            raise ParameterError(
                f"{self.folder}: cannot create ({err.strerror}); choose a writable out_dir"
            ) from err
        else:
            self._hold()
        try:
            atomic_write_text(self.folder / _MANIFEST, json.dumps({"fingerprint": key}) + "\n")
        except BaseException:
            self.abandon()  # a full disk leaves no empty checkpoint folder behind
            raise

    def _hold(self) -> None:
        """Lock the folder for this run; refuse if another run holds it."""
        if fcntl is None:  # pragma: no cover
            return
        fd = os.open(self.folder, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise ParameterError(
                f"{self.folder}: another toeid sweep is writing its checkpoints now; wait "
                "for it to finish, or give this run another out_dir",
                key="out_dir",
            ) from None
        self._lock = fd

    def _release(self) -> None:
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def _take_over(self, resume: bool) -> None:
        """Continue in an existing folder: checked, locked, refused if it holds others' work."""
        foreign = sorted(
            p.name
            for p in self.folder.iterdir()
            if not any(fnmatch.fnmatchcase(p.name, pat) for pat in _OURS) or not p.is_file()
        )
        if foreign:
            raise ParameterError(
                f"{self.folder} holds files toeid did not write ({', '.join(foreign[:5])}); "
                "it is where toeid keeps the checkpoints of out_dir: move them away or "
                "choose another out_dir",
                key="out_dir",
            )
        self._hold()
        try:
            tasks = self.files()
            if not tasks:
                return  # left by a run killed before its first task finished: reuse it
            if not resume:
                raise ParameterError(
                    f"{self.folder} holds checkpoints of an earlier run ({len(tasks)} task "
                    "files); pass resume=True to continue it, or remove the folder to start "
                    "again",
                    key="resume",
                )
            try:
                manifest = json.loads((self.folder / _MANIFEST).read_text(encoding="utf-8"))
                found = manifest.get("fingerprint")
            except (OSError, ValueError, AttributeError):
                found = None
            if found != self.key:
                raise ParameterError(
                    f"{self.folder}: the checkpoints belong to another design or other input "
                    "files; remove the folder to start again",
                    key="resume",
                )
        except BaseException:
            self._release()
            raise

    def done(
        self, grid: Sequence[Sequence[float]], names: Sequence[str], columns: Sequence[str]
    ) -> Resumed:
        """The checkpointed rows that check out against the grid and this run.

        Args:
            grid: The design's points, axis values in ``names`` order.
            names: The axis names.
            columns: The columns of this run's rows.

        Returns:
            The usable rows and a note for each task file set aside.
        """
        rows: dict[int, dict[str, Any]] = {}
        rejected: list[str] = []
        wanted = set(columns)
        for path in self.files():
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as err:
                rejected.append(f"{path.name}: unreadable ({type(err).__name__})")
                continue
            pairs, problem = _check_task(data, self.key, grid, names, wanted)
            if problem is not None:
                rejected.append(f"{path.name}: {problem}")
                continue
            for index, row in pairs:
                rows.setdefault(index, row)
        return Resumed(rows, tuple(rejected))

    @staticmethod
    def read_task(path: Path) -> list[tuple[int, dict[str, Any]]]:
        """(point index, row) pairs of one task file, unchecked; none if it is unreadable."""
        try:
            rows = json.loads(path.read_text(encoding="utf-8"))["rows"]
            return [(int(i), dict(r)) for i, r in rows]
        except (OSError, ValueError, TypeError, KeyError):
            return []

    def write(self, rows: Sequence[tuple[int, SweepRow]]) -> Path:
        """Write one finished task's rows (atomically), with the fingerprint and digest."""
        first = min(i for i, _ in rows)
        path = self.folder / f"task-{first:08d}-{len(rows)}.json"
        # Through JSON once, so the digest is of exactly what a reader will parse.
        raw = json.loads(json.dumps([[i, r.to_dict()] for i, r in rows]))
        body = {"fingerprint": self.key, "rows": raw, "sha256": _digest(self.key, raw)}
        atomic_write_text(path, json.dumps(body))
        return path

    def files(self) -> list[Path]:
        """The task files written so far."""
        return sorted(self.folder.glob(_TASKS)) if self.folder.is_dir() else []

    def remove(self) -> None:
        """Delete the checkpoints (after the final outputs are written)."""
        shutil.rmtree(self.folder, ignore_errors=True)
        self._release()

    def abandon(self) -> None:
        """After an interrupt: keep finished tasks; leave no folder if nothing finished."""
        if self.files():
            self._release()
            return
        self.remove()
        for folder in self._created:  # innermost first
            try:
                folder.rmdir()
            except OSError:
                break

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self._release()
