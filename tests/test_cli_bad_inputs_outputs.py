"""A catalogue of outputs that are not all-or-nothing, and of paths that are not files.

Refusals are checked as tests/refusal.py says: exit 2, one ``error:`` line naming the
option and what the path is, no traceback, nothing created or changed. Then the outputs
that must work: a symbolic link is written through (the file it names is updated, the
link kept, the lock is that file's), several outputs appear together or not at all (a
full file system, a late Ctrl-C), and a Ctrl-C after the outputs were committed ends
with exit 0.

A full file system is a 64 KiB tmpfs mounted for the test when the test may mount one
(root); otherwise the writer is made to fail with ENOSPC at the output that would not
fit (:func:`_no_space_at`), which is also how the cases that need the failure at one
exact output (the second of two) are made everywhere.
"""

from __future__ import annotations

import errno
import math
import os
import signal
import stat
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from export_files import write_toe, write_transmission
from refusal import assert_refused, snapshot
from typer.testing import CliRunner

import toeid.io.staged as staged
from toeid.bench import make_bench_trial
from toeid.params import read_toe_file, read_transmission_file
from toeid.vibration import free_decay_signal
from toeid_cli.main import app

J = "1.906e-4"
LONG = "n" * 300  # over the 255 bytes a name may have on common file systems
DESIGN = "schema: toeid/sweep/1\naxes:\n  stiffness: 0.5,1\n"
PNG = b"\x89PNG\r\n\x1a\n"  # how every PNG file starts

#: Each command with its inputs in ``{d}`` and its output as ``{o}``.
COMMANDS: dict[str, tuple[str, ...]] = {
    "export": ("export", "--transmission", "{d}/tr.yaml", "--toe", "{d}/toe.yaml", "-o", "{o}"),
    "bench-fit": (
        "bench-fit",
        "{d}/log.csv",
        "--ki",
        "5.9",
        "--joint",
        "knee",
        "--no-sensitivity",
        "-o",
        "{o}",
    ),
    "video": ("video", "--from-track", "{d}/track.csv", "--inertia", J, "-o", "{o}"),
    "gait": ("gait", "--no-plots", "-o", "{o}"),
    "predict": (
        "predict",
        "--toe",
        "{d}/toe.yaml",
        "--transmission",
        "{d}/tr.yaml",
        "--no-plots",
        "-o",
        "{o}",
    ),
    "sweep": ("sweep", "{d}/design.yaml", "--workers", "1", "--no-plots", "-o", "{o}"),
    "optimize": (
        "optimize",
        "{d}/design.yaml",
        "--workers",
        "1",
        "--method",
        "nelder-mead",
        "--maxiter",
        "1",
        "-o",
        "{o}",
    ),
}
FILE_OUTPUTS = ("export", "bench-fit", "video")
#: The ending of each file output's name (an export's names its format).
ENDING = {"export": ".xml", "bench-fit": ".yaml", "video": ".yaml"}


def _log() -> str:
    t = np.arange(2500, dtype=np.float64) * 2e-3
    s = make_bench_trial(t, inertia=0.787, viscous=5.375, coulomb=2.852, noise=0.05)
    rows = [f"{a:.6f},{b:.8f},{c:.6f}" for a, b, c in zip(s.t, s.angle, s.current, strict=True)]
    return "\n".join(["time,angle,current", *rows]) + "\n"


def _track() -> str:
    t, theta = free_decay_signal(120, noise=math.radians(0.05), rng=21)
    rows = [f"{a:.6f},{math.degrees(b):.5f}" for a, b in zip(t, theta, strict=True)]
    return "\n".join(["t,θ (deg)", *rows]) + "\n"


@pytest.fixture
def inputs(tmp_path: Path) -> Path:
    """Valid inputs of every command in ``tmp_path/in``."""
    d = tmp_path / "in"
    d.mkdir()
    (d / "log.csv").write_text(_log(), encoding="utf-8")
    (d / "track.csv").write_text(_track(), encoding="utf-8")
    (d / "design.yaml").write_text(DESIGN, encoding="utf-8")
    write_toe(d)
    write_transmission(d)
    return d


def _args(command: str, d: Path, out: Path | str, *extra: str) -> list[str]:
    return [a.replace("{d}", str(d)).replace("{o}", str(out)) for a in COMMANDS[command]] + [*extra]


def _run(args: list[str]) -> tuple[int, str, str]:
    result = CliRunner().invoke(app, args, catch_exceptions=False)
    return result.exit_code, result.stdout, result.stderr


