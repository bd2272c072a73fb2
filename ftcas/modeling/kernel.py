"""Turn one component's declarations into its element kernel: a few small CasADi functions.

Every kernel function takes the same ten arguments, the element's local view of the system:

    q, v, a  local dof positions, velocities, accelerations (owned dofs first, then dof-port entries)
    z      local first-order states            (owned, then state-port entries)
    w      local algebraic variables           (owned, then algebraic-port entries)
    m      the element's modes, u its inputs, p its parameters, t time
    c      Jacobian coefficients (cq, cv, ca, cz, cw) chosen by the time integrator, and the step size h

and the functions are

    eval:   r = local residual contribution (size nq + nz + nw),
            J = cq dr/dq + cv dr/dv + ca dr/da | cz dr/dz | cw dr/dw   (sparse, structural)
    mass:   local constant mass / capacity matrix over [q; z]   (depends on p only; inertia
            that depends on the state, as in a rotating frame, goes into r through ``a``)
    residual: r alone (the iterations that keep their Jacobian factors call this)
    output: per-element outputs
    update: new modes after an accepted step
    active: (optional) > 0 where the element contributes at all; the step skips the others

The generated C calls them once per element and scatters through fixed index maps, so the
code size does not depend on the number of elements. Its versions of the functions (``c_functions``)
read an extended parameter vector, p followed by the values of the functions' parameter-only
subexpressions (a node's cos(theta), a stiffness times a length...): ``c_params`` computes those once
per element when the model data is written, instead of once per call in every Newton iteration.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ModelError
from .component import Component, ElementBuilder

ARG_NAMES = ("q", "v", "a", "z", "w", "m", "u", "p", "t", "c")


@dataclass(frozen=True)
class LocalVar:
    kind: str
    source: tuple       # ("var", name) or ("port", name, index)

    @property
    def label(self) -> str:
        if self.source[0] == "var":
            return self.source[1]
        return f"{self.source[1]}[{self.source[2]}]"


@dataclass
class Kernel:
    component: Component
    builder: ElementBuilder
    local: list[LocalVar]
    nq: int
    nz: int
    nw: int
    param_names: list[str]
    input_names: list[str]
    mode_names: list[str]
    output_names: list[str]
    eval: ca.Function
    mass: ca.Function
    output: ca.Function
    update: ca.Function
    residual: ca.Function
    active: ca.Function | None = None
    bound: ca.Function | None = None  # the activity's bound for a group of elements (ElementBuilder.group_bound)
    bound_params: tuple[int, ...] = ()  # the parameters it reads: a group shares their values
    active_margin: float = 0.0
    vanishing: tuple[str, ...] = ()   # outputs exactly zero wherever active <= 0
    active_rates: bool = False        # the activity check reads velocities or accelerations
    active_modes: bool = False        # the activity check reads the element's modes
    active_mode: int = -1             # index of a mode that makes the element active where > 0.5, -1: none
    rates_read: int = 3               # what any of its functions reads: 1 velocities, 2 accelerations (bits)
    # first-order state rows whose step Jacobian depends on the element's modes (a friction slider's row: stick
    # or slide), and the modes it depends on: the step corrects these rows' Newton corrections while its kept
    # LU factors are of other modes (codegen/ftcas_step.c, fix_rows_build)
    mode_rows: tuple[int, ...] = ()
    jac_modes: tuple[int, ...] = ()
    # the step Jacobian's entries in those rows alone (indices into eval's J nonzeros) and the function that
    # computes them: the correction of the rows needs them, not the whole element Jacobian
    rows_jac: ca.Function | None = None
    rows_jac_entries: tuple[int, ...] = ()
    c_funcs: dict | None = None       # name -> the function as compiled to C: arguments with p extended
    derive: ca.Function | None = None  # p -> the parameter-only values that extend it (None: none)

    @property
    def has_activity(self) -> bool:
        return self.active is not None

    @property
    def nx(self) -> int:
        return self.nq + self.nz + self.nw

    @property
    def name(self) -> str:
        return self.component.name

    def jac_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) of the local Jacobian's nonzeros in CasADi's storage order (column-major)."""
        sp = self.eval.sparsity_out(1)
        return np.asarray(sp.row(), dtype=np.int64), np.asarray(sp.get_col(), dtype=np.int64)

    def mass_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        sp = self.mass.sparsity_out(0)
        return np.asarray(sp.row(), dtype=np.int64), np.asarray(sp.get_col(), dtype=np.int64)

    def functions(self) -> list[ca.Function]:
        return [self.eval, self.mass, self.output, self.update, self.residual] + \
            ([self.active] if self.active is not None else []) + ([self.bound] if self.bound is not None else []) + \
            ([self.rows_jac] if self.rows_jac is not None else [])

    def c_functions(self) -> list[ca.Function]:
        """The functions as the C calls them (same order as :meth:`functions`): p extended by
        :meth:`c_params`."""
        if self.c_funcs is None:
            return self.functions()
        return [self.c_funcs[f.name()] for f in self.functions()]

    def c_params(self, params: np.ndarray) -> np.ndarray:
        """count x np parameters -> count x (np + derived): each element's row followed by the values of
        the parameter-only subexpressions, as the C functions read them."""
        params = np.ascontiguousarray(params, dtype=float)
        if self.derive is None or params.shape[0] == 0:
            return params
        derived = np.asarray(self.derive.map(params.shape[0])(params.T)).reshape(-1, params.shape[0]).T
        return np.ascontiguousarray(np.hstack([params, derived]))


