"""The flattened system: global unknowns, index maps, sparsity patterns, symbolic functions.

Global unknown vector x = [q (dofs); z (first-order states); w (algebraic)], velocities v for q.
The flattened equations are

    M [q''; z'] + r(x, v, u, modes, p, t) = 0        (rows of q and z)
                  r(x, v, u, modes, p, t) = 0        (rows of w)

with r the sum of every element's kernel residual, scattered through fixed index maps. The
Jacobian pattern is the union of the element patterns, the mass pattern and the diagonal; it is
known here, before any C is generated, and it is run-time data of the generated code, so the
number of elements never changes the compiled code.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np

from ..discretize.scheme import NewtonOptions, Scheme, newmark
from ..errors import ModelError
from .kernel import ARG_NAMES, FusedMember, Kernel, fuse_kernels
from .system import System

GROUND = -1


@dataclass
class ArrayLayout:
    name: str
    kernel_index: int
    kernel: Kernel
    count: int
    xmap: np.ndarray          # count x nx_loc global x index, GROUND for clamped
    umap: np.ndarray          # nu_loc global input index
    mode_off: int
    y_off: int
    params: np.ndarray        # count x np
    jac_pos: np.ndarray       # count x nnz_jac position in the global Jacobian values, -1 skip
    mass_pos: np.ndarray      # count x nnz_mass position in the global mass values, -1 skip
    # 0: an array as declared; 1: its residual and Jacobian come from a fused array (FlatModel.fused);
    # 2: a fused array (residual and Jacobian of its members, nothing else)
    role: int = 0
    members: tuple[int, ...] = ()   # a fused array's members (indices into FlatModel.arrays)
    # a member's outputs computed by its fused array (index into FlatModel.c_arrays), -1: by its own kernel
    y_from: int = -1
    # elements one step of the system's cyclic symmetry moves (element e onto e + sym_shift), 0: left as it is
    sym_shift: int = 0


@dataclass
class GroundMemoryArray:
    """One element array of contact elements sharing a :class:`GroundMemory`."""
    array: int                # index into FlatModel.arrays
    zmax: int                 # offsets of these modes within one element's modes
    contact: int
    tip_x: int
    tip_y: int
    length: np.ndarray        # count: footprint length along x of each element (m)
    width: np.ndarray         # count: footprint width along y (m)


@dataclass
class GroundMemory:
    """A ground that remembers (soft soil's ruts): the largest sinkage z_max of each cell of a regular x-y
    grid, kept by the compiled step (``ftcas_soil_model`` in codegen/ftcas_runtime.h: after every accepted
    step the touching elements record max(cell, z_max) over their footprints, the others take the median of
    the cells under theirs). Constant model data, like the index maps: it does not change the kernels."""
    x0: float                 # centre of cell (0, 0) (m)
    y0: float
    dx: float                 # cell size (m)
    dy: float
    nx: int
    ny: int
    rebound: float            # elastic fraction of z_max (the rut left is (1 - rebound) z_max)
    arrays: list[GroundMemoryArray]


@dataclass
class FlatSymmetry:
    """A flattened :class:`~ftcas.modeling.system.CyclicSymmetry`: the unknowns' permutation of one step and
    the phase's linear forms over the inputs."""
    period: int
    perm: np.ndarray          # nx: perm[i] is the unknown i's image (of element e + shift)
    phase: np.ndarray         # 2 x (nu + 1): y's then x's coefficients, each with the constant last
    phase_unknowns: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))   # indices into x
    phase_unknown_coefs: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def phase_of(self, u, x=None) -> float:
        """The phase angle atan2(y, x) at inputs ``u``, plus the unknowns' terms at ``x``."""
        fy, fx = self.phase @ np.append(np.asarray(u, dtype=float), 1.0)
        extra = float(self.phase_unknown_coefs @ np.asarray(x, dtype=float)[self.phase_unknowns]) \
            if len(self.phase_unknowns) else 0.0
        return float(np.arctan2(fy, fx)) + extra


