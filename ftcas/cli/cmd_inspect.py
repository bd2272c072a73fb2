"""``ftcas inspect MODEL``: what a model flattens to, without generating or compiling any C."""
from __future__ import annotations

import argparse
from .common import add_json_flag, figure_path, key_value, load_model, print_json, stdout_console, stderr_console

HELP = "show a model's components, sizes, Jacobian pattern and LU fill (no C is compiled)"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "inspect", help=HELP, description=HELP + ".",
        epilog="example: ftcas inspect models/examples/ring_of_masses.py --option n=360 --sparsity ring.png")
    p.add_argument("model", metavar="MODEL", help="model file: a .py set-up defining build_system(**options)")
    p.add_argument("--option", "-o", metavar="KEY=VALUE", action="append", type=key_value, default=[],
                   help="keyword argument of build_system (repeatable); numbers are parsed as int/float")
    p.add_argument("--sparsity", metavar="PNG", type=figure_path,
                   help="write a spy plot of the Jacobian pattern (.png; .pdf and .svg work too)")
    add_json_flag(p)
    p.set_defaults(run=run)


def component_rows(flat) -> list[dict]:
    """One entry per element array of a flat model."""
    rows = []
    for lay in flat.arrays:
        k = lay.kernel
        owned = [k.builder.variables[lv.source[1]] for lv in k.local if lv.source[0] == "var"]
        rows.append({
            "name": lay.name,
            "component": k.name,
            "kernel": lay.kernel_index,
            "count": lay.count,
            "local": {"dofs": k.nq, "states": k.nz, "algebraic": k.nw},
            "owned": {key: sum(v.kind == kind for v in owned)
                      for key, kind in (("dofs", "dof"), ("states", "state"), ("algebraic", "algebraic"))},
            "ports": {name: {"kind": port.kind, "size": port.size} for name, port in k.builder.ports.items()},
            "parameters": list(k.param_names),
            "inputs": list(k.input_names),
            "outputs": list(k.output_names),
        })
    return rows


def summary(flat) -> dict:
    """The figures of ``ftcas inspect --json``."""
    lu = flat.lu
    return {
        "model": flat.name,
        "dofs": flat.nq,
        "states": flat.nz,
        "algebraic": flat.nw,
        "unknowns": flat.nx,
        "inputs": flat.nu,
        "parameters": flat.n_parameters,
        "elements": flat.n_elements,
        "kernels": len(flat.kernels),
        "jacobian_size": flat.nx,
        "jacobian_nnz": flat.jac_nnz,
        "jacobian_density": flat.jac_density,
        "lu_nnz": lu.nnz_lu,
        "lu_ordering": lu.ordering,
        "lu_fill": lu.nnz_lu / flat.jac_nnz if flat.jac_nnz else 0.0,
        "lu_flops": lu.flops(),
        "scheme": flat.scheme.name,
        "input_names": list(flat.input_names),
        "global_outputs": list(flat.global_output_names),
        "components": component_rows(flat),
        # the compiled step's fused arrays: one kernel call per element for several declared arrays
        "fused": [{"name": lay.name, "members": [flat.arrays[i].name for i in lay.members], "count": lay.count,
                   "unknowns": lay.kernel.nx, "jacobian_entries": int(lay.jac_pos.shape[1]),
                   # the members whose outputs it computes too (those feeding the step outputs: a tire's hub wrench)
                   "outputs_of": [flat.arrays[i].name for i in lay.members
                                  if flat.arrays[i].y_from == len(flat.arrays) + j]}
                  for j, lay in enumerate(flat.fused)],
        # the cyclic symmetry the compiled step keeps its LU factors by (System.cyclic_symmetry), or why a
        # declared one was left out
        "cyclic_symmetry": None if flat.symmetry is None else {
            "period": flat.symmetry.period,
            "shifts": {lay.name: lay.sym_shift for lay in flat.arrays if lay.sym_shift}},
        "cyclic_symmetry_note": flat.symmetry_note,
    }


