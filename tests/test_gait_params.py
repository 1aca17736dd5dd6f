"""Gait files are bounded by what a walk can mean, and refused before any allocation."""

import re

import pytest
from conftest import DATA, peak_allocation

from toeid.errors import ParameterError
from toeid.gait import read_gait_file
from toeid.gait.params import BYTES_PER_SAMPLE, available_memory


def _gait(tmp_path, **changes):
    text = (DATA / "gaits" / "paper_experiment.yaml").read_text()
    for key, value in changes.items():
        text, n = re.subn(rf"^{key}:\s*\S+", f"{key}: {value}", text, flags=re.M)
        assert n == 1, key
    path = tmp_path / "gait.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"steps": 100000}, "gait.yaml:steps: must lie in [2, 1000]"),
        ({"dt": "1.0e-7"}, "gait.yaml:dt: must lie in [1e-05, cycle_time / 20] s, got 1e-07"),
        ({"dt": "1e-7"}, "gait.yaml:dt: must lie in [1e-05"),  # YAML 1.1 string → a number
        ({"start_time": "1.0e7"}, "gait.yaml:start_time: must lie in [0, 60] s"),
        ({"stop_time": 61}, "gait.yaml:stop_time: must lie in [0, 60] s"),
        ({"stride_length": 50}, "gait.yaml:stride_length: must lie in [0, 5] m"),
        ({"cycle_time": 1000}, "gait.yaml:cycle_time: must lie in [0, 20] s"),
        ({"pelvis_height_max": 1e6}, "gait.yaml:pelvis_height_max: must lie in [0, 5] m"),
        (
            {
                "steps": 1000,
                "cycle_time": 20,
                "double_support_time": 8,
                "swing_peak_time": 6,
                "heel_rotation_end": 2,
                "toe_rotation_start": 4,
                "dt": 1.0e-3,
            },
            "samples, more than 10,000,000",
        ),
    ],
)
def test_gait_quantities_outside_a_walk_are_refused_at_once(tmp_path, changes, needle):
    path = _gait(tmp_path, **changes)
    err, peak = peak_allocation(lambda: read_gait_file(path))
    assert isinstance(err, ParameterError), err
    assert needle in str(err), str(err)
    assert peak < 16e6, f"allocated {peak / 1e6:.0f} MB before refusing"


def test_a_walk_that_would_not_fit_in_memory_is_refused_before_allocating(tmp_path):
    gait = read_gait_file(_gait(tmp_path, steps=1000))  # 1,603 s of walk
    have = available_memory()
    if have is None:
        pytest.skip("this system does not say how much memory is available")
    dt = gait.duration / (2 * have / BYTES_PER_SAMPLE)  # twice what is available
    err, peak = peak_allocation(lambda: gait.sampled(dt))
    assert isinstance(err, ParameterError), err
    assert re.search(r"GB, more than the .* GB available|samples, more", str(err)), str(err)
    assert peak < 16e6, f"allocated {peak / 1e6:.0f} MB before refusing"
    small = gait.sampled(0.01)
    assert small.dt == 0.01 and small.samples() * BYTES_PER_SAMPLE < 2e9


def test_shipped_gait_is_inside_every_bound():
    gait = read_gait_file(None)
    assert gait.sampled(None) == gait and gait.samples() == 9041
