"""``ftcas export fmu MODEL.tir -o tire.fmu [--fmi 2|3]``: a tire as a co-simulation FMU.

:func:`add_fmu_parser` adds the ``fmu`` target to the subparsers of ``ftcas export``
(``ftcas/cli/cmd_export.py``); :func:`register` creates an ``export`` command with only this target,
for a parser without ``cmd_export``.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from .common import UserError, add_json_flag, print_json, stderr_console, stdout_console

HELP = "co-simulation FMU (FMI 2.0 or 3.0): rim pose and velocities in, forces and moments on the rim out"
DESCRIPTION = (
    "Write a tire as a co-simulation FMU: modelDescription.xml, the C sources (generated kernels, model "
    "data, ftcas runtime, FMI wrapper) and a linux x86-64 binary. Inputs: rim_pos_x/y/z (m), rim_rot_11 .. "
    "rim_rot_33 (rim -> global rotation, row-major), rim_vel_x/y/z (m/s), rim_omega_x/y/z (rad/s), "
    "inflation_pressure (Pa), road_friction_scale, tread_temperature (K); start values: upright at the origin on "
    "the road, unloaded. Outputs: force_x/y/z (N), moment_x/y/z (N m) of the tire on the rim (rim centre, global "
    "frame), contact_force_x/y/z, contact_blocks. Parameters: internal_step (s), settle_at_start, road (0 = the "
    "road given by --road, compiled in).")


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def add_fmu_parser(export_subparsers) -> argparse.ArgumentParser:
    """Add ``fmu`` to the subparsers of ``ftcas export``; returns its parser."""
    f = export_subparsers.add_parser(
        "fmu", help=HELP, description=DESCRIPTION,
        epilog="example: ftcas export fmu models/passenger_205_55R16.tir -o tire.fmu --fmi 3 --segments 60")
    f.add_argument("model", metavar="MODEL", help="tire property file (.tir)")
    f.add_argument("-o", "--output", required=True, metavar="FMU", help="FMU file to write (e.g. tire.fmu)")
    f.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    from .cmd_export import add_numerics_flags
    add_numerics_flags(f, "compiled in; the FMU's road parameter 0 selects it (default flat); soft soil: soil:SOIL "
                          "(e.g. soil:sandy_loam), with its ground memory (ruts) in the FMU")
    f.add_argument("--internal-step", type=_positive_float, default=2e-4, metavar="H",
                   help="default of the FMU's internal_step parameter in s (default 2e-4)")
    f.add_argument("--identifier", metavar="NAME", help="model identifier (default: the tire's name)")
    add_json_flag(f)
    f.set_defaults(run=run_fmu)
    return f


def run_fmu(args: argparse.Namespace) -> int:
    from .cmd_export import export_tire as _tire
    from ..generators.fmu import FmuExportError, export_fmu

    out = Path(args.output)
    if out.is_dir():
        raise UserError(f"{out}: is a directory", hint="give a file name for -o, e.g. tire.fmu")
    if not out.parent.is_dir():
        raise UserError(f"{out.parent}: no such directory", hint="create it first or give another -o")
    if args.identifier is not None and not args.identifier.isidentifier():
        raise UserError(f"--identifier {args.identifier!r} is not a C identifier", hint="e.g. --identifier my_tire")
    tire = _tire(args)
    stderr_console().print(f"[dim]export fmu (FMI {args.fmi}): {tire.name}, {tire.flat.nx} unknowns, "
                           f"road {args.road}[/dim]")
    try:
        path = export_fmu(tire, out, fmi_version=args.fmi, model_identifier=args.identifier, road_spec=args.road,
                          internal_step=args.internal_step)
    except FmuExportError as exc:
        raise UserError(str(exc)) from None
    if args.json:
        print_json({"fmu": str(path), "fmi_version": args.fmi, "model_identifier": args.identifier or tire.name,
                    "unknowns": tire.flat.nx, "road": args.road, "size_bytes": path.stat().st_size})
    else:
        stdout_console().print(f"wrote {path} (FMI {args.fmi} co-simulation, {path.stat().st_size // 1024} KiB)")
    return 0
