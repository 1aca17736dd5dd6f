"""A catalogue of bad inputs to bench-fit, gait and the shared parameter files.

Each is refused as tests/refusal.py says: exit 2, one ``error:`` line naming the option,
file or key, no traceback, no file created or changed, inputs byte-for-byte unchanged.
The groups follow the hardening catalogue: silently accepted options, tracebacks,
resource exhaustion, misleading messages, outputs.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA
from refusal import assert_refused

from toeid.bench import make_bench_trial

GAIT = (DATA / "gaits" / "paper_experiment.yaml").read_text(encoding="utf-8")
ROBOT = (DATA / "robots" / "surena3_like.yaml").read_text(encoding="utf-8")
URDF = (DATA / "robots" / "surena3_like.urdf").read_text(encoding="utf-8")
BOMB = "".join(
    [
        "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n",
        *(
            f"{c}: &{c} [{', '.join(['*' + p] * 9)}]\n"
            for p, c in zip("abcdefgh", "bcdefghi", strict=True)
        ),
    ]
)


def _toe(stiffness: float = 0.6938, zeta: float = 0.0181, inertia: float = 1.906e-4) -> str:
    wn = (stiffness / inertia) ** 0.5
    damping = 2 * zeta * (stiffness * inertia) ** 0.5
    return (
        "schema: toeid/toe/1\ntoe_joint:\n"
        f"  stiffness: {stiffness!r}\n  damping: {damping!r}\n  inertia: {inertia!r}\n"
        f"  natural_frequency: {wn!r}\n  damping_ratio: {zeta!r}\n"
    )


TRANSMISSION = (
    "schema: toeid/transmission/1\njoints:\n  knee:\n"
    "    torque_constant: 5.9\n    inertia: {J}\n    viscous: 5.375\n    coulomb: 2.852\n"
)


@functools.lru_cache(maxsize=1)
def _log() -> str:
    t = 2e-3 * np.arange(2500)
    s = make_bench_trial(t, inertia=0.787, viscous=5.375, coulomb=2.852, noise=0.05)
    rows = [f"{a:.6f},{b:.8f},{c:.6f}" for a, b, c in zip(s.t, s.angle, s.current, strict=True)]
    return "\n".join(["time,angle,current", *rows]) + "\n"


def _gait(**changes: object) -> str:
    import re

    text = GAIT
    for key, value in changes.items():
        text = re.sub(rf"^{key}:\s*\S+", f"{key}: {value}", text, flags=re.M)
    return text


@dataclass(frozen=True)
class Case:
    """One bad input: the command line (``{d}`` is the case's folder) and what it names."""

    id: str
    args: tuple[str, ...]
    names: tuple[str, ...]
    files: dict[str, str | bytes | Callable[[], str]] = field(default_factory=dict)


def bench(id: str, *args: str, names: tuple[str, ...], **files: str | bytes) -> Case:
    base = ("bench-fit", "{d}/log.csv", "--ki", "5.9", "-o", "{d}/t.yaml", "--no-sensitivity")
    return Case(id, (*base, *args), names, {"log__csv": _log, **files})


def gait(id: str, *args: str, names: tuple[str, ...], **files: str | bytes) -> Case:
    return Case(id, ("gait", "-o", "{d}/out", "--no-plots", *args), names, dict(files))


ROBOT_FILES = {"robot__yaml": ROBOT.replace("urdf: surena3_like.urdf", "urdf: r.urdf")}
SELF_PARENT = URDF.replace(
    '<parent link="r_foot"/>\n    <child link="r_toe_link"/>',
    '<parent link="r_toe_link"/>\n    <child link="r_toe_link"/>',
)

CATALOGUE = [
    # bench-fit: options accepted silently or checked by hand before
    bench("joint-empty", "--joint", "", names=("joint name ''", "identifier")),
    bench("joint-newline", "--joint", "kn\nee", names=("joint name 'kn\\nee'",)),
    bench("joint-digit", "--joint", "1knee", names=("'1knee'",)),
    bench("joint-space", "--joint", "left knee", names=("'left knee'",)),
    bench("ki-nan", "--ki", "nan", names=("--ki nan", "finite")),
    bench("ki-inf", "--ki", "inf", names=("--ki inf",)),
    bench("ki-zero", "--ki", "0", names=("--ki",)),
    bench("ki-overflows", "--ki", "1e308", names=("Ki·viscous = 1e+308", "not a finite")),
    bench("ki-negative", "--ki", "-2", names=("--ki",)),
    bench("ki-text", "--ki", "five", names=("'--ki'",)),
    Case(
        "ki-missing",
        ("bench-fit", "{d}/log.csv", "-o", "{d}/t.yaml"),
        ("'--ki'",),
        {"log__csv": _log},
    ),
    bench("time-unit", "--time-unit", "min", names=("'--time-unit'", "'min'")),
    bench("angle-unit", "--angle-unit", "grad", names=("'--angle-unit'",)),
    bench("current-unit", "--current-unit", "kA", names=("'--current-unit'",)),
    bench("filter", "--filter", "kalman", names=("'--filter'",)),
    bench("estimator", "--estimator", "tls", names=("'--estimator'",)),
    bench("headline", "--headline", "median", names=("'--headline'",)),
    bench("cutoff-nan", "--cutoff", "nan", names=("--cutoff nan",)),
    bench("cutoff-negative", "--cutoff", "-5", names=("--cutoff",)),
    bench("dead-zone-negative", "--dead-zone", "-1", names=("--dead-zone",)),
    bench("inertia-negative", "--inertia", "-1", names=("--inertia",)),
    bench("inertia-inf", "--inertia", "inf", names=("--inertia inf",)),
    bench("inertia-source-alone", "--inertia-source", "datasheet", names=("--inertia-source",)),
    bench("asymmetric-offset", "--asymmetric", "--offset", names=("--asymmetric", "--offset")),
    bench("counts-per-rev-nan", "--counts-per-rev", "nan", names=("--counts-per-rev nan",)),
    bench("time-col-range", "--time-col", "99", names=("99",)),
    bench("current-col-unknown", "--current-col", "amps", names=("amps",)),
    bench("unknown-option", "--bogus", names=("--bogus",)),
    # bench-fit: outputs
    bench("o-is-the-log", "-o", "{d}/log.csv", names=("-o", "log.csv", "input logs")),
    bench("o-is-a-folder", "-o", "{d}/sub", names=("-o", "is a folder"), sub__keep="x"),
    bench("o-folder-missing", "-o", "{d}/none/t.yaml", names=("-o", "does not exist")),
    bench("plot-equals-o", "--plot", "{d}/t.yaml", names=("-o and --plot both name",)),
    bench(
        "o-inside-plot",
        "-o",
        "{d}/p/t.yaml",
        "--plot",
        "{d}/p",
        names=("lies inside --plot",),
        **{"p/.toeid-output": ""},
    ),
    bench("plot-user-folder", "--plot", "{d}/p", names=("--plot", "did not write"), p__notes="x"),
    bench("o-not-transmission", names=("t.yaml", "not merging"), t__yaml="schema: toeid/toe/1\n"),
    bench(
        "o-negative-j",
        names=("t.yaml:joints.knee.inertia", "not merging"),
        t__yaml=TRANSMISSION.format(J=-50),
    ),
    bench(
        "o-negative-c",
        names=("joints.knee.viscous",),
        t__yaml=TRANSMISSION.format(J=1).replace("5.375", "-1"),
    ),
    bench(
        "o-zero-ki",
        names=("joints.knee.torque_constant",),
        t__yaml=TRANSMISSION.format(J=1).replace("5.9", "0"),
    ),
    bench(
        "o-ki-overflows",
        names=("joints.knee.torque_constant", "not a finite"),
        t__yaml=TRANSMISSION.format(J=1e10).replace("5.9", "1e300"),
    ),
    bench(
        "o-sexagesimal",
        names=("joints.knee.inertia",),
        t__yaml=TRANSMISSION.format(J="1:30"),
    ),
    bench(
        "o-repeated-key",
        names=("t.yaml", "'joints.knee.inertia' is given twice"),
        t__yaml=TRANSMISSION.format(J=1) + "    inertia: 2\n",
    ),
    bench(
        "o-alias-bomb", names=("t.yaml", "alias"), t__yaml="schema: toeid/transmission/1\n" + BOMB
    ),
    bench(
        "o-python-tag",
        names=("tags are not allowed",),
        t__yaml="schema: !!python/object/apply:os.system [ls]\n",
    ),
    bench(
        "o-bad-joint-key",
        names=("'left knee'",),
        t__yaml=TRANSMISSION.format(J=1).replace("  knee:", "  left knee:"),
    ),
    # bench-fit: logs
    Case(
        "log-missing",
        ("bench-fit", "{d}/none.csv", "--ki", "1", "-o", "{d}/t.yaml"),
        ("none.csv", "not found"),
    ),
    bench("log-empty", names=("log.csv",), log__csv=""),
    bench("log-binary", names=("log.csv",), log__csv=b"\x00\xff\xfe" * 100),
    bench("log-header-only", names=("log.csv",), log__csv="time,angle,current\n"),
    bench(
        "log-text-cell",
        names=("log.csv",),
        log__csv=lambda: _log().replace("\n0.010000,", "\nten,", 1),
    ),
    bench(
        "log-time-backwards",
        names=("log.csv",),
        log__csv=lambda: _log().replace("0.010000,", "0.001000,", 1),
    ),
    bench(
        "log-zero-current",
        names=("log.csv",),
        log__csv="time,angle,current\n"
        + "".join(f"{i * 0.002},{i * 0.01},0\n" for i in range(500)),
    ),
    Case(
        "log-is-a-folder",
        ("bench-fit", "{d}/logs", "--ki", "1", "-o", "{d}/t.yaml"),
        ("logs",),
        {"logs/a": "x"},
    ),
    # gait: options
    gait("dt-nan", "--dt", "nan", names=("--dt nan",)),
    gait("dt-zero", "--dt", "0", names=("--dt",)),
    gait("dt-negative", "--dt", "-1e-3", names=("--dt",)),
    gait("dt-tiny", "--dt", "1e-7", names=("--dt", "1e-05")),
    gait("dt-coarse", "--dt", "0.5", names=("--dt", "too coarse")),
    gait("dt-text", "--dt", "fast", names=("'--dt'",)),
    # gait: gait files
    gait("gait-missing", "--gait", "{d}/none.yaml", names=("none.yaml", "not found")),
    gait(
        "gait-steps",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml:steps", "[2, 1000]"),
        g__yaml=_gait(steps=100000),
    ),
    gait(
        "gait-dt-1e-7",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml:dt", "1e-05"),
        g__yaml=_gait(dt="1e-7"),
    ),
    gait(
        "gait-start-time",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml:start_time", "[0, 60] s"),
        g__yaml=_gait(start_time="1.0e7"),
    ),
    gait(
        "gait-memory",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml",),
        g__yaml=_gait(steps=1000, dt="2.0e-4"),
    ),
    gait(
        "gait-name-bomb",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml", "alias"),
        g__yaml=GAIT + BOMB + "tag: *i\n",
    ),
    gait(
        "gait-deep",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml", "nested deeper"),
        g__yaml=GAIT + "x: " + "[" * 10000 + "]" * 10000 + "\n",
    ),
    gait(
        "gait-python-tag",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml", "tags are not allowed"),
        g__yaml=GAIT.replace("name: paper_experiment", "name: !!python/name:os.system"),
    ),
    gait(
        "gait-unknown-key",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml:step_height", "unknown key"),
        g__yaml=GAIT + "step_height: 0.1\n",
    ),
    gait(
        "gait-schema",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml:schema",),
        g__yaml=GAIT.replace("toeid/gait/1", "toeid/gait/2"),
    ),
    gait(
        "gait-long-list",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml:name", "expected a string, got ['x', 'x'"),
        g__yaml=GAIT.replace("name: paper_experiment", "name: [" + ", ".join(["x"] * 50000) + "]"),
    ),
    gait(
        "gait-long-value",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml", "more than 100,000 values"),
        g__yaml=GAIT.replace("name: paper_experiment", "name: [" + ", ".join(["x"] * 100000) + "]"),
    ),
    gait("gait-is-toe", "--gait", "{d}/toe.yaml", names=("toe.yaml:schema",), toe__yaml=_toe()),
    # gait: toe files
    gait(
        "toe-stiff",
        "--toe",
        "{d}/toe.yaml",
        names=("ωn = 9.984e+07 rad/s", "--rigid-feet"),
        toe__yaml=_toe(stiffness=1.9e12),
    ),
    gait(
        "toe-negative-inertia",
        "--toe",
        "{d}/toe.yaml",
        names=("toe.yaml:toe_joint.inertia",),
        toe__yaml=_toe().replace("inertia: 0.0001906", "inertia: -1.0"),
    ),
    gait("toe-bomb", "--toe", "{d}/toe.yaml", names=("toe.yaml", "alias"), toe__yaml=_toe() + BOMB),
    gait(
        "toe-nan",
        "--toe",
        "{d}/toe.yaml",
        names=("toe.yaml:toe_joint.stiffness", "finite"),
        toe__yaml=_toe().replace("stiffness: 0.6938", "stiffness: .nan"),
    ),
    # gait: robot files
    gait(
        "robot-sole-pattern",
        "--robot",
        "{d}/robot.yaml",
        names=("robot.yaml:frames.sole",),
        robot__yaml=ROBOT.replace('sole: "{side}_sole"', 'sole: "{side}_{0}_{foo}"'),
        r__urdf=URDF,
    ),
    gait(
        "urdf-self-parent",
        "--robot",
        "{d}/robot.yaml",
        names=("r.urdf", "its own parent"),
        **ROBOT_FILES,
        r__urdf=SELF_PARENT,
    ),
    gait("urdf-missing", "--robot", "{d}/robot.yaml", names=("r.urdf", "not found"), **ROBOT_FILES),
    gait(
        "urdf-not-xml",
        "--robot",
        "{d}/robot.yaml",
        names=("r.urdf", "not valid XML"),
        **ROBOT_FILES,
        r__urdf="robot: yaml\n",
    ),
    gait(
        "robot-limits-swapped",
        "--robot",
        "{d}/robot.yaml",
        names=("robot.yaml:limits.knee.lower",),
        robot__yaml=ROBOT.replace("{lower: 0.0,     upper: 2.2689", "{lower: 2.2689, upper: 0.0"),
        r__urdf=URDF,
    ),
    # gait: outputs
    gait("out-is-a-file", names=("-o", "is a file"), out="x"),
    gait("out-user-folder", names=("-o", "did not write"), out__notes="x"),
    gait(
        "out-holds-input",
        "--gait",
        "{d}/out/g.yaml",
        names=("-o", "holds the input"),
        out__g__yaml=GAIT,
        **{"out/.toeid-output": ""},
    ),
]


def _path(d: Path, name: str) -> Path:
    """``log__csv`` → log.csv, ``out__g__yaml`` → out/g.yaml, ``p__notes`` → p/notes."""
    if "/" in name:
        return d / name
    parts = name.split("__")
    if len(parts) > 1 and parts[-1] in ("csv", "yaml", "urdf"):
        parts = [*parts[:-2], f"{parts[-2]}.{parts[-1]}"]
    return d.joinpath(*parts)


def _make(d: Path, files: dict[str, str | bytes | Callable[[], str]]) -> None:
    for name, content in files.items():
        path = _path(d, name)
        path.parent.mkdir(parents=True, exist_ok=True)
        value = content() if callable(content) else content
        if isinstance(value, bytes):
            path.write_bytes(value)
        else:
            path.write_text(value, encoding="utf-8")


@pytest.mark.parametrize("case", CATALOGUE, ids=[c.id for c in CATALOGUE])
def test_a_bad_input_is_refused_in_one_line_and_changes_nothing(tmp_path: Path, case: Case) -> None:
    _make(tmp_path, case.files)
    args = [a.replace("{d}", str(tmp_path)) for a in case.args]
    names = [n.replace("{d}", str(tmp_path)) for n in case.names]
    assert_refused(args, watch=[tmp_path], names=names)


def test_the_catalogue_counts() -> None:
    # For the record: every group of the catalogue is represented.
    ids = [c.id for c in CATALOGUE]
    assert len(ids) == len(set(ids)) >= 70
