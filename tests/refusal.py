"""One check for every bad-input CLI test: how toeid must refuse an input.

A refusal is: exit status 2, exactly one ``error:`` line on stderr that names what the
caller expects (the option, the file, the key), no traceback, no file created or changed
in the watched folders, and every input byte-for-byte unchanged.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Sequence
from pathlib import Path

from typer.testing import CliRunner, Result

from toeid_cli.main import app


def snapshot(folders: Iterable[Path]) -> dict[Path, str]:
    """SHA-256 of every file below ``folders`` (a missing folder contributes nothing)."""
    out: dict[Path, str] = {}
    for folder in folders:
        if folder.is_file():
            out[folder] = hashlib.sha256(folder.read_bytes()).hexdigest()
            continue
        if not folder.exists():
            continue
        for p in sorted(folder.rglob("*")):
            if p.is_file():
                out[p] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def assert_refused(
    args: Sequence[str],
    *,
    watch: Iterable[Path],
    names: Sequence[str] = (),
    input: str | None = None,
) -> Result:
    """Run ``toeid ARGS`` in-process and check that it refuses cleanly.

    Args:
        args: The command line after ``toeid``.
        watch: Folders (or files) that must be byte-for-byte unchanged afterwards: the
            inputs and the output location.
        names: Substrings the one ``error:`` line must contain (an option, a file name,
            a dotted key, the offending value).
        input: Standard input for the command.

    Returns:
        The runner's result, for further checks.
    """
    watch = list(watch)
    before = snapshot(watch)
    result = CliRunner().invoke(app, list(args), input=input, catch_exceptions=True)
    shown = f"toeid {' '.join(args)}\nstdout:\n{result.stdout}\nstderr:\n{result.stderr}"
    assert result.exception is None or isinstance(result.exception, SystemExit), (
        f"{shown}\nraised {result.exception!r}"
    )
    assert result.exit_code == 2, f"exit {result.exit_code}\n{shown}"
    errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, f"expected one error: line\n{shown}"
    assert "Traceback" not in result.stdout + result.stderr, shown
    for name in names:
        assert name in errors[0], f"{name!r} not named in {errors[0]!r}"
    assert snapshot(watch) == before, f"files changed or appeared\n{shown}"
    return result