def _local_layout(b: ElementBuilder) -> list[LocalVar]:
    local = []
    for kind in ("dof", "state", "algebraic"):
        local += [LocalVar(kind, ("var", v.name)) for v in b.variables.values() if v.kind == kind]
        for port in b.ports.values():
            if port.kind == kind:
                local += [LocalVar(kind, ("port", port.name, i)) for i in range(port.size)]
    return local


def _symbol(b: ElementBuilder, lv: LocalVar, derivative: int = 0) -> ca.SX:
    if lv.source[0] == "var":
        var = b.variables[lv.source[1]]
        return (var.sym, var.vel, var.accel)[derivative]
    port = b.ports[lv.source[1]]
    return (port.syms, port.vels, port.accels)[derivative][lv.source[2]]


def compile_kernel(component: Component, prefix: str) -> Kernel:
    """Build the kernel functions of ``component``; ``prefix`` names them in generated C."""
    b = component.build()
    local = _local_layout(b)
    index = {lv.source: i for i, lv in enumerate(local)}
    kinds = [lv.kind for lv in local]
    nq, nz, nw = kinds.count("dof"), kinds.count("state"), kinds.count("algebraic")
    nx = nq + nz + nw

    q = ca.vertcat(*[_symbol(b, lv) for lv in local[:nq]]) if nq else ca.SX(0, 1)
    v = ca.vertcat(*[_symbol(b, lv, 1) for lv in local[:nq]]) if nq else ca.SX(0, 1)
    acc = ca.vertcat(*[_symbol(b, lv, 2) for lv in local[:nq]]) if nq else ca.SX(0, 1)
    z = ca.vertcat(*[_symbol(b, lv) for lv in local[nq:nq + nz]]) if nz else ca.SX(0, 1)
    w = ca.vertcat(*[_symbol(b, lv) for lv in local[nq + nz:]]) if nw else ca.SX(0, 1)
    m = ca.vertcat(*[s for s, _ in b.modes.values()]) if b.modes else ca.SX(0, 1)
    u = ca.vertcat(*[s for s, _, _ in b.inputs.values()]) if b.inputs else ca.SX(0, 1)
    p = ca.vertcat(*[par.sym for par in b.parameters.values()]) if b.parameters else ca.SX(0, 1)
    t = b.time
    c = b.coefficients
    args = [q, v, acc, z, w, m, u, p, t, c]

    def key_of(target) -> tuple:
        return ("var", target[1]) if target[0] == "var" else ("port", target[1], target[2])

    r = [ca.SX(0)] * nx
    for target, expr in b.contributions:
        r[index[key_of(target)]] = r[index[key_of(target)]] + expr
    r = ca.vertcat(*r) if nx else ca.SX(0, 1)
    r_rest = r
    # apply_at's forces: each the residual -G^T f_bar, linear in a stand-in f_bar for its force f
    point_terms = []
    for point, force, ports in b.point_forces:
        f_bar = ca.SX.sym("f_bar", force.numel())
        r_bar = [ca.SX(0)] * nx
        for port in ports:
            gen = ca.mtimes(ca.jacobian(point, port.q).T, f_bar)
            for i in range(port.size):
                k = index[("port", port.name, i)]
                r_bar[k] = r_bar[k] - gen[i]
        r_bar = ca.vertcat(*r_bar)
        point_terms.append((r_bar, f_bar, force))
        r = r + ca.substitute(r_bar, f_bar, force)

    # the exact local Jacobian of the integrator's residual, combined with its coefficients: d r / d x_{n+1}
    # = c0 dr/dq + c1 dr/dv + c2 dr/da (+ c3 dr/dz, c4 dr/dw), taken as one derivative along the shifts
    # (q + c0 eps, v + c1 eps, a + c2 eps, ...) at eps = 0, which shares the chain rule's inner factors
    # across q, v and a (a tread block's Jacobian: 9071 -> 6387 instructions)
    eps = ca.SX.sym("eps", nx)
    unknowns, shifts = [], []
    for sym, coefficient, lo, n in ((q, c[0], 0, nq), (v, c[1], 0, nq), (acc, c[2], 0, nq), (z, c[3], nq, nz),
                                    (w, c[4], nq + nz, nw)):
        if n:
            unknowns.append(sym)
            shifts.append(sym + coefficient * eps[lo:lo + n])

    def along_shifts(expr):
        shifted = ca.substitute(expr, ca.vertcat(*unknowns), ca.vertcat(*shifts))
        return ca.substitute(ca.jacobian(shifted, eps), eps, ca.DM.zeros(nx))

    jac = ca.SX(0, 0)
    if nx:
        # apply_at's forces by the chain rule through the force: d(-G^T f)/dx = (d(-G^T f_bar)/dx at f_bar = f)
        # + (-G^T) df/dx (a tread block's Jacobian: 6454 -> 4912 instructions on rt, 11 378 -> 7972 on standard)
        jac = along_shifts(r_rest)
        for r_bar, f_bar, force in point_terms:
            jac = jac + ca.substitute(along_shifts(r_bar), f_bar, force) + ca.mtimes(ca.jacobian(r_bar, f_bar),
                                                                                     along_shifts(force))

    nqz = nq + nz
    mass = ca.SX(nqz, nqz)
    for targets, matrix in b.mass_terms:
        ids = [index[key_of(tg)] for tg in targets]
        for a, ia in enumerate(ids):
            for bb, ib in enumerate(ids):
                entry = matrix if matrix.shape == (1, 1) else matrix[a, bb]
                if not entry.is_zero():
                    mass[ia, ib] = mass[ia, ib] + entry
    if nqz and ca.depends_on(mass, ca.vertcat(q, v, acc, z, w, m, u, t)):
        raise ModelError(f"{component.name}: a mass or capacity may depend on parameters only")

    outputs = ca.vertcat(*b.outputs.values()) if b.outputs else ca.SX(0, 1)
    updates = []
    for name, (sym, _) in b.modes.items():
        updates.append(b.mode_updates.get(name, sym))
    updates = ca.vertcat(*updates) if updates else ca.SX(0, 1)

    def function(name, outs, out_names, arguments=args):
        # common subexpressions found once, across the outputs too (SX does not share repeated ones by
        # itself: a belt joint's Jacobian 1919 -> 1076 instructions; a tread block's r and J 7741 -> 7080)
        outs = ca.cse(list(outs))
        try:
            return ca.Function(f"{prefix}_{name}", arguments, outs, list(ARG_NAMES), out_names)
        except RuntimeError as exc:
            free = str(exc).split("free variables:")[-1].strip() if "free" in str(exc) else str(exc)
            raise ModelError(f"{component.name}: its equations use symbols it did not declare ({free[:200]}); "
                             "declare them with parameter(), input(), dof(), port()...") from None

    exprs = {"eval": ([r, jac], ["r", "J"]), "mass": ([mass], ["M"]), "output": ([outputs], ["y"]),
             "update": ([updates], ["m_next"]), "residual": ([r], ["r"])}
    if b.activity is not None:
        exprs["active"] = ([b.activity], ["active"])
    if b.activity_group_bound is not None:
        exprs["bound"] = ([b.activity_group_bound], ["bound"])
    dependence = _mode_dependence(jac, m, nq, nz)
    rows_exprs, rows_entries = _rows_jac_exprs(jac, dependence)
    exprs.update(rows_exprs)
    c_funcs, derive = _hoisted(prefix, exprs, args, function)

    return Kernel(
        c_funcs=c_funcs, derive=derive,
        component=component, builder=b, local=local, nq=nq, nz=nz, nw=nw,
        param_names=list(b.parameters), input_names=list(b.inputs), mode_names=list(b.modes),
        output_names=list(b.outputs),
        eval=function("eval", *exprs["eval"]),
        # the residual alone: the Newton iterations that keep their factors need no Jacobian, which
        # is most of the work (a tread block: about 1000 of 10 700 instructions)
        residual=function("residual", *exprs["residual"]),
        mass=function("mass", *exprs["mass"]),
        output=function("output", *exprs["output"]),
        update=function("update", *exprs["update"]),
        active=function("active", *exprs["active"]) if "active" in exprs else None,
        bound=function("bound", *exprs["bound"]) if "bound" in exprs else None,
        bound_params=_bound_params(component, b, v, acc, m, p),
        active_margin=b.activity_margin,
        vanishing=_vanishing_outputs(component, b),
        active_rates=b.activity is not None and nq > 0 and bool(ca.depends_on(b.activity, ca.vertcat(v, acc))),
        active_modes=b.activity is not None and m.numel() > 0 and bool(ca.depends_on(b.activity, m)),
        active_mode=list(b.modes).index(b.activity_mode) if b.activity_mode is not None else -1,
        rates_read=_rates_read(nq, v, acc, [r, jac, mass, outputs, updates] + ([b.activity] if b.activity is not None
                                                                                 else [])),
        **dependence, **_rows_jac(exprs, rows_entries, function),
    )