def _special(kind: str, folder: Path) -> Path:
    """A path in ``folder`` that exists as ``kind``: fifo, chardev, folder."""
    path = folder / kind
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()
        (path / "keep").write_text("x")
    else:
        try:
            os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # a /dev/null of our own
        except PermissionError:
            return Path("/dev/null")  # not root: it cannot be replaced, so it is safe to try
    return path


# -- refusals: outputs -----------------------------------------------------------------

WHAT = {"fifo": "named pipe (FIFO)", "chardev": "character device", "folder": "is a folder"}


@pytest.mark.parametrize("kind", ["fifo", "chardev", "folder"])
@pytest.mark.parametrize("command", FILE_OUTPUTS)
def test_an_output_that_is_no_regular_file_is_refused(
    inputs: Path, tmp_path: Path, command: str, kind: str
) -> None:
    out = _special(kind, tmp_path)
    before = os.lstat(out)
    assert_refused(_args(command, inputs, out), watch=[tmp_path], names=("-o", WHAT[kind]))
    after = os.lstat(out)
    assert (stat.S_IFMT(after.st_mode), after.st_ino) == (
        stat.S_IFMT(before.st_mode),
        before.st_ino,
    )


@pytest.mark.parametrize("command", FILE_OUTPUTS)
def test_an_empty_output_name_is_refused_as_the_current_folder(
    inputs: Path, tmp_path: Path, command: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert_refused(_args(command, inputs, ""), watch=[tmp_path], names=("-o", "current folder"))


@pytest.mark.parametrize("command", FILE_OUTPUTS)
def test_an_output_name_ending_in_a_slash_is_refused_as_a_folder(
    inputs: Path, tmp_path: Path, command: str
) -> None:
    """As a path it would lose the slash, and the file would take the folder's name."""
    out = f"{tmp_path / 'newdir'}/"
    names = ("-o", "newdir/' ends in '/'", "names a folder, not a file")
    assert_refused(_args(command, inputs, out), watch=[tmp_path], names=names)


def test_export_refuses_to_replace_a_file_toeid_did_not_write(inputs: Path, tmp_path: Path) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_text("my own notes\n", encoding="utf-8")
    names = ("-o", "notes.txt", "toeid did not write", "--force")
    assert_refused(_args("export", inputs, notes), watch=[tmp_path], names=names)


def test_export_force_replaces_a_file_toeid_did_not_write(inputs: Path, tmp_path: Path) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_text("my own notes\n", encoding="utf-8")
    code, _, err = _run(_args("export", inputs, notes, "--force"))
    assert code == 0, err
    assert "Written by toeid" in notes.read_text(encoding="utf-8")
    code, _, err = _run(_args("export", inputs, notes))  # now it is toeid's: replaced freely
    assert code == 0, err


# -- refusals: names over the file system's limit -----------------------------------------

TOO_LONG_OUTPUTS = list(COMMANDS)
TOO_LONG_INPUTS = [
    ("export", "{d}/tr.yaml"),
    ("bench-fit", "{d}/log.csv"),
    ("video", "{d}/track.csv"),
    ("predict", "{d}/toe.yaml"),
    ("sweep", "{d}/design.yaml"),
    ("optimize", "{d}/design.yaml"),
]


@pytest.mark.parametrize("command", TOO_LONG_OUTPUTS)
def test_an_output_name_over_the_limit_is_one_line(
    inputs: Path, tmp_path: Path, command: str
) -> None:
    out = tmp_path / (LONG + ENDING.get(command, ""))
    assert_refused(_args(command, inputs, out), watch=[tmp_path], names=("-o", "too long"))


@pytest.mark.parametrize(("command", "given"), TOO_LONG_INPUTS)
def test_an_input_name_over_the_limit_is_one_line(
    inputs: Path, tmp_path: Path, command: str, given: str
) -> None:
    args = _args(command, inputs, tmp_path / "out")
    args = [f"{inputs}/{LONG}.yaml" if a == given.replace("{d}", str(inputs)) else a for a in args]
    assert_refused(args, watch=[tmp_path], names=("too long", "shorter name"))


def test_gait_input_name_over_the_limit_is_one_line(tmp_path: Path) -> None:
    args = ["gait", "--gait", str(tmp_path / f"{LONG}.yaml"), "-o", str(tmp_path / "g")]
    assert_refused(args, watch=[tmp_path], names=("too long",))


# -- refusals: inputs that exist but are no files ---------------------------------------

INPUT_KINDS = {
    "folder": "is a folder",
    "fifo": "named pipe (FIFO)",
    "dev-zero": "character device",
    "dev-null": "character device",
}
INPUTS = [
    ("export", "--transmission"),
    ("export", "--toe"),
    ("bench-fit", "LOG"),
    ("video", "--from-track"),
    ("video", "VIDEO"),
    ("gait", "--gait"),
    ("gait", "--toe"),
    ("gait", "--robot"),
    ("predict", "--toe"),
    ("predict", "--transmission"),
]
DESIGN_INPUTS = ["sweep", "optimize"]


def _input(kind: str, folder: Path) -> Path:
    if kind == "dev-zero":
        return Path("/dev/zero")
    if kind == "dev-null":
        return Path("/dev/null")
    return _special(kind, folder)


def _with_input(command: str, option: str, d: Path, path: Path, out: Path) -> list[str]:
    args = _args(command, d, out)
    if option == "LOG":
        args[1] = str(path)
    elif option == "VIDEO":
        args = ["video", str(path), "--inertia", J, "-o", str(out)]
    elif option in args:
        args[args.index(option) + 1] = str(path)
    else:
        args += [option, str(path)]
    return args


@pytest.mark.parametrize("kind", INPUT_KINDS)
@pytest.mark.parametrize(("command", "option"), INPUTS)
def test_an_input_that_is_no_file_is_called_what_it_is(
    inputs: Path, tmp_path: Path, command: str, option: str, kind: str
) -> None:
    path = _input(kind, tmp_path)
    args = _with_input(command, option, inputs, path, tmp_path / "out")
    assert_refused(args, watch=[tmp_path], names=(str(path), INPUT_KINDS[kind]))


@pytest.mark.parametrize("kind", INPUT_KINDS)
@pytest.mark.parametrize("command", DESIGN_INPUTS)
def test_a_design_that_is_no_file_is_called_what_it_is(
    inputs: Path, tmp_path: Path, command: str, kind: str
) -> None:
    path = _input(kind, tmp_path)
    args = _args(command, inputs, tmp_path / "out")
    args[1] = str(path)
    assert_refused(args, watch=[tmp_path], names=(str(path), INPUT_KINDS[kind]))


# -- symbolic links: written through, one lock per file ----------------------------------


def _holds(command: str, real: Path) -> bool:
    if command == "export":
        return "Written by toeid" in real.read_text(encoding="utf-8")
    if command == "bench-fit":
        return "knee" in read_transmission_file(real).joints
    return read_toe_file(real).toe_joint.stiffness > 0


@pytest.mark.parametrize("command", FILE_OUTPUTS)
def test_an_output_link_updates_the_file_it_names_and_stays_a_link(
    inputs: Path, tmp_path: Path, command: str
) -> None:
    real = tmp_path / f"real{ENDING[command]}"
    if command == "bench-fit":
        write_transmission(
            tmp_path,
            {
                "ankle_pitch": {
                    "torque_constant": 4.4,
                    "inertia": 0.5,
                    "viscous": 3.9,
                    "coulomb": 2.1,
                }
            },
            name="real.yaml",
        )
    link = tmp_path / f"link{ENDING[command]}"
    link.symlink_to(real.name)
    code, _, err = _run(_args(command, inputs, link))
    assert code == 0, err
    assert link.is_symlink() and os.readlink(link) == real.name
    assert _holds(command, real)
    if command == "bench-fit":
        assert sorted(read_transmission_file(real).joints) == ["ankle_pitch", "knee"]
    # nothing else appeared beside them: no temporary, no lock file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", link.name, real.name]


def test_concurrent_merges_through_a_link_and_the_real_name_keep_both_joints(
    inputs: Path, tmp_path: Path
) -> None:
    real, link = tmp_path / "tr.yaml", tmp_path / "link.yaml"
    link.symlink_to(real.name)
    script = "from toeid_cli.main import main; main()"
    runs = [("knee", real, "5.9"), ("ankle_pitch", link, "4.4")]
    procs = [
        subprocess.Popen(
            [
                *(sys.executable, "-c", script, "bench-fit", str(inputs / "log.csv")),
                *("--ki", ki, "--joint", joint, "--no-sensitivity", "-o", str(out)),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for joint, out, ki in runs
    ]
    results = [p.communicate() for p in procs]
    assert [p.returncode for p in procs] == [0, 0], results
    assert sorted(read_transmission_file(real).joints) == ["ankle_pitch", "knee"]
    assert link.is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "link.yaml", "tr.yaml"]


# -- several outputs: all or nothing ----------------------------------------------------


@pytest.fixture
def full(tmp_path: Path) -> Iterator[Path | None]:
    """A folder on a 64 KiB tmpfs, or None where this test may not mount one."""
    mount = tmp_path / "full"
    mount.mkdir()
    try:
        done = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
            capture_output=True,
            check=False,
        )
    except OSError:  # no mount command here
        done = None
    if done is None or done.returncode != 0:
        yield None
        return
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=True)