def run(args: argparse.Namespace) -> int:
    system = load_model(args.model, dict(args.option))
    flat = system.flatten()
    info = summary(flat)
    info["file"] = str(args.model)
    info["options"] = dict(args.option)
    if args.sparsity:
        from .plots import sparsity_plot
        info["sparsity_png"] = str(sparsity_plot(flat, args.sparsity))
        if not args.json:
            stderr_console().print(f"wrote {info['sparsity_png']}")
    if args.json:
        print_json(info)
    else:
        print_tables(info)
    return 0


def _symmetry_text(info: dict) -> str:
    sym = info["cyclic_symmetry"]
    if sym is None:
        return f"none ({info['cyclic_symmetry_note']})" if info["cyclic_symmetry_note"] else "none"
    shifts = ", ".join(f"{name} +{shift}" for name, shift in sym["shifts"].items())
    return f"period {sym['period']} (elements per step: {shifts})"


def print_tables(info: dict) -> None:
    from rich.table import Table

    con = stdout_console()
    opts = ", ".join(f"{k}={v}" for k, v in info["options"].items())
    con.print(f"[bold]{info['model']}[/bold]  ({info['file']}{'; ' + opts if opts else ''})")

    comp = Table(title="components (element arrays)", title_justify="left")
    for col, right in (("array", False), ("component", False), ("count", True), ("dofs", True), ("states", True),
                       ("alg.", True), ("ports", False), ("parameters", False), ("inputs", False),
                       ("outputs", False)):
        comp.add_column(col, justify="right" if right else "left")
    for c in info["components"]:
        own, loc = c["owned"], c["local"]
        ports = ", ".join(f"{n}" + (f"[{p['size']}]" if p["size"] > 1 else "") + ("" if p["kind"] == "dof" else
                                                                                   f" ({p['kind']})")
                          for n, p in c["ports"].items())
        comp.add_row(c["name"], c["component"], str(c["count"]),
                     f"{own['dofs']}/{loc['dofs']}", f"{own['states']}/{loc['states']}",
                     f"{own['algebraic']}/{loc['algebraic']}", ports or "-",
                     ", ".join(c["parameters"]) or "-", ", ".join(c["inputs"]) or "-",
                     ", ".join(c["outputs"]) or "-")
    con.print(comp)
    con.print("  dofs / states / alg.: owned per element / local (owned + port entries) per element", style="dim")

    sizes = Table(title="system", title_justify="left", show_header=False)
    sizes.add_column("quantity")
    sizes.add_column("value")
    rows = [
        ("dofs (q)", info["dofs"]), ("first-order states (z)", info["states"]),
        ("algebraic (w)", info["algebraic"]), ("unknowns", info["unknowns"]),
        ("inputs", info["inputs"]), ("parameters", info["parameters"]),
        ("elements", info["elements"]), ("kernels", info["kernels"]),
        ("fused in the compiled step", "; ".join(
            f"{f['name']} ({f['unknowns']} unknowns, {f['jacobian_entries']} Jacobian entries"
            + (f"; outputs of {', '.join(f['outputs_of'])}" if f["outputs_of"] else "") + ")"
            for f in info["fused"]) or "-"),
        ("cyclic symmetry", _symmetry_text(info)),
        ("Jacobian size", f"{info['jacobian_size']} x {info['jacobian_size']}"),
        ("Jacobian non-zeros", info["jacobian_nnz"]),
        ("Jacobian density", f"{info['jacobian_density']:.4g}"),
        ("LU non-zeros (fill)", f"{info['lu_nnz']} ({info['lu_fill']:.2f} x nnz)"),
        ("LU ordering", info["lu_ordering"]),
        ("LU multiply-adds", info["lu_flops"]),
        ("integration scheme", info["scheme"]),
        ("input names", ", ".join(info["input_names"]) or "-"),
        ("global outputs", ", ".join(info["global_outputs"]) or "-"),
    ]
    for name, value in rows:
        sizes.add_row(name, str(value))
    con.print(sizes)