def _mode_dependence(jac, modes, nq: int, nz: int) -> dict:
    """The state rows of the step Jacobian that depend on modes, and those modes (Kernel.mode_rows, jac_modes)."""
    if not modes.numel() or not nz or not jac.nnz():
        return {}
    rows, used = [], set()
    for i in range(nq, nq + nz):
        row = jac[i, :]
        if not row.nnz():
            continue
        reads = [j for j in range(modes.numel()) if ca.depends_on(row, modes[j])]
        if reads:
            rows.append(i)
            used.update(reads)
    return {"mode_rows": tuple(rows), "jac_modes": tuple(sorted(used))}


def _rows_jac_exprs(jac, dependence: dict) -> tuple[dict, tuple[int, ...]]:
    """For a kernel with mode rows: its "rows_jac" function as an ``exprs`` entry (the step Jacobian's entries
    in those rows, in the order of its J nonzeros), and those entries' indices among J's nonzeros."""
    rows = set(dependence.get("mode_rows", ()))
    if not rows:
        return {}, ()
    entries = tuple(k for k, r in enumerate(jac.sparsity().row()) if r in rows)
    nonzeros = jac.nonzeros()
    return {"rows_jac": ([ca.vertcat(*[nonzeros[k] for k in entries])], ["J_rows"])}, entries


