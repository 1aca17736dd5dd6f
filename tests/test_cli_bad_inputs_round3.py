"""A third round of bad and awkward inputs to bench-fit, gait, predict, sweep, optimize,
export and simulate, as a robotics engineer new to toeid meets them.

Each refusal is checked as tests/refusal.py says: exit 2, one ``error:`` line naming the
option, file or dotted key, no traceback, nothing created or changed. The first group
was answered wrongly before (a silent wrong interval, an MJCF file named ``.urdf``, a
range check switched off by degrees, a run that exhausted memory); the second is a
sample of inputs that were already refused well and must stay so.
"""

from __future__ import annotations

import functools
import math
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from conftest import DATA
from hypothesis import given
from hypothesis import strategies as st
from refusal import assert_refused
from typer.testing import CliRunner

from toeid.bench import make_bench_trial
from toeid.errors import ParameterError
from toeid.params import read_toe_file, read_transmission_file
from toeid_cli.main import app

GAIT = (DATA / "gaits" / "paper_experiment.yaml").read_text(encoding="utf-8")
ROBOT = (DATA / "robots" / "surena3_like.yaml").read_text(encoding="utf-8")
URDF = (DATA / "robots" / "surena3_like.urdf").read_text(encoding="utf-8")
MY_ROBOT = ROBOT.replace("urdf: surena3_like.urdf", "urdf: r.urdf")

K, J, ZETA = 0.6938, 1.906e-4, 0.0181
TOE: dict[str, Any] = {
    "stiffness": K,
    "damping": 2 * ZETA * math.sqrt(K * J),
    "inertia": J,
    "natural_frequency": math.sqrt(K / J),
    "damping_ratio": ZETA,
}


def _dump(data: dict[str, Any]) -> str:
    """YAML as a hand edit leaves it (PyYAML writes NaN and ∞ as .nan and .inf)."""
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def _toe(**changes: object) -> str:
    return _dump({"schema": "toeid/toe/1", "toe_joint": {**TOE, **changes}})


def _knee(**changes: object) -> dict[str, Any]:
    """A knee entry as bench-fit writes it: 3 trials, the pooled fit's sd and correlations."""
    entry: dict[str, Any] = {
        "torque_constant": 5.904,
        "inertia": 0.7837,
        "viscous": 5.3827,
        "coulomb": 2.8527,
        "trials": [
            {"name": f"knee_trial{i}", "inertia": j, "viscous": c, "coulomb": b}
            for i, (j, c, b) in enumerate(
                [(0.776, 5.40, 2.83), (0.781, 5.38, 2.86), (0.789, 5.37, 2.85)], start=1
            )
        ],
        "fit": {
            "pooled_covariance_sd": {"inertia": 2.3e-4, "viscous": 1.8e-3, "coulomb": 1.6e-3},
            "estimate_correlation": {"J~C": -0.002, "J~B": 0.004, "C~B": -0.82},
        },
    }
    for dotted, value in changes.items():
        node: Any = entry
        *path, last = dotted.split("__")
        for part in path:
            node = node[int(part)] if isinstance(node, list) else node[part]
        node[int(last) if isinstance(node, list) else last] = value
    return entry


def _transmission(**changes: object) -> str:
    return _dump({"schema": "toeid/transmission/1", "joints": {"knee": _knee(**changes)}})


@functools.lru_cache(maxsize=1)
def _log() -> str:
    t = 2e-3 * np.arange(2500, dtype=np.float64)
    s = make_bench_trial(t, inertia=0.787, viscous=5.375, coulomb=2.852, noise=0.05)
    rows = [f"{a:.6f},{b:.8f},{c:.6f}" for a, b, c in zip(s.t, s.angle, s.current, strict=True)]
    return "\n".join(["time_s,angle_rad,current_A", *rows]) + "\n"


