"""``ftcas rig static|footprint|slip MODEL.tir``: virtual test rigs of a tire with tread.

* ``static``: vertical load-deflection on a flat plate (:func:`ftcas.rigs.loading.load_deflection`);
* ``footprint``: contact length, width, area and pressure image at one load
  (:func:`ftcas.rigs.loading.footprint`);
* ``slip``: steady forces and moments on a flat track at slip angles and slip ratios
  (:func:`ftcas.rigs.rolling.roll`), kappa measured from the free-rolling radius.

Forces and moments are in the ISO/TYDEX W frame (contact point, x along the wheel heading, z up,
from the road on the tire): a positive slip angle gives a negative lateral force.
"""
from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

from .cmd_modes import DEFAULT_TIRE, add_discretisation_flags, positive_float
from .common import UserError, _short, add_json_flag, figure_path, positive_int, print_json, stderr_console, \
    stdout_console

HELP = "virtual test rigs of a tire with tread: static load-deflection, footprint, slip (flat track)"
ALPHA_MAX, KAPPA_MAX, CAMBER_MAX = 30.0, 1.0, 60.0
RAMP = 0.05                     # s: speed ramp of ftcas.rigs.rolling.trajectory
KPA = 1.0e3
FORCE_KEYS = ("fx_n", "fy_n", "fz_n", "mx_nm", "my_nm", "mz_nm")     # W frame, per slip point


# -- argument types ---------------------------------------------------------------------------
def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _list(text: str, what: str) -> list[float]:
    parts = [p for p in text.split(",") if p.strip()]
    if not parts:
        raise argparse.ArgumentTypeError(f"expected comma-separated {what} (e.g. 1,2,4), got {text!r}")
    return [_number(p) for p in parts]


def load_list(text: str) -> list[float]:
    values = _list(text, "loads in N")
    bad = [v for v in values if v <= 0]
    if bad:
        raise argparse.ArgumentTypeError(f"loads must be > 0 N, got {bad[0]:g}")
    return values


def load_value(text: str) -> float:
    value = _number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"a load must be > 0 N, got {value:g}")
    return value


def alpha_list(text: str) -> list[float]:
    values = _list(text, "slip angles in deg")
    bad = [v for v in values if abs(v) > ALPHA_MAX]
    if bad:
        raise argparse.ArgumentTypeError(f"slip angle {bad[0]:g} deg outside [-{ALPHA_MAX:g}, {ALPHA_MAX:g}] deg")
    return values


def kappa_list(text: str) -> list[float]:
    values = _list(text, "slip ratios")
    bad = [v for v in values if abs(v) > KAPPA_MAX]
    if bad:
        raise argparse.ArgumentTypeError(f"slip ratio {bad[0]:g} outside [-{KAPPA_MAX:g}, {KAPPA_MAX:g}] "
                                         f"(0.1 = 10 % drive slip)")
    return values


def camber_value(text: str) -> float:
    value = _number(text)
    if abs(value) > CAMBER_MAX:
        raise argparse.ArgumentTypeError(f"camber {value:g} deg outside [-{CAMBER_MAX:g}, {CAMBER_MAX:g}] deg")
    return value


