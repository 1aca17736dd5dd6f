"""Shared test setup: a non-interactive plotting backend and the shared real-data folder."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "data"
# Real logs recorded by others live beside the checkout, never inside it.
SHARED_REAL = REPO.parent / "shared" / "data" / "real"
