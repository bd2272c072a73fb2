"""``ftcas bench [compile|step|belt|thermal|tolerance|mpc]``: figures of the code-generation pipeline (no pass/fail).

``compile`` and ``step`` measure the ring of masses in ``models/examples/ring_of_masses.py``, the
prototype of the belt: one kernel per element type, so the generated C should not grow with the
segment count. ``belt`` measures a tire (``.tir``): the compiled residual + Jacobian assembly and
the implicit step on a rim spinning at 60 km/h. ``thermal`` measures what the operating conditions and
the thermal and wear models cost per step (:func:`ftcas.rigs.thermal.cost_figures`). ``tolerance`` measures
what the rolling step's Newton tolerance buys: cost against the hub forces' difference to the tightest one.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from .common import REPO_ROOT, add_json_flag, example_path, int_list, load_model, positive_int, print_json, \
    stderr_console, stdout_console

TIRE_HELP = ("the real-time benchmark (default): the default tire at 60 km/h, 4 kN, over a 10 x 20 mm cleat, "
             "standard and rt numerics, and the scaling with segments and blocks")
HELP = "benchmark code generation, the compiled step and the tire belt (prints figures)"
MODEL = "ring_of_masses"
BELT_H = 2e-4               # s
BELT_SPEED = 60 / 3.6       # m/s: the rim spins at BELT_SPEED / belt_radius


def register(subparsers) -> None:
    p = subparsers.add_parser("bench", help=HELP, description=HELP + f"; model of compile and step: "
                              f"models/examples/{MODEL}.py, of belt: a tire property file.")
    sub = p.add_subparsers(dest="bench", metavar="BENCH", title="benchmarks", required=False)
    add_json_flag(p)
    p.add_argument("--duration", type=float, default=1.0, metavar="S",
                   help="simulated seconds of the tire benchmark (default 1)")
    p.add_argument("--newton-tol", type=float, default=None, metavar="TOL",
                   help="Newton tolerance of both sets' rolling, in each unknown's nominal (default 1e-5; the "
                        "press before it uses the library's 1e-10; see 'ftcas bench tolerance' for what it buys)")
    p.set_defaults(run=run_tire)

    tl = sub.add_parser("tolerance", help="cost and hub-force error of the rolling step's Newton tolerance",
                        description="The real-time benchmark's scenario (default tire, 60 km/h, 4 kN, 10 x 20 mm "
                                    "cleat) in one numerics set, pressed once with the library's tolerance, then "
                                    "rolled from that same state at each Newton tolerance: us per step, Newton "
                                    "iterations and LU factorisations per step, and the largest difference of the "
                                    "hub forces and moments against the tightest tolerance.")
    tl.add_argument("--set", dest="numerics", choices=("rt", "standard"), default="rt",
                    help="numerics set (default rt)")
    tl.add_argument("--tolerances", type=_tolerance_list, default=None, metavar="TOL,TOL,...",
                    help="Newton tolerances, each in (0, 1) (default 1e-12,1e-10,1e-8,1e-7,1e-6,1e-5,1e-4)")
    tl.add_argument("--duration", type=float, default=1.0, metavar="S", help="simulated seconds (default 1)")
    add_json_flag(tl)
    tl.set_defaults(run=run_tolerance)

    c = sub.add_parser("compile", help="flatten, C generation and compile time versus the segment count",
                       description="Flatten, C generation and compile time (cache bypassed: a fresh FTCAS_CACHE) "
                                   "of the ring of masses at each segment count, the generated source size, and "
                                   "whether the sources are identical across counts. The -O level is $FTCAS_OPT "
                                   "(default -O3).")
    c.add_argument("--counts", type=int_list, default=[60, 360], metavar="N,N,...",
                   help="segment counts (default 60,360)")
    add_json_flag(c)
    c.set_defaults(run=run_compile)

    s = sub.add_parser("step", help="wall time and Newton iterations per step versus the segment count",
                       description="Per-step cost of the compiled ring of masses: simulate N steps of 1e-4 s "
                                   "from a small random displacement (no recording), best of --repeat runs.")
    s.add_argument("--counts", type=int_list, default=[60, 120, 240], metavar="N,N,...",
                   help="segment counts (default 60,120,240)")
    s.add_argument("--steps", type=positive_int, default=5000, metavar="N", help="steps per run (default 5000)")
    s.add_argument("--repeat", type=positive_int, default=3, metavar="R", help="runs per count, best kept (default 3)")
    add_json_flag(s)
    s.set_defaults(run=run_step)

    from .cmd_modes import DEFAULT_TIRE, add_discretisation_flags
    b = sub.add_parser("belt", help="residual + Jacobian assembly and implicit step of a tire on a spinning rim",
                       description="Cost of a tire's compiled code: (a) one residual + Jacobian assembly "
                                   "(Instance.evaluate, best of several batches; also the residual alone), "
                                   f"(b) implicit steps of h = {BELT_H:g} s on a rim spinning at "
                                   f"{BELT_SPEED * 3.6:.0f} km/h from the steady state (no recording): us per "
                                   "step, Newton iterations per step and the real-time factor (wall / simulated "
                                   "time). Also the model size and LU fill.")
    b.add_argument("--model", metavar="PATH", default=str(DEFAULT_TIRE),
                   help=f"tire property file (default {DEFAULT_TIRE.relative_to(REPO_ROOT)})")
    add_discretisation_flags(b)
    b.add_argument("--steps", type=positive_int, default=500, metavar="N", help="steps of the run (default 500)")
    add_json_flag(b)
    b.set_defaults(run=run_belt)

    th = sub.add_parser("thermal", help="step cost of pressure / tread depth changed every step, thermal and wear on",
                        description="CPU microseconds per implicit step of the default tire rolling at 60 km/h with "
                                    "2 deg slip under 4 kN (rt numerics by default: 60 segments, 3 shapes, 15 blocks "
                                    "per segment, h = 0.25 ms): plain; inflation pressure changed every step; tread "
                                    "depth changed every step; thermal model on; thermal and wear on. The five "
                                    "cases run side by side from the same pressed state, advanced in turn by chunks "
                                    "of 100 steps over --duration simulated seconds, timed with process CPU time, "
                                    "all --repeats times: per chunk the best (and the median) of the repeats, and "
                                    "the cost in percent against plain: from the best, as the median of the "
                                    "chunk-by-chunk ratios, and per Newton iteration.")
    th.add_argument("--model", metavar="PATH", default=None, help="tire property file (default the passenger tire)")
    th.add_argument("--segments", type=positive_int, default=60, metavar="N", help="belt segments (default 60)")
    th.add_argument("--shapes", type=int, default=3, metavar="X", help="lateral shapes (default 3)")
    th.add_argument("--blocks", type=positive_int, default=15, metavar="B", help="blocks per segment (default 15)")
    th.add_argument("--strips", type=positive_int, default=5, metavar="S", help="tread strips (default 5)")
    th.add_argument("--duration", type=float, default=0.5, metavar="S",
                    help="simulated seconds timed per run, after 0.1 s of rolling (default 0.5)")
    th.add_argument("--repeats", type=positive_int, default=5, metavar="N", help="interleaved repeats (default 5)")
    add_json_flag(th)
    th.set_defaults(run=run_thermal)

    m = sub.add_parser("mpc", help="per-solve time of the suspension MPC: generated C against CasADi's solver",
                       description="The quarter-car MPC of 'ftcas ocp' (point-contact design model, 10 ms steps, "
                                   "--horizon steps of preview; sqpmethod + qrqp): solve time of the generated C "
                                   "and of the same solver in CasADi's interpreter over --solves random measured "
                                   "states and road previews, each warm-started from the previous solution, and "
                                   "the largest difference of their commands.")
    m.add_argument("--horizon", type=positive_int, default=30, metavar="N", help="MPC steps (default 30)")
    m.add_argument("--solves", type=positive_int, default=200, metavar="N", help="solves timed (default 200)")
    add_json_flag(m)
    m.set_defaults(run=run_mpc)


def _tolerance_list(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers such as 1e-10,1e-6, got {text!r}")
    if len(values) < 2 or not all(0.0 < v < 1.0 for v in values):
        raise argparse.ArgumentTypeError(f"expected two or more tolerances in (0, 1), got {text!r}")
    return values


@contextmanager
def fresh_cache():
    """FTCAS_CACHE pointing to an empty temporary directory for the duration."""
    old = os.environ.get("FTCAS_CACHE")
    with tempfile.TemporaryDirectory(prefix="ftcas-bench-cache-") as tmp:
        os.environ["FTCAS_CACHE"] = tmp
        try:
            yield tmp
        finally:
            if old is None:
                os.environ.pop("FTCAS_CACHE", None)
            else:
                os.environ["FTCAS_CACHE"] = old


def _machine() -> dict:
    import platform
    return {"cpus": os.cpu_count(), "machine": platform.machine(), "python": platform.python_version()}


# -- compile ----------------------------------------------------------------------------------
def run_compile(args: argparse.Namespace) -> int:
    from ftcas.generators.c_kernels import library_sources
    from ftcas.runtime.build import build_shared, optimisation_flag

    err = stderr_console()
    path = example_path(MODEL)
    rows, sources_seen = [], []
    for n in args.counts:
        err.print(f"[dim]bench compile: {MODEL} n={n}[/dim]")
        t0 = time.perf_counter()
        system = load_model(path, {"n": n})
        t1 = time.perf_counter()
        flat = system.flatten()
        t2 = time.perf_counter()
        sources = library_sources(flat)
        t3 = time.perf_counter()
        with fresh_cache():
            result = build_shared(sources, f"ftcas_{flat.name}", host_only=True)
        t4 = time.perf_counter()
        if result.cached:       # cannot happen with an empty cache; guards the measurement
            raise RuntimeError("bench compile: the library came from the cache")
        sources_seen.append(sources)
        rows.append({
            "count": n, "unknowns": flat.nx, "jacobian_nnz": flat.jac_nnz,
            "build_s": t1 - t0, "flatten_s": t2 - t1, "generate_s": t3 - t2, "compile_s": t4 - t3,
            "source_bytes": sum(len(text.encode()) for text in sources.values()),
            "generated_bytes": len(sources["ftcas_kernels.c"].encode()) if "ftcas_kernels.c" in sources else None,
        })
    identical = all(s == sources_seen[0] for s in sources_seen[1:])
    out = {"model": MODEL, "opt": optimisation_flag(), "compile": rows, "identical_source": identical,
           "machine": _machine()}
    if args.json:
        print_json(out)
        return 0
    from rich.table import Table
    table = Table(title=f"ftcas bench compile: {MODEL}, {out['opt']}, cache bypassed", title_justify="left")
    for col in ("segments", "unknowns", "nnz", "build s", "flatten s", "generate s", "compile s",
                "source bytes", "generated bytes"):
        table.add_column(col, justify="right")
    for r in rows:
        table.add_row(str(r["count"]), str(r["unknowns"]), str(r["jacobian_nnz"]), f"{r['build_s']:.3f}",
                      f"{r['flatten_s']:.3f}", f"{r['generate_s']:.3f}", f"{r['compile_s']:.2f}",
                      f"{r['source_bytes']:,}", f"{r['generated_bytes']:,}")
    con = stdout_console()
    con.print(table)
    con.print(f"identical generated sources across counts: {'yes' if identical else 'NO'}  "
              f"(build = load + kernel derivation, compile = gcc {out['opt']} of all sources)")
    return 0


# -- step -------------------------------------------------------------------------------------
def run_step(args: argparse.Namespace) -> int:
    import numpy as np

    from ftcas.runtime.native import compile_model

    err = stderr_console()
    path = example_path(MODEL)
    h = 1e-4
    rows = []
    for n in args.counts:
        err.print(f"[dim]bench step: {MODEL} n={n}, {args.steps} steps x {args.repeat}[/dim]")
        flat = load_model(path, {"n": n}).flatten()
        model = compile_model(flat)
        inst = model.instance()
        x0 = np.random.default_rng(n).normal(scale=1e-4, size=flat.nx)
        best, newton = float("inf"), 0.0
        for _ in range(args.repeat):
            inst.reset(x=x0)
            inst.initialize()
            before = inst.stats()
            start = time.perf_counter()
            inst.simulate(args.steps, h, record_x=False, record_outputs=False)
            wall = time.perf_counter() - start
            after = inst.stats()
            steps = after["steps"] - before["steps"]
            its = after["newton_iterations"] - before["newton_iterations"]
            if wall < best:
                best, newton = wall, its / max(steps, 1)
        rows.append({"count": n, "unknowns": flat.nx, "jacobian_nnz": flat.jac_nnz, "lu_nnz": flat.lu.nnz_lu,
                     "steps": args.steps, "h": h, "us_per_step": 1e6 * best / args.steps,
                     "newton_per_step": newton, "cached": model.cached})
    out = {"model": MODEL, "step": rows, "machine": _machine()}
    if args.json:
        print_json(out)
        return 0
    from rich.table import Table
    table = Table(title=f"ftcas bench step: {MODEL}, h = {h:g} s, best of {args.repeat} x {args.steps} steps",
                  title_justify="left")
    for col in ("segments", "unknowns", "nnz", "LU nnz", "us / step", "us / step / unknown", "Newton / step"):
        table.add_column(col, justify="right")
    for r in rows:
        table.add_row(str(r["count"]), str(r["unknowns"]), str(r["jacobian_nnz"]), str(r["lu_nnz"]),
                      f"{r['us_per_step']:.2f}", f"{r['us_per_step'] / r['unknowns']:.3f}",
                      f"{r['newton_per_step']:.2f}")
    stdout_console().print(table)
    return 0


# -- belt -------------------------------------------------------------------------------------
def _per_call(fn, budget_s: float = 0.25, batches: int = 5) -> float:
    """Seconds per call of ``fn()``: best of ``batches`` batches of about ``budget_s`` each."""
    fn()                                       # warm up (first-touch of the work memory)
    start = time.perf_counter()
    calls = 0
    while time.perf_counter() - start < 0.05:
        fn()
        calls += 1
    per = (time.perf_counter() - start) / calls
    reps = max(1, int(budget_s / per))
    best = float("inf")
    for _ in range(batches):
        start = time.perf_counter()
        for _ in range(reps):
            fn()
        best = min(best, (time.perf_counter() - start) / reps)
    return best


def run_belt(args: argparse.Namespace) -> int:
    from ftcas.rigs.modes import equilibrium

    from .common import _short
    from .cmd_modes import load_tire

    err = stderr_console()
    tire = load_tire(args.model, args.segments, args.shapes)
    model = _short(Path(args.model))          # the default, absolute, relative to the working directory
    flat = tire.flat
    p = tire.params
    err.print(f"[dim]bench belt: {tire.name}, {p.segments} segments, {p.shapes} shapes, {flat.nx} unknowns[/dim]")
    start = time.perf_counter()
    compiled = tire.compiled                   # generate and compile (or take from the cache)
    compile_s = time.perf_counter() - start

    # (a) residual + Jacobian assembly at the steady state on the spinning rim
    inst = equilibrium(tire, speed=BELT_SPEED)
    inst.initialize()
    x, v, acc, modes, u, t = inst.x, inst.v, inst.acc[: flat.nq], inst.modes, inst.inputs, inst.time
    err.print("[dim]bench belt: residual + Jacobian assembly[/dim]")
    rj = _per_call(lambda: inst.evaluate(x, v, a=acc, u=u, modes=modes, t=t, jacobian=True))
    r_only = _per_call(lambda: inst.evaluate(x, v, a=acc, u=u, modes=modes, t=t, jacobian=False))

    # (b) implicit steps from the same state
    err.print(f"[dim]bench belt: {args.steps} steps of {BELT_H:g} s at {BELT_SPEED * 3.6:.0f} km/h[/dim]")
    before = inst.stats()
    start = time.perf_counter()
    inst.simulate(args.steps, BELT_H, record_x=False, record_outputs=False)
    wall = time.perf_counter() - start
    after = inst.stats()
    steps = after["steps"] - before["steps"]
    newton = (after["newton_iterations"] - before["newton_iterations"]) / max(steps, 1)
    out = {
        "model": model, "segments": p.segments, "shapes": p.shapes, "unknowns": flat.nx,
        "jacobian_nnz": flat.jac_nnz, "lu_nnz": flat.lu.nnz_lu, "lu_flops": flat.lu.flops(),
        "residual_jacobian_us": 1e6 * rj, "residual_us": 1e6 * r_only,
        "step_us": 1e6 * wall / args.steps, "newton_per_step": newton, "rtf": wall / (args.steps * BELT_H),
        "steps": args.steps, "h": BELT_H, "speed_mps": BELT_SPEED, "compile_s": compile_s,
        "cached": compiled.cached, "machine": _machine(),
    }
    if args.json:
        print_json(out)
        return 0
    from rich.table import Table
    table = Table(title=f"ftcas bench belt: {tire.name} ({model})", title_justify="left", show_header=False)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    rows = [
        ("segments x dofs per node", f"{p.segments} x {4 + p.shapes} ({p.shapes} shapes)"),
        ("unknowns", f"{flat.nx}"),
        ("Jacobian non-zeros", f"{flat.jac_nnz:,}"),
        ("LU non-zeros (fill)", f"{flat.lu.nnz_lu:,} ({flat.lu.nnz_lu / flat.jac_nnz:.2f} x nnz)"),
        ("LU multiply-adds", f"{flat.lu.flops():,}"),
        ("residual + Jacobian, us / call", f"{out['residual_jacobian_us']:.1f}"),
        ("residual only, us / call", f"{out['residual_us']:.1f}"),
        (f"implicit step (h = {BELT_H:g} s, {BELT_SPEED * 3.6:.0f} km/h), us / step", f"{out['step_us']:.1f}"),
        ("Newton iterations / step", f"{newton:.2f}"),
        ("real-time factor (wall / simulated time)", f"{out['rtf']:.3g}"),
    ]
    for name, value in rows:
        table.add_row(name, value)
    con = stdout_console()
    con.print(table)
    con.print(f"  assembly timed through Instance.evaluate (includes the ctypes call); step: one run of {args.steps} "
              "steps from the steady state on the spinning rim, no recording", style="dim")
    return 0


def run_tire(args: argparse.Namespace) -> int:
    """ftcas bench: the default tire's real-time benchmark (standard and rt sets, scaling)."""
    from ..rigs.benchmark import benchmark
    from .cmd_modes import DEFAULT_TIRE

    from ..rigs.benchmark import STEP_TOL
    from .common import UserError, newton_options
    tol = STEP_TOL if args.newton_tol is None else newton_options(args.newton_tol).tol
    if not (args.duration > 0.0):
        raise UserError(f"--duration must be positive, got {args.duration}", hint="e.g. --duration 0.5")
    err = stderr_console()
    with err.status("tire benchmark: standard and rt numerics, then scaling...") as status:
        result = benchmark(DEFAULT_TIRE, duration=args.duration, newton_tol=tol,
                           progress=lambda what: status.update(f"tire benchmark: {what} done ..."))
    if args.json:
        print_json({"configs": [{"name": c["name"], "rtf": c["rtf"], "us_per_step": c["us_per_step"],
                                 "newton_per_step": c["newton_per_step"], **c} for c in result["configs"]],
                    "scaling": result["scaling"], "slopes": result["slopes"], "scenario": result["scenario"],
                    "targets": result["targets"]})
        return 0
    from rich.table import Table
    con = stdout_console()
    table = Table(title=f"ftcas bench: default tire, 60 km/h, 4 kN, 10 x 20 mm cleat, one thread, hub wrench out, "
                        f"Newton tolerance {tol:g} (press {result['scenario']['press_tol']:g})", title_justify="left")
    for col in ("set", "segments", "shapes", "blocks", "h (ms)", "unknowns", "us / step", "Newton / step", "LU / step",
                "checks / step", "RTF", "target RTF"):
        table.add_column(col, justify="right")
    targets = {"standard": 1.0, "rt": 0.25}
    for c in result["configs"]:
        table.add_row(c["name"], str(c["segments"]), str(c["shapes"]), str(c["blocks"]), f"{1e3 * c['h']:.2f}",
                      str(c["unknowns"]), f"{c['us_per_step']:.0f}", f"{c['newton_per_step']:.2f}",
                      f"{c['factorizations_per_step']:.2f}", f"{c['activity_checks_per_step']:.0f}", f"{c['rtf']:.2f}",
                      f"{targets[c['name']]:.2f}")
    con.print(table)
    con.print("checks / step: contact elements' activity checks and group bounds a step evaluates (screening)")
    scale = Table(title="scaling (rt set, 0.2 s)", title_justify="left")
    for col in ("varied", "segments", "blocks", "us / step"):
        scale.add_column(col, justify="right")
    for c in result["scaling"]:
        scale.add_row(c["name"], str(c["segments"]), str(c["blocks"]), f"{c['us_per_step']:.0f}")
    con.print(scale)
    con.print(f"log-log slopes: segments {result['slopes']['segments']:.2f}, blocks {result['slopes']['blocks']:.2f} "
              f"(target <= 1.1)")
    return 0