@dataclass(frozen=True)
class Case:
    """One input: the command line (``{d}`` is the case's folder), what the error names."""

    id: str
    args: tuple[str, ...]
    names: tuple[str, ...]
    files: Mapping[str, str | Callable[[], str]] = field(default_factory=dict)


TOE_PATH, TR = "{d}/toe.yaml", "{d}/tr.yaml"


def _params(**files: str) -> dict[str, str]:
    """A toe and a transmission file, as ``TOE_PATH`` and ``TR``, and other files."""
    return {"toe.yaml": _toe(), "tr.yaml": _transmission(), **files}


def predict(id: str, *args: str, names: tuple[str, ...], **files: str) -> Case:
    base = ("predict", "--toe", TOE_PATH, "--transmission", TR, "--no-plots", "-o", "{d}/out")
    return Case(id, (*base, *args), names, _params(**files))


def export(id: str, *args: str, names: tuple[str, ...], **files: str) -> Case:
    return Case(
        id, ("export", "--toe", TOE_PATH, "--transmission", TR, *args), names, _params(**files)
    )


def simulate(id: str, *args: str, names: tuple[str, ...], **files: str) -> Case:
    base = ("simulate", "--toe", TOE_PATH, "--transmission", TR)
    return Case(id, (*base, *args), names, _params(**files))


def gait(id: str, *args: str, names: tuple[str, ...], **files: str) -> Case:
    return Case(id, ("gait", "--no-plots", "-o", "{d}/out", *args), names, dict(files))


def bench(id: str, *args: str, names: tuple[str, ...], **files: str | Callable[[], str]) -> Case:
    base = ("bench-fit", "--ki", "5.9", "--joint", "knee", "-o", "{d}/t.yaml", "--no-sensitivity")
    return Case(id, (*base, *args), names, dict(files))


def sweep(id: str, command: str, design: str, *args: str, names: tuple[str, ...]) -> Case:
    files = {"design.yaml": design, "toe.yaml": _toe()}
    return Case(id, (command, "{d}/design.yaml", "-o", "{d}/out", *args), names, files)


DESIGN = "schema: toeid/sweep/1\ntoe: toe.yaml\noptions: {dt: 0.01}\naxes:\n  stiffness: 0.5,1\n"

