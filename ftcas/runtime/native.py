"""Load a model's compiled library and drive it through ctypes.

The Python side only sets up the constant model data (index maps, patterns, parameters) once and
then calls the compiled step; ``simulate`` runs N steps in one C call.
"""
from __future__ import annotations

import ctypes as C
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..errors import SimulationError
from ..modeling.flat import FlatModel
from ..generators.c_lanes import FUNCTIONS as LANE_FUNCTIONS
from .build import build_shared

ABI_VERSION = 16
STATUS = {0: "ok", 1: "bad input", 2: "Newton failure", 3: "singular Jacobian", 4: "kernel failure",
          5: "bad argument", 6: "out of memory"}

_i = C.POINTER(C.c_int)
_d = C.POINTER(C.c_double)
_fn = C.c_void_p


class LUPatternStruct(C.Structure):
    _fields_ = [("n", C.c_int), ("nnz_a", C.c_int), ("nnz_lu", C.c_int), ("rowptr", _i), ("colind", _i),
                ("diag", _i), ("perm", _i), ("a2lu", _i)]


class KernelStruct(C.Structure):
    _fields_ = [("name", C.c_char_p)] + [(n, _fn) for n in
                                          ("eval", "mass", "output", "update",
                                           "eval_work", "mass_work", "output_work", "update_work",
                                           "active", "active_work")] + [("active_margin", C.c_double)] + \
        [(n, _fn) for n in ("residual", "residual_work", "vanishing")] + [("active_rates", C.c_int), ("active_mode", C.c_int), ("rates_read", C.c_int),
                                                    ("bound", _fn), ("bound_work", _fn), ("nbound_params", C.c_int),
                                                    ("bound_params", _i), ("rows_jac", _fn), ("rows_jac_work", _fn),
                                                    ("nrows_jac", C.c_int), ("rows_jac_entries", _i),
                                                    ("active_reads_modes", C.c_int)] + \
        [(f + "4", _fn) for f in LANE_FUNCTIONS] + \
        [("nuniform_params", C.c_int), ("uniform_params", _i)]
    # ... ending in the four-lane entries (the generator's order) and the parameters those read once an array


class ArrayStruct(C.Structure):
    _fields_ = [("name", C.c_char_p), ("kernel", C.c_int), ("count", C.c_int), ("nq", C.c_int), ("nz", C.c_int),
                ("nw", C.c_int), ("nmode", C.c_int), ("nu", C.c_int), ("np", C.c_int), ("ny", C.c_int),
                ("nnz_jac", C.c_int), ("nnz_mass", C.c_int), ("xmap", _i), ("umap", _i), ("mode_off", C.c_int),
                ("y_off", C.c_int), ("params", _d), ("jac_pos", _i), ("mass_pos", _i), ("role", C.c_int),
                ("y_from", C.c_int), ("nfix_rows", C.c_int), ("fix_rows", _i), ("nfix_modes", C.c_int), ("fix_modes", _i),
                ("sym_shift", C.c_int)]


class SoilArrayStruct(C.Structure):
    _fields_ = [("array", C.c_int), ("zmax", C.c_int), ("contact", C.c_int), ("tip_x", C.c_int), ("tip_y", C.c_int),
                ("length", _d), ("width", _d)]


class SoilModelStruct(C.Structure):
    _fields_ = [("x0", C.c_double), ("y0", C.c_double), ("dx", C.c_double), ("dy", C.c_double), ("nx", C.c_int),
                ("ny", C.c_int), ("rebound", C.c_double), ("narrays", C.c_int), ("arrays", C.POINTER(SoilArrayStruct))]


