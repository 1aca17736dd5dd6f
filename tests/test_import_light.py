"""What ``toeid video``'s process loads, builds, runs on how many threads, and how it ends.

Each check runs in a fresh interpreter and reads ``sys.modules``: importing a package
loads nothing heavy until a name is used, and the command's own modules leave out what
it does not run (the clip generator, the markerless follower, the figure, SciPy).
"""

from __future__ import annotations

import importlib
import importlib.metadata
import os
import subprocess
import sys

import pytest

import toeid
import toeid.params
import toeid.vibration
import toeid.video

#: Neither the video command nor the packages' import needs these.
NEVER = ("scipy", "matplotlib", "pandas")


def _loaded(code: str, names: tuple[str, ...]) -> list[str]:
    """Which of ``names`` are in ``sys.modules`` after ``code`` runs in a new interpreter."""
    probe = f"{code}\nimport sys\nprint(','.join(m for m in {names!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return [m for m in out.stdout.strip().split(",") if m]


def test_importing_the_video_and_vibration_packages_loads_no_numpy_or_video_library():
    names = ("numpy", "cv2", "av", *NEVER)
    assert _loaded("import toeid.video, toeid.vibration", names) == []


def test_the_video_command_imports_neither_scipy_nor_what_it_does_not_run():
    code = "import toeid_cli.main, toeid.video.run, toeid.video.track"
    unused = ("toeid.video.synth", "toeid.video.markerless", "toeid.vibration.plot")
    # a track file's reader and the transmission file: a clip's run reads neither
    unused += ("toeid.vibration.trackcsv", "toeid.params.transmission")
    assert _loaded(code, (*NEVER, *unused)) == []


@pytest.mark.parametrize(
    "package", [toeid.video, toeid.vibration, toeid.params], ids=lambda p: p.__name__
)
def test_every_lazily_exported_name_is_its_modules_own_object(package):
    for name in package.__all__:
        home = importlib.import_module(f"{package.__name__}.{package._HOME[name]}")
        assert getattr(package, name) is getattr(home, name), name
    assert set(package.__all__) <= set(dir(package))
    assert set(package._HOME) == set(package.__all__)  # no name loadable but unlisted
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        _ = package.nothing


@pytest.mark.parametrize(
    "args", [["video", "--help"], ["video"], ["vidoe"], ["--help"]], ids="|".join
)
def test_the_console_script_answers_as_the_whole_app_does(args):
    """Given its sub-command first, it builds that one alone; the words are the app's."""
    outs = []
    for call in ("main()", "app()"):
        code = f"import sys\nfrom toeid_cli.main import app, main\nsys.argv = ['toeid', *{args!r}]\n{call}"
        run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        outs.append((run.returncode, run.stdout, run.stderr))
    assert outs[0] == outs[1]
    assert outs[0][1] or outs[0][2]


def _video_command(tmp_path, prelude: str, **kwargs) -> subprocess.CompletedProcess[str]:
    """``toeid video`` on a file that is no video, in a new interpreter, after ``prelude``."""
    clip = tmp_path / "clip.mp4"
    clip.write_bytes(b"no video")
    code = (
        f"{prelude}\nimport sys\nfrom toeid_cli.main import main\n"
        f"sys.argv = ['toeid', 'video', {str(clip)!r}, '--inertia', '1e-4', '-o', "
        f"{str(tmp_path / 'toe.yaml')!r}]\nmain()\n"
    )
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, **kwargs)


def test_the_video_command_tracks_with_the_collector_off_in_its_own_process_alone(tmp_path):
    """Its work leaves no cycles (test_video_run.py), so nothing is lost; a caller keeps its own."""
    spy = (
        "import gc, os, sys\n"
        "import toeid.video.track\n"
        "def track_video(*args, **kwargs):\n"
        "    print(gc.isenabled(), file=sys.__stdout__, flush=True)\n"
        "    os._exit(0)\n"
        "toeid.video.track.track_video = track_video"
    )
    out = _video_command(tmp_path, spy, check=True)
    assert out.stdout.split() == ["False"]
    clip = tmp_path / "clip.mp4"
    code = (
        f"{spy}\nfrom typer.testing import CliRunner\nfrom toeid_cli.main import app\n"
        f"CliRunner().invoke(app, ['video', {str(clip)!r}, '--inertia', '1e-4', '-o', "
        f"{str(tmp_path / 'toe.yaml')!r}])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True"]