#: Inputs answered wrongly before this round: each test here failed on the earlier code.
FIXED = [
    # transmission.yaml hand-edited where --uncertainty reads it: before, a negative or NaN
    # sd, a correlation of 5 or a trial of text changed the interval silently (exit 0)
    predict(
        "tr-sd-negative",
        "--uncertainty",
        "4",
        names=("tr.yaml:joints.knee.fit.pooled_covariance_sd.inertia", "-0.5", ">= 0"),
        **{"tr.yaml": _transmission(fit__pooled_covariance_sd__inertia=-0.5)},
    ),
    predict(
        "tr-sd-nan",
        "--uncertainty",
        "4",
        names=("tr.yaml:joints.knee.fit.pooled_covariance_sd.viscous", "nan"),
        **{"tr.yaml": _transmission(fit__pooled_covariance_sd__viscous=math.nan)},
    ),
    predict(
        "tr-correlation-5",
        names=("tr.yaml:joints.knee.fit.estimate_correlation.J~C", "[-1, 1]", "5.0"),
        **{"tr.yaml": _transmission(**{"fit__estimate_correlation__J~C": 5.0})},
    ),
    predict(
        "tr-trial-text",
        names=("tr.yaml:joints.knee.trials[0].inertia", "'abc'"),
        **{"tr.yaml": _transmission(trials__0__inertia="abc")},
    ),
    predict(
        "tr-trial-huge",
        "--uncertainty",
        "4",
        names=("tr.yaml:joints.knee.trials[1].viscous", "1e+200"),
        **{"tr.yaml": _transmission(trials__1__viscous=1e200)},
    ),
    predict(
        "tr-trial-infinite",
        names=("tr.yaml:joints.knee.trials[2].coulomb", "inf"),
        **{"tr.yaml": _transmission(trials__2__coulomb=math.inf)},
    ),
    # an asymmetric B− written with a sign, or a coulomb that the B± no longer average to
    export(
        "tr-coulomb-negative-signed",
        "-o",
        "{d}/m.xml",
        names=("tr.yaml:joints.knee.coulomb_negative", "-2", "magnitude"),
        **{"tr.yaml": _transmission(coulomb=0.5, coulomb_positive=3.0, coulomb_negative=-2.0)},
    ),
    export(
        "tr-coulomb-not-the-mean",
        "-o",
        "{d}/m.xml",
        names=("tr.yaml:joints.knee.coulomb", "2.852", "= 2.5"),
        **{"tr.yaml": _transmission(coulomb=2.852, coulomb_positive=3.0, coulomb_negative=2.0)},
    ),
    # a toe.yaml R² above 1 is no fit
    export(
        "toe-r2-above-1",
        "-o",
        "{d}/m.xml",
        names=("toe.yaml:toe_joint.r_squared", "<= 1"),
        **{"toe.yaml": _toe(r_squared=5.0)},
    ),
    # export: an MJCF file named .urdf (the default format), a URDF named .xml
    export("export-mjcf-named-urdf", "-o", "{d}/m.urdf", names=("-o", ".urdf", "--format urdf")),
    export(
        "export-urdf-named-xml",
        "--format",
        "urdf",
        "-o",
        "{d}/my model.xml",
        names=("--format mjcf", ".xml"),
    ),
    export("export-yaml-named-xml", "--format", "yaml", "-o", "{d}/m.xml", names=(".xml",)),
    # robot limits in degrees switched the range check off (130 rad for the knee)
    gait(
        "robot-limits-in-degrees",
        "--robot",
        "{d}/robot.yaml",
        names=("robot.yaml:limits.knee.upper", "130 rad", "2.2689 rad"),
        **{
            "robot.yaml": MY_ROBOT.replace("upper: 2.2689", "upper: 130.0"),
            "r.urdf": URDF,
        },
    ),
    gait(
        "robot-limits-in-degrees-negative",
        "--robot",
        "{d}/robot.yaml",
        names=("robot.yaml:limits.hip_pitch.lower", "-100 rad"),
        **{
            "robot.yaml": MY_ROBOT.replace("{lower: -1.7453,", "{lower: -100.0,"),
            "r.urdf": URDF,
        },
    ),
    gait(
        "urdf-limits-in-degrees",
        "--robot",
        "{d}/robot.yaml",
        names=("r.urdf", "r_knee", "130 rad", "2.2689 rad"),
        **{
            "robot.yaml": MY_ROBOT.split("\nlimits:")[0] + "\n",
            "r.urdf": URDF.replace('upper="2.2689"', 'upper="130"'),
        },
    ),
    # 10⁸ draws: before, predict was killed for memory and optimize never ended
    predict("uncertainty-1e8", "--uncertainty", "100000000", names=("--uncertainty", "100,000")),
    sweep(
        "design-uncertainty-1e8",
        "optimize",
        DESIGN + "uncertainty: 100000000\n",
        names=("design.yaml:uncertainty", "100000000", "100,000"),
    ),
    # a film inside the output folder: before, "folder … does not exist; create it"
    simulate(
        "simulate-film-inside-the-output-folder",
        *("-o", "{d}/out", "--video", "{d}/out/walk.mp4"),
        names=("--video", "lies inside -o", "replaced whole"),
    ),
    # a population or a generation count no run ends with (--popsize 10⁶ ran on for hours)
    sweep(
        "optimize-popsize-1e6",
        "optimize",
        DESIGN,
        "--popsize",
        "1000000",
        names=("--popsize", "1,000,000", "<= 1,000"),
    ),
    sweep(
        "optimize-maxiter-1e8",
        "optimize",
        DESIGN,
        "--maxiter",
        "100000000",
        names=("--maxiter", "<= 10,000"),
    ),
]

