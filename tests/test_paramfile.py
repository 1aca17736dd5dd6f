from dataclasses import dataclass, field
from typing import Any, Literal

import pytest

from toeid.errors import ParameterError
from toeid.io import atomic_output_dir, read_param_file, write_yaml


@dataclass(frozen=True)
class Inner:
    stiffness: float
    note: str | None = None

    def __post_init__(self) -> None:
        if self.stiffness <= 0:
            raise ParameterError(f"stiffness must be > 0, got {self.stiffness}", key="stiffness")


@dataclass(frozen=True)
class Outer:
    toe_joint: Inner
    mode: Literal["a", "b"] = "a"
    values: list[float] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)


def _write(tmp_path, text):
    p = tmp_path / "p.yaml"
    p.write_text(text)
    return p


def test_round_trip_through_write_yaml(tmp_path):
    p = tmp_path / "out.yaml"
    write_yaml(p, {"schema": "toeid/x/1", "toe_joint": {"stiffness": 0.69}, "values": [1, 2.5]})
    got = read_param_file(p, Outer, schema="toeid/x/1")
    assert got.toe_joint.stiffness == 0.69 and got.values == [1.0, 2.5]
    assert not [f for f in tmp_path.iterdir() if f.name.startswith(".")]


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        (
            "schema: toeid/x/1\ntoe_joint: {stiffness: 1, stifness: 2}\n",
            "p.yaml:toe_joint.stifness",
        ),
        (
            "schema: toeid/x/1\ntoe_joint: {stiffness: soft}\n",
            "toe_joint.stiffness: expected a number",
        ),
        (
            "schema: toeid/x/1\ntoe_joint: {stiffness: -1}\n",
            "toe_joint.stiffness: stiffness must be > 0",
        ),
        ("schema: toeid/x/1\ntoe_joint: {}\n", "toe_joint.stiffness: missing"),
        ("schema: toeid/x/1\ntoe_joint: {stiffness: 1}\nmode: c\n", "mode: 'c' is not one of"),
        ("schema: toeid/x/1\ntoe_joint: {stiffness: 1}\nvalues: [1, x]\n", "values[1]"),
        ("toe_joint: {stiffness: 1}\n", "schema: missing"),
        ("schema: toeid/x/2\ntoe_joint: {stiffness: 1}\n", "reads version 1"),
        ("schema: toeid/y/1\ntoe_joint: {stiffness: 1}\n", "is this the right file"),
        ("schema: [unclosed\n", "not valid YAML at line"),
        ("- 1\n- 2\n", "expected a YAML mapping"),
    ],
)
def test_loader_names_file_and_dotted_key(tmp_path, text, needle):
    with pytest.raises(ParameterError) as info:
        read_param_file(_write(tmp_path, text), Outer, schema="toeid/x/1")
    assert needle in str(info.value)


def test_missing_file_is_a_parameter_error(tmp_path):
    with pytest.raises(ParameterError, match="file not found"):
        read_param_file(tmp_path / "nope.yaml", Outer, schema="toeid/x/1")


def test_failed_output_dir_leaves_nothing(tmp_path):
    dest = tmp_path / "run"
    with pytest.raises(RuntimeError), atomic_output_dir(dest) as tmp:
        (tmp / "half.csv").write_text("1,2\n")
        raise RuntimeError("boom")
    assert not dest.exists()
    assert list(tmp_path.iterdir()) == []
    with atomic_output_dir(dest) as tmp:
        (tmp / "whole.csv").write_text("1,2\n")
    assert (dest / "whole.csv").read_text() == "1,2\n"


def test_written_yaml_is_readable_text_with_normal_permissions(tmp_path):
    import os

    p = write_yaml(tmp_path / "u.yaml", {"schema": "toeid/x/1", "unit": "N·m/rad"})
    assert "N·m/rad" in p.read_text(encoding="utf-8")
    umask = os.umask(0)
    os.umask(umask)
    assert (p.stat().st_mode & 0o777) == (0o666 & ~umask)


def test_write_param_file_refuses_content_that_would_not_read_back(tmp_path):
    from toeid.io import write_param_file

    dest = tmp_path / "p.yaml"
    with pytest.raises(ParameterError, match=r"p.yaml:toe_joint.stiffness: stiffness must be > 0"):
        write_param_file(dest, Outer, {"toe_joint": {"stiffness": -1.0}}, schema="toeid/x/1")
    assert list(tmp_path.iterdir()) == []
    write_param_file(dest, Outer, {"toe_joint": {"stiffness": 2.0}}, schema="toeid/x/1")
    assert read_param_file(dest, Outer, schema="toeid/x/1").toe_joint.stiffness == 2.0


