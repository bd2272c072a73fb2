"""``ftcas ocp quarter-car``: optimal control of an active suspension with the ftcas tire in the loop.

Passive, tuned passive, skyhook and groundhook baselines, the OCP optimum (the bound on what any
controller can reach over the window; computed on the smooth tire model, replayed in the full one)
and a receding-horizon MPC with a generated C solver in closed loop with the tire
(:mod:`ftcas.ocp.study`). Costs: mean weighted squares of body acceleration (1 m/s²), dynamic tire
load (1 kN), travel (1 cm) and actuator force (1 kN).
"""
from __future__ import annotations

import argparse
from pathlib import Path

from .cmd_modes import positive_float
from .common import REPO_ROOT, RunFailed, UserError, add_json_flag, figure_path, print_json, stderr_console, stdout_console

HELP = "optimal control of an active quarter-car suspension with the flexible tire in the loop"
DEFAULT_TIRE = REPO_ROOT / "models" / "passenger_205_55R16.tir"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "ocp", help=HELP,
        description=HELP + ": passive, skyhook and groundhook baselines tuned on the full model, the optimal "
        "control (Gauss-Newton through the tire's implicit step, replayed in the full non-smooth model) and an "
        "MPC whose sqpmethod/qrqp solver is generated as C.",
        epilog="example: ftcas ocp quarter-car --road bump:height=0.02,length=1,x0=2.72 --json. The window opens "
               "after --run-in seconds of flat rolling, with the wheel at x = speed * run-in.")
    p.add_argument("setup", choices=["quarter-car"], help="the vehicle set-up")
    p.add_argument("--tire", type=Path, default=DEFAULT_TIRE, metavar="FILE.tir", help="tire property file")
    p.add_argument("--road", metavar="SPEC", help="road spec as for 'ftcas rig' (default: a 20 mm x 1 m "
                                                  "raised-cosine bump 0.5 m ahead of the window)")
    p.add_argument("--speed", type=positive_float, default=40.0, metavar="KMH", help="driving speed (km/h)")
    p.add_argument("--horizon", type=positive_float, default=0.3, metavar="S", help="window length (s)")
    p.add_argument("--run-in", type=positive_float, default=0.2, metavar="S", help="flat rolling before the window")
    p.add_argument("--segments", type=int, default=24, help="belt segments of the study tire (16-360)")
    p.add_argument("--comfort", type=float, default=1.0, help="weight of body acceleration (per 1 m/s² RMS)")
    p.add_argument("--road-holding", type=float, default=0.5, help="weight of dynamic tire load (per 1 kN RMS)")
    p.add_argument("--travel-weight", type=float, default=0.0, help="weight of suspension travel (per 1 cm RMS)")
    p.add_argument("--effort", type=float, default=0.01, help="weight of actuator force (per 1 kN RMS)")
    p.add_argument("--iso2631", action="store_true",
                   help="comfort on the body acceleration weighted by ISO 2631-1 Wk (seated, vertical)")
    p.add_argument("--max-travel", type=positive_float, default=0.08, metavar="M", help="travel limit (m)")
    p.add_argument("--max-force", type=positive_float, default=2500.0, metavar="N", help="actuator force limit")
    p.add_argument("--max-rate", type=positive_float, default=2.0e5, metavar="N/S", help="actuator force-rate limit")
    p.add_argument("--no-mpc", action="store_true", help="skip the closed-loop MPC")
    p.add_argument("--plot", type=figure_path, metavar="PNG", help="controllers' body acceleration, tire load, travel")
    add_json_flag(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..ocp.problem import Limits, Weights
    from ..ocp.study import Study, StudyOptions

    if not args.tire.is_file():
        raise UserError(f"{args.tire}: no such tire property file", hint=f"e.g. --tire {DEFAULT_TIRE}")
    opts = StudyOptions(tire=str(args.tire), road=args.road, speed=args.speed / 3.6, horizon=args.horizon,
                        run_in=args.run_in, segments=args.segments,
                        weights=Weights(args.comfort, args.road_holding, args.travel_weight, args.effort,
                                        args.iso2631),
                        limits=Limits(args.max_travel, args.max_force, args.max_rate), mpc=not args.no_mpc)
    err = stderr_console()
    with err.status("setting up the quarter car...") as status:
        study = Study(opts, progress=lambda message: status.update(message))
        result = study.run()
    solved = result["solver_status"].startswith("Solve")
    if not solved and not args.json:
        raise RunFailed(f"the optimal-control solve ended with {result['solver_status']}: {result['diagnosis']}",
                        hint="see 'ftcas ocp --help' for the limits (--max-travel, --max-force, --max-rate)")
    if args.plot:
        from .plots import controller_plot
        path = controller_plot(result["t"], study.series, args.plot,
                               f"quarter car on {args.tire.name}, {args.speed:g} km/h")
        err.print(f"wrote {path}")
    if args.json:
        result = dict(result)
        result.pop("t")
        print_json(result)
    elif solved:
        print_table(result)
    return 0 if solved else 1


def print_table(result: dict) -> None:
    from rich.table import Table
    table = Table(title="controller costs over the window (full tire model)")
    for col in ("controller", "cost", "vs passive", "gain (N s/m)", "note"):
        table.add_column(col, justify="left" if col in ("controller", "note") else "right")
    base = result["passive_cost"]
    rows = [("passive", base, None, "")]
    for name, c in result.get("controllers", {}).items():
        note = (f"C solve {c['solve_us_mean']:.0f} µs mean, {c['solve_us_max']:.0f} max" if name == "mpc" else "")
        rows.append((name, c["cost"], c.get("gain_n_s_per_m"), note))
    rows.append(("optimal (predicted)", result["optimal_cost"], None, result["solver_status"]))
    rows.append(("optimal (replayed)", result["replay_cost"], None, "full non-smooth model"))
    for name, cost, gain, note in rows:
        table.add_row(name, f"{cost:.4f}", f"{cost / base - 1:+.1%}", "" if gain is None else f"{gain:.0f}", note)
    stdout_console().print(table)
