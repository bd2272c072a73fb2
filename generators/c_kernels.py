"""Generate the C of a flattened model's element kernels and the kernel table the runtime reads.

Only the kernels are generated: element counts, index maps and sparsity patterns are run-time
data, so the generated source (and the compile time) is the same for a ring of 60 or 360
segments. The hand-written step driver and sparse LU in ``codegen/`` are compiled alongside.
"""
from __future__ import annotations

import math
import re
from collections import Counter

import casadi as ca
import numpy as np

from ftcas.codegen import SOURCE_DIR, source
from ftcas.modeling.flat import FlatModel
from ftcas.generators.c_lanes import FUNCTIONS as LANE_FUNCTIONS, lane_block

RUNTIME_SOURCES = ("ftcas_step.c", "ftcas_lu.c")
RUNTIME_HEADERS = ("ftcas_runtime.h", "ftcas_lu.h")
FUNCTIONS = ("eval", "mass", "output", "update")


def kernel_source(model: FlatModel) -> str:
    """C text of every kernel function plus ``ftcas_generated_kernels()``."""
    cg = ca.CodeGenerator("ftcas_kernels.c", {"casadi_int": "int", "with_header": False, "with_mem": False,
                                               "verbose": False, "indent": 2})
    for kernel in model.c_kernels:
        for fn in kernel.c_functions():     # p extended by the parameter-only values (Kernel.c_params)
            cg.add(fn)
    body = _shared_reciprocals(_inline_math(cg.dump()))
    lane_names = [_lane_wrappers(kernel) for kernel in model.c_kernels]
    uniform = uniform_params(model)
    lanes, with_lanes = lane_block(body, [w for ws in lane_names for w in ws.values()],
                                   {w: uniform[i] for i, ws in enumerate(lane_names) for w in ws.values()})
    table = ['', '#include "ftcas_runtime.h"', '', lanes]
    rows = []
    for i, kernel in enumerate(model.c_kernels):
        vanishing = "0"
        if kernel.vanishing:
            vanishing = f"ftcas_vanishing_{i}"
            flags = ", ".join("1" if n in kernel.vanishing else "0" for n in kernel.output_names)
            table.append(f"static const unsigned char {vanishing}[{len(kernel.output_names)}] = {{{flags}}};")
        names = [f.name() for f in kernel.functions()[:4]]
        active = kernel.active.name() if kernel.has_activity else None
        resid = kernel.residual.name()
        bound = kernel.bound.name() if kernel.bound is not None else None
        bound_params = "0"
        if kernel.bound_params:
            bound_params = f"ftcas_bound_params_{i}"
            table.append(f"static const int {bound_params}[{len(kernel.bound_params)}] = "
                         f"{{{', '.join(map(str, kernel.bound_params))}}};")
        rows_jac, rows_entries = kernel.rows_jac.name() if kernel.rows_jac is not None else None, "0"
        if kernel.rows_jac_entries:
            rows_entries = f"ftcas_rows_jac_entries_{i}"
            table.append(f"static const int {rows_entries}[{len(kernel.rows_jac_entries)}] = "
                         f"{{{', '.join(map(str, kernel.rows_jac_entries))}}};")
        x4 = ", ".join(f"FTCAS_X4({lane_names[i][f]}_x4)" if lane_names[i].get(f) in with_lanes else "0"
                       for f in LANE_FUNCTIONS)
        alike = "0"
        if uniform[i]:
            alike = f"ftcas_uniform_params_{i}"
            table.append(f"static const int {alike}[{len(uniform[i])}] = {{{', '.join(map(str, sorted(uniform[i])))}}};")
        x4 += f", {len(uniform[i])}, {alike}"
        rows.append("  {\"%s\", %s, %s, %s, %s, %r, %s, %s, %s, %d, %d, %d, %s, %s, %d, %s, %s, %s, %d, %s, %d, %s}" % (
            kernel.name, ", ".join(names), ", ".join(n + "_work" for n in names),
            active or "0", (active + "_work") if active else "0", float(kernel.active_margin),
            resid, resid + "_work", vanishing, int(kernel.active_rates), kernel.active_mode, kernel.rates_read,
            bound or "0", (bound + "_work") if bound else "0", len(kernel.bound_params), bound_params,
            rows_jac or "0", (rows_jac + "_work") if rows_jac else "0", len(kernel.rows_jac_entries), rows_entries,
            int(kernel.active_modes), x4))
    table.append(f"static const ftcas_kernel ftcas_kernel_table[{max(len(rows), 1)}] = {{")
    table.append(",\n".join(rows))
    table.append("};")
    table.append("")
    table.append("const ftcas_kernel* ftcas_generated_kernels(int* n) {")
    table.append(f"  if (n) *n = {len(rows)};")
    table.append("  return ftcas_kernel_table;")
    table.append("}")
    return body + "\n".join(table) + "\n"