class ModelStruct(C.Structure):
    _fields_ = [("abi_version", C.c_int), ("nq", C.c_int), ("nz", C.c_int), ("nw", C.c_int), ("nx", C.c_int),
                ("nu", C.c_int), ("nmode", C.c_int), ("ny", C.c_int), ("narrays", C.c_int), ("nkernels", C.c_int),
                ("arrays", C.POINTER(ArrayStruct)), ("kernels", C.POINTER(KernelStruct)),
                ("jac_nnz", C.c_int), ("jac_rowptr", _i), ("jac_colind", _i),
                ("mass_nnz", C.c_int), ("mass_rowptr", _i), ("mass_colind", _i), ("mass_to_jac", _i),
                ("lu", LUPatternStruct),
                ("alpha_m", C.c_double), ("alpha_f", C.c_double), ("beta", C.c_double), ("gamma", C.c_double),
                ("newton_tol", C.c_double), ("newton_rtol", C.c_double), ("pivot_tol", C.c_double),
                ("newton_max_iter", C.c_int), ("max_halvings", C.c_int), ("newton_reuse", C.c_int),
                ("newton_reuse_steps", C.c_int), ("newton_fix_rows", C.c_int),
                ("nominal", _d), ("var_names", C.POINTER(C.c_char_p)), ("input_names", C.POINTER(C.c_char_p)),
                ("ngout", C.c_int), ("gout_ptr", _i), ("gout_idx", _i), ("soil", C.POINTER(SoilModelStruct)),
                ("sym_period", C.c_int), ("sym_perm", _i), ("sym_phase", _d),
                ("sym_nphase_unknowns", C.c_int), ("sym_phase_unknown", _i), ("sym_phase_coef", _d),
                ("newton_cyclic_reuse_steps", C.c_int), ("newton_cyclic_second_set_angle", C.c_double)]


class StatsStruct(C.Structure):
    _fields_ = [("steps", C.c_longlong), ("newton_iterations", C.c_longlong), ("halvings", C.c_longlong),
                ("mode_changes", C.c_longlong), ("failed_steps", C.c_longlong),
                ("last_newton_iterations", C.c_int), ("min_step", C.c_double), ("factorizations", C.c_longlong),
                ("activity_checks", C.c_longlong), ("screening_redos", C.c_longlong), ("row_fixes", C.c_longlong)]


def _ip(a: np.ndarray):
    return a.ctypes.data_as(_i)


def _dp(a: np.ndarray | None):
    return None if a is None else a.ctypes.data_as(_d)


@lru_cache(maxsize=None)
def _load(path: str) -> C.CDLL:
    lib = C.CDLL(path)
    lib.ftcas_generated_kernels.restype = C.POINTER(KernelStruct)
    lib.ftcas_generated_kernels.argtypes = [_i]
    lib.ftcas_new.restype = C.c_void_p
    lib.ftcas_new.argtypes = [C.POINTER(ModelStruct), C.c_char_p, C.c_int]
    lib.ftcas_free.argtypes = [C.c_void_p]
    lib.ftcas_set_state.argtypes = [C.c_void_p, C.c_double, _d, _d, _d, _d]
    lib.ftcas_get_state.argtypes = [C.c_void_p, _d, _d, _d, _d, _d, _d]
    lib.ftcas_initialize.argtypes = [C.c_void_p]
    lib.ftcas_static.argtypes = [C.c_void_p, C.c_int]
    lib.ftcas_step.argtypes = [C.c_void_p, C.c_double, _d]
    lib.ftcas_update_modes.argtypes = [C.c_void_p, C.c_double]
    lib.ftcas_simulate.argtypes = [C.c_void_p, C.c_int, C.c_double, _d, _d, _d, _d]
    lib.ftcas_outputs.argtypes = [C.c_void_p, _d, _d]
    lib.ftcas_select_outputs.argtypes = [C.c_void_p, C.c_char_p]
    lib.ftcas_set_newton_tolerance.argtypes = [C.c_void_p, C.c_double, C.c_double]
    lib.ftcas_eval.argtypes = [C.c_void_p, _d, _d, _d, _d, _d, C.c_double, _d, _d, _d]
    lib.ftcas_mass_values.argtypes = [C.c_void_p, _d]
    lib.ftcas_message.restype = C.c_char_p
    lib.ftcas_message.argtypes = [C.c_void_p]
    lib.ftcas_get_stats.argtypes = [C.c_void_p, C.POINTER(StatsStruct)]
    lib.ftcas_soil_grid.restype = C.c_void_p
    lib.ftcas_soil_grid.argtypes = [C.c_void_p, _i, _i, _d, _d, _d, _d]
    lib.ftcas_soil_reset.argtypes = [C.c_void_p, _d]
    lib.ftcas_soil_exchange.argtypes = [C.c_void_p, C.c_int]
    return lib


