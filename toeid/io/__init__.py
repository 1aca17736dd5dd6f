"""Reading and writing toeid's files: validated YAML parameter files, atomic outputs."""

from toeid.io.atomic import (
    OUTPUT_MARKER,
    atomic_output_dir,
    atomic_write_bytes,
    atomic_write_text,
    check_inputs_outside,
    check_output_paths,
    sha256_file,
)
from toeid.io.paramfile import (
    check_param_body,
    dump_yaml,
    from_mapping,
    load_yaml,
    parse_yaml,
    read_param_file,
    write_param_file,
    write_yaml,
)
from toeid.io.table import numeric_columns, read_csv_table

__all__ = [
    "OUTPUT_MARKER",
    "atomic_output_dir",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_inputs_outside",
    "check_output_paths",
    "check_param_body",
    "dump_yaml",
    "from_mapping",
    "load_yaml",
    "numeric_columns",
    "parse_yaml",
    "read_csv_table",
    "read_param_file",
    "sha256_file",
    "write_param_file",
    "write_yaml",
]
