"""Hand-written C that ships inside every generated artifact (step driver, Newton loop, sparse LU)."""
from pathlib import Path

SOURCE_DIR = Path(__file__).resolve().parent


def source(name: str) -> Path:
    """Path of one of the shipped C files, e.g. ``source("ftcas_lu.c")``."""
    path = SOURCE_DIR / name
    if not path.is_file():
        raise FileNotFoundError(f"ftcas C runtime file {name!r} missing in {SOURCE_DIR}")
    return path