#: A sample of inputs already refused well: they must stay so.
ALREADY_RIGHT = [
    predict(
        "tr-trial-not-a-mapping",
        names=("tr.yaml:joints.knee.trials[0]", "mapping"),
        **{"tr.yaml": _transmission(trials__0=0.78)},
    ),
    export(
        "toe-key-misspelt",
        "-o",
        "{d}/m.xml",
        names=("toe_joint.stifness", "'stiffness'"),
        **{"toe.yaml": _toe().replace("stiffness:", "stifness:")},
    ),
    export(
        "toe-old-schema",
        "-o",
        "{d}/m.xml",
        names=("toe.yaml:schema", "toeid/toe/0"),
        **{"toe.yaml": _toe().replace("toeid/toe/1", "toeid/toe/0")},
    ),
    export(
        "toe-is-a-transmission",
        "-o",
        "{d}/m.xml",
        names=("toeid/transmission/1",),
        **{"toe.yaml": _transmission()},
    ),
    export(
        "toe-a-folder", "--toe", "{d}/dir", "-o", "{d}/m.xml", names=("folder",), **{"dir/x": ""}
    ),
    export(
        "toe-sd-negative",
        "-o",
        "{d}/m.xml",
        names=("toe_joint.stiffness_sd", ">= 0"),
        **{"toe.yaml": _toe(stiffness_sd=-0.1)},
    ),
    export(
        "tr-ki-zero",
        "-o",
        "{d}/m.xml",
        names=("joints.knee.torque_constant",),
        **{"tr.yaml": _transmission(torque_constant=0.0)},
    ),
    export(
        "tr-joint-of-another-robot",
        "-o",
        "{d}/m.xml",
        names=("joints.elbow", "no such"),
        **{"tr.yaml": _transmission().replace("knee:", "elbow:")},
    ),
    export("export-out-is-its-input", "-o", "{d}/toe.yaml", names=("-o", "input")),
    bench(
        "bench-3-rows",
        "{d}/log.csv",
        names=("has 3 samples", "at least 50"),
        **{"log.csv": lambda: "".join(_log().splitlines(keepends=True)[:4])},
    ),
    bench(
        "bench-header-only",
        "{d}/log.csv",
        names=("no data rows",),
        **{"log.csv": "time_s,angle_rad,current_A\n"},
    ),
    bench(
        "bench-time-backwards",
        "{d}/log.csv",
        names=("time goes backwards", "line 4"),
        **{"log.csv": lambda: _swap_lines(_log(), 2, 3)},
    ),
    bench(
        "bench-same-log-twice",
        "{d}/log.csv",
        "{d}/log.csv",
        names=("given twice",),
        **{"log.csv": _log},
    ),
    gait(
        "gait-steps-fraction",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml:steps", "integer"),
        **{"g.yaml": GAIT.replace("steps: 4", "steps: 2.5")},
    ),
    gait(
        "gait-stride-in-mm",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml:stride_length", "400"),
        **{"g.yaml": GAIT.replace("stride_length: 0.40", "stride_length: 400")},
    ),
    gait(
        "gait-ds-longer-than-cycle",
        "--gait",
        "{d}/g.yaml",
        names=("g.yaml:double_support_time", "cycle_time"),
        **{"g.yaml": GAIT.replace("double_support_time: 0.64", "double_support_time: 2.0")},
    ),
    gait(
        "robot-joint-renamed",
        "--robot",
        "{d}/robot.yaml",
        names=("r.urdf", "r_knee"),
        **{"robot.yaml": MY_ROBOT, "r.urdf": URDF.replace("r_knee", "right_knee")},
    ),
    predict(
        "predict-sweep-with-draws",
        "--sweep-stiffness",
        "1,2",
        "--uncertainty",
        "4",
        names=("--uncertainty",),
    ),
    predict("predict-heel-off-alone", "--rigid-heel-off", "5", names=("--compare-rigid",)),
    Case(
        "predict-out-holds-its-toe",
        ("predict", "--toe", "{d}/out/toe.yaml", "--transmission", TR, "-o", "{d}/out"),
        ("-o", "holds the input"),
        _params(**{"out/toe.yaml": _toe()}),
    ),
    sweep("optimize-maxiter-0", "optimize", DESIGN, "--maxiter", "0", names=("--maxiter",)),
    sweep(
        "optimize-objective-unknown",
        "optimize",
        DESIGN,
        "--objective",
        "power",
        names=("--objective", "'power'"),
    ),
    sweep(
        "sweep-axis-misspelt",
        "sweep",
        DESIGN.replace("stiffness:", "stifness:"),
        names=("design.yaml:axes.stifness",),
    ),
    simulate("simulate-out-is-a-file", "-o", "{d}/f", names=("-o", "is a file"), f="x"),
]