def run_tolerance(args: argparse.Namespace) -> int:
    """ftcas bench tolerance: what the rolling step's Newton tolerance costs and buys."""
    from ..rigs.benchmark import TOLERANCES, tolerance_study
    from .cmd_modes import DEFAULT_TIRE

    from .common import UserError
    if not (args.duration > 0.0):
        raise UserError(f"--duration must be positive, got {args.duration}", hint="e.g. --duration 0.5")
    tolerances = args.tolerances or list(TOLERANCES)
    err = stderr_console()
    with err.status(f"tolerance study: pressing the {args.numerics} set...") as status:
        out = tolerance_study(DEFAULT_TIRE, args.numerics, tolerances, args.duration,
                              progress=lambda what: status.update(f"tolerance study: rolled at {what} ..."))
    out["machine"] = _machine()
    if args.json:
        print_json(out)
        return 0
    from rich.table import Table
    table = Table(title=f"ftcas bench tolerance: {args.numerics} set ({out['segments']} segments, {out['shapes']} "
                        f"shapes, {out['blocks']} blocks, h = {1e3 * out['h']:g} ms), {out['duration_s']:g} s over the "
                        f"cleat from one state pressed at {out['press_tol']:g}", title_justify="left")
    for col in ("Newton tol", "us / step", "Newton / step", "LU / step", "halvings",
                f"max |dF| vs {out['reference_tol']:g} (N)", "max |dM| (N m)"):
        table.add_column(col, justify="right")
    for r in out["rows"]:
        table.add_row(f"{r['newton_tol']:g}", f"{r['us_per_step']:.0f}", f"{r['newton_per_step']:.2f}",
                      f"{r['factorizations_per_step']:.2f}", str(r["halvings"]), f"{r['max_force_diff_n']:.2e}",
                      f"{r['max_moment_diff_nm']:.2e}")
    con = stdout_console()
    con.print(table)
    con.print("  differences are of the hub forces / moments at every step, the largest of the three axes", style="dim")
    return 0


