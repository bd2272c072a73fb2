"""``ftcas demo``: the default tire through its rigs, with plots and a summary table.

The default passenger tire (models/passenger_205_55R16.tir) with demo numerics (60 segments,
3 lateral shapes, 24 blocks per segment, so the whole demo takes about a minute on two cores):
modes on a fixed rim, load-deflection on a flat plate, the footprint at 4 kN, a slip-angle sweep
on a flat track at 36 km/h and a 10 mm cleat at 36 km/h.

``ftcas demo --mechanism`` runs the generic mechanism instead: the spring chain (n = 10) and the
ring of masses (n = 60), displaced by 1 mm and simulated for 1 s at h = 1e-4 s with
average-acceleration Newmark, with their response, energy balance and spectrum against

    omega_j^2 = (k_f + 4 k sin^2(j pi / n)) / m,   j = 0 .. n/2.
"""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from .common import add_json_flag, example_path, load_model, print_json, stderr_console, stdout_console

HELP = "run the default tire through modes, static, footprint, slip and cleat rigs and write plots"
DEMO_NUMERICS = {"segments": 60, "shapes": 3, "blocks": 24, "strips": 8}
H = 1e-4
DURATION = 1.0
DISPLACEMENT = 1e-3


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "demo", help=HELP,
        description=HELP + " (demo numerics: 60 segments, 3 shapes, 24 blocks per segment); --mechanism runs "
                           "the spring chain and ring of masses instead.")
    p.add_argument("--out", type=Path, default=Path("out/demo"), metavar="DIR",
                   help="directory for the plots (default out/demo)")
    p.add_argument("--mechanism", action="store_true",
                   help=f"the generic mechanism: spring chain and ring of masses, {DURATION:g} s at h = {H:g} s")
    add_json_flag(p)
    p.set_defaults(run=run)


class _Stages:
    """Rich progress lines on stderr, one per stage, with the stage's wall time."""

    def __init__(self):
        from rich.progress import Progress, SpinnerColumn, TextColumn
        self.progress = Progress(SpinnerColumn(finished_text="[green]done[/green]"),
                                 TextColumn("{task.description}"), console=stderr_console())

    def __enter__(self):
        self.progress.__enter__()
        return self

    def __exit__(self, *exc):
        return self.progress.__exit__(*exc)

    def run(self, label: str, fn, *args, **kwargs):
        task = self.progress.add_task(f"{label} ...", total=1)
        start = time.perf_counter()
        out = fn(*args, **kwargs)
        seconds = time.perf_counter() - start
        self.progress.update(task, completed=1, description=f"{label:<46} {seconds:7.3f} s")
        return out, seconds


def _simulate(stages: _Stages, name: str, options: dict, first_array: str):
    """Flatten, compile, displace element 0 of ``first_array`` and simulate; the run's figures."""
    import numpy as np

    from ftcas.runtime.native import compile_model

    flat, t_flat = stages.run(f"{name}: build + flatten", lambda: load_model(example_path(name), options).flatten())
    model, t_comp = stages.run(f"{name}: generate + compile C", compile_model, flat)
    inst = model.instance()
    x0 = flat.x_start.copy()
    first = flat.var_index(first_array, "x", 0)
    x0[first] += DISPLACEMENT
    inst.reset(x=x0)
    inst.initialize()
    energy_names = [g for g in flat.global_output_names if g.endswith("energy")]
    _, g0 = inst.outputs()
    steps = int(round(DURATION / H))
    res, t_sim = stages.run(f"{name}: simulate {DURATION:g} s ({steps} steps)", inst.simulate, steps, H)
    idx = [flat.global_output_names.index(g) for g in energy_names]
    e0 = float(np.sum(g0[idx]))
    energy = res.g[:, idx].sum(axis=1)
    drift = (energy - e0) / e0
    stats = inst.stats()
    t = np.concatenate([[0.0], res.t])
    xs = np.vstack([x0, res.x])
    figures = {
        "model": name, "options": options, "unknowns": flat.nx, "jacobian_nnz": flat.jac_nnz,
        "lu_nnz": flat.lu.nnz_lu, "flatten_s": t_flat, "compile_s": t_comp, "cached": model.cached,
        "steps": steps, "h": H, "simulate_s": t_sim, "wall_per_simulated_s": t_sim / (steps * H),
        "newton_per_step": stats["newton_iterations"] / max(stats["steps"], 1),
        "initial_energy_J": e0, "max_energy_drift": float(np.max(np.abs(drift))),
    }
    return flat, t, xs, np.concatenate([[0.0], drift]), figures


