"""A catalogue of bad robot files, sampling steps and flag combinations to gait and predict.

Each is refused as tests/refusal.py says: exit 2, one ``error:`` line naming the file,
option or bound, no traceback, no file created or changed, inputs byte-for-byte
unchanged; and nothing is planned (the planner raises if it is reached). The robot files
are read once, by ``toeid.robot.load_robot``, for every command: gait, predict, export
and sweep all see the same checks. The large URDFs are generated here.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from conftest import DATA
from refusal import assert_refused

from toeid.robot.checks import MAX_URDF_BYTES, MAX_URDF_DEPTH, MAX_URDF_LINKS

ROBOT = (DATA / "robots" / "surena3_like.yaml").read_text(encoding="utf-8")
URDF = (DATA / "robots" / "surena3_like.urdf").read_text(encoding="utf-8")
CLIP = str(DATA / "video" / "toe_vibration_240fps.mp4")
TOE = (
    "schema: toeid/toe/1\ntoe_joint:\n  stiffness: 0.6938\n  damping: 0.0004\n"
    "  inertia: 1.906e-4\n  natural_frequency: 60.3324\n  damping_ratio: 0.0181\n"
)
TRANSMISSION = (
    "schema: toeid/transmission/1\njoints:\n"
    "  knee: {torque_constant: 5.9, inertia: 0.787, viscous: 5.375, coulomb: 2.852}\n"
)
# The shipped robot file, reading the URDF beside it in the case's folder.
ROBOT_R = ROBOT.replace("urdf: surena3_like.urdf", "urdf: r.urdf")


def chained(n: int) -> Callable[[], str]:
    """The shipped URDF with ``n`` massless links chained by fixed joints under the torso."""

    def text() -> str:
        parts, parent = [], "torso"
        for i in range(n):
            parts.append(
                f'  <link name="c{i}"/>\n  <joint name="cj{i}" type="fixed">'
                f'<parent link="{parent}"/><child link="c{i}"/>'
                '<origin xyz="0 0 0.001" rpy="0 0 0"/></joint>\n'
            )
            parent = f"c{i}"
        return URDF.replace("</robot>", "".join(parts) + "</robot>")

    return text


def _urdf(old: str, new: str) -> str:
    assert old in URDF
    return URDF.replace(old, new, 1)


@dataclass(frozen=True)
class Case:
    """One bad input: the command line (``{d}`` is the case's folder) and what it names."""

    id: str
    args: tuple[str, ...]
    names: tuple[str, ...]
    files: dict[str, str | Callable[[], str]] = field(default_factory=dict)


def gait(id: str, *args: str, names: tuple[str, ...], **files: str | Callable[[], str]) -> Case:
    return Case(id, ("gait", "-o", "{d}/out", "--no-plots", *args), names, files)


def predict(id: str, *args: str, names: tuple[str, ...], **files: str | Callable[[], str]) -> Case:
    base = ("predict", "--toe", "{d}/toe.yaml", "--transmission", "{d}/tr.yaml")
    return Case(
        id,
        (*base, "-o", "{d}/out", "--no-plots", *args),
        names,
        {"toe.yaml": TOE, "tr.yaml": TRANSMISSION, **files},
    )


def export(id: str, *args: str, names: tuple[str, ...], **files: str | Callable[[], str]) -> Case:
    base = ("export", "--robot", "{d}/robot.yaml", "--transmission", "{d}/tr.yaml")
    return Case(id, (*base, *args), names, {"tr.yaml": TRANSMISSION, **files})


def robot(id: str, urdf: str | Callable[[], str], names: tuple[str, ...]) -> Case:
    """``toeid gait --robot`` on the shipped robot file with another URDF."""
    return gait(
        id, "--robot", "{d}/robot.yaml", names=names, **{"robot.yaml": ROBOT_R, "r.urdf": urdf}
    )


DEEP = ("r.urdf", f"{MAX_URDF_DEPTH} joints deep")
LARGE = ("r.urdf", f"more than the {MAX_URDF_LINKS:,}")
ROBOT_FILES: dict[str, str | Callable[[], str]] = {"robot.yaml": ROBOT_R, "r.urdf": chained(20_000)}
ROBOT_FILES_1000: dict[str, str | Callable[[], str]] = {
    "robot.yaml": ROBOT_R,
    "r.urdf": chained(1000),
}
ROBOT_ON_PROC = ROBOT.replace("urdf: surena3_like.urdf", "urdf: /proc/self/mem")

CATALOGUE = [
    # Trees too large or too deep for Pinocchio and MuJoCo (which crash with SIGSEGV on
    # 20,000 chained links, and the MJCF export recursed on 1,000): every command.
    robot("urdf-chain-20000", chained(20_000), names=LARGE),
    robot("urdf-chain-1000", chained(1000), names=LARGE),
    robot("urdf-chain-deep", chained(MAX_URDF_DEPTH + 10), names=DEEP),
    robot(
        "urdf-joints-1024",
        URDF.replace("</robot>", '<joint name="x" type="fixed"/>\n' * 1001 + "</robot>"),
        names=("r.urdf", "1,024 <joint> elements"),
    ),
    robot(
        "urdf-over-16-mib",
        lambda: URDF.replace("</robot>", "<!--" + "x" * MAX_URDF_BYTES + "--></robot>"),
        names=("r.urdf", f"more than {MAX_URDF_BYTES:,} bytes"),
    ),
    predict("predict-chain-20000", "--robot", "{d}/robot.yaml", names=LARGE, **ROBOT_FILES),
    export("export-chain-1000", "-o", "{d}/m.xml", names=LARGE, **ROBOT_FILES_1000),
    export(
        "export-urdf-chain-20000",
        "--format",
        "urdf",
        "-o",
        "{d}/m.urdf",
        names=LARGE,
        **ROBOT_FILES,
    ),
    Case(
        "sweep-chain-20000",
        ("sweep", "{d}/d.yaml", "-o", "{d}/out", "--workers", "1", "--no-plots"),
        LARGE,
        {"d.yaml": "schema: toeid/sweep/1\nrobot: robot.yaml\naxes:\n  stiffness: 1,2\n"}
        | ROBOT_FILES,
    ),
    # Numbers the C++ URDF parser would complain about on the terminal, line after line.
    robot(
        "urdf-origin-nan",
        _urdf('<origin xyz="0 0 0.05" rpy="0 0 0"/>', '<origin xyz="0 0 nan" rpy="0 0 0"/>'),
        names=("r.urdf", "joint 'torso_fixed'", "xyz", "3 finite numbers"),
    ),
    robot(
        "urdf-origin-inf",
        _urdf('<origin xyz="0 0 0.05" rpy="0 0 0"/>', '<origin xyz="0 0 0.05" rpy="inf 0 0"/>'),
        names=("r.urdf", "rpy", "finite"),
    ),
    robot(
        "urdf-origin-two-numbers",
        _urdf('<origin xyz="0 0 0.05" rpy="0 0 0"/>', '<origin xyz="0 0.05" rpy="0 0 0"/>'),
        names=("r.urdf", "'0 0.05'", "3 finite numbers"),
    ),
    robot(
        "urdf-mass-text",
        _urdf('<mass value="', '<mass value="heavy'),
        names=("r.urdf", "<mass value=", "a finite number"),
    ),
    robot(
        "urdf-unknown-joint-type",
        _urdf('type="fixed"', 'type="bogus"'),
        names=("r.urdf", "Pinocchio cannot read it", "bogus"),
    ),
    # Files that exist but cannot be read (EIO).
    gait(
        "robot-urdf-proc-self-mem",
        "--robot",
        "{d}/robot.yaml",
        names=("/proc/self/mem", "cannot be read"),
        **{"robot.yaml": ROBOT_ON_PROC},
    ),
    gait(
        "toe-proc-self-mem", "--toe", "/proc/self/mem", names=("/proc/self/mem", "cannot be read")
    ),
    gait("gait-proc-self-mem", "--gait", "/proc/self/mem", names=("/proc/self/mem",)),
    gait("robot-proc-self-mem", "--robot", "/proc/self/mem", names=("/proc/self/mem",)),
    Case(
        "transmission-proc-self-mem",
        ("predict", "--toe", "{d}/toe.yaml", "--transmission", "/proc/self/mem", "-o", "{d}/o"),
        ("/proc/self/mem", "cannot be read"),
        {"toe.yaml": TOE},
    ),
    # Sampling steps: out of range, or a walk larger than memory allows (the one check
    # GaitParams.sampled; gait and sweep refused 1e-9 already, predict now too).
    predict("predict-dt-1e-9", "--dt", "1e-9", names=("--dt 1e-09", "1e-05")),
    predict("predict-dt-1e-5", "--dt", "1e-5", names=("--dt 1e-05", "904,001 samples", "GB")),
    predict(
        "predict-compare-dt-5e-5",
        "--dt",
        "5e-5",
        "--compare-rigid",
        names=("--dt 5e-05", "180,801 samples", "GB"),
    ),
    gait("gait-dt-1e-5", "--dt", "1e-5", names=("--dt 1e-05", "904,001 samples", "GB")),
    # Flags that cannot both apply.
    predict(
        "trajectory-and-dt",
        "--trajectory",
        "{d}/joints.csv",
        "--dt",
        "1e-3",
        names=("--dt", "--trajectory"),
        **{"joints.csv": "t_s\n0\n"},
    ),
    predict(
        "trajectory-and-gait",
        "--trajectory",
        "{d}/joints.csv",
        "--gait",
        "{d}/g.yaml",
        names=("--gait", "--trajectory"),
        **{
            "joints.csv": "t_s\n0\n",
            "g.yaml": (DATA / "gaits" / "paper_experiment.yaml").read_text(),
        },
    ),
    gait(
        "rigid-feet-and-toe",
        "--rigid-feet",
        "--toe",
        "{d}/toe.yaml",
        names=("--rigid-feet", "--toe"),
        **{"toe.yaml": TOE},
    ),
    # video: a clip end before the clip starts.
    Case(
        "video-end-negative",
        ("video", CLIP, "--inertia", "1.906e-4", "--end", "-1", "-o", "{d}/t.yaml"),
        ("--end", "> 0 s", "-1"),
    ),
    Case(
        "video-end-zero",
        ("video", CLIP, "--inertia", "1.906e-4", "--end", "0", "-o", "{d}/t.yaml"),
        ("--end", "> 0 s"),
    ),
]


def _make(d: Path, files: dict[str, str | Callable[[], str]]) -> None:
    for name, content in files.items():
        path = d / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(content() if callable(content) else content, encoding="utf-8")


@pytest.fixture
def no_planning(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make planning a walk fail the test: a refusal comes before any work."""
    import toeid.gait

    def plan_walk(*args: object, **kwargs: object) -> None:
        raise AssertionError("the walk was planned before the input was refused")

    monkeypatch.setattr(toeid.gait, "plan_walk", plan_walk)


@pytest.mark.parametrize("case", CATALOGUE, ids=[c.id for c in CATALOGUE])
def test_a_bad_robot_step_or_flag_is_refused_in_one_line_and_changes_nothing(
    tmp_path: Path, case: Case, no_planning: None, capfd: pytest.CaptureFixture[str]
) -> None:
    _make(tmp_path, case.files)
    args = [a.replace("{d}", str(tmp_path)) for a in case.args]
    assert_refused(args, watch=[tmp_path], names=case.names)
    # Nothing reached the terminal behind the runner's back (the URDF parser writes to
    # file descriptor 2 directly).
    assert capfd.readouterr().err == ""


def test_a_chain_just_inside_the_depth_bound_loads_and_exports(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from toeid.robot import load_robot
    from toeid_cli.main import app

    # pelvis (0), torso (1), then c0 at depth 2: the last of n links lies n + 1 deep
    _make(
        tmp_path,
        {"robot.yaml": ROBOT_R, "r.urdf": chained(MAX_URDF_DEPTH - 1), "tr.yaml": TRANSMISSION},
    )
    model = load_robot(tmp_path / "robot.yaml").model
    assert model.existFrame(f"c{MAX_URDF_DEPTH - 2}")
    args = ["export", "--robot", str(tmp_path / "robot.yaml"), "--transmission"]
    args += [str(tmp_path / "tr.yaml"), "-o", str(tmp_path / "m.xml")]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert f'name="c{MAX_URDF_DEPTH - 2}"' in (tmp_path / "m.xml").read_text(encoding="utf-8")


def test_the_memory_a_walk_needs_is_stated_and_bounded_unless_forced(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    import toeid.gait.params as params
    from toeid.errors import ParameterError
    from toeid.gait import read_gait_file

    monkeypatch.setattr(params, "available_memory", lambda: 10**12)
    monkeypatch.setattr(params, "memory_bound", lambda: 2 * params.MEMORY_NOTE)
    gait = read_gait_file()
    per_sample = 1.5 * params.MEMORY_NOTE / gait.samples()  # between the note and the bound
    with caplog.at_level(logging.WARNING, logger="toeid"):
        assert gait.sampled(None, bytes_per_sample=per_sample) == gait
    assert f"{gait.samples():,} samples" in caplog.text and "1.5 GB of memory" in caplog.text
    with pytest.raises(ParameterError, match=r"more than the 2 GB run without force=True") as info:
        gait.sampled(None, bytes_per_sample=3 * per_sample)
    assert info.value.key == "dt"
    assert gait.sampled(None, bytes_per_sample=3 * per_sample, force=True) == gait
    # never beyond what the machine has, forced or not
    monkeypatch.setattr(params, "available_memory", lambda: params.MEMORY_NOTE)
    with pytest.raises(ParameterError, match=r"GB available"):
        gait.sampled(None, bytes_per_sample=per_sample, force=True)


def test_the_memory_bound_is_a_quarter_of_the_ram_at_most(monkeypatch: pytest.MonkeyPatch) -> None:
    import toeid.gait.params as params

    monkeypatch.setattr(params, "physical_memory", lambda: 8_000_000_000)
    assert params.memory_bound() == 2_000_000_000
    monkeypatch.setattr(params, "physical_memory", lambda: 10**12)
    assert params.memory_bound() == params.MAX_MEMORY


@pytest.mark.parametrize("command", ["gait", "predict"])
def test_force_runs_a_walk_over_the_memory_bound(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, command: str
) -> None:
    from typer.testing import CliRunner

    import toeid.gait.params as params
    from toeid_cli.main import app

    gait = (DATA / "gaits" / "paper_experiment.yaml").read_text(encoding="utf-8")
    for key, value in {"steps": 2, "start_time": 0.3, "stop_time": 0.3, "dt": 0.01}.items():
        gait = re.sub(rf"^{key}:\s*\S+", f"{key}: {value}", gait, flags=re.M)
    _make(tmp_path, {"g.yaml": gait, "toe.yaml": TOE, "tr.yaml": TRANSMISSION})
    monkeypatch.setattr(params, "memory_bound", lambda: 1000)
    args = [command, "--gait", str(tmp_path / "g.yaml"), "--no-plots"]
    if command == "predict":
        args += ["--toe", str(tmp_path / "toe.yaml"), "--transmission", str(tmp_path / "tr.yaml")]
    assert_refused([*args, "-o", str(tmp_path / "a")], watch=[tmp_path], names=("--force",))
    result = CliRunner().invoke(app, [*args, "-o", str(tmp_path / "b"), "--force"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "b" / "joints.csv").is_file()
