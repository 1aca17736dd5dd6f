"""Shared test setup: plotting backend, data folders, shipped robots, a walk, Hypothesis profiles."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

os.environ.setdefault("MPLBACKEND", "Agg")
# MuJoCo picks its OpenGL backend when first imported: headless EGL for offscreen rendering.
os.environ.setdefault("MUJOCO_GL", "egl")

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "data"
# Real logs recorded by others live beside the checkout, never inside it; TOEID_REAL_DATA
# points elsewhere (tests that need them skip when the folder is absent).
SHARED_REAL = Path(os.environ.get("TOEID_REAL_DATA", REPO.parent / "shared" / "data" / "real"))


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--long", action="store_true", help="also run tests marked long")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--long"):
        return
    skip = pytest.mark.skip(reason="long: run with --long")
    for item in items:
        if "long" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def robot():
    """The shipped robot with passive toes (read-only: every test shares it)."""
    from toeid.robot import load_robot

    return load_robot()


@pytest.fixture(scope="session")
def rigid():
    """The shipped robot with its toes locked into the feet (read-only, shared)."""
    from toeid.robot import load_robot

    return load_robot(rigid_feet=True)


@pytest.fixture(scope="session")
def walk(robot):
    """Two planned steps of the shipped gait on ``robot`` (read-only, shared)."""
    from walks import short_walk

    return short_walk(robot)


# Property tests: a fixed seed and a small budget by default (CI); HYPOTHESIS_PROFILE=long
# explores further.
settings.register_profile("ci", derandomize=True, max_examples=40, deadline=None)
settings.register_profile("long", max_examples=2000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def peak_allocation(call):
    """Run ``call()`` and return (its result or exception, the peak bytes it allocated).

    A refusal "at once" is checked by what it allocated (tracemalloc, which sees NumPy's
    buffers too): the same on any machine, where a time bound is not.
    """
    import tracemalloc

    tracemalloc.start()
    try:
        try:
            out = call()
        except Exception as err:
            out = err
        return out, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def dark_disks(points, radius=6.0, size=(240, 400)):
    """A grey (200) frame with a dark (40) anti-aliased disk at each (x, y) [px]."""
    import numpy as np

    from toeid.video.scene import disk_coverage

    h, w = size
    img = np.full(size, 200.0)
    for x, y in points:
        cov = disk_coverage(np.array([x]), np.array([y]), radius, 0, 0, w, h, 4)
        img = img * (1 - cov) + 40.0 * cov
    return np.rint(img).astype(np.uint8)


def grey_view(img):
    """The whole of a grey frame as a marker search looks at it."""
    from toeid.video.regions import Bounds
    from toeid.video.search import FrameView

    return FrameView(img, None, None, Bounds(0, 0, img.shape[1], img.shape[0]))
