"""Design files and axis values of ``toeid sweep``: parsing, validation, one-line refusals."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from conftest import DATA
from hypothesis import given
from hypothesis import strategies as st
from refusal import assert_refused

from toeid.errors import ParameterError
from toeid.gait import read_gait_file
from toeid.sweep import gait_at, parse_axis_values, read_design

TOE = """schema: toeid/toe/1
toe_joint:
  stiffness: 0.6938
  damping: 0.0004
  inertia: 1.906e-4
  natural_frequency: 60.3324
  damping_ratio: 0.0181
"""

TRANSMISSION = """schema: toeid/transmission/1
joints:
  knee: {torque_constant: 2.5, inertia: 0.787, viscous: 5.375, coulomb: 2.852}
  ankle_pitch: {torque_constant: 2.5, inertia: 0.787, viscous: 5.375, coulomb: 2.852}
"""

#: A 12-point grid with every status but error: stride 0.7 m is out of the legs' reach,
#: a 2 cm pelvis sway puts the single-support ZMP outside the sole.
GRID_12 = {
    "stiffness": "0.7,7,20",
    "stride_length": "0.4,0.7",
    "pelvis_sway_max": "0.09,0.02",
}


def write_design(folder, axes, *, options=None, name="design.yaml", **extra):
    """A design on a short walk (2 steps, 0.3 s standing, dt 10 ms) with toe and transmission."""
    (folder / "toe.yaml").write_text(TOE, encoding="utf-8")
    (folder / "transmission.yaml").write_text(TRANSMISSION, encoding="utf-8")
    gait = yaml.safe_load((DATA / "gaits" / "paper_experiment.yaml").read_text(encoding="utf-8"))
    gait.update(steps=2, start_time=0.3, stop_time=0.3, dt=0.01)
    (folder / "gait.yaml").write_text(yaml.safe_dump(gait), encoding="utf-8")
    body = {
        "schema": "toeid/sweep/1",
        "toe": "toe.yaml",
        "transmission": "transmission.yaml",
        "gait": "gait.yaml",
        **({"options": options} if options else {}),
        "axes": axes,
        **extra,
    }
    path = folder / name
    path.write_text(yaml.safe_dump(body, sort_keys=False), encoding="utf-8")
    return path


# -- axis values ---------------------------------------------------------------------------


def test_the_three_forms_give_the_values_written():
    assert parse_axis_values("0.7,7,70", name="stiffness").values == (0.7, 7.0, 70.0)
    assert parse_axis_values("1:2:3", name="stride_length").values == (1.0, 1.5, 2.0)
    log = parse_axis_values("log:0.1:1000:5", name="stiffness")
    assert log.log and log.values[0] == 0.1 and log.values[-1] == 1000.0
    np.testing.assert_allclose(np.diff(np.log10(log.values)), 1.0, rtol=1e-12)
    assert parse_axis_values([0.5, 2], name="damping").values == (0.5, 2.0)
    assert parse_axis_values(3, name="heel_off_deg").values == (3.0,)


@given(
    start=st.floats(1e-3, 1e3),
    ratio=st.floats(1.01, 1e3),
    n=st.integers(2, 200),
)
def test_a_log_range_is_geometric_with_exact_ends(start, ratio, n):
    axis = parse_axis_values(f"log:{start!r}:{start * ratio!r}:{n}", name="stiffness")
    assert len(axis.values) == n
    assert axis.values[0] == start and axis.values[-1] == start * ratio
    steps = np.diff(np.log(axis.values))
    np.testing.assert_allclose(steps, steps.mean(), rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize(
    ("spec", "name", "why"),
    [
        ("", "stiffness", "empty"),
        ("1,,2", "stiffness", "empty item"),
        ("0.1:1:0", "stiffness", "empty range"),
        ("nan,1", "stiffness", "not a finite number"),
        ("1,inf", "damping", "not a finite number"),
        ("log:0:10:5", "damping", "log range needs start and stop > 0"),
        ("log:-1:10:5", "stiffness", "log range needs start and stop > 0"),
        ("0,1,2", "stiffness", "K must be > 0"),
        ("-1:5:3", "stiffness", "K must be > 0"),
        ("-0.001,0.01", "damping", "C must be >= 0"),
        ("1:2:100001", "stiffness", "at most 10000"),
        ("1:2:2.5", "stiffness", "whole number"),
        ("1:1:3", "stiffness", "start equals stop"),
        ("0.2:3:1", "stiffness", r"n = 1 keeps 0.2 alone and drops the stop 3"),
        ("log:0.2:3:1", "stiffness", r"n = 1 keeps 0.2 alone"),
        ("1,2,1", "stiffness", "appears twice"),
        ("a,b", "stiffness", "not a list of numbers"),
        ("1:2", "stiffness", "three fields"),
    ],
)
def test_bad_axis_values_are_refused_with_the_reason(spec, name, why):
    with pytest.raises(ParameterError, match=why) as err:
        parse_axis_values(spec, name=name, where=f"d.yaml:axes.{name}")
    assert str(err.value).startswith(f"d.yaml:axes.{name}: ")


def test_an_unknown_axis_lists_the_known_ones():
    with pytest.raises(
        ParameterError, match=r"unknown axis 'sole_width'.*stiffness, damping, toe_length"
    ):
        parse_axis_values("1,2", name="sole_width")


# -- gait points ---------------------------------------------------------------------------


def test_a_cycle_time_value_scales_the_gaits_other_times():
    base = read_gait_file(None)
    g = gait_at(base, {"cycle_time": 2.0})
    ratio = 2.0 / base.cycle_time
    assert g.cycle_time == 2.0
    assert g.double_support_time == pytest.approx(base.double_support_time * ratio)
    assert g.toe_rotation_start == pytest.approx(base.toe_rotation_start * ratio)
    # Given explicitly, a time is not scaled.
    assert gait_at(base, {"cycle_time": 2.0, "double_support_time": 0.5}).double_support_time == 0.5
    assert gait_at(base, {"stiffness": 3.0}) is base


def test_a_design_reads_its_files_relative_to_itself(tmp_path):
    path = write_design(tmp_path, GRID_12)
    design = read_design(path)
    assert design.names == ("stiffness", "stride_length", "pelvis_sway_max")
    assert design.n_points == 12 and len(design.points()) == 12
    assert design.points()[1] == (0.7, 0.4, 0.02)  # last axis fastest
    assert design.toe == tmp_path / "toe.yaml" and design.robot is None


def test_a_grid_over_max_points_needs_force(tmp_path):
    path = write_design(tmp_path, {"stiffness": "log:0.1:10:50", "damping": "log:1e-4:1e-2:50"})
    with pytest.raises(
        ParameterError, match=r"2,500 points \(50 × 50\), over max_points=1000; .* pass force=True"
    ):
        read_design(path, max_points=1000)
    assert read_design(path, max_points=1000, force=True).n_points == 2500


# -- the CLI refuses bad design files in one line ------------------------------------------


def _refuse(tmp_path, axes, names, *, extra_args=(), **kw):
    path = write_design(tmp_path, axes, **kw)
    out = tmp_path / "out"
    assert_refused(
        ["sweep", str(path), "-o", str(out), "--workers", "1", *extra_args],
        watch=[tmp_path],
        names=[str(path), *names],
    )
    assert not out.exists()


@pytest.mark.parametrize(
    ("axes", "names"),
    [
        ({"sole_width": "0.1,0.2"}, ["axes.sole_width", "unknown axis"]),
        ({"stiffness": "1:10:0"}, ["axes.stiffness", "empty range"]),
        ({"damping": "log:0:0.01:4"}, ["axes.damping", "start and stop > 0"]),
        ({"stiffness": "0,1,10"}, ["axes.stiffness", "K must be > 0"]),
        ({"heel_off_deg": "10,70"}, ["axes.heel_off_deg", "70 deg gives no valid gait"]),
        ({"cycle_time": "0.1,1.6"}, ["axes.cycle_time", "0.1 s gives no valid gait"]),
        ({}, ["axes", "expected a mapping"]),
    ],
)
def test_bad_design_files_are_refused_naming_file_and_key(tmp_path, axes, names):
    _refuse(tmp_path, axes, names)


def test_a_grid_over_max_points_is_refused(tmp_path):
    _refuse(
        tmp_path,
        {"stiffness": "log:1:10:4", "damping": "log:1e-4:1e-2:3"},
        ["axes", "12 points", "--max-points 10", "--force"],
        extra_args=("--max-points", "10"),
    )


def test_unknown_keys_missing_files_and_bad_options_are_refused(tmp_path):
    _refuse(tmp_path, {"stiffness": "1,2"}, ["steps", "unknown key"], steps=3)
    _refuse(
        tmp_path, {"stiffness": "1,2"}, ["options.ds_split", "'lsq'"], options={"ds_split": "lsq"}
    )
    _refuse(
        tmp_path, {"stiffness": "1,2"}, ["options.solver", "unknown option"], options={"solver": 1}
    )
    # friction has a default, so null is no value for it (dt: null keeps the gait's step)
    _refuse(
        tmp_path,
        {"stiffness": "1,2"},
        ["options.friction", "expected a number, got None"],
        options={"friction": None, "dt": 0.005},
    )
    path = write_design(tmp_path, {"stiffness": "1,2"})
    text = path.read_text(encoding="utf-8").replace("toe: toe.yaml", "toe: missing.yaml")
    path.write_text(text, encoding="utf-8")
    assert_refused(
        ["sweep", str(path), "-o", str(tmp_path / "out")],
        watch=[tmp_path],
        names=[f"{path}:toe", "missing.yaml not found"],
    )
    path.write_text(text.replace("toeid/sweep/1", "toeid/sweep/2"), encoding="utf-8")
    assert_refused(
        ["sweep", str(path), "-o", str(tmp_path / "out")],
        watch=[tmp_path],
        names=[f"{path}:schema", "toeid/sweep/1"],
    )


def test_checkpoints_of_an_earlier_run_are_not_overwritten_without_resume(tmp_path):
    path = write_design(tmp_path, {"stiffness": "1,2"})
    partial = tmp_path / "out.partial"
    partial.mkdir()
    (partial / "manifest.json").write_text('{"fingerprint": "x"}', encoding="utf-8")
    (partial / "task-00000000-1.json").write_text(
        '{"fingerprint": "x", "rows": [], "sha256": ""}', encoding="utf-8"
    )
    assert_refused(
        ["sweep", str(path), "-o", str(tmp_path / "out"), "--workers", "1"],
        watch=[tmp_path],
        names=["out.partial", "--resume"],
    )
    # A resume against another design's checkpoints is refused too.
    assert_refused(
        ["sweep", str(path), "-o", str(tmp_path / "out"), "--workers", "1", "--resume"],
        watch=[tmp_path],
        names=["out.partial", "another design"],
    )


def test_a_range_with_nan_or_inf_ends_is_refused():
    # float() accepts these spellings; the parser must not.
    for spec in ("nan:1:3", "1:inf:3"):
        with pytest.raises(ParameterError, match="finite"):
            parse_axis_values(spec, name="stride_length")
