"""A catalogue of bad inputs to ``toeid simulate``.

Refusals are checked as tests/refusal.py says: exit 2, one ``error:`` line naming the
option, the value or the file, no traceback, nothing created or changed. Every case is
refused before the simulation starts.
"""

from __future__ import annotations

import pytest
import yaml
from export_files import write_robot
from refusal import assert_refused
from test_sweep_design import write_design


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("inputs")
    write_design(folder, {"stiffness": "0.7"})
    gait = yaml.safe_load((folder / "gait.yaml").read_text(encoding="utf-8"))
    (folder / "gait_typo.yaml").write_text(
        yaml.safe_dump({**gait, "stride_lenght": 0.3}), encoding="utf-8"
    )
    toeless = folder / "toeless"
    toeless.mkdir()
    write_robot(toeless, rigid=True)
    return folder


def _args(folder, out, *extra, toe="toe.yaml", transmission="transmission.yaml"):
    return [
        "simulate",
        "--toe",
        str(folder / toe),
        "--transmission",
        str(folder / transmission),
        "-o",
        str(out),
        *extra,
    ]


CASES = [
    # options out of range or not numbers
    ("kp-scale-negative", ["--kp-scale", "-1"], ["--kp-scale", "-1"]),
    ("kp-scale-inf", ["--kp-scale", "inf"], ["--kp-scale", "inf"]),
    ("bandwidth-zero", ["--bandwidth", "0"], ["--bandwidth"]),
    ("bandwidth-above-100-hz", ["--bandwidth", "1000"], ["--bandwidth", "100"]),
    ("weld-shorter-than-two-steps", ["--weld-timeconst", "0.001"], ["--weld-timeconst"]),
    ("weld-too-long", ["--weld-timeconst", "20"], ["--weld-timeconst", "10"]),
    ("ds-split-unknown", ["--ds-split", "best"], ["--ds-split", "best"]),
    ("friction-zero", ["--friction", "0"], ["--friction"]),
    ("friction-nan", ["--friction", "nan"], ["--friction"]),
    ("dt-nan", ["--dt", "nan"], ["--dt"]),
    ("dt-too-coarse", ["--dt", "0.5"], ["--dt", "0.1"]),
    ("dt-too-fine-for-memory", ["--dt", "1e-5"], ["--dt", "GB"]),
    # the film
    ("video-not-mp4", ["--video", "{d}/walk.avi"], ["--video", "walk.avi", ".mp4"]),
    ("video-no-suffix", ["--video", "{d}/walk"], ["--video", ".mp4"]),
    ("video-is-an-input", ["--video", "{d}/toe.yaml"], ["--video"]),
    ("video-in-a-missing-folder", ["--video", "{d}/nowhere/walk.mp4"], ["--video", "nowhere"]),
    ("video-is-a-folder", ["--video", "{d}/toeless"], ["--video"]),
    # files
    ("gait-missing", ["--gait", "missing.yaml"], ["missing.yaml"]),
    ("gait-unknown-key", ["--gait", "{d}/gait_typo.yaml"], ["stride_lenght"]),
    ("robot-without-toes", ["--robot", "{d}/toeless/robot.yaml"], ["toe"]),
    (
        "robot-without-toes-compare-rigid",
        ["--robot", "{d}/toeless/robot.yaml", "--compare-rigid"],
        ["toe"],
    ),
]


@pytest.mark.parametrize(("extra", "names"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_a_bad_option_or_file_is_refused_in_one_line_with_nothing_written(
    files, tmp_path, extra, names
):
    out = tmp_path / "out"
    extra = [e.replace("{d}", str(files)) for e in extra]
    assert_refused(_args(files, out, *extra), watch=[files, tmp_path], names=names)
    assert not out.exists()


def test_a_missing_toe_file_is_named(files, tmp_path):
    out = tmp_path / "out"
    assert_refused(_args(files, out, toe="nope.yaml"), watch=[files, tmp_path], names=["nope.yaml"])


def test_a_transmission_file_given_as_the_toe_is_refused(files, tmp_path):
    out = tmp_path / "out"
    assert_refused(
        _args(files, out, toe="transmission.yaml"),
        watch=[files, tmp_path],
        names=["transmission.yaml"],
    )


@pytest.mark.parametrize("target", ["toe.yaml", "transmission.yaml", "gait.yaml"])
def test_an_output_folder_that_is_an_input_is_refused(files, target):
    assert_refused(
        _args(files, files / target, "--gait", str(files / "gait.yaml")),
        watch=[files],
        names=["-o"],
    )


def test_a_film_inside_the_output_folder_is_refused(files, tmp_path):
    out = tmp_path / "out"
    assert_refused(
        _args(files, out, "--video", str(out / "walk.mp4")),
        watch=[files, tmp_path],
        names=["--video"],
    )


def test_an_output_folder_that_toeid_did_not_write_is_refused(files, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n", encoding="utf-8")
    assert_refused(_args(files, out), watch=[files, tmp_path], names=["-o"])