# -- the command ------------------------------------------------------------------------------
def register(subparsers) -> None:
    p = subparsers.add_parser(
        "rig", help=HELP, description=HELP + ". The tire needs a [FTCAS_TREAD] section. Not yet available: "
        "stiffness, cleat, rolling-resistance, parking and run rigs.",
        epilog="examples: ftcas rig static models/passenger_205_55R16.tir --load 2000,4000,6000 --plot static.png; "
               "ftcas rig slip models/validation/brush_limit.tir --alpha 1,2,4 --load 4000 --plot slip.png")
    sub = p.add_subparsers(dest="rig", metavar="RIG", title="rigs", required=True)

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("model", metavar="MODEL", help="tire property file (.tir) with a [FTCAS_TREAD] section")
    add_discretisation_flags(common)
    common.add_argument("--blocks", type=positive_int, metavar="B",
                        help="tread blocks per segment (default: the file's blocks_per_segment)")
    common.add_argument("--plot", metavar="PNG", type=figure_path,
                        help="write a figure (.png; .pdf and .svg work too)")
    add_json_flag(common)

    s = sub.add_parser("static", parents=[common], help="vertical load-deflection on a flat plate",
                       description="Lower the rim onto a flat plate in small static steps and report the "
                                   "deflection (from the unloaded outer radius) at each load.",
                       epilog="example: ftcas rig static models/passenger_205_55R16.tir --load 2000,4000,6000")
    s.add_argument("--load", type=load_list, default=[2000.0, 4000.0, 6000.0], metavar="N,N,...",
                   help="vertical loads in N (default 2000,4000,6000)")
    s.set_defaults(run=run_static)

    f = sub.add_parser("footprint", parents=[common], help="contact length, width, area and pressure image",
                       description="Press the tire onto a flat plate to the load and report the footprint: "
                                   "length and width (over the touching blocks, one block added), contact area; "
                                   "--plot draws the contact pressure of each touching block.",
                       epilog="example: ftcas rig footprint models/passenger_205_55R16.tir --load 4000 "
                              "--plot footprint.png")
    f.add_argument("--load", type=load_value, default=4000.0, metavar="F", help="vertical load in N (default 4000)")
    f.set_defaults(run=run_footprint)

    r = sub.add_parser("slip", parents=[common], help="steady forces and moments at slip angles / slip ratios",
                       description="Roll the tire on a flat track (prescribed rim motion, height from a static "
                                   "press to the load) once per (alpha, kappa) combination and report the mean "
                                   "forces and moments over the last 30 %% of each run, ISO/TYDEX W frame. "
                                   "kappa = 0 is free rolling: the free-rolling radius is found first (two "
                                   "runs). Only --alpha: kappa 0; only --kappa: alpha 0.",
                       epilog="example: ftcas rig slip models/validation/brush_limit.tir --alpha 1,2,4 --load 4000")
    r.add_argument("--alpha", type=alpha_list, metavar="DEG,...",
                   help=f"slip angles in deg, within +/-{ALPHA_MAX:g} (default 0; e.g. -4,-2,2,4)")
    r.add_argument("--kappa", type=kappa_list, metavar="K,...",
                   help=f"longitudinal slip ratios, within +/-{KAPPA_MAX:g} (default 0)")
    r.add_argument("--camber", type=camber_value, default=0.0, metavar="DEG",
                   help=f"camber angle in deg, within +/-{CAMBER_MAX:g} (default 0)")
    r.add_argument("--load", type=load_value, default=4000.0, metavar="F", help="vertical load in N (default 4000)")
    r.add_argument("--speed", type=positive_float, default=10.0, metavar="V", help="speed in m/s (default 10)")
    r.add_argument("--duration", type=positive_float, default=0.3, metavar="S",
                   help="simulated time of each run in s (default 0.3; the speed ramps up over the first "
                        f"{RAMP:g} s)")
    r.add_argument("--step", type=positive_float, default=2e-4, metavar="H", help="time step in s (default 2e-4)")
    # "--alpha -4,-2,2": let argparse take a comma-separated list of numbers starting with '-' as a value
    r._negative_number_matcher = re.compile(r"^-\d*\.?\d+(e[-+]?\d+)?(,-?\d*\.?\d+(e[-+]?\d+)?)*,?$", re.I)
    r.set_defaults(run=run_slip)


def load_tread_tire(args):
    """The Tire of ``args.model`` with the discretisation flags; a tire without tread is a UserError."""
    path = Path(args.model)
    hint = f"give a tire property file with a [FTCAS_TREAD] section, e.g. {_short(DEFAULT_TIRE)}"
    if path.suffix.lower() != ".tir":
        raise UserError(f"{path}: not a tire property file (suffix {path.suffix or 'none'!r}); "
                        "this command needs a .tir file", hint=hint)
    if not path.exists():
        raise UserError(f"{path}: no such tire property file", hint=hint)
    if path.is_dir():
        raise UserError(f"{path}: is a directory, not a tire property file", hint=hint)
    from ..tire.model import Tire
    tire = Tire.from_file(path, segments=args.segments, shapes=args.shapes, blocks=args.blocks)   # ModelError: 2
    if not tire.params.has_tread:
        raise UserError(f"{path}: no [FTCAS_TREAD] section: this tire has no contact with the road", hint=hint)
    return tire


def _rig(fn, *a, **kw):
    """Call a rig function, turning its RigError (a load it cannot carry, ...) into a UserError."""
    from ..rigs.loading import RigError
    try:
        return fn(*a, **kw)
    except RigError as exc:
        raise UserError(str(exc), hint="lower the load (or check the tire's stiffness and pressure)") from None


def _header(err, tire, what: str) -> None:
    p = tire.params
    err.print(f"[dim]rig {what}: {tire.name}, {p.segments} segments, {p.shapes} shapes, "
              f"{int(p.values['blocks_per_segment'])} blocks per segment[/dim]")