def test_the_video_command_parses_its_options_without_pydantic(tmp_path):
    """Typer 0.29 coerces each option through a pydantic TypeAdapter: ~0.1 s a start."""
    prelude = "import atexit, sys\natexit.register(lambda: print('pydantic' in sys.modules))"
    out = _video_command(tmp_path, prelude)
    assert out.returncode == 2, out.stderr  # parsed, then refused: the file is no video
    assert out.stdout.split() == ["False"]


_OTHER_BLAS_THREADS = ("GOTO_NUM_THREADS", "OMP_NUM_THREADS")


@pytest.mark.parametrize("chosen, used", [(None, "1"), ("2", "2")], ids=["default", "the user's"])
def test_the_video_command_loads_openblas_and_opencv_with_one_thread_unless_told(
    tmp_path, chosen, used
):
    names = ("OPENBLAS_NUM_THREADS", "OPENCV_FOR_THREADS_NUM")
    prelude = (
        "import atexit, os, sys\n"
        f"atexit.register(lambda: print(*(os.environ.get(n) for n in {names!r}), "
        "'numpy' in sys.modules))"
    )
    # OpenBLAS also reads these two: a user's (or a CI machine's) setting is left alone
    env = {k: v for k, v in os.environ.items() if k not in (*names, *_OTHER_BLAS_THREADS)}
    if chosen is not None:
        env.update(dict.fromkeys(names, chosen))
    out = _video_command(tmp_path, prelude, env=env)
    assert out.returncode == 2, out.stderr  # refused once numpy has loaded
    assert out.stdout.split() == [used, used, "True"]


def test_the_package_version_is_the_installed_one_and_needs_no_metadata_lookup():
    assert toeid.__version__ == importlib.metadata.version("toeid")
    assert _loaded("import toeid_cli.main", ("importlib.metadata",)) == []


def test_an_openmp_thread_count_of_the_users_is_left_to_openblas(tmp_path):
    names = ("OPENBLAS_NUM_THREADS", "OPENCV_FOR_THREADS_NUM")
    prelude = (
        "import atexit, os\n"
        f"atexit.register(lambda: print(*(os.environ.get(n, '-') for n in {names!r})))"
    )
    env = {k: v for k, v in os.environ.items() if k not in (*names, *_OTHER_BLAS_THREADS)}
    env["OMP_NUM_THREADS"] = "3"
    out = _video_command(tmp_path, prelude, env=env)
    assert out.stdout.split() == ["-", "1"]


def test_run_inside_a_program_the_video_command_freezes_nothing_and_sets_no_threads(tmp_path):
    import gc

    from typer.testing import CliRunner

    from toeid_cli.main import app

    clip = tmp_path / "clip.mp4"
    clip.write_bytes(b"no video")
    before = gc.get_freeze_count()
    threads = os.environ.get("OPENBLAS_NUM_THREADS")
    run = CliRunner().invoke(app, ["video", str(clip), "--inertia", "1e-4", "-o", "t.yaml"])
    assert run.exit_code == 2
    assert gc.get_freeze_count() == before
    assert os.environ.get("OPENBLAS_NUM_THREADS") == threads


@pytest.mark.parametrize("other_thread", [False, True], ids=["alone", "with-a-thread"])
def test_a_finished_run_ends_after_its_exit_handlers_with_its_whole_output(tmp_path, other_thread):
    """At once, without Python's teardown; while another thread runs, by Python's own exit."""
    from conftest import DATA

    clip = DATA / "video" / "toe_vibration_240fps.mp4"
    prelude = (
        "import atexit, os, sys, threading\n"
        "atexit.register(lambda: print('exit handler'))\n"
        "end = os._exit\n"
        "def at_once(code):\n"
        "    sys.__stdout__.write(f'at once {code}\\n'); sys.__stdout__.flush(); end(code)\n"
        "os._exit = at_once\n"
    )
    if other_thread:
        # a thread that outlives the command: it prints once the main thread is done
        prelude += (
            "waits = lambda: (threading.main_thread().join(), print('thread'))\n"
            "threading.Thread(target=waits).start()\n"
        )
    code = (
        f"{prelude}from toeid_cli.main import main\n"
        f"sys.argv = ['toeid', 'video', {str(clip)!r}, '--inertia', '1.906e-4', '-o', "
        f"{str(tmp_path / 'toe.yaml')!r}]\nmain()\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0].startswith("free decay:")
    wrote = lines.index(f"wrote {tmp_path / 'toe.yaml'}")
    if other_thread:
        assert "at once 0" not in lines and {"thread", "exit handler"} <= set(lines[wrote:])
    else:
        assert lines[wrote + 1 :] == ["exit handler", "at once 0"]
