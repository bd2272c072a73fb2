"""``ftcas demo``: the mechanism end to end on its two examples, with plots.

Until the tire components land this runs the spring chain (n = 10) and the ring of masses
(n = 60, the prototype of the belt): flatten, generate + compile C, displace the first mass by
1 mm, simulate 1 s at h = 1e-4 s with average-acceleration Newmark (no numerical damping), then
plot what a dynamics engineer checks first: the response and the energy balance of the chain,
and the spectrum of a ring segment against the analytic ring frequencies

    omega_j^2 = (k_f + 4 k sin^2(j pi / n)) / m,   j = 0 .. n/2.
"""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from .common import add_json_flag, example_path, load_model, print_json, stderr_console, stdout_console

HELP = "run the example models end to end and write plots (spring chain, ring of masses)"
H = 1e-4
DURATION = 1.0
DISPLACEMENT = 1e-3


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "demo", help=HELP,
        description=HELP + f": compile, displace the first mass by {DISPLACEMENT * 1e3:g} mm, simulate "
                           f"{DURATION:g} s at h = {H:g} s (average-acceleration Newmark), write PNG plots and "
                           "print a summary. The tire itself is not in the demo yet.")
    p.add_argument("--out", type=Path, default=Path("out/demo"), metavar="DIR",
                   help="directory for the plots (default out/demo)")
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
