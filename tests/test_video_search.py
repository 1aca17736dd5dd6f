"""A window search is a function of its inputs; a follower's state changes only as it records."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
from conftest import dark_disks, grey_view

from toeid.video.follow import Follower
from toeid.video.markers import Blob
from toeid.video.regions import Bounds, Box, Claim, Partner
from toeid.video.search import find_in
from toeid.video.tuning import TUNING


def _followed(x=100.0, y=120.0, frames=6):
    """A follower that located a dark 6 px marker moving 2 px a frame to the right."""
    blob = Blob(x, y, 6.0, 6.0, 160.0, 0.95, "dark")
    f = Follower.of(blob, None)
    for k in range(frames):
        f.step(grey_view(dark_disks([(x + 2 * k, y)])))
    return f


def test_a_search_leaves_the_follower_as_it_was_and_answers_the_same_twice():
    f = _followed()
    before = copy.deepcopy(f)
    view = grey_view(dark_disks([(112.3, 120.4)]))
    box = Box.around(112.0, 120.0, 20.0)
    one = find_in(f, view, box, 112.0, 120.0, f.size, direct=True)
    two = find_in(f, view, box, 112.0, 120.0, f.size, direct=True)
    assert one is not None and one == two
    assert math.hypot(one.x - 112.3, one.y - 120.4) < 0.05
    state = [fl.name for fl in dataclasses.fields(Follower) if fl.name != "placer"]
    assert [getattr(f, n) for n in state] == [getattr(before, n) for n in state]
    assert f.placer.look is not None and before.placer.look is not None
    assert np.array_equal(f.placer.look.template, before.placer.look.template)


def test_a_claimed_place_and_a_partner_steer_the_search():
    f = _followed()
    # Two marker-like blobs in the window: the one nearer the prediction is taken...
    view = grey_view(dark_disks([(113.0, 120.0), (113.0, 150.0)]))
    box = Box.around(112.0, 135.0, 30.0)
    near = find_in(f, view, box, 112.0, 125.0, f.size, direct=False)
    assert near is not None and abs(near.y - 120.0) < 0.1
    # ... unless another follower holds it,
    held = find_in(
        f, view, box, 112.0, 125.0, f.size, direct=False, taken=[Claim(113.0, 120.0, 7.0)]
    )
    assert held is not None and abs(held.y - 150.0) < 0.1
    # ... or a partner on the link keeps its distance only to the other one.
    kept = find_in(
        f, view, box, 112.0, 125.0, f.size, direct=False, partners=(Partner(113.0, 250.0, 100.0),)
    )
    assert kept is not None and abs(kept.y - 150.0) < 0.1


def test_a_search_reads_the_tuning_it_is_given():
    f = _followed()
    view = grey_view(dark_disks([(113.0, 120.0)]))
    box = Box.around(112.0, 120.0, 20.0)
    assert find_in(f, view, box, 112.0, 120.0, f.size, direct=True) is not None
    # A mass band that excludes the marker's own mass finds nothing.
    none = dataclasses.replace(TUNING, mass_band=(3.0, 4.0), relaxed_mass_band=(3.0, 4.0))
    assert find_in(f, view, box, 112.0, 120.0, f.size, direct=True, t=none) is None


def test_a_marker_lost_twice_is_looked_for_as_when_still_and_a_reject_counts_the_miss():
    f = _followed()
    f.blur = 3.0  # a streak seen in the last frame
    f.record(None)
    assert f.missed == 1 and f.blur > 0
    f.record(None)
    assert f.missed == TUNING.still_after and f.blur == 0.0
    g = _followed()
    g.blur = 3.0
    x, blur = g.x, g.blur
    g.step(grey_view(dark_disks([(g.x + 2, g.y)])))
    g.reject_last()
    assert g.missed == 1 and g.x == x and g.blur == blur and math.isnan(g.xs[-1])


def test_a_late_follower_counts_the_frames_before_it_as_lost():
    blob = Blob(50.0, 60.0, 5.0, 5.0, 100.0, 0.9, "light")
    f = Follower.of(blob, None, frames_before=4)
    assert len(f.xs) == 4 and all(math.isnan(v) for v in f.xs)
    assert f.coverage() == 0.0 and f.wide_box(Bounds(0, 0, 400, 240)).holds(50.0, 60.0)