def _swap_lines(text: str, a: int, b: int) -> str:
    lines = text.splitlines(keepends=True)
    lines[a], lines[b] = lines[b], lines[a]
    return "".join(lines)


def _make(d: Path, files: Mapping[str, str | Callable[[], str]]) -> None:
    for name, content in files.items():
        path = d / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(content() if callable(content) else content, encoding="utf-8")


@pytest.fixture
def no_walk(monkeypatch: pytest.MonkeyPatch) -> None:
    """A refusal comes before any walk or search: those stages raise if reached."""

    def reached(*args: object, **kwargs: object) -> None:
        raise AssertionError("the expensive stage ran before the refusal")

    monkeypatch.setattr("toeid.dynamics.run_prediction", reached)
    monkeypatch.setattr("toeid.sweep.optimize.optimize_design", reached)
    monkeypatch.setattr("toeid.sweep.run_sweep", reached)


CATALOGUE = FIXED + ALREADY_RIGHT


@pytest.mark.parametrize("case", CATALOGUE, ids=[c.id for c in CATALOGUE])
def test_a_bad_input_is_refused_in_one_line_and_changes_nothing(
    tmp_path: Path, case: Case, no_walk: None
) -> None:
    _make(tmp_path, case.files)
    args = [a.replace("{d}", str(tmp_path)) for a in case.args]
    assert_refused(args, watch=[tmp_path], names=case.names)


@pytest.fixture
def read_only(tmp_path: Path) -> Iterator[Path]:
    """A folder nobody may write in: mode 555, and immutable where root ignores modes."""
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    immutable = False
    if os.access(folder, os.W_OK) and shutil.which("chattr"):
        immutable = subprocess.run(["chattr", "+i", str(folder)], check=False).returncode == 0
    try:
        if os.access(folder, os.W_OK):
            pytest.skip("this file system lets root write in any folder (no chattr +i)")
        yield folder
    finally:
        if immutable:
            subprocess.run(["chattr", "-i", str(folder)], check=True)
        folder.chmod(0o755)


@pytest.mark.parametrize("command", ["predict", "gait"])
def test_a_new_output_folder_in_a_read_only_place_is_refused_before_the_walk(
    tmp_path: Path, read_only: Path, no_walk: None, command: str
) -> None:
    # before: the whole walk was computed, then "cannot write here"
    _make(tmp_path, _params())
    out = ["--no-plots", "--dt", "0.01", "-o", str(read_only / "runs" / "out")]
    inputs = ["--toe", str(tmp_path / "toe.yaml"), "--transmission", str(tmp_path / "tr.yaml")]
    args = [command, *(inputs if command == "predict" else []), *out]
    assert_refused(args, watch=[tmp_path], names=("-o", f"folder {read_only} is not writable"))


def test_a_measured_log_of_two_rows_is_no_energy_comparison(tmp_path: Path) -> None:
    # before: exit 0 with "error +1384.1 %" between 0.00 J and 0.00 J
    case = predict(
        "measured-2-rows",
        *("--dt", "0.01", "--measured", "{d}/m.csv"),
        names=("m.csv", "only 2 of its rows", "at least 20"),
        **{"m.csv": "t_s,r_knee_A\n0,1\n0.01,2\n"},
    )
    _make(tmp_path, case.files)
    args = [a.replace("{d}", str(tmp_path)) for a in case.args]
    assert_refused(args, watch=[tmp_path], names=case.names)