def run(args: argparse.Namespace) -> int:
    return run_mechanism(args) if args.mechanism else run_tire(args)


def run_tire(args: argparse.Namespace) -> int:
    from ..rigs.loading import footprint, load_deflection
    from ..rigs.modes import tire_modes
    from ..rigs.rolling import RollingCase, cleat_run, free_rolling_radius, roll
    from ..road import Cleat
    from ..tire.model import Tire
    from .cmd_rig import cleat_plot, footprint_plot, slip_plot, static_plot
    from .plots import tire_modes_plot

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    path = Path(__file__).resolve().parents[2] / "models" / "passenger_205_55R16.tir"
    plots, figures = {}, {}
    with _Stages() as stages:
        tire = Tire.from_file(path, **DEMO_NUMERICS)
        _, t_comp = stages.run("tire: generate + compile C", lambda: tire.compiled)
        modes, _ = stages.run("modes on a fixed rim (up to 200 Hz)", tire_modes, tire, 0.0, 200.0)
        plots["modes"] = tire_modes_plot(modes, tire.theta, tire.dof_names, tire.params.belt_width,
                                         f"{tire.name}: modes on a fixed rim", out / "modes.png")
        points, _ = stages.run("static: load-deflection 2, 4, 6 kN", load_deflection, tire, [2000, 4000, 6000])
        plots["static"] = static_plot(tire, points, out / "static.png")
        fp, _ = stages.run("footprint at 4 kN", footprint, tire, 4000.0)
        plots["footprint"] = footprint_plot(tire, fp, out / "footprint.png")
        speed = 10.0
        radius, _ = stages.run("free rolling radius at 36 km/h", free_rolling_radius, tire, speed, 4000.0)
        alphas = [0.0, 1.0, 2.0, 4.0, 8.0]
        slip = []
        for a in alphas:
            r, _ = stages.run(f"slip: alpha = {a:g} deg", roll, tire, RollingCase(speed, alpha_deg=a, load=4000.0),
                              0.3, 2e-4, radius)
            slip.append({"alpha_deg": a, "kappa": 0.0, **r.steady()})
        rig = argparse.Namespace(load=4000.0, speed=speed, camber=0.0, height=0.01, width=0.02)
        plots["slip"] = slip_plot(tire, rig, slip, out / "slip.png")
        cleat_tire = Tire(tire.params, name=f"{tire.name}_cleat", road=Cleat(x0=1.0, height_m=0.01, width=0.02))
        cleat, _ = stages.run("cleat 10 x 20 mm at 36 km/h", cleat_run, cleat_tire, speed, 4000.0)
        plots["cleat"] = cleat_plot(tire, rig, [cleat], out / "cleat.png")
    low = [m for m in modes if m.frequency_hz > 1.0]
    c_fa = -next(p for p in slip if p["alpha_deg"] == 1.0)["fy_n"]
    trail = next(p for p in slip if p["alpha_deg"] == 1.0)["mz_nm"] / c_fa
    figures = {
        "model": str(path), "numerics": DEMO_NUMERICS, "unknowns": tire.flat.nx,
        "blocks": int(tire.flat.layout("tread").count), "compile_s": t_comp, "cached": tire.compiled.cached,
        "first_modes_hz": {f"{m.plane} n={m.n} {m.label}": round(m.frequency_hz, 1) for m in low[:6]},
        "deflection_mm": {f"{p.load_n:.0f} N": round(1e3 * p.deflection_m, 2) for p in points},
        "footprint_mm": [round(1e3 * fp.length_m, 1), round(1e3 * fp.width_m, 1)],
        "rolling_radius_m": radius, "cornering_stiffness_n_per_deg": c_fa, "trail_mm": 1e3 * trail,
        "slip": slip, "cleat_peak_n": {"fx": cleat.peak_fx_n, "fz": cleat.peak_fz_n},
    }
    result = {"out": str(out), "tire": figures, "plots": {k: str(v) for k, v in plots.items()},
              "total_s": time.perf_counter() - start}
    if args.json:
        print_json(result)
        return 0
    from rich.table import Table
    table = Table(title=f"ftcas demo: {tire.name} ({', '.join(f'{k} {v}' for k, v in DEMO_NUMERICS.items())})",
                  title_justify="left")
    table.add_column("figure")
    table.add_column("value", justify="right")
    for name, value in figures["first_modes_hz"].items():
        table.add_row(f"mode {name}", f"{value:.1f} Hz")
    for name, value in figures["deflection_mm"].items():
        table.add_row(f"deflection at {name}", f"{value:.2f} mm")
    table.add_row("footprint at 4 kN (length x width)", f"{figures['footprint_mm'][0]:.0f} x "
                  f"{figures['footprint_mm'][1]:.0f} mm")
    table.add_row("free rolling radius (36 km/h)", f"{1e3 * radius:.1f} mm")
    table.add_row("cornering stiffness at 4 kN", f"{c_fa:.0f} N/deg")
    table.add_row("pneumatic trail at 1 deg", f"{1e3 * trail:.1f} mm")
    for p in slip[1:]:
        table.add_row(f"Fy, Mz at {p['alpha_deg']:g} deg", f"{p['fy_n']:.0f} N, {p['mz_nm']:.1f} N m")
    table.add_row("cleat peaks Fx, Fz (fixed axle)", f"{cleat.peak_fx_n:.0f} N, {cleat.peak_fz_n:.0f} N")
    con = stdout_console()
    con.print(table)
    for name, p in result["plots"].items():
        con.print(f"plot {name}: {p}")
    con.print(f"total {result['total_s']:.1f} s (ISO 8855 / TYDEX W-frame forces, road on tire)")
    return 0