@dataclass
class FlatModel:
    name: str
    scheme: Scheme
    newton: NewtonOptions
    kernels: list[Kernel]
    arrays: list[ArrayLayout]
    nq: int
    nz: int
    nw: int
    var_names: list[str]
    var_kinds: list[str]
    nominal: np.ndarray
    x_start: np.ndarray
    input_names: list[str]
    input_defaults: np.ndarray
    input_units: list[str]
    mode_names: list[str]
    mode_start: np.ndarray
    output_names: list[str]             # per-element outputs, "array[e].name"
    global_output_names: list[str]
    gout_ptr: np.ndarray
    gout_idx: np.ndarray
    jac_rowptr: np.ndarray
    jac_colind: np.ndarray
    mass_rowptr: np.ndarray
    mass_colind: np.ndarray
    mass_to_jac: np.ndarray
    system: System = field(repr=False, default=None)
    ground_memory: GroundMemory | None = field(repr=False, default=None)
    #: arrays that assemble several declared arrays' residuals and Jacobians in one kernel call per element
    #: (flatten's ``fuse``): the compiled step's, after ``arrays``; the symbolic view does without them
    fused: list[ArrayLayout] = field(default_factory=list)
    #: the system's cyclic symmetry, or None (System.cyclic_symmetry)
    symmetry: FlatSymmetry | None = None
    #: why a symmetry declared not required was left out ("" if none was)
    symmetry_note: str = ""

    @property
    def c_arrays(self) -> list[ArrayLayout]:
        """The arrays of the compiled model: the declared ones, then the fused ones."""
        return self.arrays + self.fused

    @cached_property
    def _assembled_by(self) -> np.ndarray:
        """nx: how many elements of the compiled step assemble each unknown's row."""
        counts = np.zeros(self.nx, dtype=np.int64)
        for lay in self.c_arrays:
            if lay.role != 1:
                cols = lay.xmap.ravel()
                np.add.at(counts, cols[cols >= 0], 1)
        return counts

    def fix_rows(self, lay: ArrayLayout) -> tuple[np.ndarray, tuple[int, ...]]:
        """The local rows of ``lay``'s kernel.mode_rows that the compiled step may correct on their own (rows of
        unknowns no other element of the compiled step assembles: a friction element's slider state, whose
        step Jacobian row is the element's own plus its capacity), and the modes those rows depend on (none
        without rows)."""
        rows = np.asarray(lay.kernel.mode_rows, dtype=np.int64)
        if not rows.size or lay.role == 1:
            return np.zeros(0, dtype=np.int64), ()
        col = lay.xmap[:, rows]
        owned = np.all((col >= 0) & (self._assembled_by[np.maximum(col, 0)] == 1), axis=0)
        rows = rows[owned]
        return rows, (lay.kernel.jac_modes if rows.size else ())

    @property
    def c_kernels(self) -> list[Kernel]:
        """The kernels of the compiled model, in the order its arrays' kernel indices count them."""
        extra = []
        for lay in self.fused:
            if lay.kernel not in extra:
                extra.append(lay.kernel)
        return self.kernels + extra

    # -- sizes --------------------------------------------------------------------------
    @property
    def nx(self) -> int:
        return self.nq + self.nz + self.nw

    @property
    def nu(self) -> int:
        return len(self.input_names)

    @property
    def nmode(self) -> int:
        return len(self.mode_names)

    @property
    def ny(self) -> int:
        return len(self.output_names)

    @property
    def jac_nnz(self) -> int:
        return int(self.jac_rowptr[-1])

    @property
    def jac_density(self) -> float:
        return self.jac_nnz / float(self.nx * self.nx) if self.nx else 0.0

    @property
    def n_elements(self) -> int:
        return sum(a.count for a in self.arrays)

    @property
    def n_parameters(self) -> int:
        return int(sum(a.params.size for a in self.arrays))

    @cached_property
    def lu(self):
        from ..runtime.sparse_lu import analyse
        return analyse(self.nx, self.jac_rowptr, self.jac_colind)

    def var_index(self, array: str, var: str, element=None) -> np.ndarray | int:
        """Global x index of an owned variable (all elements, or one)."""
        lay = self.layout(array)
        locals_ = [lv.source for lv in lay.kernel.local]
        if ("var", var) not in locals_:
            raise ModelError(f"{array} has no variable {var!r}")
        col = lay.xmap[:, locals_.index(("var", var))]
        return col if element is None else int(col[element])

    def layout(self, array: str) -> ArrayLayout:
        for lay in self.arrays:
            if lay.name == array:
                return lay
        raise ModelError(f"{self.name}: no element array {array!r}")

    def output_index(self, array: str, output: str) -> np.ndarray:
        lay = self.layout(array)
        names = lay.kernel.output_names
        if output not in names:
            raise ModelError(f"{array} has no output {output!r}; it has {names}")
        ny = len(names)
        return lay.y_off + np.arange(lay.count) * ny + names.index(output)

    def param_vector(self) -> np.ndarray:
        return np.concatenate([lay.params.ravel() for lay in self.arrays]) if self.arrays else np.zeros(0)

    # -- symbolic (CasADi) view: reference evaluation, linearisation, IDAS, OCP ------------
    def _mapped(self, which: str, x, v, a, u, m, p, t, c):
        """Evaluate one kernel function for every element with Function.map; returns per-array results."""
        x_ext = ca.vertcat(x, 0)
        v_ext = ca.vertcat(v, 0)
        a_ext = ca.vertcat(a, 0)
        results = []
        p_off = 0
        for lay in self.arrays:
            k = lay.kernel
            fn = getattr(k, which).map(lay.count, "serial")
            xm = np.where(lay.xmap < 0, self.nx, lay.xmap)
            vm = np.where(lay.xmap[:, :k.nq] < 0, self.nq, lay.xmap[:, :k.nq])

            def gather(vec, idx, rows):
                if rows == 0:
                    return ca.SX(0, lay.count) if isinstance(vec, ca.SX) else ca.MX(0, lay.count)
                return ca.reshape(vec[idx.T.ravel(order="F").tolist()], rows, lay.count)

            q_loc = gather(x_ext, xm[:, :k.nq], k.nq)
            v_loc = gather(v_ext, vm, k.nq)
            a_loc = gather(a_ext, vm, k.nq)
            z_loc = gather(x_ext, xm[:, k.nq:k.nq + k.nz], k.nz)
            w_loc = gather(x_ext, xm[:, k.nq + k.nz:], k.nw)
            nm = len(k.mode_names)
            m_loc = ca.reshape(m[lay.mode_off:lay.mode_off + nm * lay.count], nm, lay.count) if nm \
                else ca.DM(0, lay.count)
            u_loc = u[lay.umap.tolist()] if len(lay.umap) else ca.DM(0, 1)
            npar = lay.params.shape[1]
            p_loc = ca.reshape(p[p_off:p_off + npar * lay.count], npar, lay.count) if npar else ca.DM(0, lay.count)
            p_off += npar * lay.count
            results.append((lay, fn(q_loc, v_loc, a_loc, z_loc, w_loc, m_loc, u_loc, p_loc, t, c)))
        return results

    @cached_property
    def _symbols(self):
        x = ca.SX.sym("x", self.nx)
        v = ca.SX.sym("v", self.nq)
        a = ca.SX.sym("a", self.nq)
        u = ca.SX.sym("u", self.nu)
        m = ca.SX.sym("m", self.nmode)
        p = ca.SX.sym("p", len(self.param_vector()))
        t = ca.SX.sym("t")
        c = ca.SX.sym("c", 6)
        return x, v, a, u, m, p, t, c

    @cached_property
    def residual_function(self) -> ca.Function:
        """r(x, v, a, u, m, p, t): the summed element residuals (without the constant mass terms), as in the C."""
        x, v, a, u, m, p, t, c = self._symbols
        r = ca.SX.zeros(self.nx)
        for lay, (r_loc, _) in self._mapped("eval", x, v, a, u, m, p, t, ca.DM([1, 1, 1, 1, 1, 0])):
            r += self._scatter_matrix(lay) @ ca.vec(r_loc)
        return ca.Function(f"{self.name}_residual", [x, v, a, u, m, p, t], [r],
                           ["x", "v", "a", "u", "m", "p", "t"], ["r"])

    @cached_property
    def residual_function_mx(self) -> ca.Function:
        """The same residual as :attr:`residual_function`, built from MX calls of the mapped element
        kernels instead of one inlined SX expression: derivatives (an optimiser's Hessian) are then
        taken kernel by kernel, which keeps them small for large models."""
        x, v, a = ca.MX.sym("x", self.nx), ca.MX.sym("v", self.nq), ca.MX.sym("a", self.nq)
        u, m = ca.MX.sym("u", self.nu), ca.MX.sym("m", self.nmode)
        p, t = ca.MX.sym("p", len(self.param_vector())), ca.MX.sym("t")
        r = ca.MX.zeros(self.nx)
        for lay, (r_loc, _) in self._mapped("eval", x, v, a, u, m, p, t, ca.DM([1, 1, 1, 1, 1, 0])):
            r += ca.mtimes(self._scatter_matrix(lay), ca.vec(r_loc))
        return ca.Function(f"{self.name}_residual_mx", [x, v, a, u, m, p, t], [r],
                           ["x", "v", "a", "u", "m", "p", "t"], ["r"])

    @cached_property
    def output_function_mx(self) -> ca.Function:
        """:attr:`output_function` from MX calls of the mapped kernels (see residual_function_mx)."""
        x, v, a = ca.MX.sym("x", self.nx), ca.MX.sym("v", self.nq), ca.MX.sym("a", self.nq)
        u, m = ca.MX.sym("u", self.nu), ca.MX.sym("m", self.nmode)
        p, t = ca.MX.sym("p", len(self.param_vector())), ca.MX.sym("t")
        parts = [ca.vec(y) for _, y in self._mapped("output", x, v, a, u, m, p, t, ca.DM([1, 1, 1, 1, 1, 0]))]
        y = ca.vertcat(*parts) if parts else ca.MX(0, 1)
        return ca.Function(f"{self.name}_outputs_mx", [x, v, a, u, m, p, t], [y],
                           ["x", "v", "a", "u", "m", "p", "t"], ["y"])

    @cached_property
    def depends_on_acceleration(self) -> bool:
        """True when some element has state-dependent inertia (it reads accelerations)."""
        x, v, a, u, m, p, t, c = self._symbols
        return bool(self.nq) and ca.depends_on(self.residual_function(x, v, a, u, m, p, t), a)

    @cached_property
    def output_function(self) -> ca.Function:
        x, v, a, u, m, p, t, c = self._symbols
        parts = [ca.vec(y) for _, y in self._mapped("output", x, v, a, u, m, p, t, c)]
        y = ca.vertcat(*parts) if parts else ca.SX(0, 1)
        return ca.Function(f"{self.name}_outputs", [x, v, a, u, m, p, t], [y],
                           ["x", "v", "a", "u", "m", "p", "t"], ["y"])

    def _scatter_matrix(self, lay: ArrayLayout) -> ca.DM:
        nloc = lay.kernel.nx
        rows = lay.xmap.ravel()              # element-major == column-major vec of (nloc x count)
        cols = np.arange(nloc * lay.count)
        keep = rows >= 0
        return ca.DM(ca.Sparsity.triplet(self.nx, nloc * lay.count, rows[keep].tolist(), cols[keep].tolist()),
                     1.0)

    def mass_matrix(self) -> np.ndarray:
        """Numeric mass/capacity matrix over [q; z] (dense; for analysis of small and medium models)."""
        nqz = self.nq + self.nz
        mass = np.zeros((nqz, nqz))
        for lay in self.arrays:
            k = lay.kernel
            rows, cols = k.mass_pattern()
            if rows.size == 0:
                continue
            fn = k.mass.map(lay.count, "serial")
            dummy = [ca.DM.zeros(fn.size1_in(i), fn.size2_in(i)) for i in range(fn.n_in())]
            dummy[ARG_NAMES.index("p")] = ca.DM(lay.params.T) if lay.params.size else ca.DM(0, lay.count)
            vals = np.asarray(ca.DM(fn(*dummy)).nonzeros()).reshape(lay.count, -1)   # per element, CCS order
            gr, gc = lay.xmap[:, rows], lay.xmap[:, cols]
            keep = (gr >= 0) & (gc >= 0)
            np.add.at(mass, (gr[keep], gc[keep]), vals[keep])
        return mass

    def evaluate(self, x, v, a=None, u=None, m=None, t=0.0, p=None) -> np.ndarray:
        """Numeric residual r(x, v, a, ...) from the symbolic functions (the reference for the C code)."""
        a = np.zeros(self.nq) if a is None else a
        u = self.input_defaults if u is None else u
        m = self.mode_start if m is None else m
        p = self.param_vector() if p is None else p
        return np.asarray(self.residual_function(x, v, a, u, m, p, t)).ravel()


