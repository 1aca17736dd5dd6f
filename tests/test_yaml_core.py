"""Every toeid file is read as YAML 1.2 (core schema) with no repeated key.

YAML 1.1, PyYAML's default, reads ``1:30`` as the base-60 number 90, ``yes`` as true and
``010`` as eight, and keeps the last of two equal keys: each a silent wrong answer.
"""

from __future__ import annotations

import math
import re

import pytest
import yaml
from conftest import DATA
from hypothesis import given
from hypothesis import strategies as st
from test_sweep_design import write_design

from toeid.errors import ParameterError
from toeid.gait import read_gait_file
from toeid.io.paramfile import dump_yaml
from toeid.io.safeyaml import ParamDumper, RefusedYaml, parse_yaml
from toeid.sweep import read_design

GAIT = (DATA / "gaits" / "paper_experiment.yaml").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1:2", "1:2"),  # YAML 1.1: 62
        ("1:2:0", "1:2:0"),  # 3720
        ("1:30", "1:30"),  # 90
        ("5:20:4", "5:20:4"),
        ("yes", "yes"),
        ("No", "No"),
        ("on", "on"),
        ("y", "y"),
        ("2001-12-14", "2001-12-14"),
        ("1_000", "1_000"),
        ("010", 10),  # YAML 1.1: octal 8
        ("0o17", 15),
        ("0x1F", 31),
        ("-7", -7),
        ("1e-7", 1e-7),
        ("2E3", 2000.0),
        (".5", 0.5),
        ("+1.", 1.0),
        ("-.inf", -math.inf),
        ("true", True),
        ("FALSE", False),
        ("~", None),
        ("null", None),
        ("'1:30'", "1:30"),
    ],
)
def test_plain_scalars_resolve_as_in_the_yaml_1_2_core_schema(text, value):
    assert parse_yaml(f"a: {text}\n") == {"a": value}


def test_nan_is_a_float():
    assert math.isnan(parse_yaml("a: .NaN\n")["a"])


@pytest.mark.parametrize(
    ("text", "key", "line"),
    [
        ("a: 1\nb: 2\na: 3\n", "'a'", 1),
        ("axes:\n  stiffness: 1,2\n  stiffness: 3,4\n", "'axes.stiffness'", 2),
        ("l:\n  - {k: 1, k: 2}\n", "'l[0].k'", 2),
        ("x: {1: a, 1: b}\n", "'x.1'", 1),
    ],
)
def test_a_key_given_twice_is_refused_with_its_path_and_lines(text, key, line):
    with pytest.raises(RefusedYaml) as info:
        parse_yaml(text)
    assert f"key {key} is given twice (first at line {line})" in info.value.message


def test_equal_keys_in_different_mappings_are_fine():
    assert parse_yaml("a: {k: 1}\nb: {k: 2}\n") == {"a": {"k": 1}, "b": {"k": 2}}
    assert parse_yaml("a: &x {k: 1}\nb: *x\n") == {"a": {"k": 1}, "b": {"k": 1}}


def test_a_sexagesimal_looking_axis_is_read_as_written(tmp_path):
    # docs/sweep.md's own example: heel_off_deg from 5 to 20 deg in 4 values.
    design = read_design(write_design(tmp_path, {"heel_off_deg": "5:20:4"}))
    assert [a.values for a in design.axes] == [(5.0, 10.0, 15.0, 20.0)]
    (tmp_path / "d2.yaml").write_text(
        (tmp_path / "design.yaml").read_text().replace("'5:20:4'", "1:2"), encoding="utf-8"
    )
    with pytest.raises(ParameterError, match=r"d2\.yaml:axes\.heel_off_deg"):
        read_design(tmp_path / "d2.yaml")  # "1:2" is no axis (YAML 1.1 read 62)


@pytest.mark.parametrize("value", ["1:30", "1:2:3", "yes"])
def test_a_gait_time_written_as_base_60_is_refused(tmp_path, value):
    path = tmp_path / "g.yaml"
    path.write_text(re.sub(r"^cycle_time:.*$", f"cycle_time: {value}", GAIT, flags=re.M))
    with pytest.raises(ParameterError, match=r"g\.yaml.*cycle_time"):
        read_gait_file(path)


def test_a_gait_key_given_twice_is_refused_with_the_file(tmp_path):
    path = tmp_path / "g.yaml"
    path.write_text(GAIT.replace("steps: 4", "steps: 4\nsteps: 6"), encoding="utf-8")
    with pytest.raises(ParameterError, match=r"g\.yaml at line \d+.*key 'steps' is given twice"):
        read_gait_file(path)


def test_a_design_axis_given_twice_is_refused_with_the_file(tmp_path):
    path = write_design(tmp_path, {"stiffness": "1,2"})
    text = path.read_text().replace("stiffness: 1,2", "stiffness: 1,2\n  stiffness: 3,4")
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ParameterError, match=r"design\.yaml.*'axes\.stiffness' is given twice"):
        read_design(path)


# -- round trip: what toeid writes, it reads back equal --------------------------------------

_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.floats(allow_nan=False),
    st.text(max_size=12),
    st.sampled_from(
        ["1:30", "yes", "no", "on", "y", "010", "0o17", "0x1F", "1e-7", ".inf", "null", "~", ""]
    ),
    st.from_regex(r"\A[-+]?[0-9]{1,3}([:._][0-9]{1,3}){0,2}([eE][-+]?[0-9])?\Z"),
)
_values = st.recursive(
    _scalars,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)


@given(st.dictionaries(st.text(min_size=1, max_size=10), _values, max_size=6))
def test_a_mapping_toeid_writes_reads_back_equal(data):
    assert parse_yaml(dump_yaml(data)) == data


@given(st.dictionaries(st.text(min_size=1, max_size=10), _values, max_size=6))
def test_pyyamls_own_emitter_writes_what_reads_back_equal_too(data):
    """What a machine whose PyYAML lacks libyaml writes (and any machine, for a surrogate)."""
    text = yaml.dump(data, Dumper=ParamDumper, sort_keys=False, allow_unicode=True, width=100)
    assert parse_yaml(text) == data


@pytest.mark.parametrize("text", ["clip\udc80.mp4", "\U0001f600 toe", "a\x85b"])
def test_a_text_libyaml_cannot_write_as_is_reads_back_equal(text):
    assert parse_yaml(dump_yaml({"path": text, text: 1})) == {"path": text, text: 1}


@given(
    st.dictionaries(
        st.from_regex(r"\A[a-z_]{1,8}\Z"), st.integers(min_value=0, max_value=99), min_size=1
    ),
    st.data(),
)
def test_a_mapping_with_a_repeated_key_is_refused(data, draw):
    text = dump_yaml(data)
    key = draw.draw(st.sampled_from(sorted(data)))
    at = draw.draw(st.integers(min_value=0, max_value=len(data)))
    lines = text.splitlines()
    lines.insert(at, f"{key}: 1")
    with pytest.raises(RefusedYaml, match="is given twice"):
        parse_yaml("\n".join(lines) + "\n")
