"""Shared test setup: a non-interactive plotting backend and the shared real-data folder."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "data"
# Real logs recorded by others live beside the checkout, never inside it; TOEID_REAL_DATA
# points elsewhere (tests that need them skip when the folder is absent).
SHARED_REAL = Path(os.environ.get("TOEID_REAL_DATA", REPO.parent / "shared" / "data" / "real"))