def _port_bindings(system: System, owned_index: dict[str, np.ndarray]) -> dict[tuple[str, str], np.ndarray]:
    """For every (array, port): count x size global indices of the variables it is bound to."""
    bindings: dict[tuple[str, str], np.ndarray] = {}
    for arr in system.arrays.values():
        for pname, port in arr.kernel.builder.ports.items():
            bindings[(arr.name, pname)] = np.full((arr.count, port.size), -2, dtype=np.int64)
    for port_sel, target in system.connections:
        table = bindings[(port_sel.array.name, port_sel.port)]
        if target is None:
            table[port_sel.elements, :] = GROUND
            continue
        exposed = target.array.kernel.builder.exposed[target.port]
        cols = [owned_index[target.array.name][:, _owned_position(target.array, v)] for v in exposed.variables]
        table[port_sel.elements, :] = np.column_stack(cols)[target.elements]
    for (aname, pname), table in bindings.items():
        missing = np.nonzero((table == -2).any(axis=1))[0]
        if missing.size:
            raise ModelError(f"port {aname}[{int(missing[0])}].{pname} is not connected "
                             f"({missing.size} element(s)); connect it or ground it")
    return bindings


def _owned_position(arr, vname: str) -> int:
    owned = [lv.source[1] for lv in arr.kernel.local if lv.source[0] == "var"]
    return owned.index(vname)


