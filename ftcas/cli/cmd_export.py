"""``ftcas export clib MODEL.tir -o DIR``: a self-contained C project of a tire.

DIR gets the generated kernels and model data, the runtime, the tire-level API (``ftcas_tire.h``),
a Makefile and a CMakeLists.txt building ``libftcas_tire.a`` / ``libftcas_tire.so`` and the
example host ``example``, and a README.txt. Building it needs only a C99 compiler and libm.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from .common import UserError, add_json_flag, newton_options, positive_int, print_json, stderr_console, stdout_console

HELP = "export a tire: a self-contained C library (clib) or a co-simulation FMU (fmu)"


def register(subparsers) -> None:
    p = subparsers.add_parser("export", help=HELP, description=HELP + ".")
    sub = p.add_subparsers(dest="target", metavar="TARGET", title="targets")
    c = sub.add_parser(
        "clib", help="C project: library (static + shared), tire-level API, example host, Makefile, CMake",
        description="Write a self-contained C project of a tire into DIR: generated kernels and model data, the "
                    "ftcas runtime, ftcas_tire.h/.c (create, set_rim, settle, step, hub_wrench), a Makefile and "
                    "CMakeLists.txt building libftcas_tire.a, libftcas_tire.so and the example host, a README.txt.",
        epilog="example: ftcas export clib models/passenger_205_55R16.tir -o out/clib && make -C out/clib && "
               "out/clib/example 0.296 10 100 2e-4")
    c.add_argument("model", metavar="MODEL", help="tire property file (.tir)")
    c.add_argument("-o", "--output", required=True, metavar="DIR", help="directory to write (created if needed)")
    add_numerics_flags(c, "compiled into the kernels (default flat); soft soil: soil:SOIL "
                          "(ftcas.road.soil.soil_from_spec, e.g. soil:sandy_loam or soil:clay:rebound=0.05), with its "
                          "ground memory (ruts) in the library")
    add_json_flag(c)
    c.set_defaults(run=run_clib)
    from .cmd_export_fmu import add_fmu_parser
    add_fmu_parser(sub)
    p.set_defaults(run=lambda args: (_ for _ in ()).throw(
        UserError("export: give a target", hint="ftcas export clib MODEL.tir -o DIR")))


def add_numerics_flags(parser: argparse.ArgumentParser, road_help: str) -> None:
    """The exported tire's numerics and road (``export clib`` and ``export fmu``)."""
    parser.add_argument("--segments", type=positive_int, metavar="N", help="belt segments (default: the file's)")
    parser.add_argument("--shapes", type=int, metavar="X",
                        help="lateral shape functions per segment (default: the file's)")
    parser.add_argument("--blocks", type=positive_int, metavar="B", help="tread blocks per segment (default: the file's)")
    parser.add_argument("--strips", type=positive_int, metavar="S", help="tread strips (default: the file's)")
    parser.add_argument("--newton-tol", type=float, metavar="TOL",
                        help="Newton tolerance in each unknown's nominal (default 1e-10; looser, e.g. 1e-6: corrections "
                             "below 1 nm, is cheaper, and the blocks' stick / slide decisions may differ: see the README)")
    parser.add_argument("--road", default="flat", metavar="SPEC",
                        help="road spec (ftcas.road.surfaces.road_from_spec), " + road_help)


def export_tire(args):
    """The tire of an export command's MODEL, numerics flags and --road; user mistakes are UserErrors."""
    from ..errors import ModelError
    from ..road.soil import soil_from_spec
    from ..road.surfaces import road_from_spec
    from ..tire.model import Tire

    path = Path(args.model)
    hint = "give a tire property file, e.g. models/passenger_205_55R16.tir"
    if path.suffix.lower() != ".tir":
        raise UserError(f"{path}: not a tire property file (suffix {path.suffix or 'none'!r})", hint=hint)
    if not path.is_file():
        raise UserError(f"{path}: no such tire property file", hint=hint)
    if args.shapes is not None and args.shapes < 0:
        raise UserError(f"--shapes must be >= 0, got {args.shapes}")
    newton = newton_options(args.newton_tol)
    kind, _, rest = args.road.partition(":")
    try:
        # soft soil (ftcas.road.soil): the soil's values are kernel parameters and its ground memory model data
        road = soil_from_spec(rest) if kind.strip().lower() == "soil" else road_from_spec(args.road)
    except ModelError as exc:
        raise UserError(f"--road: {exc}", hint="e.g. --road flat, --road cleat:height=0.01,width=0.02,x0=1.0 or "
                                               "--road soil:sandy_loam") from None
    tire = Tire.from_file(path, segments=args.segments, shapes=args.shapes, blocks=args.blocks, strips=args.strips,
                          road=road, newton=newton)
    if not tire.params.has_tread:
        raise UserError(f"{path}: no [FTCAS_TREAD] section: the exported tire needs road contact", hint=hint)
    return tire


def run_clib(args: argparse.Namespace) -> int:
    from ..generators.clib import export_clib

    tire = export_tire(args)
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UserError(f"{out}: exists and is not a directory", hint="give a directory for -o")
    stderr_console().print(f"[dim]export clib: {tire.name}, {tire.flat.nx} unknowns, road {args.road}[/dim]")
    files = export_clib(tire, out, road_spec=args.road)
    if args.json:
        print_json({"directory": str(out), "files": sorted(f.name for f in files), "unknowns": tire.flat.nx,
                    "inputs": tire.flat.input_names, "outputs": tire.flat.global_output_names,
                    "unloaded_radius_m": tire.unloaded_radius})
    else:
        con = stdout_console()
        con.print(f"wrote {len(files)} files to {out}: build with 'make -C {out}' (or cmake), "
                  f"run '{out}/example HEIGHT SPEED STEPS H'")
    return 0
