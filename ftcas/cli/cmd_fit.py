"""``ftcas fit FILE.tir -o OUT.tir``: internal parameters identified from the file's user-level data.

The [FTIRE_DATA] block (static deflections, tangential stiffnesses, slip and cornering stiffness,
trail, modal frequencies and damping, with their ``weight_*`` keys) is matched by the virtual rigs
of the tire (:func:`ftcas.fit.identify.fit`); OUT.tir holds the fitted internal blocks and the
[FTIRE_DATA] block, and loads like any other tire. The table gives every datum's target, achieved
value (at the file's numerics), error and weight; a datum the fit cannot meet is named with the
data it conflicts with and why.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from .common import UserError, add_json_flag, figure_path, positive_int, print_json, stderr_console, stdout_console

HELP = "fit a tire's internal parameters to its user-level data ([FTIRE_DATA]) with the virtual rigs"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "fit", help=HELP,
        description=HELP + ": static deflections, tangential stiffnesses, slip / cornering stiffness, trail and "
        "the modes f1 f2 f4 f5 f6 with D1 D2 D4, weighted by the weight_* keys; weighted least squares with "
        "exact gradients through the model (finite differences for the rolling data), coarse numerics in the "
        "loop and a check with the file's own.",
        epilog="example: ftcas estimate '205/55 R16 91V' -o est.tir && ftcas fit est.tir -o fitted.tir "
               "--report fit.png")
    p.add_argument("model", metavar="FILE.tir", help="property file with an [FTIRE_DATA] block")
    p.add_argument("-o", "--output", required=True, metavar="OUT.tir", help="fitted property file to write (.tir)")
    p.add_argument("--report", type=figure_path, metavar="PNG",
                   help="figure: target vs achieved per datum, and the load-deflection curve with the two "
                        "measured points")
    p.add_argument("--max-evaluations", type=positive_int, default=30, metavar="N",
                   help="rig evaluations per least-squares round (default 30)")
    p.add_argument("--corrections", type=int, choices=range(0, 4), default=1, metavar="K",
                   help="rounds that move the coarse targets by the file numerics' results (0..3, default 1)")
    add_json_flag(p)
    p.set_defaults(run=run)


def _check_paths(source: Path, out: Path) -> None:
    if source.suffix.lower() != ".tir":
        raise UserError(f"{source}: not a tire property file (suffix {source.suffix or 'none'!r})",
                        hint="give a .tir file with an [FTIRE_DATA] block, e.g. one written by 'ftcas estimate'")
    if not source.exists():
        raise UserError(f"{source}: no such property file", hint="check the path")
    if out.suffix.lower() != ".tir":
        raise UserError(f"{out}: the output must be a tire property file ending in .tir", hint="e.g. -o fitted.tir")
    if out.is_dir():
        raise UserError(f"{out}: is a directory", hint="give a file name, e.g. -o fitted.tir")


def run(args: argparse.Namespace) -> int:
    from ..fit.identify import fit, read_for_fit, write_fitted
    from ..tire.parameters import load

    source, out = Path(args.model), Path(args.output)
    _check_paths(source, out)
    user, pf = read_for_fit(source)                  # PropertyFileError / FitError: exit 2, file:line: key
    err = stderr_console()
    with err.status("fitting ...") as status:
        result = fit(user, corrections=args.corrections, max_evaluations=args.max_evaluations,
                     log=lambda line: status.update(f"fitting: {line}"))
    write_fitted(result, pf, out)
    if load(out)[0].values != result.params.values:           # the promise of the file format
        raise UserError(f"{out}: reads back different numbers", hint="please report this with the input file")
    err.print(f"wrote {out} ({result.seconds['total']:.0f} s, {result.evaluations} rig evaluations)")
    if args.report:
        err.print(f"wrote {report_plot(result, args.report)}")
    if args.json:
        print_json({"input": str(source), "output": str(out), **result.as_dict()})
        return 0
    con = stdout_console()
    con.print(result.table())
    con.print("factors on the first guess: " + ", ".join(f"{k} {v:.3g}" for k, v in result.factors.items()))
    for c in result.conflicts:
        con.print(f"[red]conflict[/red]: {c.message}")
    return 0


def report_plot(result, path: Path) -> Path:
    """Target vs achieved per datum (bars in % of the target, the tolerance band shaded), and the
    fitted load-deflection curve with the two measured points."""
    import numpy as np

    from ..fit.identify import load_deflection_curve
    from .plots import _figure, _save

    fig = _figure(11.0, 4.8)
    bars, curve = fig.subplots(1, 2, width_ratios=[1.6, 1.0])
    names = [d.key for d in result.data]
    x = np.arange(len(names))
    bars.bar(x - 0.2, 100.0 * np.ones(len(x)), 0.4, color="0.75", label="target")
    bars.bar(x + 0.2, [100.0 * (1 + d.error) for d in result.data], 0.4,
             color=["tab:blue" if d.met else "tab:red" for d in result.data], label="achieved")
    for i, d in enumerate(result.data):
        bars.fill_between([i - 0.45, i + 0.45], 100 * (1 - d.spec.tolerance), 100 * (1 + d.spec.tolerance),
                          color="tab:green", alpha=0.15, linewidth=0)
    bars.set_xticks(x, names, rotation=60, ha="right", fontsize=8)
    bars.set_ylabel("% of target (band: tolerance)")
    bars.set_title("user-level data: target vs achieved (red: off)", fontsize=10)
    bars.legend(fontsize=8, loc="lower left")
    bars.grid(True, axis="y", linewidth=0.3)
    d, f = load_deflection_curve(result.params, result.user)
    curve.plot(1e3 * d, 1e-3 * f, "-", color="tab:blue", label="fitted tire")
    u = result.user.values
    measured = [(u["first_deflection"], u["stat_wheel_load_at_first_defl"]),
                (u["second_deflection"], u["stat_wheel_load_at_second_defl"])]
    curve.plot([1e3 * m[0] for m in measured], [1e-3 * m[1] for m in measured], "s", color="tab:red",
               label="measured")
    curve.set_xlabel("deflection (mm)")
    curve.set_ylabel("vertical load (kN)")
    curve.set_xlim(left=0)
    curve.set_ylim(bottom=0)
    curve.grid(True, linewidth=0.3)
    curve.legend(fontsize=8)
    curve.set_title("load-deflection on a flat plate", fontsize=10)
    return _save(fig, path)
