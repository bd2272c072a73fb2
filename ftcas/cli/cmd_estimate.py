"""``ftcas estimate SIZE -o OUT.tir``: a tire property file from a size designation.

User-level data ([FTIRE_DATA]) by public rules (:mod:`ftcas.tire.estimate`: ETRTO geometry and
measuring rim, load-index and speed-symbol tables, Rhyne's vertical stiffness, template stiffness
ratios, ring-on-foundation modes), then the closed-form first guess of the internal parameters
(:func:`ftcas.tire.user_data.initial_parameters`). The file loads like any other tire, e.g.
``ftcas rig static OUT.tir``; ``ftcas fit`` refines it.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from .cmd_modes import positive_float
from .common import UserError, add_json_flag, print_json, stderr_console, stdout_console

HELP = "estimate a tire property file (.tir) from a size designation such as '205/55 R16 91V'"
BAR = 1.0e5
SI_UNITS = {"[LENGTH]": "m", "[FORCE]": "N", "[MASS]": "kg", "[TIME]": "s", "[ANGLE]": "rad", "[PRESSURE]": "Pa"}


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "estimate", help=HELP,
        description=HELP + ": geometry, load capacity, mass, stiffnesses, slip figures and modal frequencies by "
        "public rules, written as [FTIRE_DATA] with the first guess of the internal parameters. Sizes: metric "
        "(205/55 R16 91V, 225/40 ZR18 92Y XL, 215/65 R16C 109/107R, LT265/75R16 123/120Q, 315/80 R22.5 156/150L, "
        "120/70 ZR17 58W) and inch codes (aircraft H44.5x16.5-21, 46x16; flotation 31x10.50R15 LT).",
        epilog="example: ftcas estimate '205/55 R16 91V' --pressure 2.4 -o est.tir && ftcas rig static est.tir")
    p.add_argument("size", metavar="SIZE", help="size designation, quoted (e.g. '205/55 R16 91V')")
    p.add_argument("--pressure", type=positive_float, metavar="BAR",
                   help="inflation pressure in bar, gauge (default: the reference pressure of the load index: "
                        "2.5 passenger, 2.9 XL and motorcycle, 4.5 C / LT, 9 truck, 12 aircraft)")
    p.add_argument("-o", "--output", required=True, metavar="OUT.tir", help="property file to write (.tir)")
    add_json_flag(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..tire.estimate import parse_size, write_estimate

    out = Path(args.output)
    if out.suffix.lower() != ".tir":
        raise UserError(f"{out}: the output must be a tire property file ending in .tir", hint="e.g. -o est.tir")
    if out.is_dir():
        raise UserError(f"{out}: is a directory", hint="give a file name, e.g. -o est.tir")
    size = parse_size(args.size)                 # SizeError: exit 2 with the size named
    pressure = None if args.pressure is None else args.pressure * BAR
    size, user, params = write_estimate(size, out, pressure)
    stderr_console().print(f"wrote {out}")
    if args.json:
        print_json({"size": size.as_dict(), "output": str(out), "user_data": user.values, "texts": user.texts,
                    "parameters": params.values})
    else:
        print_tables(size, user, out)
    return 0


def _unit(unit: str) -> str:
    for placeholder, si in SI_UNITS.items():
        unit = unit.replace(placeholder, si)
    return unit


def print_tables(size, user, out: Path) -> None:
    from rich.table import Table

    from ..tire.user_data import USER_KEYS, user_data_to_block

    con = stdout_console()
    s = size
    li = "" if s.load_index is None else f", load index {s.load_index}" + \
        (f"/{s.dual_load_index}" if s.dual_load_index is not None else "")
    ss = "" if s.speed_symbol is None else f", speed {s.speed_symbol} ({s.speed_kmh:g} km/h)"
    con.print(f"[bold]{s.text.strip()}[/bold]: {s.kind}, section {1e3 * s.section_width:g} x "
              f"{1e3 * s.section_height:.4g} mm, rim {s.rim_diameter / 0.0254:g} in x "
              f"{s.rim_width / 0.0254:g} in, outer diameter {1e3 * s.outer_diameter:.1f} mm{li}{ss}")
    block = user_data_to_block(user)               # the values as written (SI and the keys' own units)
    table = Table(title=f"[FTIRE_DATA] written to {out}", title_justify="left")
    for col, right in (("key", False), ("value", True), ("unit", False), ("meaning", False)):
        table.add_column(col, justify="right" if right else "left")
    for key in USER_KEYS:
        if key.name in block:
            value = block[key.name].value
            table.add_row(key.name, value if isinstance(value, str) else f"{value:.6g}", _unit(key.unit), key.doc)
    con.print(table)