def test_a_bench_fit_file_with_a_trial_not_identified_still_reads(tmp_path: Path) -> None:
    # bench-fit writes a trial's parameter it could not identify as null
    path = tmp_path / "tr.yaml"
    path.write_text(_transmission(trials__0__inertia=None), encoding="utf-8")
    entry = read_transmission_file(path).joints["knee"]
    assert entry.trials[0]["inertia"] is None and entry.trials[1]["inertia"] == 0.781


def test_a_windows_toe_file_with_a_bom_and_crlf_exports_its_values(tmp_path: Path) -> None:
    toe = tmp_path / "toe.yaml"
    toe.write_bytes(b"\xef\xbb\xbf" + _toe(stiffness=0.6938).replace("\n", "\r\n").encode())
    (tmp_path / "tr.yaml").write_text(_transmission(), encoding="utf-8")
    out = tmp_path / "m.xml"
    args = ["export", "--toe", str(toe), "--transmission", str(tmp_path / "tr.yaml")]
    result = CliRunner().invoke(app, [*args, "-o", str(out)])
    assert result.exit_code == 0, result.stderr
    assert read_toe_file(toe).toe_joint.stiffness == 0.6938
    assert 'stiffness="0.6938"' in out.read_text(encoding="utf-8")


def test_limits_of_a_full_turn_are_still_radians(tmp_path: Path) -> None:
    from toeid.robot.params import JointLimitsEntry

    entry = JointLimitsEntry(lower=-2 * math.pi, upper=2 * math.pi)
    assert entry.upper == 2 * math.pi
    with pytest.raises(ParameterError, match="more than a full turn"):
        JointLimitsEntry(lower=0.0, upper=6.3)


SD = st.floats(min_value=0.0, max_value=1e6, allow_nan=False)
RHO = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
BAD_SD = st.one_of(
    st.floats(max_value=-1e-300, allow_infinity=False, allow_nan=False),
    st.just(math.nan),
    st.just(math.inf),
    st.text(min_size=1, max_size=8).filter(lambda s: s.strip() != "" and not _number(s)),
)
BAD_RHO = st.one_of(
    st.floats(min_value=1.0, exclude_min=True, allow_infinity=False, allow_nan=False),
    st.floats(max_value=-1.0, exclude_max=True, allow_infinity=False, allow_nan=False),
    st.just(math.nan),
)


def _number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _read(text: str) -> Any:
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "tr.yaml"
        path.write_text(text, encoding="utf-8")
        return read_transmission_file(path)


@given(sd=st.tuples(SD, SD, SD), rho=st.tuples(RHO, RHO, RHO))
def test_a_stated_spread_reads_back_as_written(
    sd: tuple[float, float, float], rho: tuple[float, float, float]
) -> None:
    names = ("inertia", "viscous", "coulomb")
    pairs = ("J~C", "J~B", "C~B")
    changes = {f"fit__pooled_covariance_sd__{n}": v for n, v in zip(names, sd, strict=True)}
    changes |= {f"fit__estimate_correlation__{p}": v for p, v in zip(pairs, rho, strict=True)}
    fit = _read(_transmission(**changes)).joints["knee"].fit
    assert fit["pooled_covariance_sd"] == dict(zip(names, sd, strict=True))
    assert fit["estimate_correlation"] == dict(zip(pairs, rho, strict=True))


@given(bad=BAD_SD, name=st.sampled_from(["inertia", "viscous", "coulomb"]))
def test_a_stated_sd_that_is_no_sd_is_refused_by_its_key(bad: object, name: str) -> None:
    text = _transmission(**{f"fit__pooled_covariance_sd__{name}": bad})
    with pytest.raises(
        ParameterError, match=rf"tr.yaml:joints.knee.fit.pooled_covariance_sd.{name}"
    ):
        _read(text)