def test_unwritable_destinations_are_one_line_output_errors(tmp_path):
    from toeid.errors import OutputError

    with pytest.raises(OutputError, match=r"nope/p.yaml: cannot write here .*choose a writable"):
        write_yaml(tmp_path / "nope" / "p.yaml", {"schema": "toeid/x/1"})
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OutputError, match="cannot write here"), atomic_output_dir(blocker / "run"):
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        # A "billion laughs" alias bomb is refused before anything expands.
        (
            "schema: toeid/x/1\na: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n"
            + "".join(
                f"{c}: &{c} [{', '.join(['*' + p] * 9)}]\n"
                for p, c in zip("abcdefgh", "bcdefghi", strict=True)
            )
            + "toe_joint: {stiffness: *i}\n",
            "it holds more than 100,000 values (aliases expanded)",
        ),
        ("schema: toeid/x/1\ntoe_joint: " + "[" * 10000 + "]" * 10000 + "\n", "nested deeper"),
        (
            "schema: toeid/x/1\ntoe_joint: !!python/object/apply:os.system [echo]\n",
            "tags are not allowed",
        ),
        ("schema: toeid/x/1\ntoe_joint: !custom {stiffness: 1}\n", "tags are not allowed"),
    ],
)
def test_yaml_constructs_that_blow_up_or_run_code_are_refused_at_once(tmp_path, text, needle):
    from conftest import peak_allocation

    path = _write(tmp_path, text)
    err, peak = peak_allocation(lambda: read_param_file(path, Outer, schema="toeid/x/1"))
    assert isinstance(err, ParameterError), err
    assert needle in str(err) and "p.yaml" in str(err)
    # Refused while composing: an expanded alias bomb would take gigabytes.
    assert peak < 64e6, f"allocated {peak / 1e6:.0f} MB before refusing"


def test_exponent_without_a_dot_is_a_number(tmp_path):
    text = "schema: toeid/x/1\ntoe_joint: {stiffness: 1e-7}\nvalues: [2E3, -1e+2, 5]\n"
    got = read_param_file(_write(tmp_path, text), Outer, schema="toeid/x/1")
    assert got.toe_joint.stiffness == 1e-7 and got.values == [2000.0, -100.0, 5.0]
    quoted = "schema: toeid/x/1\ntoe_joint: {stiffness: 1, note: '1e-7'}\n"
    assert read_param_file(_write(tmp_path, quoted), Outer, schema="toeid/x/1").toe_joint.note == (
        "1e-7"
    )


def test_values_quoted_in_messages_are_cut_to_80_characters(tmp_path):
    big = "x" * 100_000
    for text in (
        f"schema: toeid/x/1\ntoe_joint: {{stiffness: {big}}}\n",
        f"schema: toeid/x/1\ntoe_joint: {{stiffness: [{', '.join(['1'] * 50_000)}]}}\n",
        f"schema: toeid/x/1\ntoe_joint: {{stiffness: 1, {big}: 2}}\n",
        f"schema: {big}\n",
    ):
        with pytest.raises(ParameterError) as info:
            read_param_file(_write(tmp_path, text), Outer, schema="toeid/x/1")
        assert len(str(info.value)) < 300, str(info.value)[:400]


def test_a_key_with_line_breaks_is_quoted_so_the_message_stays_one_line(tmp_path):
    text = "schema: toeid/x/1\n? '\n\n  '\n: 1\ntoe_joint: {stiffness: 1}\n"
    with pytest.raises(ParameterError) as info:
        read_param_file(_write(tmp_path, text), Outer, schema="toeid/x/1")
    assert "\n" not in str(info.value) and "unknown key" in str(info.value)


def test_a_value_that_overflows_a_dataclass_check_is_a_parameter_error(tmp_path):
    from toeid.params import read_toe_file

    text = (
        "schema: toeid/toe/1\ntoe_joint:\n  damping: 0.000416\n  damping_ratio: 0.0181\n"
        "  inertia: 0.0001906\n  natural_frequency: 1.0e+308\n  stiffness: 0.6938\n"
    )
    with pytest.raises(ParameterError, match=r"p.yaml:toe_joint: a value is too large"):
        read_toe_file(_write(tmp_path, text))


def test_benign_aliases_read_and_a_self_referring_one_is_refused(tmp_path):
    text = "schema: toeid/x/1\ntoe_joint: &t {stiffness: 2}\nextra: {copy: *t}\n"
    got = read_param_file(_write(tmp_path, text), Outer, schema="toeid/x/1")
    assert got.toe_joint.stiffness == 2 and got.extra == {"copy": {"stiffness": 2}}
    with pytest.raises(ParameterError, match="refers to the value that holds it"):
        read_param_file(_write(tmp_path, "schema: toeid/x/1\nv: &v [*v]\n"), Outer, schema="x")


def test_a_tab_in_a_yaml_file_is_named_and_utf16_is_read(tmp_path):
    from toeid.io.paramfile import load_yaml

    tabbed = tmp_path / "tab.yaml"
    tabbed.write_bytes(b"toe_joint:\n\tstiffness: 0.69\n")
    with pytest.raises(ParameterError, match=r"at line 2, column 1: a tab.*use spaces"):
        load_yaml(tabbed)
    wide = tmp_path / "wide.yaml"  # PowerShell 5: `... > wide.yaml`
    wide.write_bytes("toe_joint:\r\n  stiffness: 0.69\r\n".encode("utf-16"))
    assert load_yaml(wide) == {"toe_joint": {"stiffness": 0.69}}
