"""Choosing the toe's marker pair: rigid over the whole track, both members moving with it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import dark_disks, grey_view

from toeid.video.centroid import locate
from toeid.video.follow import Follower
from toeid.video.markers import Blob, parse_marker
from toeid.video.pairing import MarkerSearchError, choose_markers
from toeid.video.rigid import rigid_fit

PIVOT = np.array([384.0, 396.0])
AUTO = parse_marker("auto")


def _angle(n: int = 120) -> np.ndarray:
    # A 30 fps free decay: about four frames a cycle, 0.2 rad down to 0.05 rad.
    t = np.arange(n) / 30.0
    return 0.2 * np.exp(-1.8 * t) * np.cos(45.7 * t)


def _follower(track: np.ndarray, radius: float = 12.0) -> Follower:
    x0, y0 = (float(v) for v in track[0])
    blob = Blob(x0, y0, radius, radius, 60.0, 0.9, "light")
    f = Follower(blob=blob, x=x0, y=y0, radius=radius)
    f.xs = [float(v) for v in track[:, 0]]
    f.ys = [float(v) for v in track[:, 1]]
    return f


def _on_link(distance: float, th: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    p = PIVOT + distance * np.stack([np.cos(th), -np.sin(th)], 1)
    return p + rng.normal(0.0, 0.05, p.shape)


def _jittery_static(xy: tuple[float, float], n: int, rng: np.random.Generator) -> np.ndarray:
    # A look-alike on a textured backdrop: it never moves, but its centroid is
    # nudged a few pixels when the link passes over it.
    return np.asarray(xy) + rng.normal(0.0, 1.6, (n, 2))


def test_a_static_look_alike_is_no_partner_of_the_moving_marker():
    # The case that gave a wrong answer: the tip marker lost, the hinge-side marker
    # paired with a still look-alike on the textured backdrop 360 px away.
    rng = np.random.default_rng(3)
    th = _angle()
    hinge_side = _on_link(256.0, th, rng)
    look_alike = _jittery_static((293.0, 509.0), th.size, rng)
    with pytest.raises(MarkerSearchError, match="constant distance"):
        choose_markers([_follower(hinge_side), _follower(look_alike)], 2, AUTO, (0, th.size - 1))


def test_the_true_pair_is_chosen_over_a_jittery_look_alike():
    rng = np.random.default_rng(4)
    th = _angle()
    a, b = _on_link(256.0, th, rng), _on_link(665.0, th, rng)
    s = _jittery_static((700.0, 400.0), th.size, rng)  # on the link's line, near the tip
    fa, fb, fs = _follower(a), _follower(b), _follower(s)
    chosen, table = choose_markers([fs, fb, fa], 2, AUTO, (0, th.size - 1))
    assert chosen == [fa, fb]
    assert [c.verdict for c in table].count("chosen") == 2


def test_a_frame_that_breaks_the_rigid_distance_is_lost_not_kept():
    # One frame in which a follower sat on grain 60 px off: the pair is right, but
    # that frame's location is no measurement of the link.
    rng = np.random.default_rng(5)
    th = _angle()
    a, b = _on_link(256.0, th, rng), _on_link(665.0, th, rng)
    b[40] += (45.0, -40.0)
    fa, fb = _follower(a), _follower(b)
    chosen, _ = choose_markers([fa, fb], 2, AUTO, (0, th.size - 1))
    assert chosen == [fa, fb]
    assert math.isnan(fb.xs[40]) and math.isnan(fa.xs[40])
    assert np.isfinite(np.asarray(fb.xs)).sum() == th.size - 1


def test_a_pair_that_keeps_its_distance_only_part_of_the_time_is_rejected():
    # Two markers on one link for the first third, then one follower wandered onto
    # another moving thing: not a link over the track.
    rng = np.random.default_rng(6)
    th = _angle()
    a, b = _on_link(256.0, th, rng), _on_link(665.0, th, rng)
    b[40:] = _on_link(500.0, 1.7 * th[40:] + 0.3, rng)
    with pytest.raises(MarkerSearchError):
        choose_markers([_follower(a), _follower(b)], 2, AUTO, (0, th.size - 1))


def test_rigid_fit_reports_each_members_own_residual():
    rng = np.random.default_rng(7)
    th = _angle()
    a = _on_link(256.0, th, rng)
    s = _jittery_static((130.0, 396.0), th.size, rng)  # on the link's line, behind the hinge
    fit = rigid_fit(s, a)
    assert fit is not None
    # The look-alike's own jitter is not the rotation the other one shows.
    assert fit.residual_a_px > 0.25 * fit.moved_a_px
    good = rigid_fit(a, _on_link(665.0, th, rng))
    assert good is not None
    assert good.residual_a_px < 0.2 and good.residual_b_px < 0.2
    assert good.inlier_share == 1.0


def _link_followers(th, n_on):
    """Two dark markers on a link about (40, 120), followed for ``n_on`` frames."""
    pivot = np.array([40.0, 120.0])
    ra, rb = 100.0, 300.0
    pts = [pivot + r * np.stack([np.cos(th), -np.sin(th)], 1) for r in (ra, rb)]
    fol = []
    for p in pts:
        blob = Blob(float(p[0, 0]), float(p[0, 1]), 6.0, 6.0, 160.0, 0.95, "dark")
        f = Follower(blob=blob, x=float(p[0, 0]), y=float(p[0, 1]), radius=6.0)
        fol.append(f)
    for k in range(n_on):
        img = dark_disks([pts[0][k], pts[1][k]])
        for f in fol:
            f.step(grey_view(img))
    return fol, pts


def test_a_location_off_the_link_is_replaced_by_the_marker_where_the_link_puts_it():
    from toeid.video.link import hold_to_link
    from toeid.video.rigid import link_of

    th = 0.15 * np.cos(np.arange(60) * 0.5)
    (fa, fb), pts = _link_followers(th, 40)
    link = link_of(fa, fb)
    assert link is not None
    assert math.hypot(link.pivot[0] - 40, link.pivot[1] - 120) < 1.0
    # Frame 40: the tip's follower took a look-alike 30 px off the marker.
    k = 40
    img = dark_disks([pts[0][k], pts[1][k], pts[1][k] + (0.0, -30.0)])
    fa.step(grey_view(img))
    fb.record(locate(img, *(pts[1][k] + (0.0, -30.0)), 6.0, sign=-1.0))
    assert abs(fb.ys[-1] - (pts[1][k][1] - 30.0)) < 0.5
    hold_to_link((fa, fb), link, grey_view(img))
    assert math.hypot(fb.xs[-1] - pts[1][k][0], fb.ys[-1] - pts[1][k][1]) < 0.3
    assert len(fb.xs) == k + 1


def test_a_frame_where_the_pair_does_not_fit_the_link_is_lost():
    from toeid.video.link import hold_to_link
    from toeid.video.rigid import link_of

    th = 0.15 * np.cos(np.arange(60) * 0.5)
    (fa, fb), pts = _link_followers(th, 40)
    link = link_of(fa, fb)
    assert link is not None
    k = 40
    wrong = pts[1][k] + (0.0, -30.0)
    img = dark_disks([pts[0][k] + (0.0, 25.0), wrong])  # the link itself is not in view
    fa.record(locate(img, *(pts[0][k] + (0.0, 25.0)), 6.0, sign=-1.0))
    fb.record(locate(img, *wrong, 6.0, sign=-1.0))
    hold_to_link((fa, fb), link, grey_view(img))
    # No angle from this frame: at least one of the two is lost.
    assert math.isnan(fa.xs[-1]) or math.isnan(fb.xs[-1])
    assert len(fa.xs) == len(fb.xs) == k + 1