def uniform_params(model: FlatModel) -> list[frozenset[int]]:
    """Per kernel of the compiled model: the parameters (of p as the C functions read it, Kernel.c_params) that
    every element of each array of the kernel has alike; its four-lane functions read those from the array's first
    element's, and the step checks the model data for them (ftcas_new)."""
    sets = []
    for i, kernel in enumerate(model.c_kernels):
        same = None
        for lay in model.c_arrays:
            if lay.kernel_index != i or lay.count == 0:
                continue
            p = kernel.c_params(lay.params)
            alike = np.all(p == p[:1], axis=0) if p.shape[1] else np.zeros(0, dtype=bool)
            same = alike if same is None else same & alike
        sets.append(frozenset(np.flatnonzero(same).tolist()) if same is not None else frozenset())
    return sets


def _lane_wrappers(kernel) -> dict[str, str]:
    """The generated names of the kernel's functions the driver evaluates four at a time (those it has: the activity
    check and the group bound are optional)."""
    functions = {f: getattr(kernel, f) for f in LANE_FUNCTIONS}
    if not kernel.has_activity:
        functions.pop("active")
    return {f: fn.name() for f, fn in functions.items() if fn is not None}


# C99's fmax / fmin (the other operand where one is NaN), inline: libm's are calls through the PLT that GCC
# expands only under -ffinite-math-only (about 1 % of a rolling tire's step).
# atan2(y, x) near the positive x axis (x > 0, 0 < |y / x| <= 1/4: a belt node's angle to its neighbour or its
# rim position) by atan's series to the power 25 (the first term left out is 7e-18 of the value there), and sin
# and cos of 0 < |x| <= 1/4 (a tread block's half twist) by theirs to the powers 13 and 14, within an ulp of
# libm's (tests/test_codegen.py), inline, and the same sums four lanes at a time (generators/c_lanes.py: a
# vector function calling libm spills every vector register it holds); elsewhere libm's, with its zeros,
# infinities and NaNs. Sixteenth session: atan2 rt 3-4 % faster a step, sin and cos 1-3 %
ATAN_SERIES = [(-1.0) ** k / (2 * k + 1) for k in range(12, 0, -1)]
SIN_SERIES = [(-1.0) ** k / math.factorial(2 * k + 1) for k in range(6, 0, -1)]
COS_SERIES = [(-1.0) ** k / math.factorial(2 * k) for k in range(7, 0, -1)]


def horner(coefficients, indent="  ", first="double p = {!r};") -> str:
    """p = c0; p = p * u + c1; ...: a series' sum in u = x * x, highest power first (first: how p starts, the
    four-lane form's a splat: generators/c_lanes.py)"""
    return indent + first.format(coefficients[0]) + "\n" + "".join(f"{indent}p = p * u + {c!r};\n"
                                                                   for c in coefficients[1:])


_INLINE_MATH = f"""
static inline double ftcas_fmax(double x, double y) {{ return x > y || y != y ? x : y; }}
static inline double ftcas_fmin(double x, double y) {{ return x < y || y != y ? x : y; }}
static inline double ftcas_atan2(double y, double x) {{
  const double t = y / x, u = t * t;
  if (!(x > 0.0 && t != 0.0 && fabs(t) <= 0.25)) return atan2(y, x);
{horner(ATAN_SERIES)}  return t + t * (u * p);
}}
static inline double ftcas_sin(double x) {{
  const double u = x * x;
  if (!(x != 0.0 && fabs(x) <= 0.25)) return sin(x);
{horner(SIN_SERIES)}  return x + x * (u * p);
}}
static inline double ftcas_cos(double x) {{
  const double u = x * x;
  if (!(fabs(x) <= 0.25)) return cos(x);
{horner(COS_SERIES)}  return 1.0 + u * p;
}}
"""


