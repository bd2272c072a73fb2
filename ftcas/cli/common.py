"""Helpers shared by the CLI commands: consoles, JSON output, user errors, model loading.

Conventions of every ``ftcas`` command:

* results go to stdout, progress and diagnostics to stderr;
* ``--json`` prints exactly one JSON object on stdout (also on failure: ``{"error": ...}``);
* exit codes: 0 ok, 1 a run failed (:class:`~ftcas.errors.SimulationError`, a failed build),
  2 a user error (bad arguments, bad or missing model file) with a one-line
  ``ftcas: error: ...`` message and a hint, never a traceback.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from ..errors import FtcasError

REPO_ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = REPO_ROOT / "models" / "examples"

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class UserError(FtcasError):
    """A mistake the user can fix, with a hint of what to do (exit code 2)."""

    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.hint = hint


class RunFailed(FtcasError):
    """A run that could not finish (exit code 1), other than a SimulationError."""

    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.hint = hint


# -- consoles -------------------------------------------------------------------------------
def stdout_console():
    from rich.console import Console
    # a pipe or file gets a fixed, wide layout instead of rich's 80 columns
    return Console(file=sys.stdout, width=None if sys.stdout.isatty() else 120, highlight=False)


def stderr_console():
    from rich.console import Console
    return Console(file=sys.stderr, stderr=True, highlight=False)


def _plain(obj):
    """JSON-able copy of ``obj``: numpy scalars and arrays, paths, non-finite floats (as null)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "tolist"):           # numpy scalar or array
        return _plain(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def print_json(obj: dict) -> None:
    sys.stdout.write(json.dumps(_plain(obj), indent=2) + "\n")
    sys.stdout.flush()


# -- arguments ------------------------------------------------------------------------------
def parse_value(text: str):
    """A command-line value: int, float, true/false, else the string itself."""
    low = text.strip().lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def key_value(text: str) -> tuple[str, object]:
    """argparse type of ``--option KEY=VALUE``."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key.isidentifier():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE (e.g. n=60), got {text!r}")
    return key, parse_value(value)


def int_list(text: str) -> list[int]:
    """argparse type of ``--counts 60,360``."""
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers (e.g. 60,360), got {text!r}") from None
    if not values or any(v < 1 for v in values):
        raise argparse.ArgumentTypeError(f"expected positive integers, got {text!r}")
    return values


def newton_options(tol: float | None):
    """NewtonOptions of a --newton-tol flag (None: the library's default); out of (0, 1) is a UserError."""
    from ..discretize.scheme import NewtonOptions
    if tol is None:
        return NewtonOptions()
    if not (0.0 < tol < 1.0):
        raise UserError(f"--newton-tol must lie in (0, 1), got {tol}", hint="e.g. --newton-tol 1e-6")
    return NewtonOptions(tol=tol, rtol=tol)


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def figure_path(text: str) -> Path:
    """argparse type of a plot file name: a supported image suffix."""
    path = Path(text)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a file name ending in "
                                         f"{', '.join(FIGURE_SUFFIXES)} (e.g. jacobian.png)")
    return path


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of tables")


# -- models ---------------------------------------------------------------------------------
def load_model(path: str | Path, options: dict | None = None):
    """The System of a model file, turning every mistake in it into a :class:`UserError`."""
    from ..io.model_files import load_system

    options = dict(options or {})
    path = Path(path)
    if not path.exists():
        raise UserError(f"{path}: no such model file",
                        hint=f"give the path of a .py set-up file, e.g. {_short(EXAMPLES / 'spring_chain.py')}")
    if path.is_dir():
        raise UserError(f"{path}: is a directory, not a model file",
                        hint=f"give the path of a .py set-up file, e.g. {_short(EXAMPLES / 'spring_chain.py')}")
    try:
        return load_system(path, **options)
    except FtcasError:
        raise
    except Exception as exc:     # the user's build_system(...) raised: report it, not a traceback
        call = ", ".join(f"{k}={v!r}" for k, v in options.items())
        raise UserError(f"{path}: build_system({call}) failed: {type(exc).__name__}: {exc}",
                        hint="check the --option values against build_system's signature in the model file "
                             "(FTCAS_DEBUG=1 shows the traceback)") from exc


def _short(path: Path) -> str:
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def example_path(name: str) -> Path:
    path = EXAMPLES / f"{name}.py"
    if not path.is_file():
        raise UserError(f"example model {name!r} not found at {path}",
                        hint="run ftcas from a source checkout (the examples live in models/examples)")
    return path


def timed(fn, *args, **kwargs):
    """(result, seconds) of one call, wall time by time.perf_counter."""
    import time
    start = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - start
