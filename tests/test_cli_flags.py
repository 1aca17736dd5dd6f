"""cli.flags: the library's option keywords become the command's flags."""

from __future__ import annotations

import pytest

from toeid.errors import OutputError, ParameterError
from toeid.io import atomic_output_dir, check_output_paths
from toeid_cli.flags import OUT_DIR_FLAGS, flags_in_errors, with_flags


def test_a_refused_output_folder_names_out_dir_in_the_library_and_o_in_the_cli(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    with pytest.raises(OutputError) as lib, atomic_output_dir(mine):
        pass
    assert str(lib.value).startswith(f"out_dir {mine} already holds files")
    with pytest.raises(OutputError) as cli, flags_in_errors(OUT_DIR_FLAGS), atomic_output_dir(mine):
        pass
    assert str(cli.value).startswith(f"-o {mine} already holds files")
    assert "out_dir" not in str(cli.value)


def test_an_output_named_by_keyword_is_named_by_its_flag(tmp_path):
    src = tmp_path / "t.yaml"
    with pytest.raises(ParameterError) as err, flags_in_errors({"output": "-o"}):
        check_output_paths({"output": src}, [src])
    assert str(err.value) == f"-o {src} is one of the input files; choose another name"
    assert err.value.key == "output"


def test_a_bare_out_dir_keyword_becomes_the_flag():
    message = "out/.partial: cannot create (Permission denied); choose a writable out_dir"
    assert with_flags(message, OUT_DIR_FLAGS).endswith("choose a writable -o")


def test_a_warning_logged_inside_names_the_flag_and_only_inside():
    import io
    import logging

    log = logging.getLogger("toeid")
    stream = io.StringIO()
    handler = logging.StreamHandler(stream)
    log.addHandler(handler)
    try:
        with flags_in_errors({"rigid_feet": "--rigid-feet"}):
            log.warning("rigid_feet: the toe file's K and C are not used")
        log.warning("rigid_feet: after the block")
    finally:
        log.removeHandler(handler)
    lines = stream.getvalue().splitlines()
    assert lines == [
        "--rigid-feet: the toe file's K and C are not used",
        "rigid_feet: after the block",
    ]