_INLINE_CALL = re.compile(r"^(\s*a\d+=)(atan2|sin|cos)\(", re.M)


def _inline_math(body: str) -> str:
    """The inline math above: CasADi's casadi_fmax / casadi_fmin helpers calling the inline versions (each left as it is where its
    text differs, and the whole body where it has no math.h to put them after), its atan2, sin and cos lines
    the inline ones."""
    head, sep, rest = body.partition("#include <math.h>\n")
    if not sep:
        return body
    for name in ("fmax", "fmin"):
        rest = rest.replace(f"return {name}(x, y);", f"return ftcas_{name}(x, y);")
    rest = _INLINE_CALL.sub(r"\1ftcas_\2(", rest)
    return head + sep + _INLINE_MATH + rest


# one CasADi operation a line: "a07=(a02/a01);", every variable an a<number> local of its function
_DIV = re.compile(r"^(\s*)(a\d+)=\((a\d+)/(a\d+)\);$")
_ASSIGN = re.compile(r"^\s*(a\d+)=")


def _shared_reciprocals(body: str) -> str:
    """Each generated function's divisions by one value (a variable between two of its assignments) made a
    reciprocal and products where there are two or more: x / d -> x * (1 / d), the same arithmetic with other
    rounding. The kernels' gradients divide by the same norms many times (a tread block's residual 32
    divisions, ten by one length; 1036 in the rt set's kernels, 397 after) and GCC keeps every division
    without -freciprocal-math, which would do the same but only where a build has the flag (the exported
    Makefile, a user's CFLAGS): here every build computes the same bits. rt set 3-4 % faster a step, the
    standard set the same (fifteenth session); the hub forces 1e-9 N from the divisions' ones."""
    lines = body.split("\n")
    out = []
    i = 0
    while i < len(lines):
        out.append(lines[i])
        if lines[i].startswith("static int casadi_f") and lines[i].rstrip().endswith("{"):
            j = i + 1
            while j < len(lines) and lines[j] != "}":
                j += 1
            out.extend(_function_reciprocals(lines[i + 1:j]))
            i = j
            continue
        i += 1
    return "\n".join(out)


def _division_keys(lines: list[str]):
    """Each line, its division match and the value it divides by: (denominator, how often it was assigned
    before), None where the line divides by nothing."""
    version = {}
    for line in lines:
        m = _DIV.match(line)
        yield line, m, (m.group(4), version.get(m.group(4), 0)) if m else None
        a = _ASSIGN.match(line)
        if a:                              # a later division by it divides by another value
            version[a.group(1)] = version.get(a.group(1), 0) + 1


def _function_reciprocals(lines: list[str]) -> list[str]:
    """One function body's lines with its shared divisions as products (_shared_reciprocals)."""
    keyed = list(_division_keys(lines))
    count = Counter(key for _, _, key in keyed if key is not None)
    recip, shown = {}, []
    for line, m, key in keyed:
        if key is None or count[key] < 2:
            shown.append(line)
            continue
        indent, dst, num, den = m.groups()
        if key not in recip:
            recip[key] = f"r{len(recip):02d}"
            shown.append(f"{indent}{recip[key]}=(1./{den});")
        shown.append(f"{indent}{dst}=({num}*{recip[key]});")
    if not recip:
        return lines
    names = sorted(recip.values())
    return ["  casadi_real " + ", ".join(names[k:k + 12]) + ";" for k in range(0, len(names), 12)] + shown


def library_sources(model: FlatModel) -> dict[str, str]:
    """All sources of the model's shared library: generated kernels plus the shipped runtime."""
    sources = {"ftcas_kernels.c": kernel_source(model)}
    for name in RUNTIME_SOURCES + RUNTIME_HEADERS:
        sources[name] = source(name).read_text()
    return sources


__all__ = ["kernel_source", "library_sources", "SOURCE_DIR"]