# -- thermal ----------------------------------------------------------------------------------
THERMAL_CASES = (("plain", "plain"), ("pressure_every_step", "pressure / step"),
                 ("tread_depth_every_step", "tread depth / step"), ("thermal", "thermal"),
                 ("thermal_wear", "thermal + wear"))


def run_thermal(args: argparse.Namespace) -> int:
    from ftcas.rigs.thermal import cost_figures

    from .common import UserError
    if args.duration <= 0:
        raise UserError(f"--duration must be positive, got {args.duration}", "e.g. --duration 0.5")
    err = stderr_console()
    err.print(f"[dim]bench thermal: {args.segments} segments, {args.shapes} shapes, {args.blocks} blocks, "
              f"{len(THERMAL_CASES)} cases x {args.repeats} repeats of {args.duration:g} s[/dim]")
    with err.status("bench thermal: building and pressing the five models...") as status:
        out = cost_figures(args.model, segments=args.segments, shapes=args.shapes, blocks=args.blocks,
                           strips=args.strips, duration=args.duration, repeats=args.repeats,
                           progress=lambda done, total: status.update(f"bench thermal: repeat {done} / {total}"))
    out["machine"] = _machine()
    if args.json:
        print_json(out)
        return 0
    from rich.table import Table
    table = Table(title=f"ftcas bench thermal: {out['segments']} segments, {out['shapes']} shapes, {out['blocks']} "
                        f"blocks, h = {1e3 * out['h']:g} ms, 60 km/h, 2 deg slip; CPU time, {out['repeats']} "
                        f"repeats x {out['timed_steps']} steps in chunks of {out['chunk_steps']}, interleaved",
                  title_justify="left")
    for col in ("case", "us/step best", "us/step median", "Newton/step", "cost % best", "cost % median",
                "% per Newton"):
        table.add_column(col, justify="right")
    for key, label in THERMAL_CASES:
        pct = [f"{out[key + k]:+.1f}" if key != "plain" else "" for k in
               ("_cost_pct", "_median_cost_pct", "_cost_per_newton_pct")]
        table.add_row(label, f"{out[key + '_us']:.1f}", f"{out[key + '_median_us']:.1f}",
                      f"{out[key + '_newton']:.2f}", *pct)
    con = stdout_console()
    con.print(table)
    con.print("  targets (issue 8): pressure changed every step < 5 %, thermal + wear on < 15 % (against plain)",
              style="dim")
    return 0


