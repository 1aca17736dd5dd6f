"""Reading and writing toeid's files: YAML parameter files, tables, atomic outputs."""

# The names load on first use, so importing one light module (``toeid.io.columns``, as
# the command line does for its unit choices) does not import numpy, pandas and yaml.

from __future__ import annotations

from typing import TYPE_CHECKING

from toeid.lazy import lazy_names

if TYPE_CHECKING:
    from toeid.io.atomic import (
        OUTPUT_MARKER,
        atomic_output_dir,
        atomic_write_bytes,
        atomic_write_text,
        check_inputs_outside,
        check_output_paths,
        check_written_by_toeid,
        sha256_file,
    )
    from toeid.io.lock import exclusive_lock
    from toeid.io.mapping import from_mapping
    from toeid.io.paramfile import (
        check_param_body,
        dump_yaml,
        load_yaml,
        read_param_file,
        write_param_file,
        write_yaml,
    )
    from toeid.io.paths import check_input_file
    from toeid.io.safeyaml import parse_yaml
    from toeid.io.staged import committed_count, staged_outputs
    from toeid.io.table import Table, read_table

__all__ = [
    "OUTPUT_MARKER",
    "Table",
    "atomic_output_dir",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_input_file",
    "check_inputs_outside",
    "check_output_paths",
    "check_param_body",
    "check_written_by_toeid",
    "committed_count",
    "dump_yaml",
    "exclusive_lock",
    "from_mapping",
    "load_yaml",
    "parse_yaml",
    "read_param_file",
    "read_table",
    "sha256_file",
    "staged_outputs",
    "write_param_file",
    "write_yaml",
]

_HOME = {
    "OUTPUT_MARKER": "atomic",
    "Table": "table",
    "atomic_output_dir": "atomic",
    "atomic_write_bytes": "atomic",
    "atomic_write_text": "atomic",
    "check_input_file": "paths",
    "check_inputs_outside": "atomic",
    "check_output_paths": "atomic",
    "check_param_body": "paramfile",
    "check_written_by_toeid": "atomic",
    "committed_count": "staged",
    "dump_yaml": "paramfile",
    "exclusive_lock": "lock",
    "from_mapping": "mapping",
    "load_yaml": "paramfile",
    "parse_yaml": "safeyaml",
    "read_param_file": "paramfile",
    "read_table": "table",
    "sha256_file": "atomic",
    "staged_outputs": "staged",
    "write_param_file": "paramfile",
    "write_yaml": "paramfile",
}

__getattr__, __dir__ = lazy_names(__name__, _HOME)
