"""The ``ftcas`` console script: wires the subcommands and maps errors to exit codes.

Each subcommand is one module under ``ftcas/cli/`` with ``register(subparsers)``, which adds its
parser and sets ``run`` (``args -> exit code``) as default. A new command is a new module plus
one entry in :data:`COMMANDS`. Exit codes: 0 ok, 1 a run failed, 2 a user error.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from . import common
from .common import EXIT_FAILED, EXIT_OK, EXIT_USAGE

#: subcommand modules, in the order ``ftcas --help`` lists them
COMMANDS = ("cmd_inspect", "cmd_modes", "cmd_rig", "cmd_bench", "cmd_demo", "cmd_export", "cmd_estimate",
            "cmd_ocp", "cmd_fit")


def version() -> str:
    from importlib.metadata import PackageNotFoundError, version as dist_version

    def of(dist: str) -> str:
        try:
            return dist_version(dist)
        except PackageNotFoundError:     # running from a tree that is not installed
            return "unknown"
    return f"ftcas {of('ftcas')} (casadi {of('casadi')}, python {sys.version.split()[0]})"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ftcas",
        description="ftcas: an open, physics-based tire model of the FTire class "
                    "(equation-based components in CasADi, implicit Newmark, generated C).",
        epilog="Run 'ftcas COMMAND --help' for the options of a command. Exit codes: 0 ok, 1 a run failed, "
               "2 a usage or model error.")
    parser.add_argument("--version", action="version", version=version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    for name in COMMANDS:
        importlib.import_module(f"{__package__}.{name}").register(sub)
    return parser


def _error(message: str, hint: str | None, code: int, as_json: bool, kind: str) -> int:
    lines = str(message).strip().splitlines() or ["unknown error"]
    print(f"ftcas: error: {lines[0]}", file=sys.stderr)
    for extra in lines[1:]:           # compiler output and the like: keep it, indented
        print(f"  {extra}", file=sys.stderr)
    if hint:
        print(f"ftcas: hint: {hint}", file=sys.stderr)
    if as_json:
        common.print_json({"error": str(message).strip(), "type": kind, "hint": hint, "exit_code": code})
    return code


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)       # usage errors: argparse prints them and exits 2
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    as_json = bool(getattr(args, "json", False))
    debug = bool(os.environ.get("FTCAS_DEBUG"))

    from ..errors import FtcasError, ModelError, SimulationError
    from ..runtime.build import BuildError, compiler

    try:
        return int(args.run(args) or EXIT_OK)
    except KeyboardInterrupt:
        print("ftcas: interrupted", file=sys.stderr)
        return 130
    except SimulationError as exc:
        if debug:
            raise
        at = f" (t = {exc.time:g} s)" if exc.time is not None else ""
        return _error(f"{exc}{at}", "try a smaller step h or check the initial state and inputs",
                      EXIT_FAILED, as_json, "SimulationError")
    except common.RunFailed as exc:
        if debug:
            raise
        return _error(str(exc), exc.hint, EXIT_FAILED, as_json, "RunFailed")
    except BuildError as exc:
        if debug:
            raise
        try:
            compiler()
        except BuildError as missing:        # no C compiler: the user's environment
            return _error(str(missing), "install gcc (e.g. apt-get install gcc) or set CC", EXIT_USAGE,
                          as_json, "BuildError")
        return _error(str(exc), "the generated C did not compile: please report this with the model file",
                      EXIT_FAILED, as_json, "BuildError")
    except common.UserError as exc:
        if debug:
            raise
        return _error(str(exc), exc.hint, EXIT_USAGE, as_json, "UserError")
    except ModelError as exc:
        if debug:
            raise
        return _error(str(exc), "fix the model file: the message names the file, element, parameter or connection at fault",
                      EXIT_USAGE, as_json, "ModelError")
    except FtcasError as exc:
        if debug:
            raise
        return _error(str(exc), "check the command's arguments ('ftcas COMMAND --help')", EXIT_USAGE, as_json,
                      type(exc).__name__)
    except OSError as exc:               # unwritable output path, missing directory, ...
        if debug:
            raise
        return _error(f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc),
                      "check the file and directory names given", EXIT_USAGE, as_json, "OSError")


if __name__ == "__main__":
    sys.exit(main())
