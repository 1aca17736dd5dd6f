"""``toeid simulate --video``: the free run filmed, or one line saying there is no OpenGL.

Which branch this machine takes is found out independently: a child interpreter opens
MuJoCo's offscreen renderer under each backend the film would try. The other branch is
forced with ``MUJOCO_GL=disable``, MuJoCo's own switch for no rendering.
"""

from __future__ import annotations

import os
import subprocess
import sys

import av
import numpy as np
import pytest
import yaml
from test_sweep_design import write_design
from typer.testing import CliRunner

from toeid.simulate import FilmSettings
from toeid_cli.main import app

_PROBE = (
    "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); "
    "mujoco.Renderer(m, 32, 32).render()"
)


def _renders(backend):
    env = {**os.environ, "MUJOCO_GL": backend}  # as the film's child gets it
    probe = subprocess.run(
        [sys.executable, "-c", _PROBE], env=env, capture_output=True, check=False
    )
    return probe.returncode == 0


MACHINE_RENDERS = any(_renders(b) for b in FilmSettings().backends)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("film")
    write_design(folder, {"stiffness": "0.7"})
    return folder


def _simulate(folder, out, video, monkeypatch, backend):
    if backend is None:
        monkeypatch.delenv("MUJOCO_GL", raising=False)
    else:
        monkeypatch.setenv("MUJOCO_GL", backend)
    args = [
        "simulate",
        "--toe",
        str(folder / "toe.yaml"),
        "--transmission",
        str(folder / "transmission.yaml"),
        "--gait",
        str(folder / "gait.yaml"),
        "--no-plots",
        "-o",
        str(out),
        "--video",
        str(video),
    ]
    return CliRunner().invoke(app, args, catch_exceptions=False)


def _assert_no_film_and_the_rest_written(result, out, video):
    assert result.exit_code == 0, result.stderr
    said = [line for line in result.stderr.splitlines() if "OpenGL" in line]
    assert len(said) == 1 and said[0].startswith("warning: no OpenGL backend"), result.stderr
    assert video.name in said[0]
    assert not video.exists()
    assert {p.name for p in out.iterdir()} >= {"summary.yaml", "timeseries_free.csv"}
    assert not list(video.parent.glob(f".{video.name}*"))  # no temporary left


def test_the_film_shows_the_free_run_or_says_in_one_line_there_is_no_opengl(
    folder, tmp_path, monkeypatch
):
    out, video = tmp_path / "out", tmp_path / "walk.mp4"
    result = _simulate(folder, out, video, monkeypatch, None)
    if not MACHINE_RENDERS:
        _assert_no_film_and_the_rest_written(result, out, video)
        return
    assert result.exit_code == 0, result.stderr
    assert f"film to {video}" in result.stdout
    summary = yaml.safe_load((out / "summary.yaml").read_text(encoding="utf-8"))
    s = FilmSettings()
    duration = summary["free"]["duration_s"]
    with av.open(str(video)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        assert (stream.width, stream.height) == (s.width, s.height)
        assert stream.average_rate == s.fps
        frames = [f.to_ndarray(format="gray") for f in container.decode(stream)]
    # one frame per 1/fps of the run, the first at its first step
    assert len(frames) == int(np.floor(duration * s.fps + 1e-6)) + 1
    # a lit robot on a lit floor, and a robot that moves between frames a step apart
    assert all(f.std() > 10 for f in frames[:: s.fps])
    assert np.abs(frames[s.fps].astype(float) - frames[2 * s.fps]).mean() > 0.5


def test_with_no_opengl_backend_one_line_says_so_and_everything_else_is_written(
    folder, tmp_path, monkeypatch
):
    out, video = tmp_path / "out", tmp_path / "walk.mp4"
    result = _simulate(folder, out, video, monkeypatch, "disable")
    _assert_no_film_and_the_rest_written(result, out, video)
