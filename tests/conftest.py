"""Shared test set-up: -O1 builds and one compile cache for the whole run (and later runs)."""
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("FTCAS_OPT", "-O1")
os.environ.setdefault("FTCAS_CACHE", str(ROOT / "build" / "test-cache"))