@dataclass
class CompiledModel:
    """A flat model with its compiled library and the C-side constant model data."""
    flat: FlatModel
    library: Path
    cached: bool
    compile_seconds: float

    def __post_init__(self):
        self.lib = _load(str(self.library))
        self._struct = self._make_struct()

    def _make_struct(self) -> ModelStruct:
        f = self.flat
        keep = []   # everything the C struct points into must outlive it

        def hold(a):
            keep.append(a)
            return a

        n_k = C.c_int(0)
        kernels = self.lib.ftcas_generated_kernels(C.byref(n_k))
        if n_k.value != len(f.c_kernels):
            raise SimulationError(f"compiled library has {n_k.value} kernels, model expects {len(f.c_kernels)}")
        arrays = (ArrayStruct * max(len(f.c_arrays), 1))()
        for i, lay in enumerate(f.c_arrays):
            k = lay.kernel
            a = arrays[i]
            a.name = hold(lay.name.encode())
            a.kernel = lay.kernel_index
            a.count = lay.count
            a.nq, a.nz, a.nw = k.nq, k.nz, k.nw
            params = hold(k.c_params(lay.params))      # with the parameter-only values the C functions read
            a.nmode, a.nu, a.np, a.ny = len(k.mode_names), len(k.input_names), params.shape[1], len(k.output_names)
            a.nnz_jac, a.nnz_mass = lay.jac_pos.shape[1], lay.mass_pos.shape[1]
            a.xmap, a.umap = _ip(hold(lay.xmap)), _ip(hold(lay.umap))
            a.mode_off, a.y_off = lay.mode_off, lay.y_off
            a.params = _dp(params)
            a.jac_pos, a.mass_pos = _ip(hold(lay.jac_pos)), _ip(hold(lay.mass_pos))
            a.role, a.y_from = lay.role, lay.y_from
            rows, modes = f.fix_rows(lay)
            fix_rows = hold(np.ascontiguousarray(rows, dtype=np.int32))
            fix_modes = hold(np.ascontiguousarray(modes, dtype=np.int32))
            a.nfix_rows, a.fix_rows = len(fix_rows), _ip(fix_rows)
            a.nfix_modes, a.fix_modes = len(fix_modes), _ip(fix_modes)
            a.sym_shift = lay.sym_shift
        m = ModelStruct()
        m.abi_version = ABI_VERSION
        m.nq, m.nz, m.nw, m.nx = f.nq, f.nz, f.nw, f.nx
        m.nu, m.nmode, m.ny = f.nu, f.nmode, f.ny
        m.narrays, m.nkernels = len(f.c_arrays), len(f.c_kernels)
        m.arrays, m.kernels = arrays, kernels
        m.jac_nnz = f.jac_nnz
        m.jac_rowptr, m.jac_colind = _ip(f.jac_rowptr), _ip(f.jac_colind)
        m.mass_nnz = int(f.mass_rowptr[-1])
        m.mass_rowptr, m.mass_colind, m.mass_to_jac = _ip(f.mass_rowptr), _ip(f.mass_colind), _ip(f.mass_to_jac)
        lu = f.lu
        m.lu = LUPatternStruct(lu.n, lu.nnz_a, lu.nnz_lu, _ip(lu.rowptr), _ip(lu.colind), _ip(lu.diag),
                               _ip(lu.perm), _ip(lu.a2lu))
        s, nt = f.scheme, f.newton
        m.alpha_m, m.alpha_f, m.beta, m.gamma = s.alpha_m, s.alpha_f, s.beta, s.gamma
        m.newton_tol, m.newton_rtol, m.pivot_tol = nt.tol, nt.rtol, nt.pivot_tol
        m.newton_max_iter, m.max_halvings = nt.max_iter, nt.max_halvings
        m.newton_reuse = int(nt.reuse_factors)
        m.newton_reuse_steps = int(nt.reuse_steps)
        m.newton_fix_rows = int(nt.fix_switched_rows)
        if f.symmetry is not None:
            m.sym_period = f.symmetry.period
            m.sym_perm = _ip(hold(np.ascontiguousarray(f.symmetry.perm, dtype=np.int32)))
            m.sym_phase = _dp(hold(np.ascontiguousarray(f.symmetry.phase.ravel(), dtype=float)))
            m.sym_nphase_unknowns = len(f.symmetry.phase_unknowns)
            m.sym_phase_unknown = _ip(hold(np.ascontiguousarray(f.symmetry.phase_unknowns, dtype=np.int32)))
            m.sym_phase_coef = _dp(hold(np.ascontiguousarray(f.symmetry.phase_unknown_coefs, dtype=float)))
            m.newton_cyclic_reuse_steps = int(nt.cyclic_reuse_steps)
            m.newton_cyclic_second_set_angle = float(nt.cyclic_second_set_angle)
        m.nominal = _dp(hold(np.ascontiguousarray(f.nominal, dtype=float)))
        names = hold([n.encode() for n in f.var_names])
        m.var_names = hold((C.c_char_p * max(len(names), 1))(*names))
        inames = hold([n.encode() for n in f.input_names])
        m.input_names = hold((C.c_char_p * max(len(inames), 1))(*inames))
        m.ngout = len(f.global_output_names)
        m.gout_ptr, m.gout_idx = _ip(f.gout_ptr), _ip(hold(np.ascontiguousarray(f.gout_idx, dtype=np.int32)))
        gm = f.ground_memory
        if gm is not None:
            soil_arrays = (SoilArrayStruct * max(len(gm.arrays), 1))()
            for k, ga in enumerate(gm.arrays):
                sa = soil_arrays[k]
                sa.array, sa.zmax, sa.contact, sa.tip_x, sa.tip_y = ga.array, ga.zmax, ga.contact, ga.tip_x, ga.tip_y
                sa.length = _dp(hold(np.ascontiguousarray(ga.length, dtype=float)))
                sa.width = _dp(hold(np.ascontiguousarray(ga.width, dtype=float)))
            soil = SoilModelStruct(gm.x0, gm.y0, gm.dx, gm.dy, gm.nx, gm.ny, gm.rebound, len(gm.arrays),
                                   soil_arrays)
            hold(soil_arrays)
            m.soil = C.pointer(hold(soil))
        hold(arrays)
        self._keep = keep
        return m

    def instance(self) -> "Instance":
        return Instance(self)