# -- static -----------------------------------------------------------------------------------
def run_static(args: argparse.Namespace) -> int:
    from ..rigs.loading import load_deflection

    tire = load_tread_tire(args)
    err = stderr_console()
    _header(err, tire, "static")
    with err.status("pressing onto the plate..."):
        points = _rig(load_deflection, tire, args.load)
    if args.plot:
        err.print(f"wrote {static_plot(tire, points, args.plot)}")
    if args.json:
        print_json({"model": str(args.model),
                    "points": [{"load_n": pt.load_n, "deflection_m": pt.deflection_m} for pt in points]})
        return 0
    from rich.table import Table
    con = stdout_console()
    con.print(f"[bold]{tire.name}[/bold]  ({args.model})")
    table = Table(title="load-deflection, flat plate", title_justify="left")
    for col in ("load (N)", "deflection (mm)", "secant stiffness (N/mm)", "rim contact (N)"):
        table.add_column(col, justify="right")
    for pt in points:
        d = 1e3 * pt.deflection_m
        table.add_row(f"{pt.load_n:.0f}", f"{d:.2f}", f"{pt.load_n / d:.1f}" if d > 0 else "-",
                      f"{pt.rim_contact_n:.0f}")
    con.print(table)
    return 0


def static_plot(tire, points, path):
    import numpy as np
    from .plots import _figure, _save

    fig = _figure(6.0, 4.5)
    ax = fig.add_subplot()
    d = np.array([0.0] + [1e3 * pt.deflection_m for pt in points])
    fz = np.array([0.0] + [pt.load_n for pt in points])
    ax.plot(d, fz, "-o", color="tab:blue", markersize=4, linewidth=1.2)
    for x, y in zip(d[1:], fz[1:]):
        ax.annotate(f"{x:.1f} mm", (x, y), textcoords="offset points", xytext=(6, -10), fontsize=8, color="0.3")
    ax.set_xlabel("deflection (mm)")
    ax.set_ylabel("vertical load (N)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.grid(True, linewidth=0.3)
    ax.set_title(f"{tire.name}: load-deflection on a flat plate", fontsize=10)
    return _save(fig, path)


# -- footprint --------------------------------------------------------------------------------
def run_footprint(args: argparse.Namespace) -> int:
    from ..rigs.loading import footprint

    tire = load_tread_tire(args)
    err = stderr_console()
    _header(err, tire, "footprint")
    with err.status("pressing onto the plate..."):
        fp = _rig(footprint, tire, args.load)
    if args.plot:
        err.print(f"wrote {footprint_plot(tire, fp, args.plot)}")
    out = {"load_n": fp.load_n, "deflection_m": fp.deflection_m, "length_m": fp.length_m, "width_m": fp.width_m,
           "area_m2": fp.area_m2}
    if args.json:
        print_json(out)
        return 0
    con = stdout_console()
    con.print(f"[bold]{tire.name}[/bold]  ({args.model})")
    mean = fp.load_n / fp.area_m2 / KPA if fp.area_m2 > 0 else float("nan")
    con.print(f"load {fp.load_n:.0f} N (asked {args.load:g} N), deflection {1e3 * fp.deflection_m:.2f} mm\n"
              f"footprint length {1e3 * fp.length_m:.1f} mm, width {1e3 * fp.width_m:.1f} mm, "
              f"area {1e4 * fp.area_m2:.1f} cm^2, mean pressure {mean:.0f} kPa, "
              f"peak {fp.pressure.max() / KPA if fp.pressure.size else 0.0:.0f} kPa ({fp.x.size} blocks touching)")
    return 0


def footprint_plot(tire, fp, path):
    from .plots import _figure, _save

    fig = _figure(6.4, 5.0)
    ax = fig.add_subplot()
    dots = ax.scatter(1e3 * fp.x, 1e3 * fp.y, c=fp.pressure / KPA, cmap="viridis", s=22, marker="s",
                      linewidths=0)
    fig.colorbar(dots, ax=ax, label="contact pressure (kPa)")
    ax.set_aspect("equal")
    ax.set_xlabel("x, rolling direction (mm)")
    ax.set_ylabel("y, lateral (mm)")
    ax.grid(True, linewidth=0.3)
    ax.set_title(f"{tire.name}: footprint at {fp.load_n:.0f} N\nlength {1e3 * fp.length_m:.0f} mm, "
                 f"width {1e3 * fp.width_m:.0f} mm, area {1e4 * fp.area_m2:.0f} cm²", fontsize=10)
    return _save(fig, path)


# -- slip -------------------------------------------------------------------------------------
def run_slip(args: argparse.Namespace) -> int:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from ..rigs.loading import footprint, load_deflection
    from ..rigs.rolling import RollingCase, free_rolling_radius, roll

    if args.step >= args.duration:
        raise UserError(f"--step {args.step:g} s is not shorter than --duration {args.duration:g} s",
                        hint="use e.g. --duration 0.3 --step 2e-4")
    if args.duration < 2 * RAMP:
        raise UserError(f"--duration {args.duration:g} s is too short: the speed ramps up over {RAMP:g} s and "
                        f"the forces are averaged over the last 30 % of the run",
                        hint=f"use --duration {2 * RAMP:g} or longer (default 0.3)")
    alphas = args.alpha if args.alpha is not None else [0.0]
    kappas = args.kappa if args.kappa is not None else [0.0]
    cases = [(a, k) for k in kappas for a in alphas]
    tire = load_tread_tire(args)
    err = stderr_console()
    _header(err, tire, "slip")
    with err.status("pressing onto the plate (height and footprint)..."):
        point = _rig(load_deflection, tire, [args.load])[0]
        fp = _rig(footprint, tire, args.load)
    height = tire.unloaded_radius - point.deflection_m
    points = []
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=err) as progress:
        task = progress.add_task("free-rolling radius", total=len(cases) + 1)
        radius = _rig(free_rolling_radius, tire, args.speed, args.load, args.duration, args.step)
        progress.advance(task)
        for a, k in cases:
            progress.update(task, description=f"alpha {a:g} deg, kappa {k:g}")
            case = RollingCase(speed=args.speed, alpha_deg=a, kappa=k, camber_deg=args.camber, load=args.load)
            res = _rig(roll, tire, case, duration=args.duration, h=args.step, rolling_radius=radius, height=height)
            steady = res.steady()
            points.append({"alpha_deg": a, "kappa": k, **{key: steady[key] for key in FORCE_KEYS}})
            progress.advance(task)
    if args.plot:
        err.print(f"wrote {slip_plot(tire, args, points, args.plot)}")
    if args.json:
        print_json({"model": str(args.model), "speed_mps": args.speed, "load_n": args.load,
                    "camber_deg": args.camber, "deflection_m": point.deflection_m,
                    "contact_length_m": fp.length_m, "rolling_radius_m": radius, "points": points})
        return 0
    from rich.table import Table
    con = stdout_console()
    con.print(f"[bold]{tire.name}[/bold]  ({args.model})")
    con.print(f"load {args.load:g} N, speed {args.speed:g} m/s, camber {args.camber:g} deg; deflection "
              f"{1e3 * point.deflection_m:.2f} mm, contact length {1e3 * fp.length_m:.1f} mm, free-rolling radius "
              f"{1e3 * radius:.2f} mm")
    table = Table(title="steady forces and moments, ISO/TYDEX W frame (mean over the last 30 % of each run)",
                  title_justify="left")
    for col in ("alpha (deg)", "kappa", "Fx (N)", "Fy (N)", "Fz (N)", "Mx (N m)", "My (N m)", "Mz (N m)"):
        table.add_column(col, justify="right")
    for pt in points:
        table.add_row(f"{pt['alpha_deg']:g}", f"{pt['kappa']:g}", *(f"{pt[key]:.1f}" for key in
                      FORCE_KEYS))
    con.print(table)
    return 0