@given(bad=BAD_RHO, pair=st.sampled_from(["J~C", "J~B", "C~B"]))
def test_a_stated_correlation_outside_minus_one_one_is_refused(bad: float, pair: str) -> None:
    text = _transmission(**{f"fit__estimate_correlation__{pair}": bad})
    with pytest.raises(ParameterError, match=rf"joints.knee.fit.estimate_correlation.{pair}"):
        _read(text)


def test_a_bench_log_with_a_mostly_empty_event_column_fits_as_without_it(tmp_path: Path) -> None:
    # before, the header was not found ("no time column … no header row")
    lines = _log().splitlines()
    plain, noted = tmp_path / "plain.csv", tmp_path / "noted.csv"
    plain.write_text("\n".join(lines) + "\n", encoding="utf-8")
    events = [lines[0] + ",event"] + [
        row + ("," + ("reversal" if k == 900 else "")) for k, row in enumerate(lines[1:])
    ]
    noted.write_text("\n".join(events) + "\n", encoding="utf-8")
    fits = []
    for log in (plain, noted):
        out = tmp_path / f"{log.stem}.yaml"
        args = ["bench-fit", str(log), "--ki", "5.9", "--joint", "knee", "-o", str(out)]
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 0, result.stderr
        fits.append(read_transmission_file(out).joints["knee"].inertia)
    assert fits[0] == fits[1]


def test_a_bench_log_in_degrees_without_a_unit_is_called_out(tmp_path: Path) -> None:
    # before: read as radians without a word (J and C 57 times too small, exit 0)
    lines = _log().splitlines()
    rows = [r.split(",") for r in lines[1:]]
    degrees = [f"{t},{math.degrees(float(a)):.6f},{i}" for t, a, i in rows]
    log = tmp_path / "log.csv"
    log.write_text("\n".join(["time_s,angle,current_A", *degrees]) + "\n", encoding="utf-8")
    args = ["bench-fit", str(log), "--ki", "5.9", "--joint", "knee", "-o", str(tmp_path / "t.yaml")]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.stderr
    warned = [w for w in result.output.splitlines() if "angle column 'angle' has no unit" in w]
    assert len(warned) == 1 and "--angle-unit deg" in warned[0], result.output
    plain = tmp_path / "plain.csv"
    plain.write_text(_log(), encoding="utf-8")
    result = CliRunner().invoke(app, [*args[:1], str(plain), *args[2:]])
    assert result.exit_code == 0 and "has no unit" not in result.output


NAME = st.from_regex(r"[a-z][a-z_]{0,8}", fullmatch=True)


@given(
    data=st.integers(3, 40).flatmap(
        lambda n: st.lists(
            st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=n, max_size=n),
            min_size=2,
            max_size=5,
        )
    ),
    names=st.lists(NAME, min_size=5, max_size=5, unique=True),
    noted=st.sets(st.integers(0, 39)),
)
def test_a_trailing_column_mostly_empty_keeps_the_header_and_the_numbers(
    data: list[list[float]], names: list[str], noted: set[int]
) -> None:
    from toeid.io import read_table

    columns, n = names[: len(data)], len(data[0])
    rows = [
        ",".join([*(repr(col[i]) for col in data), "x" if i in noted else ""]) for i in range(n)
    ]
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "t.csv"
        path.write_text("\n".join([",".join([*columns, "notes"]), *rows]) + "\n", encoding="utf-8")
        table = read_table(path)
        assert table.header and list(table.names[: len(columns)]) == columns
        for j, col in enumerate(data):
            assert table.numbers(j).tolist() == col


def test_the_catalogue_counts() -> None:
    ids = [c.id for c in CATALOGUE]
    assert len(ids) == len(set(ids)) and len(FIXED) >= 20 and len(ALREADY_RIGHT) >= 24
