"""Checkpoints of a sweep in ``DIR.partial/``, beside the output folder: one JSON file per task.

Each file is written atomically as its task finishes, so a run that is interrupted
(Ctrl-C) or killed keeps every finished point, and a run with ``resume`` skips them. The folder
sits next to ``DIR``, not inside it: until a run completes, ``DIR`` is exactly as it was
(absent, or the previous run's complete outputs), so an interrupted run writes nothing
half-done where the results go. The folder holds a ``manifest.json`` with the fingerprint
of the design and its input files: a resume against a different design or changed inputs
is refused rather than mixing results. It is removed once the final outputs are written,
or on an interrupt when no task had finished.

JSON keeps floats exactly (Python writes the shortest repr that reads back to the same
double), so a resumed table equals an uninterrupted one bit for bit.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from toeid.errors import ParameterError
from toeid.io import atomic_write_text

__all__ = [
    "PARTIAL_SUFFIX",
    "Checkpoint",
    "checkpoint_folder",
    "checkpointed_points",
    "fingerprint",
]

PARTIAL_SUFFIX = ".partial"
_MANIFEST = "manifest.json"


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
    return sum(len(Checkpoint.read_task(p)) for p in folder.glob("task-*.json"))


def fingerprint(content: Mapping[str, Any]) -> str:
    """SHA-256 of a JSON-serialisable description of the run (design, options, inputs)."""
    text = json.dumps(content, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class Checkpoint:
    """The checkpoint folder of one output folder.

    Args:
        out_dir: The sweep's output folder (``DIR``).
        key: The run's :func:`fingerprint`.
        resume: Continue from existing checkpoints (else refuse to overwrite them).

    Raises:
        ParameterError: Checkpoints exist and ``resume`` is false, or they belong to
            another design or other inputs.
    """

    def __init__(self, out_dir: str | os.PathLike[str], key: str, *, resume: bool) -> None:
        self.out_dir = Path(out_dir)
        self.folder = checkpoint_folder(out_dir)
        self.key = key
        # Folders this run creates above the checkpoints, removed again if nothing finished.
        self._created: list[Path] = []
        parent = self.folder.parent
        while not parent.exists() and parent != parent.parent:
            self._created.append(parent)
            parent = parent.parent
        manifest = self.folder / _MANIFEST
        if self.folder.exists():
            if not resume:
                raise ParameterError(
                    f"{self.folder} holds checkpoints of an earlier run; pass resume=True to "
                    "continue it, or remove the folder to start again",
                    key="resume",
                )
            try:
                found = json.loads(manifest.read_text(encoding="utf-8")).get("fingerprint")
            except (OSError, ValueError, AttributeError):
                found = None
            if found != key:
                raise ParameterError(
                    f"{self.folder}: the checkpoints belong to another design or other input "
                    "files; remove the folder to start again",
                    key="resume",
                )
        else:
            try:
                self.folder.mkdir(parents=True)
            except OSError as err:
                raise ParameterError(
                    f"{self.folder}: cannot create ({err.strerror}); choose a writable out_dir"
                ) from err
            atomic_write_text(manifest, json.dumps({"fingerprint": key}) + "\n")

    def done(self) -> dict[int, dict[str, Any]]:
        """Point index → row of every checkpointed point."""
        out: dict[int, dict[str, Any]] = {}
        for path in sorted(self.folder.glob("task-*.json")):
            for index, row in self.read_task(path):
                out[int(index)] = row
        return out

    @staticmethod
    def read_task(path: Path) -> list[tuple[int, dict[str, Any]]]:
        """(point index, row) pairs of one task file; none if it is unreadable."""
        try:
            rows = json.loads(path.read_text(encoding="utf-8"))
            return [(int(i), dict(r)) for i, r in rows]
        except (OSError, ValueError, TypeError):
            return []  # unreadable: its points are simply run again

    def write(self, rows: Sequence[tuple[int, Mapping[str, Any]]]) -> Path:
        """Write one finished task's rows (atomically)."""
        first = min(i for i, _ in rows)
        path = self.folder / f"task-{first:08d}-{len(rows)}.json"
        atomic_write_text(path, json.dumps([[i, dict(r)] for i, r in rows]))
        return path

    def files(self) -> list[Path]:
        """The task files written so far."""
        return sorted(self.folder.glob("task-*.json")) if self.folder.exists() else []

    def remove(self) -> None:
        """Delete the checkpoints (after the final outputs are written)."""
        shutil.rmtree(self.folder, ignore_errors=True)

    def abandon(self) -> None:
        """After an interrupt: keep finished tasks; leave no folder if nothing finished."""
        if self.files():
            return
        self.remove()
        for folder in self._created:  # innermost first
            try:
                folder.rmdir()
            except OSError:
                break