def slip_plot(tire, args, points, path):
    from .plots import _figure, _save

    alphas = sorted({pt["alpha_deg"] for pt in points})
    kappas = sorted({pt["kappa"] for pt in points})
    panels = []          # (x key, y key, x label, y label, group key)
    if len(alphas) > 1 or len(kappas) == 1:
        panels += [("alpha_deg", "fy_n", "slip angle α (deg)", "lateral force Fy (N)", "kappa"),
                   ("alpha_deg", "mz_nm", "slip angle α (deg)", "aligning moment Mz (N m)", "kappa")]
    if len(kappas) > 1:
        panels.append(("kappa", "fx_n", "slip ratio κ (-)", "longitudinal force Fx (N)", "alpha_deg"))
        if len(panels) == 1:
            panels.append(("kappa", "fy_n", "slip ratio κ (-)", "lateral force Fy (N)", "alpha_deg"))
    fig = _figure(4.2 * len(panels), 4.2)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (xk, yk, xlabel, ylabel, group) in zip(axes, panels):
        values = sorted({pt[group] for pt in points})
        for g in values:
            sel = sorted((pt for pt in points if pt[group] == g), key=lambda pt: pt[xk])
            label = (f"κ = {g:g}" if group == "kappa" else f"α = {g:g}°") if len(values) > 1 else None
            ax.plot([pt[xk] for pt in sel], [pt[yk] for pt in sel], "-o", markersize=4, linewidth=1.2, label=label)
        ax.axhline(0, color="0.5", linewidth=0.6)
        ax.axvline(0, color="0.5", linewidth=0.6)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(True, linewidth=0.3)
        if len(values) > 1:
            ax.legend(fontsize=8)
    fig.suptitle(f"{tire.name}: flat track, Fz = {args.load:g} N, V = {args.speed:g} m/s, "
                 f"camber {args.camber:g}° (ISO/TYDEX W frame)", fontsize=10)
    return _save(fig, path)
