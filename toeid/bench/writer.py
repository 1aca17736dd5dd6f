"""Writing ``transmission.yaml``: one joint added or replaced, the others kept, atomically.

Several ``toeid bench-fit`` runs may write one file at once (one per joint): the
read–merge–rename is done under an exclusive lock on the file it really is (a symbolic
link is followed, so two names of one file share one lock; see
:func:`toeid.io.exclusive_lock`), so no run's joint is lost.
"""

from __future__ import annotations

import datetime as _dt
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import toeid
from toeid.bench.logs import BenchTrial, ColumnSpec
from toeid.bench.options import FitOptions
from toeid.bench.results import TransmissionFit
from toeid.errors import IdentificationError, ParameterError
from toeid.io import check_param_body, exclusive_lock, staged_outputs, write_param_file
from toeid.params.transmission import (
    TRANSMISSION_SCHEMA,
    JointTransmission,
    TransmissionFile,
    read_transmission_file,
)

__all__ = [
    "LOCK_TIMEOUT",
    "bench_provenance",
    "check_merge_target",
    "check_transmission_output",
    "merge_transmission",
    "write_transmission_file",
]

LOCK_TIMEOUT = 60.0
"""Longest wait for another run's lock on the same ``transmission.yaml`` [s]."""


def bench_provenance(
    fit: TransmissionFit,
    logs: Sequence[str | os.PathLike[str]],
    trials: Sequence[BenchTrial],
    spec: ColumnSpec,
    options: FitOptions,
) -> dict[str, Any]:
    """Where a joint's fit came from: the logs with their SHA-256, the options, the version.

    Args:
        fit: The joint's fit (it carries the options actually used, auto values resolved).
        logs: The log files as given, in order.
        trials: The trials read from them.
        spec: The column and unit choices.
        options: The fit options as given.

    Returns:
        A plain mapping for ``provenance.joints.<joint>``.
    """
    sha = {t.path: t.sha256 for t in reversed(trials)}
    return {
        "toeid_version": toeid.__version__,
        "files": [{"path": str(p), "sha256": sha[str(p)]} for p in logs if str(p) in sha],
        "options": {
            "columns": {k: v for k, v in vars(spec).items() if v is not None},
            "cutoff_hz": fit.cutoff,
            "filter": fit.filter,
            "estimator": fit.estimator,
            "dead_zone_rad_s": fit.dead_zone,
            "asymmetric": options.asymmetric,
            "offset": options.offset,
            "inertia_fixed": fit.inertia_fixed,
            "inertia_source": fit.inertia_source,
            "headline": fit.headline,
            "ki": fit.torque_constant,
        },
    }


def merge_transmission(
    path: str | os.PathLike[str],
    fit: TransmissionFit,
    *,
    provenance: dict[str, Any] | None = None,
    force: bool = False,
) -> TransmissionFile:
    """The content ``path`` will hold once ``fit``'s joint is added or replaced.

    Args:
        path: An existing ``transmission.yaml`` (its other joints are kept) or a new file.
        fit: The joint's fit.
        provenance: Input files, options and version for this joint.
        force: Merge even a fit that identifies nothing trustworthy
            (``fit.problems``); its problems are then kept in the entry's warnings.

    Returns:
        The validated new content.

    Raises:
        IdentificationError: ``fit.problems`` is not empty and ``force`` is not set.
        ParameterError: The existing file is not a valid transmission file (it is
            then left untouched; write to another file).
    """
    _refuse_problems(fit, force)
    p = Path(path)
    joints: dict[str, JointTransmission] = {}
    file_prov: dict[str, Any] = {}
    if p.exists():
        existing = _read_existing(p)
        joints = dict(existing.joints)
        file_prov = dict(existing.provenance)
    joints[fit.joint] = _entry(fit)
    per_joint = dict(file_prov.get("joints") or {})
    per_joint[fit.joint] = {
        **(provenance or {}),
        "written": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }
    file_prov["joints"] = per_joint
    file_prov["generator"] = "toeid bench-fit"
    content = TransmissionFile(joints=joints, provenance=file_prov)
    # Round-trip through the validating loader before anything touches the disk.
    check_param_body(TransmissionFile, _body(content), path=p)
    return content