def compile_model(flat: FlatModel) -> CompiledModel:
    """Generate, compile (or take from the cache) and load the C of ``flat``."""
    from ftcas.generators.c_kernels import library_sources
    result = build_shared(library_sources(flat), f"ftcas_{flat.name}", host_only=True)
    return CompiledModel(flat, result.library, result.cached, result.seconds)


class Instance:
    """One running copy of a compiled model: its own state, work memory and statistics."""

    def __init__(self, model: CompiledModel):
        self.model = model
        self.flat = model.flat
        self.lib = model.lib
        err = C.create_string_buffer(512)
        self._ptr = self.lib.ftcas_new(C.byref(model._struct), err, 512)
        if not self._ptr:
            raise SimulationError(f"{self.flat.name}: cannot create instance: {err.value.decode()}")
        f = self.flat
        self.reset()
        self._y = np.zeros(f.ny)
        self._g = np.zeros(len(f.global_output_names))

    def __del__(self):
        ptr = getattr(self, "_ptr", None)
        if ptr:
            self.lib.ftcas_free(ptr)
            self._ptr = None

    # -- errors ---------------------------------------------------------------------------
    def _check(self, status: int, what: str) -> None:
        if status:
            msg = self.lib.ftcas_message(self._ptr).decode()
            raise SimulationError(f"{self.flat.name}: {what} failed ({STATUS.get(status, status)}): {msg}",
                                  status=status, time=self.time)

    # -- state ----------------------------------------------------------------------------
    def reset(self, t: float = 0.0, x=None, v=None, modes=None, u=None) -> None:
        f = self.flat
        x = np.ascontiguousarray(f.x_start if x is None else x, dtype=float)
        v = np.ascontiguousarray(np.zeros(f.nq) if v is None else v, dtype=float)
        modes = np.ascontiguousarray(f.mode_start if modes is None else modes, dtype=float)
        u = np.ascontiguousarray(f.input_defaults if u is None else u, dtype=float)
        for name, arr, n in (("x", x, f.nx), ("v", v, f.nq), ("modes", modes, f.nmode), ("u", u, f.nu)):
            if arr.shape != (n,):
                raise SimulationError(f"{f.name}: {name} must have {n} entries, got shape {arr.shape}")
        self._check(self.lib.ftcas_set_state(self._ptr, t, _dp(x), _dp(v), _dp(modes), _dp(u)), "set state")

    def set_inputs(self, **values) -> None:
        u = self.inputs.copy()
        for name, value in values.items():
            u[self.input_index(name)] = value
        self._check(self.lib.ftcas_set_state(self._ptr, self.time, None, None, None, _dp(u)), "set inputs")

    def input_index(self, name: str) -> int:
        try:
            return self.flat.input_names.index(name)
        except ValueError:
            raise SimulationError(f"{self.flat.name} has no input {name!r}; inputs: {self.flat.input_names}") from None

    def _state(self):
        f = self.flat
        t = C.c_double()
        x, v, acc, modes, u = np.zeros(f.nx), np.zeros(f.nq), np.zeros(f.nq + f.nz), np.zeros(f.nmode), np.zeros(f.nu)
        self.lib.ftcas_get_state(self._ptr, C.byref(t), _dp(x), _dp(v), _dp(acc), _dp(modes), _dp(u))
        return t.value, x, v, acc, modes, u

    @property
    def time(self) -> float:
        t = C.c_double()
        self.lib.ftcas_get_state(self._ptr, C.byref(t), None, None, None, None, None)
        return t.value

    @property
    def x(self) -> np.ndarray:
        return self._state()[1]

    @property
    def v(self) -> np.ndarray:
        return self._state()[2]

    @property
    def acc(self) -> np.ndarray:
        return self._state()[3]

    @property
    def modes(self) -> np.ndarray:
        return self._state()[4]

    @property
    def inputs(self) -> np.ndarray:
        return self._state()[5]

    # -- running --------------------------------------------------------------------------
    def initialize(self) -> None:
        """Consistent accelerations, state rates and algebraic variables at the current state."""
        self._check(self.lib.ftcas_initialize(self._ptr), "initialization")

    def static_equilibrium(self, max_iter: int = 50) -> None:
        self._check(self.lib.ftcas_static(self._ptr, max_iter), "static equilibrium")

    def update_modes(self, h: float = 0.0) -> None:
        """Re-evaluate modes and element history (tread tips) at the current state."""
        self._check(self.lib.ftcas_update_modes(self._ptr, h), "mode update")

    def set_newton_tolerance(self, tol: float, rtol: float | None = None) -> None:
        """This instance's Newton convergence test from now on (``rtol`` defaults to ``tol``); the model's
        NewtonOptions until set. Lets a run solve its initial state tight and step looser."""
        self._check(self.lib.ftcas_set_newton_tolerance(self._ptr, tol, tol if rtol is None else rtol),
                    "Newton tolerance")

    def step(self, h: float, u=None) -> None:
        u = None if u is None else np.ascontiguousarray(u, dtype=float)
        self._check(self.lib.ftcas_step(self._ptr, h, _dp(u)), "step")

    def simulate(self, nsteps: int, h: float, u=None, record_x: bool = True,
                 record_outputs: bool | str | list[str] | tuple[str, ...] = True):
        """Run ``nsteps`` steps in one C call; ``u`` is None, one input vector, or nsteps x nu.

        ``record_outputs``: True (per-element and global outputs), "global" (global only: cheaper), a list
        of global output names (only these, the others NaN: cheaper still, the elements that feed none of
        them are not evaluated) or False. Results hold the states after each step (the initial state is
        not repeated).
        """
        f = self.flat
        if isinstance(record_outputs, (list, tuple)):
            unknown = [n for n in record_outputs if n not in f.global_output_names]
            if unknown:
                raise SimulationError(f"{f.name}: no global output {unknown}; it has {f.global_output_names}")
            want = bytes(int(n in record_outputs) for n in f.global_output_names)
            self.lib.ftcas_select_outputs(self._ptr, want)
            try:
                return self.simulate(nsteps, h, u, record_x, "global")
            finally:
                self.lib.ftcas_select_outputs(self._ptr, None)
        if u is not None:
            u = np.asarray(u, dtype=float)
            u = np.ascontiguousarray(np.broadcast_to(u, (nsteps, f.nu)) if u.ndim == 1 else u)
            if u.shape != (nsteps, f.nu):
                raise SimulationError(f"{f.name}: inputs must be ({nsteps}, {f.nu}), got {u.shape}")
        t0 = self.time
        xs = np.zeros((nsteps, f.nx)) if record_x else None
        ys = np.zeros((nsteps, f.ny)) if record_outputs is True else None
        gs = np.zeros((nsteps, len(f.global_output_names))) if record_outputs else None
        status = self.lib.ftcas_simulate(self._ptr, nsteps, h, _dp(u), _dp(xs), _dp(ys), _dp(gs))
        self._check(status, "simulation")
        return SimulationResult(t=t0 + h * np.arange(1, nsteps + 1), x=xs, y=ys, g=gs, flat=f)

    def outputs(self) -> tuple[np.ndarray, np.ndarray]:
        self._check(self.lib.ftcas_outputs(self._ptr, _dp(self._y), _dp(self._g)), "outputs")
        return self._y.copy(), self._g.copy()

    def evaluate(self, x, v, a=None, u=None, modes=None, t: float = 0.0, c=(1.0, 1.0, 1.0, 1.0, 1.0),
                 jacobian: bool = True, h: float = 0.0):
        """Summed element residual and Jacobian values from the compiled code (for checks).

        ``c`` = (cq, cv, ca, cz, cw) weighs the Jacobian blocks d/dq, d/dv, d/da, d/dz, d/dw;
        ``h`` is the step size the elements see.
        """
        f = self.flat
        x = np.ascontiguousarray(x, dtype=float)
        v = np.ascontiguousarray(v, dtype=float)
        acc = np.zeros(f.nq + f.nz)
        if a is not None:
            acc[: f.nq] = a
        u = np.ascontiguousarray(f.input_defaults if u is None else u, dtype=float)
        modes = np.ascontiguousarray(f.mode_start if modes is None else modes, dtype=float)
        c = np.ascontiguousarray(list(c)[:5] + [h], dtype=float)
        r = np.zeros(f.nx)
        jac = np.zeros(f.jac_nnz) if jacobian else None
        self._check(self.lib.ftcas_eval(self._ptr, _dp(x), _dp(v), _dp(acc), _dp(u), _dp(modes), t, _dp(c), _dp(r),
                                        _dp(jac)), "evaluation")
        return r, jac

    def mass_values(self) -> np.ndarray:
        vals = np.zeros(int(self.flat.mass_rowptr[-1]))
        self.lib.ftcas_mass_values(self._ptr, _dp(vals))
        return vals

    # -- ground memory (soft soil) ----------------------------------------------------------
    def soil_grid(self) -> np.ndarray | None:
        """The ground memory's z_max grid (nx x ny, m; cell (i, j) centred at x0 + i dx, y0 + j dy, see
        :attr:`soil_geometry`): a live, writable view of the instance's C memory (it keeps the instance
        alive), None when the model has none. The compiled step keeps it: touching blocks record, the
        others read the rut under them after every step."""
        nx, ny = C.c_int(), C.c_int()
        addr = self.lib.ftcas_soil_grid(self._ptr, C.byref(nx), C.byref(ny), None, None, None, None)
        if not addr:
            return None
        buf = (C.c_double * (nx.value * ny.value)).from_address(addr)
        buf._owner = self                 # the view keeps the instance (the memory's owner) alive
        return np.frombuffer(buf, dtype=float).reshape(nx.value, ny.value)

    @property
    def soil_geometry(self) -> dict | None:
        """x0, y0 (centre of cell (0, 0)), dx, dy (m), nx, ny and the soil's rebound of the ground memory."""
        gm = self.flat.ground_memory
        if gm is None:
            return None
        return {"x0": gm.x0, "y0": gm.y0, "dx": gm.dx, "dy": gm.dy, "nx": gm.nx, "ny": gm.ny, "rebound": gm.rebound}

    def soil_reset(self, zmax=None) -> None:
        """Set the ground memory to ``zmax`` (nx x ny, m, >= 0), or to virgin soil (None)."""
        if zmax is not None:
            gm = self.flat.ground_memory
            zmax = np.ascontiguousarray(zmax, dtype=float)
            if gm is not None and zmax.shape != (gm.nx, gm.ny):
                raise SimulationError(f"{self.flat.name}: the ground memory has {gm.nx} x {gm.ny} cells, "
                                      f"got shape {zmax.shape}")
        self._check(self.lib.ftcas_soil_reset(self._ptr, _dp(zmax)), "ground memory reset")

    def soil_exchange(self, record: bool = True) -> None:
        """The exchange of blocks and ground now: as after a step (``record``), or every block takes the
        ground under it and nothing is recorded (a monotonic static press)."""
        self._check(self.lib.ftcas_soil_exchange(self._ptr, int(bool(record))), "ground memory exchange")

    def stats(self) -> dict:
        s = StatsStruct()
        self.lib.ftcas_get_stats(self._ptr, C.byref(s))
        return {name: getattr(s, name) for name, _ in StatsStruct._fields_}


@dataclass
class SimulationResult:
    t: np.ndarray
    x: np.ndarray | None
    y: np.ndarray | None
    g: np.ndarray | None
    flat: FlatModel

    def output(self, name: str) -> np.ndarray:
        """A global output's time series by name."""
        if name not in self.flat.global_output_names:
            raise KeyError(f"no global output {name!r}; have {self.flat.global_output_names}")
        return self.g[:, self.flat.global_output_names.index(name)]