def run_mechanism(args: argparse.Namespace) -> int:
    import numpy as np

    from .plots import chain_response_plot, sparsity_plot, spectrum_plot

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    plots = {}
    with _Stages() as stages:
        # -- spring chain: response of a few masses and the energy balance ------------------
        chain, t, xs, drift, chain_fig = _simulate(stages, "spring_chain", {"n": 10}, "mass")
        picks = [0, 1, 4, 9]
        sel = {f"mass {i + 1}": xs[:, chain.var_index("mass", "x", i)] for i in picks}
        title = (f"spring chain, n = 10, first mass displaced {DISPLACEMENT * 1e3:g} mm; "
                 f"Newmark h = {H:g} s")
        plots["chain_response"], _ = stages.run(
            "spring_chain: plot response and energy", chain_response_plot, t, sel, drift, title,
            out / "chain_response.png")

        # -- ring of masses: spectrum of one segment against the analytic frequencies -------
        ring, t, xs, drift, ring_fig = _simulate(stages, "ring_of_masses", {"n": 60}, "segment")
        n = ring.layout("segment").count
        m = _param(ring, "segment", "m")
        k = _param(ring, "link", "k")
        kf = _param(ring, "foundation", "k")
        j = np.arange(n // 2 + 1)
        omega = np.sqrt((kf + 4 * k * np.sin(j * math.pi / n) ** 2) / m)
        f_analytic = omega / (2 * math.pi)

        def spectrum():
            seg = xs[:, ring.var_index("segment", "x", 0)]
            seg = seg - seg.mean()
            nfft = 4 * len(seg)
            amp = np.abs(np.fft.rfft(seg * np.hanning(len(seg)), n=nfft)) * H
            freq = np.fft.rfftfreq(nfft, H)
            # Newmark (average acceleration) lengthens periods: T_num / T - 1 = (omega h)^2 / 12 + ...
            shift = 1 - 1 / ring.scheme.period_ratio(float(omega[-1] * H))
            note = (f"lines: analytic $\\omega_j^2 = (k_f + 4k\\,\\sin^2(j\\pi/n))/m$, j = 0..{n // 2}; "
                    f"Newmark period elongation: top mode {100 * shift:.2f} % low")
            title_ = (f"ring of masses, n = {n}: spectrum of segment 0 after a {DISPLACEMENT * 1e3:g} mm "
                      f"displacement ({DURATION:g} s, h = {H:g} s)")
            path = spectrum_plot(freq, amp, f_analytic, title_, out / "ring_spectrum.png", note=note)
            lo = (freq > 0.5 * f_analytic[0]) & (freq < 0.5 * (f_analytic[0] + f_analytic[1]))
            return path, float(freq[lo][np.argmax(amp[lo])]), shift

        (plots["ring_spectrum"], f_low, shift), _ = stages.run("ring_of_masses: plot spectrum", spectrum)
        plots["ring_sparsity"], _ = stages.run("ring_of_masses: plot sparsity", sparsity_plot, ring,
                                               out / "ring_sparsity.png")
        ring_fig["modes"] = {"analytic_hz": [float(f_analytic[0]), float(f_analytic[-1])],
                             "lowest_peak_hz": f_low, "top_mode_newmark_shift": shift}
    total = time.perf_counter() - start
    result = {"out": str(out), "scheme": ring.scheme.name, "h": H, "duration_s": DURATION,
              "models": [chain_fig, ring_fig], "plots": {k: str(v) for k, v in plots.items()}, "total_s": total}
    if args.json:
        print_json(result)
    else:
        _print_summary(result)
    return 0


def _param(flat, array: str, name: str) -> float:
    lay = flat.layout(array)
    return float(lay.params[0, lay.kernel.param_names.index(name)])


def _print_summary(result: dict) -> None:
    from rich.table import Table

    table = Table(title=f"ftcas demo: {result['duration_s']:g} s simulated at h = {result['h']:g} s, "
                        f"{result['scheme']} (average acceleration)", title_justify="left")
    for col, right in (("model", False), ("unknowns", True), ("nnz", True), ("compile s", True),
                       ("cached", False), ("wall s / sim s", True), ("Newton / step", True),
                       ("max |E/E0 - 1|", True)):
        table.add_column(col, justify="right" if right else "left")
    for m in result["models"]:
        opts = ", ".join(f"{k}={v}" for k, v in m["options"].items())
        table.add_row(f"{m['model']} ({opts})", str(m["unknowns"]), str(m["jacobian_nnz"]),
                      f"{m['compile_s']:.2f}", "yes" if m["cached"] else "no",
                      f"{m['wall_per_simulated_s']:.3f}", f"{m['newton_per_step']:.2f}",
                      f"{m['max_energy_drift']:.1e}")
    con = stdout_console()
    con.print(table)
    ring = result["models"][1]["modes"]
    con.print(f"ring: analytic modes {ring['analytic_hz'][0]:.1f} .. {ring['analytic_hz'][1]:.1f} Hz, "
              f"lowest simulated peak {ring['lowest_peak_hz']:.1f} Hz")
    for name, path in result["plots"].items():
        con.print(f"plot {name}: {path}")
    con.print(f"total {result['total_s']:.1f} s")