def _rows_jac(exprs: dict, entries: tuple[int, ...], function) -> dict:
    """Kernel fields rows_jac and rows_jac_entries (none without mode rows)."""
    if "rows_jac" not in exprs:
        return {}
    return {"rows_jac": function("rows_jac", *exprs["rows_jac"]), "rows_jac_entries": entries}


def _hoisted(prefix: str, exprs: dict, args: list, function):
    """The C versions of the kernel's functions: every subexpression that depends on parameters alone
    becomes an extra parameter (p extended by them, the same extension for all functions), and
    ``derive`` computes those from p. (None, None) where there is nothing to take out."""
    p = args[ARG_NAMES.index("p")]
    if not p.numel():
        return None, None
    names = list(exprs)
    ret, symbols, values = ca.extract_parametric([e for name in names for e in exprs[name][0]], p)
    if not symbols:
        return None, None
    extended = list(args)
    extended[ARG_NAMES.index("p")] = ca.vertcat(p, *symbols)
    c_funcs, k = {}, 0
    for name in names:
        outs, out_names = exprs[name]
        fn = function(name, ret[k:k + len(outs)], out_names, extended)
        c_funcs[fn.name()] = fn
        k += len(outs)
    derive = ca.Function(f"{prefix}_derive", [p], [ca.cse(ca.vertcat(*values))], ["p"], ["derived"])
    return c_funcs, derive


