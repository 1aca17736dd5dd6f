"""The predict output writer: CSV tables from named columns, without pandas."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd

from toeid.dynamics.writer import write_csv


def test_csv_from_columns_matches_the_frame_form_byte_for_byte(tmp_path):
    rng = np.random.default_rng(3)
    x = rng.normal(size=300) * 10.0 ** rng.integers(-9, 9, size=300)
    x[[0, 7, 299]] = np.nan
    cols = {
        "t_s": np.arange(300) * 1e-3,
        "x": x,
        "n": np.arange(300, dtype=np.int64) - 150,
        "flag": x > 0,
        "label": np.where(x > 0, "sole", "swing"),
    }
    write_csv(cols, tmp_path / "cols.csv")
    write_csv(pd.DataFrame(cols), tmp_path / "frame.csv")
    assert (tmp_path / "cols.csv").read_bytes() == (tmp_path / "frame.csv").read_bytes()
    back = pd.read_csv(tmp_path / "cols.csv")
    np.testing.assert_array_equal(back["x"].to_numpy(), x)
    assert back["n"].tolist() == cols["n"].tolist()
    assert back["label"].tolist() == cols["label"].tolist()
    assert back["flag"].tolist() == cols["flag"].tolist()


def test_writing_columns_does_not_import_pandas(tmp_path):
    code = (
        "import sys, numpy as np\n"
        "from toeid.dynamics.writer import write_csv\n"
        f"write_csv({{'a': np.array([1.5, np.nan]), 'b': np.array(['x', 'é'])}}, {str(tmp_path / 'a.csv')!r})\n"
        "assert 'pandas' not in sys.modules, 'pandas imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    assert (tmp_path / "a.csv").read_text(encoding="utf-8").splitlines() == ["a,b", "1.5,x", ",é"]
