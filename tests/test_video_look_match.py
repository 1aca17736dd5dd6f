"""A look's match in a small window is the match of the full window, or says it is not."""

from __future__ import annotations

import numpy as np
import pytest

from toeid.video.appearance import LOOK, Look


def _frame(x: float, y: float, radius: float = 9.0, seed: int = 0) -> np.ndarray:
    """A grey frame with a dark disk marker (anti-aliased edge) at (x, y) [px], with noise."""
    h, w = 160, 200
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    d = np.hypot(xs - x, ys - y)
    cover = np.clip(radius + 0.5 - d, 0.0, 1.0)
    img = 200.0 - 150.0 * cover + 2.0 * np.random.default_rng(seed).normal(size=(h, w))
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


@pytest.mark.parametrize(("dx", "dy"), [(0.0, 0.0), (0.37, -0.81), (1.6, 1.2)])
def test_small_window_finds_the_full_windows_match_near_the_marker(dx, dy):
    look = Look.take(_frame(100.0, 80.0), 100.0, 80.0, 9.0)
    assert look is not None
    gray = _frame(100.0 + dx, 80.0 + dy, seed=1)
    bounds = (0, 0, gray.shape[1], gray.shape[0])
    span = LOOK.pad + LOOK.near * look.half
    full = look.match(gray, 100.0, 80.0, span, bounds)
    quick = look.match(gray, 100.0, 80.0, LOOK.quick, bounds)
    assert full is not None and quick is not None
    assert quick.inside and full.inside
    assert quick.score >= LOOK.renew
    # The same peak: position and score agree to rounding of the correlation.
    assert quick.x == pytest.approx(full.x, abs=1e-3)
    assert quick.y == pytest.approx(full.y, abs=1e-3)
    assert quick.score == pytest.approx(full.score, abs=1e-5)
    assert full.x == pytest.approx(100.0 + dx, abs=0.1)
    assert full.y == pytest.approx(80.0 + dy, abs=0.1)


def test_small_window_says_so_when_the_marker_lies_beyond_it():
    look = Look.take(_frame(100.0, 80.0), 100.0, 80.0, 9.0)
    assert look is not None
    gray = _frame(106.0, 80.0, seed=2)  # 6 px off: outside the small window's ±3 px
    bounds = (0, 0, gray.shape[1], gray.shape[0])
    quick = look.match(gray, 100.0, 80.0, LOOK.quick, bounds)
    full = look.match(gray, 100.0, 80.0, LOOK.pad + LOOK.near * look.half, bounds)
    assert quick is not None and full is not None
    assert not quick.inside  # its best lies on its edge, toward the marker
    assert full.inside and full.x == pytest.approx(106.0, abs=0.1)