def _rates_read(nq: int, v, acc, expressions) -> int:
    """Bits of what the kernel's functions read: 1 velocities, 2 accelerations (the step gathers only those)."""
    if not nq:
        return 0
    reads = lambda sym: any(e.numel() and ca.depends_on(ca.vec(e), sym) for e in expressions)
    return (1 if reads(v) else 0) | (2 if reads(acc) else 0)


def _bound_params(component: Component, b: ElementBuilder, v, acc, m, p) -> tuple[int, ...]:
    """Indices of the parameters a group bound reads; it may not read rates or modes."""
    bound = b.activity_group_bound
    if bound is None:
        return ()
    for sym, what in ((v, "velocities"), (acc, "accelerations"), (m, "modes")):
        if sym.numel() and ca.depends_on(bound, sym):
            raise ModelError(f"{component.name}: group_bound() may not read {what}")
    return tuple(i for i in range(p.numel()) if ca.depends_on(bound, p[i]))


def _vanishing_outputs(component: Component, b: ElementBuilder) -> tuple[str, ...]:
    names = b.activity_vanishing
    if names == "all":
        return tuple(b.outputs)
    unknown = [n for n in names if n not in b.outputs]
    if unknown:
        raise ModelError(f"{component.name}: active_when(vanishing=...) names outputs it does not declare: "
                         f"{unknown}; it has {list(b.outputs)}")
    return tuple(names)


@dataclass(frozen=True)
class FusedMember:
    """One array's place in a fused kernel: where its local unknowns, inputs and parameters sit in the
    fused kernel's (slots into [q; z; w], indices into u and p), and whether the fused kernel reads its
    modes (one member at most), and whether its outputs are among the fused kernel's (``outputs``: the arrays
    that feed the system's step outputs, such as the hub wrench, so that those make one call per element too)."""
    kernel: Kernel
    slots: tuple[int, ...]
    inputs: tuple[int, ...]
    params: tuple[int, ...]
    reads_modes: bool
    outputs: bool = False


class _Fused(Component):
    """Stands for the fused kernel's members in names and messages."""

    def __init__(self, name: str):
        super().__init__()
        self.type_name = name