# -- mpc --------------------------------------------------------------------------------------
def run_mpc(args: argparse.Namespace) -> int:
    import numpy as np

    from ftcas.ocp.mpc import MpcController, time_solves
    from ftcas.runtime.build import optimisation_flag
    from ftcas.road import FlatRoad
    from ftcas.vehicle.setups import QuarterCarData, quarter_car

    err = stderr_console()
    err.print(f"[dim]bench mpc: horizon {args.horizon} x 10 ms, {args.solves} solves, building the C solver[/dim]")
    car = quarter_car(None, QuarterCarData(), FlatRoad())
    ctrl = MpcController(car, 0.01, args.horizon)
    compiled = ctrl.generate()
    inst = car.compiled.instance()
    inst.reset(u=car.input_rows(np.zeros(1))[0])
    inst.static_equilibrium()
    g = dict(zip(car.flat.global_output_names, inst.outputs()[1]))
    rng = np.random.default_rng(0)
    params = []
    for _ in range(args.solves):
        meas = {"body_z": g["body_z"] + rng.normal(0, 0.01), "body_velocity": rng.normal(0, 0.1),
                "wheel_z": inst.x[car.var("wheel", "z")] + rng.normal(0, 0.003),
                "wheel_velocity": rng.normal(0, 0.3), "actuator_force": rng.normal(0, 300.0)}
        phase = rng.uniform(0, 2 * np.pi)
        nodes = np.arange(args.horizon + 1)
        road = np.vstack([0.01 * np.sin(0.3 * nodes + phase), 0.3 * np.cos(0.3 * nodes + phase)])
        params.append(ctrl.parameters(meas, 0.0, road))
    generated = time_solves(ctrl, params, compiled)
    python = time_solves(ctrl, params[: max(1, args.solves // 4)])
    diff = max(abs(ctrl.solve(p, None, compiled)["command"] - ctrl.solve(p)["command"]) for p in params[:20])
    out = {"horizon_steps": args.horizon, "control_period_ms": 10.0, "variables": ctrl.n_w,
           "generated_c": generated, "casadi_interpreted": python, "max_command_difference_n": diff,
           "opt": optimisation_flag(), "machine": _machine()}
    if args.json:
        print_json(out)
        return 0
    from rich.table import Table
    table = Table(title=f"ftcas bench mpc: quarter car, {args.horizon} x 10 ms, {ctrl.n_w} unknowns",
                  title_justify="left")
    for col in ("solver", "solves", "mean us", "median us", "max us"):
        table.add_column(col, justify="right")
    for name, r in (("generated C", generated), ("CasADi", python)):
        table.add_row(name, str(r["solves"]), f"{r['mean_us']:.0f}", f"{r['median_us']:.0f}", f"{r['max_us']:.0f}")
    stdout_console().print(table)
    stdout_console().print(f"largest command difference C vs CasADi: {diff:.2e} N")
    return 0
