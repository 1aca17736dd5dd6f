"""Reading and writing toeid's files: YAML parameter files, tables, atomic outputs."""

from toeid.io.atomic import (
    OUTPUT_MARKER,
    atomic_output_dir,
    atomic_write_bytes,
    atomic_write_text,
    check_inputs_outside,
    check_output_paths,
    sha256_file,
)
from toeid.io.mapping import from_mapping
from toeid.io.paramfile import (
    check_param_body,
    dump_yaml,
    load_yaml,
    read_param_file,
    write_param_file,
    write_yaml,
)
from toeid.io.safeyaml import parse_yaml
from toeid.io.table import Table, read_table

__all__ = [
    "OUTPUT_MARKER",
    "Table",
    "atomic_output_dir",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_inputs_outside",
    "check_output_paths",
    "check_param_body",
    "dump_yaml",
    "from_mapping",
    "load_yaml",
    "parse_yaml",
    "read_param_file",
    "read_table",
    "sha256_file",
    "write_param_file",
    "write_yaml",
]