def fuse_kernels(prefix: str, name: str, members: list[FusedMember], nq: int, nz: int, nw: int,
                 input_names: list[str], npar: int) -> Kernel:
    """One kernel for the residual and step Jacobian of several element arrays that act on the same unknowns
    (a belt node's side wall, Maxwell arms and friction elements): the members' functions called on their
    slices of one local view and summed. The step makes one call, one gather and one scatter per element
    instead of one per member, and CasADi's common subexpressions find what the members share (the node's
    polar deflection: an atan2 each). Its outputs are those of the members marked ``outputs``, one after the
    other in the members' order (named ``member.output``), which the step writes where the members' own
    would go; mass, mode updates and the other members' outputs stay with the members' own arrays."""
    nx = nq + nz + nw
    q, v, acc = ca.SX.sym("q", nq), ca.SX.sym("v", nq), ca.SX.sym("a", nq)
    z, w = ca.SX.sym("z", nz), ca.SX.sym("w", nw)
    moded = [m for m in members if m.reads_modes]
    modes = ca.SX.sym("m", len(moded[0].kernel.mode_names)) if moded else ca.SX(0, 1)
    u, p, t, c = ca.SX.sym("u", len(input_names)), ca.SX.sym("p", npar), ca.SX.sym("t"), ca.SX.sym("c", 6)
    x = ca.vertcat(q, z, w)
    r, r_only, jac = ca.SX.zeros(nx), ca.SX.zeros(nx), ca.SX(nx, nx)
    outputs, output_names = [], []
    rates = 0
    for m in members:
        k = m.kernel
        s = np.asarray(m.slots, dtype=np.int64)
        sq = s[:k.nq].tolist()
        args = [q[sq], v[sq], acc[sq], x[s[k.nq:k.nq + k.nz].tolist()], x[s[k.nq + k.nz:].tolist()],
                modes if m.reads_modes else ca.SX(0, 1), u[list(m.inputs)], p[list(m.params)], t, c]
        r_k, j_k = k.eval(*args)
        # P (nx x nx_k): the member's local unknown j is the fused kernel's unknown slots[j]
        place = ca.DM(ca.Sparsity.triplet(nx, k.nx, s.tolist(), list(range(k.nx))), 1.0)
        r = r + ca.mtimes(place, r_k)
        r_only = r_only + ca.mtimes(place, k.residual(*args))
        jac = jac + ca.mtimes(ca.mtimes(place, j_k), place.T)
        rates |= k.rates_read
        if m.outputs:
            outputs.append(k.output(*args))
            output_names += [f"{k.name}.{o}" for o in k.output_names]
    args = [q, v, acc, z, w, modes, u, p, t, c]

    def function(fname, outs, out_names, arguments=args):
        return ca.Function(f"{prefix}_{fname}", arguments, ca.cse(list(outs)), list(ARG_NAMES), out_names)

    exprs = {"eval": ([r, jac], ["r", "J"]), "mass": ([ca.SX(nq + nz, nq + nz)], ["M"]),
             "output": ([ca.vertcat(*outputs) if outputs else ca.SX(0, 1)], ["y"]),
             "update": ([ca.SX(0, 1)], ["m_next"]), "residual": ([r_only], ["r"])}
    dependence = _mode_dependence(jac, modes, nq, nz)
    rows_exprs, rows_entries = _rows_jac_exprs(jac, dependence)
    exprs.update(rows_exprs)
    c_funcs, derive = _hoisted(prefix, exprs, args, function)
    kinds = ["dof"] * nq + ["state"] * nz + ["algebraic"] * nw
    return Kernel(
        c_funcs=c_funcs, derive=derive, component=_Fused(name), builder=None,
        local=[LocalVar(kind, ("fused", i)) for i, kind in enumerate(kinds)], nq=nq, nz=nz, nw=nw,
        param_names=[f"p{i}" for i in range(npar)], input_names=list(input_names),
        mode_names=list(moded[0].kernel.mode_names) if moded else [], output_names=output_names,
        eval=function("eval", *exprs["eval"]), residual=function("residual", *exprs["residual"]),
        mass=function("mass", *exprs["mass"]), output=function("output", *exprs["output"]),
        update=function("update", *exprs["update"]), rates_read=rates, **dependence, **_rows_jac(exprs, rows_entries, function))