def _refuse_problems(fit: TransmissionFit, force: bool) -> None:
    if fit.problems and not force:
        raise IdentificationError(
            f"joint '{fit.joint}' not written: "
            + "; and ".join(fit.problems)
            + " (pass force=True to write it anyway)"
        )


def check_transmission_output(
    path: str | os.PathLike[str], fit: TransmissionFit, *, force: bool = False
) -> None:
    """Fail early, before plots or other outputs, when :func:`write_transmission_file` would.

    Args:
        path: The ``transmission.yaml`` to be written or updated.
        fit: The joint's fit.
        force: As for :func:`merge_transmission`.

    Raises:
        IdentificationError: ``fit.problems`` is not empty and ``force`` is not set.
        ParameterError: The existing file is not a valid transmission file, or the fit's
            entry would not read back.
    """
    _refuse_problems(fit, force)
    p = Path(path)
    check_merge_target(p)
    check_param_body(TransmissionFile, {"joints": {fit.joint: _entry(fit)}}, path=p)


def check_merge_target(path: str | os.PathLike[str]) -> None:
    """Refuse, before any work, an existing file a joint cannot be merged into.

    The file is never replaced whole: one that does not read as a transmission file is
    refused, as a file to fix when it has the schema line in its first 4 KiB, else as a
    file of the user's that is no transmission file at all.

    Args:
        path: The ``transmission.yaml`` to be written or updated.

    Raises:
        ParameterError: ``path`` exists and is not a valid transmission file.
    """
    p = Path(path)
    if not p.is_file():
        return
    try:
        _read_existing(p)
    except ParameterError as err:
        with open(p, "rb") as fh:
            if f"schema: {TRANSMISSION_SCHEMA}".encode() in fh.read(4096):
                raise
        raise ParameterError(
            f"output {p} is not a transmission file ({err.__cause__}); not merging into it "
            "— choose another name",
            key="output",
        ) from err.__cause__


def _entry(fit: TransmissionFit) -> JointTransmission:
    try:
        return fit.to_joint()
    except ParameterError as err:
        raise ParameterError(
            f"joint '{fit.joint}' not written: {err}", key=f"joints.{fit.joint}.{err.key}"
        ) from err


def _read_existing(p: Path) -> TransmissionFile:
    try:
        return read_transmission_file(p)
    except ParameterError as err:
        raise ParameterError(
            f"{err}; not merging into it — fix it or write to another file"
        ) from err


def _body(content: TransmissionFile) -> dict[str, Any]:
    return {"joints": content.joints, "provenance": content.provenance}


def write_transmission_file(
    path: str | os.PathLike[str],
    fit: TransmissionFit,
    *,
    provenance: dict[str, Any] | None = None,
    force: bool = False,
) -> Path:
    """Add or replace ``fit``'s joint in ``path`` (schema ``toeid/transmission/1``).

    The file is read, merged, validated in memory and replaced atomically, all under an
    exclusive lock on the file (links followed), so concurrent writers of other joints
    are not lost; a failure leaves the old file (or no file) in place. Inside a
    :func:`toeid.io.staged_outputs` block the lock is held until the block's outputs
    are renamed in.

    Args:
        path: Destination; created if missing, other joints kept if present.
        fit: The joint's fit.
        provenance: Input files, options and version for this joint.
        force: Write even a fit with ``problems`` (see :func:`merge_transmission`).

    Returns:
        The destination path.

    Raises:
        IdentificationError: See :func:`merge_transmission`.
        ParameterError: See :func:`merge_transmission`.
        OutputError: The lock could not be taken within :data:`LOCK_TIMEOUT` seconds, or
            the file cannot be written.
    """
    p = Path(path)
    _refuse_problems(fit, force)
    with staged_outputs() as staged:
        # held until the rename: a joint merged by another run meanwhile would be lost
        staged.hold(exclusive_lock(p, timeout=LOCK_TIMEOUT))
        content = merge_transmission(p, fit, provenance=provenance, force=force)
        return write_param_file(p, TransmissionFile, _body(content), schema=TRANSMISSION_SCHEMA)