def _fill(folder: Path, leave: int) -> None:
    """Fill ``folder``'s file system up to ``leave`` bytes."""
    free = os.statvfs(folder).f_bavail * os.statvfs(folder).f_frsize
    (folder / "filler").write_bytes(b"\0" * max(0, free - leave))


def _no_space_at(monkeypatch: pytest.MonkeyPatch, n: int) -> None:
    """The ``n``-th output a run stages fails as on a full disk (removed, not staged)."""
    add = staged.StagedOutputs.add
    count = [0]

    def failing(self: staged.StagedOutputs, dest: Path, tmp: Path, **kw: object) -> None:
        count[0] += 1
        if count[0] == n:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        add(self, dest, tmp, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(staged.StagedOutputs, "add", failing)


@dataclass(frozen=True)
class Full:
    """A run on a full disk: its command, extra outputs, old files, and the space left."""

    id: str
    command: str
    out: str
    extra: tuple[str, ...] = ()
    old: tuple[str, ...] = ()
    leave: int = 0
    nth: int = 1  # without a tmpfs: the staged output that fails (0: none stands in)


FULL = [
    # toe.yaml (11 kB) fits, the figure (~200 kB) does not: before, toe.yaml was new
    Full(
        "video-plot",
        "video",
        "toe.yaml",
        ("--plot", "{f}/fit.png"),
        ("toe.yaml", "fit.png"),
        leave=48 * 1024,
        nth=2,
    ),
    Full("bench-fit-plot", "bench-fit", "t.yaml", ("--plot", "{f}/p"), ("t.yaml",), leave=8192),
    Full("gait", "gait", "g"),
    Full("optimize", "optimize", "o"),
    Full("sweep", "sweep", "s", nth=0),  # the checkpoint folder's first file fails
]


@pytest.mark.parametrize("case", FULL, ids=[c.id for c in FULL])
def test_a_full_disk_is_one_line_and_leaves_everything_as_it_was(
    inputs: Path,
    tmp_path: Path,
    full: Path | None,
    monkeypatch: pytest.MonkeyPatch,
    case: Full,
) -> None:
    folder = full if full is not None else tmp_path / "full"
    for name in case.old:
        if case.command == "bench-fit":
            write_transmission(folder, name=name)
        elif name.endswith(".png"):  # toeid replaces only a PNG with its figure
            (folder / name).write_bytes(PNG + b"old " + name.encode())
        else:  # and only a toe.yaml with its toe.yaml
            write_toe(folder, name=name)
    extra = [a.replace("{f}", str(folder)) for a in case.extra]
    args = _args(case.command, inputs, folder / case.out, *extra)
    if full is not None:
        _fill(folder, case.leave)
    elif case.nth:
        _no_space_at(monkeypatch, case.nth)
    else:
        pytest.skip("a full checkpoint folder needs a tmpfs; this test may not mount one")
    assert_refused(args, watch=[folder, inputs], names=("no space left",))
    assert not (folder / f"{case.out}.partial").exists()  # sweep: no empty checkpoint folder


def _old_outputs(folder: Path) -> dict[str, Path]:
    outs = {"toe": folder / "toe.yaml", "plot": folder / "fit.png", "t": folder / "t.yaml"}
    write_toe(folder)
    outs["plot"].write_bytes(PNG + b"old png")
    write_transmission(folder, name="t.yaml")
    return outs


TWO_OUTPUTS = {
    "video": ("video", "-o", "toe.yaml", "--plot", "fit.png"),
    "bench-fit": ("bench-fit", "-o", "t.yaml", "--plot", "p"),
}


def _two(command: str, d: Path, folder: Path) -> list[str]:
    _, _, out, flag, second = TWO_OUTPUTS[command]
    return _args(command, d, folder / out, flag, str(folder / second))


@pytest.mark.parametrize("command", TWO_OUTPUTS)
def test_when_the_second_output_fails_the_first_is_not_written(
    inputs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, command: str
) -> None:
    folder = tmp_path / "out"
    folder.mkdir()
    _old_outputs(folder)
    _no_space_at(monkeypatch, 2)
    assert_refused(_two(command, inputs, folder), watch=[folder], names=("no space left",))


def _interrupt_at_write(monkeypatch: pytest.MonkeyPatch, n: int) -> None:
    """Ctrl-C while the ``n``-th output a run stages is being written."""
    add = staged.StagedOutputs.add
    count = [0]

    def interrupted(self: staged.StagedOutputs, dest: Path, tmp: Path, **kw: object) -> None:
        count[0] += 1
        if count[0] == n:
            raise KeyboardInterrupt
        add(self, dest, tmp, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(staged.StagedOutputs, "add", interrupted)


@pytest.mark.parametrize("command", TWO_OUTPUTS)
def test_a_late_ctrl_c_before_the_commit_leaves_the_old_outputs(
    inputs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, command: str
) -> None:
    folder = tmp_path / "out"
    folder.mkdir()
    _old_outputs(folder)
    before = snapshot([folder])
    _interrupt_at_write(monkeypatch, 2)
    code, _, err = _run(_two(command, inputs, folder))
    assert code == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert snapshot([folder]) == before


def _interrupt_in_commit(monkeypatch: pytest.MonkeyPatch) -> None:
    """A real SIGINT to this process at the first rename of the commit."""
    sent: list[bool] = []
    for name in ("rename", "replace"):
        real = getattr(os, name)

        def signalled(src: str, dst: str, real: Callable[[str, str], None] = real) -> None:
            if not sent:
                sent.append(True)
                os.kill(os.getpid(), signal.SIGINT)
            real(src, dst)

        monkeypatch.setattr(os, name, signalled)


@pytest.mark.parametrize("command", TWO_OUTPUTS)
def test_a_ctrl_c_during_the_commit_finishes_it_with_exit_0(
    inputs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, command: str
) -> None:
    folder = tmp_path / "out"
    folder.mkdir()
    outs = _old_outputs(folder)
    _interrupt_in_commit(monkeypatch)
    code, _, err = _run(_two(command, inputs, folder))
    assert code == 0, err
    if command == "video":
        assert read_toe_file(outs["toe"]).toe_joint.stiffness > 0
        assert outs["plot"].read_bytes()[:4] == b"\x89PNG"
    else:
        assert (folder / "p" / "knee_current.png").is_file()
        assert read_transmission_file(outs["t"]).provenance["generator"] == "toeid bench-fit"
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]


def _interrupt_summary(monkeypatch: pytest.MonkeyPatch, command: str) -> None:
    """Ctrl-C while the command prints its summary, after its outputs were committed."""

    def interrupted(*args: object, **kwargs: object) -> str:
        raise KeyboardInterrupt

    if command == "export":
        from toeid.export.run import ExportResult

        monkeypatch.setattr(ExportResult, "summary", interrupted)
    else:
        module = "toeid_cli.video" if command == "video" else "toeid_cli.bench_fit"
        monkeypatch.setattr(f"{module}.with_flags", interrupted)


@pytest.mark.parametrize("command", FILE_OUTPUTS)
def test_a_ctrl_c_after_the_commit_ends_with_exit_0(
    inputs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, command: str
) -> None:
    out = tmp_path / f"out{ENDING[command]}"
    _interrupt_summary(monkeypatch, command)
    code, _, err = _run(_args(command, inputs, out))
    assert code == 0, err
    assert "outputs were written" in err
    assert _holds(command, out)


def test_a_real_ctrl_c_after_the_output_is_reported_ends_with_exit_0(
    inputs: Path, tmp_path: Path
) -> None:
    out = tmp_path / "m.xml"
    script = "from toeid_cli.main import main; main()"
    proc = subprocess.Popen(
        [sys.executable, "-c", script, *_args("export", inputs, out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith("wrote "):
            break
    proc.send_signal(signal.SIGINT)  # the run may have ended already: 0 all the same
    _, err = proc.communicate()
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    assert _holds("export", out)


def test_no_lock_file_is_left_by_a_merge_that_fails(
    inputs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _no_space_at(monkeypatch, 1)
    assert_refused(
        _args("bench-fit", inputs, tmp_path / "t.yaml"), watch=[tmp_path], names=("no space",)
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]