def flatten(system: System, scheme: Scheme | None = None, newton: NewtonOptions | None = None,
            fuse: bool = True) -> FlatModel:
    """The system's global unknowns, index maps and patterns. ``fuse``: arrays without activity that act on
    the same unknowns assemble through one fused kernel in the compiled step (:func:`_fused_arrays`); the
    symbolic view and every name stay those of the declared arrays."""
    if not system.arrays:
        raise ModelError(f"system {system.name!r} has no elements")
    scheme = scheme or newmark()
    newton = newton or NewtonOptions()
    arrays = list(system.arrays.values())

    # global numbering of owned variables: all dofs, then all states, then all algebraic
    owned_index: dict[str, np.ndarray] = {}
    var_names, var_kinds, nominal, x_start = [], [], [], []
    counts = {"dof": 0, "state": 0, "algebraic": 0}
    per_kind_tables: dict[str, dict[str, np.ndarray]] = {k: {} for k in counts}
    for kind in ("dof", "state", "algebraic"):
        for arr in arrays:
            owned = [arr.kernel.builder.variables[lv.source[1]] for lv in arr.kernel.local if lv.source[0] == "var"]
            mine = [v for v in owned if v.kind == kind]
            if not mine:
                continue
            base = len(var_names)
            table = base + np.arange(arr.count * len(mine)).reshape(arr.count, len(mine))
            per_kind_tables[kind][arr.name] = table
            for e in range(arr.count):
                for v in mine:
                    var_names.append(f"{arr.name}[{e}].{v.name}")
                    var_kinds.append(kind)
                    nominal.append(v.nominal)
                    x_start.append(arr.starts[v.name][e])
            counts[kind] += table.size
    for arr in arrays:
        owned = [arr.kernel.builder.variables[lv.source[1]] for lv in arr.kernel.local if lv.source[0] == "var"]
        cols, seen = [], {k: 0 for k in counts}
        for v in owned:
            cols.append(per_kind_tables[v.kind][arr.name][:, seen[v.kind]])
            seen[v.kind] += 1
        owned_index[arr.name] = np.column_stack(cols) if cols else np.zeros((arr.count, 0), dtype=np.int64)

    bindings = _port_bindings(system, owned_index)

    # inputs merged by name
    input_names, input_defaults, input_units = [], [], []
    for arr in arrays:
        for iname, (_, default, unit) in arr.kernel.builder.inputs.items():
            if iname in input_names:
                j = input_names.index(iname)
                if input_defaults[j] != default:
                    raise ModelError(f"input {iname!r}: default {default} in {arr.name} differs from "
                                     f"{input_defaults[j]} declared elsewhere")
            else:
                input_names.append(iname)
                input_defaults.append(default)
                input_units.append(unit)

    nx = len(var_names)
    layouts, kernels = [], []
    mode_names, mode_start, output_names = [], [], []
    jac_keys, mass_keys = [], []
    for arr in arrays:
        k = arr.kernel
        if k not in kernels:
            kernels.append(k)
        cols = []
        for lv in k.local:
            if lv.source[0] == "var":
                cols.append(owned_index[arr.name][:, _owned_position(arr, lv.source[1])])
            else:
                cols.append(bindings[(arr.name, lv.source[1])][:, lv.source[2]])
        xmap = np.column_stack(cols).astype(np.int64) if cols else np.zeros((arr.count, 0), dtype=np.int64)
        for j, lv in enumerate(k.local):     # a port must bind variables of its own kind
            bound = xmap[:, j]
            ok = bound < 0
            ok |= np.array([var_kinds[i] == lv.kind for i in np.maximum(bound, 0)]) | ok
            if not ok.all():
                raise ModelError(f"{arr.name}.{lv.label} is bound to a variable of another kind")
        mode_off = len(mode_names)
        for e in range(arr.count):
            for mname, (_, start) in k.builder.modes.items():
                mode_names.append(f"{arr.name}[{e}].{mname}")
                mode_start.append(start)
        y_off = len(output_names)
        for e in range(arr.count):
            output_names += [f"{arr.name}[{e}].{o}" for o in k.output_names]
        jr, jc = k.jac_pattern()
        gr, gc = xmap[:, jr], xmap[:, jc]
        jk = np.where((gr >= 0) & (gc >= 0), gr * nx + gc, -1)
        mr, mc = k.mass_pattern()
        mgr, mgc = xmap[:, mr], xmap[:, mc]
        mk = np.where((mgr >= 0) & (mgc >= 0), mgr * nx + mgc, -1)
        jac_keys.append(jk)
        mass_keys.append(mk)
        layouts.append(ArrayLayout(arr.name, kernels.index(k), k, arr.count, xmap,
                                   np.array([input_names.index(n) for n in k.input_names], dtype=np.int64),
                                   mode_off, y_off, arr.param_matrix(), None, None))

    # algebraic variables need an equation
    touched = np.zeros(nx, dtype=bool)
    for jk in jac_keys:
        touched[(jk[jk >= 0] // nx)] = True
    for i in np.nonzero(~touched)[0]:
        if var_kinds[i] == "algebraic":
            raise ModelError(f"algebraic variable {var_names[i]} has no equation")

    # global patterns: Jacobian = elements + mass + diagonal; mass separately
    all_mass = np.concatenate([mk.ravel() for mk in mass_keys])
    all_mass = np.unique(all_mass[all_mass >= 0])
    all_jac = np.concatenate([jk.ravel() for jk in jac_keys] + [all_mass, np.arange(nx) * (nx + 1)])
    all_jac = np.unique(all_jac[all_jac >= 0])
    jac_rowptr = np.concatenate([[0], np.cumsum(np.bincount(all_jac // nx, minlength=nx))])
    mass_rowptr = np.concatenate([[0], np.cumsum(np.bincount(all_mass // nx, minlength=nx))])
    for lay, jk, mk in zip(layouts, jac_keys, mass_keys):
        lay.jac_pos = np.where(jk >= 0, np.searchsorted(all_jac, jk), -1)
        lay.mass_pos = np.where(mk >= 0, np.searchsorted(all_mass, mk), -1)

    gout_names, gptr, gidx = [], [0], []
    for go in system.global_outputs.values():
        gout_names.append(go.name)
        for aname, oname, elems in go.terms:
            lay = next(lay for lay in layouts if lay.name == aname)
            ny = len(lay.kernel.output_names)
            gidx += list(lay.y_off + elems * ny + lay.kernel.output_names.index(oname))
        gptr.append(len(gidx))

    feeding = {aname for go in system.global_outputs.values() if go.name in system.step_outputs
               for aname, _, _ in go.terms}
    symmetry = _cyclic_permutation(system, layouts, owned_index, nx, input_names, var_names)
    fused = _fused_arrays(layouts, var_kinds, input_names, all_jac, nx, len(kernels), feeding) if fuse else []
    symmetry_note = ""
    if symmetry is not None:
        for lay in fused:
            lay.sym_shift = layouts[lay.members[0]].sym_shift
        try:
            _check_symmetry(system.name, layouts + fused, symmetry.perm, var_names)
        except ModelError as exc:
            if system.symmetry.required:
                raise
            symmetry, symmetry_note = None, str(exc)
            for lay in layouts + fused:
                lay.sym_shift = 0
    i32 = lambda a: np.ascontiguousarray(a, dtype=np.int32)  # noqa: E731
    for lay in layouts + fused:
        lay.xmap, lay.umap = i32(lay.xmap), i32(lay.umap)
        lay.jac_pos, lay.mass_pos = i32(lay.jac_pos), i32(lay.mass_pos)
        lay.params = np.ascontiguousarray(lay.params, dtype=float)
    return FlatModel(
        name=system.name, scheme=scheme, newton=newton, kernels=kernels, arrays=layouts,
        nq=counts["dof"], nz=counts["state"], nw=counts["algebraic"],
        var_names=var_names, var_kinds=var_kinds, nominal=np.asarray(nominal, float), x_start=np.asarray(x_start, float),
        input_names=input_names, input_defaults=np.asarray(input_defaults, float), input_units=input_units,
        mode_names=mode_names, mode_start=np.asarray(mode_start, float), output_names=output_names,
        global_output_names=gout_names, gout_ptr=i32(gptr), gout_idx=i32(gidx),
        jac_rowptr=i32(jac_rowptr), jac_colind=i32(all_jac % nx),
        mass_rowptr=i32(mass_rowptr), mass_colind=i32(all_mass % nx),
        mass_to_jac=i32(np.searchsorted(all_jac, all_mass)), system=system, fused=fused, symmetry=symmetry,
        symmetry_note=symmetry_note,
    )


def _cyclic_permutation(system: System, layouts: list[ArrayLayout], owned_index: dict[str, np.ndarray], nx: int,
                        input_names: list[str], var_names: list[str]) -> FlatSymmetry | None:
    """The unknowns' permutation of one step of the system's cyclic symmetry: each unknown an array in its
    shifts owns goes to the same unknown of element e + shift, all others stay; and the phase's forms."""
    sym = system.symmetry
    if sym is None:
        return None
    perm = np.arange(nx)
    for lay in layouts:
        lay.sym_shift = int(sym.shifts.get(lay.name, 0))
        own = owned_index[lay.name]
        if lay.sym_shift and own.size:
            perm[own] = np.roll(own, -lay.sym_shift, axis=0)
    phase = np.zeros((2, len(input_names) + 1))
    for row, form in enumerate((sym.phase_y, sym.phase_x)):
        for name, coef in form.items():
            if name and name not in input_names:
                raise ModelError(f"{system.name}: the cyclic symmetry's phase reads {name!r}, which is no input "
                                 f"of the system (inputs: {', '.join(input_names)})")
            phase[row, input_names.index(name) if name else -1] += float(coef)
    index = {name: i for i, name in enumerate(var_names)}
    unknowns, coefs = [], []
    for name, coef in sym.phase_unknowns.items():
        if name not in index:
            raise ModelError(f"{system.name}: the cyclic symmetry's phase reads {name!r}, which is no unknown of the "
                             f"system (unknowns are named array[element].variable)")
        if perm[index[name]] != index[name]:
            raise ModelError(f"{system.name}: the cyclic symmetry's phase reads {name!r}, which the symmetry moves")
        unknowns.append(index[name])
        coefs.append(float(coef))
    if not phase[:, :-1].any() and not unknowns:
        raise ModelError(f"{system.name}: the cyclic symmetry's phase depends on no input and no unknown")
    return FlatSymmetry(sym.period, np.ascontiguousarray(perm, dtype=np.int32), phase,
                        np.asarray(unknowns, dtype=np.int32), np.asarray(coefs, dtype=float))


def _check_symmetry(name: str, layouts: list[ArrayLayout], perm: np.ndarray, var_names: list[str]) -> None:
    """Every element's unknowns carried by ``perm`` onto those of its image, else the first that is not."""
    for lay in layouts:
        image = np.where(lay.xmap >= 0, perm[np.maximum(lay.xmap, 0)], lay.xmap)
        target = np.roll(lay.xmap, -lay.sym_shift, axis=0)
        bad = np.argwhere(image != target)
        if len(bad):
            e, j = (int(v) for v in bad[0])
            e2 = (e + lay.sym_shift) % lay.count
            got = var_names[image[e, j]] if image[e, j] >= 0 else "ground"
            want = var_names[target[e, j]] if target[e, j] >= 0 else "ground"
            raise ModelError(f"{name}: the cyclic symmetry does not carry {lay.name}[{e}] onto {lay.name}[{e2}]: "
                             f"its local unknown {j} goes to {got}, but {lay.name}[{e2}]'s is {want} (list the "
                             f"array in shifts with its elements per step, or leave the symmetry out)")


#: the most local unknowns a fused kernel takes (a belt node with its two neighbours and the side walls'
#: states: 25 on a car tire with three lateral shapes)
FUSE_MAX_LOCALS = 40
_KIND_ORDER = {"dof": 0, "state": 1, "algebraic": 2}


def _fusable(lay: ArrayLayout) -> bool:
    k = lay.kernel
    return (not k.has_activity and k.bound is None and lay.count > 0 and k.nx > 0
            and bool((lay.xmap >= 0).all()))


def _join(union: list[np.ndarray], lay: ArrayLayout) -> list[int] | None:
    """Slots of the array's local unknowns among the union's columns (new ones appended to ``union``), if
    every element of it meets the union's element of the same index on the same unknowns; else None and
    ``union`` unchanged."""
    first = {int(col[0]): i for i, col in enumerate(union)}
    slots, new = [], []
    for j in range(lay.xmap.shape[1]):
        col = lay.xmap[:, j]
        i = first.get(int(col[0]))
        if i is None:
            i = len(union) + len(new)
            first[int(col[0])] = i
            new.append(col)
        elif not np.array_equal((union + new)[i], col):
            return None
        slots.append(i)
    union.extend(new)
    return slots


def _fused_arrays(layouts: list[ArrayLayout], var_kinds: list[str], input_names: list[str], all_jac: np.ndarray,
                  nx: int, nkernels: int, feeding: set[str] = frozenset()) -> list[ArrayLayout]:
    """Groups of arrays, none with an activity check or a grounded unknown, whose element e acts on unknowns
    shared with element e of the others (a belt node's side wall, Maxwell arms, friction elements, the links and joints
    at the node), each assembled by one fused kernel: one call, gather and scatter per element instead of
    one per member. The members keep their mode updates and mass (role 1); at most one member of a group has
    modes, which the fused kernel reads where they lie. The outputs of the members named in ``feeding`` (those
    that the system's step outputs sum: a tire's side walls, Maxwell arms and friction elements for its hub
    wrench) come from the fused kernel too (their ``y_from``), the others' from their own kernels: a host that
    reads the wrench alone does not pay for the belt's energies. Parameters of the same name and the same values in every
    element are taken once, so that the kernel's common subexpressions find what the members compute alike
    (the node's polar deflection)."""
    fused, cache, used = [], {}, set()
    for start, lay0 in enumerate(layouts):
        if start in used or not _fusable(lay0):
            continue
        union: list[np.ndarray] = []
        members = [(start, _join(union, lay0))]
        moded = bool(lay0.kernel.mode_names)
        for j in range(start + 1, len(layouts)):
            lay = layouts[j]
            if j in used or not _fusable(lay) or lay.count != lay0.count or (moded and lay.kernel.mode_names):
                continue
            if not set(lay.xmap[0].tolist()) & {int(col[0]) for col in union}:
                continue
            trial = list(union)
            slots = _join(trial, lay)
            if slots is None or len(trial) > FUSE_MAX_LOCALS:
                continue
            union[:] = trial
            members.append((j, slots))
            moded = moded or bool(lay.kernel.mode_names)
        if len(members) < 2:
            continue
        used.update(i for i, _ in members)
        # the fused kernel's unknowns ordered [q; z; w], as every kernel's, and each kind's in the order they lie
        # in at a middle element: there a belt node's part reads its neighbours' and its own dofs in one piece,
        # in place (the compiled step's four-lane gathers), at all but the ring's seam
        mid = lay0.count // 2
        order = sorted(range(len(union)), key=lambda i: (_KIND_ORDER[var_kinds[int(union[i][0])]], int(union[i][mid])))
        slot_of = {old: new for new, old in enumerate(order)}
        nq, nz = (sum(var_kinds[int(union[i][0])] == kind for i in order) for kind in ("dof", "state"))
        nw = len(order) - nq - nz
        umap, pcols, pnames, parts = [], [], [], []
        for i, slots in members:
            lay = layouts[i]
            inputs = []
            for g in lay.umap.tolist():
                if g not in umap:
                    umap.append(g)
                inputs.append(umap.index(g))
            params = []
            for c, name in enumerate(lay.kernel.param_names):
                col = lay.params[:, c]
                same = [n for n, (pn, pc) in enumerate(zip(pnames, pcols)) if pn == name and np.array_equal(pc, col)]
                if same:
                    params.append(same[0])
                else:
                    params.append(len(pcols))
                    pnames.append(name)
                    pcols.append(col)
            parts.append(FusedMember(lay.kernel, tuple(slot_of[s] for s in slots), tuple(inputs), tuple(params),
                                     bool(lay.kernel.mode_names),
                                     lay.name in feeding and bool(lay.kernel.output_names)))
        key = tuple((id(p.kernel), p.slots, p.inputs, p.params, p.reads_modes, p.outputs) for p in parts) + \
            ((nq, nz, nw),)
        name = "+".join(layouts[i].name for i, _ in members)
        if key not in cache:
            cache[key] = (fuse_kernels(f"kf{len(cache)}", name, parts, nq, nz, nw,
                                       [input_names[g] for g in umap], len(pcols)), nkernels + len(cache))
        kernel, kernel_index = cache[key]
        xmap = np.column_stack([union[i] for i in order]).astype(np.int64)
        jr, jc = kernel.jac_pattern()
        keys = xmap[:, jr] * nx + xmap[:, jc]
        jac_pos = np.searchsorted(all_jac, keys)
        if not np.array_equal(all_jac[np.minimum(jac_pos, len(all_jac) - 1)], keys):
            raise ModelError(f"fused arrays {name}: a Jacobian entry outside the model's pattern")
        moded_member = next((layouts[i] for i, _ in members if layouts[i].kernel.mode_names), None)
        for (i, _), part in zip(members, parts):
            layouts[i].role = 1
            if part.outputs:
                layouts[i].y_from = len(layouts) + len(fused)
        params = np.column_stack(pcols) if pcols else np.zeros((lay0.count, 0))
        fused.append(ArrayLayout(name, kernel_index, kernel, lay0.count, xmap, np.asarray(umap, dtype=np.int64),
                                 moded_member.mode_off if moded_member else 0, 0, params, jac_pos,
                                 np.zeros((lay0.count, 0), dtype=np.int64), role=2,
                                 members=tuple(i for i, _ in members)))
    return fused
