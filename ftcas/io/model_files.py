"""Find and load model files.

A model file is either a tire property file (``.tir``, added with the tire components) or a
Python set-up file (``.py``) defining ``build_system(**options) -> System``, the form of the
example set-ups in ``models/examples``.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

from ..errors import FtcasError, ModelError


def load_system(path: str | Path, **options):
    """The :class:`~ftcas.modeling.system.System` described by a model file."""
    path = Path(path)
    if not path.is_file():
        raise FtcasError(f"{path}: no such model file")
    if path.suffix == ".py":
        spec = importlib.util.spec_from_file_location(f"ftcas_model_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(module)
        except FtcasError:
            raise
        except Exception as exc:  # a user's set-up file: report where, not a traceback
            raise ModelError(f"{path}: cannot load set-up file: {type(exc).__name__}: {exc}") from None
        build = getattr(module, "build_system", None)
        if build is None:
            raise ModelError(f"{path}: a Python model file must define build_system(**options)")
        import inspect
        accepted = [n for n in inspect.signature(build).parameters]
        unknown = sorted(set(options) - set(accepted))
        if unknown and not any(p.kind == p.VAR_KEYWORD for p in inspect.signature(build).parameters.values()):
            raise ModelError(f"{path}: unknown option(s) {unknown}; build_system accepts {accepted}")
        try:
            return build(**options)
        except FtcasError:
            raise
        except (TypeError, ValueError) as exc:
            raise ModelError(f"{path}: build_system({', '.join(f'{k}={v!r}' for k, v in options.items())}) "
                             f"failed: {exc}") from None
    raise ModelError(f"{path}: unknown model file type {path.suffix!r} (expected .py)")
