"""Four elements at once (generators/c_lanes.py): every operation the rewrite knows gives the scalar function's
bits lane by lane, and a tire rolled over the cleat with the four-lane functions ends in the very state, outputs
and counts of the scalar ones."""
import ctypes
import re
import struct

import casadi as ca
import numpy as np
import pytest

from ftcas.errors import SimulationError
from ftcas.generators.c_kernels import _inline_math, library_sources, uniform_params
from ftcas.generators.c_lanes import FUNCTIONS as LANE_FUNCTIONS, lane_block, lane_function
from ftcas.rigs.benchmark import HUB_WRENCH, Rolling, prepare
from ftcas.runtime.build import build_shared
from ftcas.runtime.native import CompiledModel, Instance, KernelStruct
from helpers import ROOT

PASSENGER = ROOT / "models" / "passenger_205_55R16.tir"


def _every_operation():
    """A function of two inputs with every operation CasADi writes that the rewrite knows."""
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    outs = [a + b, a - b, a * b, a / b, 2.5 * a, 1.0 / b, -a, ca.sqrt(a), ca.fabs(b), a ** 2, ca.sin(a), ca.cos(b),
            ca.exp(b), ca.log(a), ca.tanh(b), ca.atan2(a, b), ca.fmax(a, b), ca.fmin(a, b), ca.sign(b),
            ca.floor(b), ca.ceil(a), a ** b, a < b, a <= b, a == b, a != b, ca.logic_and(a > 0, b > 0),
            ca.logic_or(a > 1, b < 0), ca.logic_not(a), ca.if_else(a > b, a * b, b - a), ca.if_else(b < 0, 3.0, b)]
    return ca.Function("every", [a, b], [ca.vertcat(*outs)])


def _bits(values):
    return [struct.pack("<d", v) for v in values]


def test_every_operation_gives_the_scalar_bits_lane_by_lane():
    """The four-lane form of a function with every known operation computes, on ordinary numbers, zeros of
    either sign, infinities and NaNs, the bits of the scalar function on each lane's inputs."""
    fn = _every_operation()
    cg = ca.CodeGenerator("every.c", {"casadi_int": "int", "with_header": False, "with_mem": False,
                                       "verbose": False, "indent": 2})
    cg.add(fn)
    body = _inline_math(cg.dump())                 # as kernel_source writes them
    lane = lane_function(body, "every")
    assert lane is not None                            # every line known
    # the rewrite met each kind of line CasADi wrote (the function covers them)
    for form in ("ftcas_ld4(", "ftcas_splat(", "FTCAS_LANES1(", "FTCAS_SHARED1(", "FTCAS_SHARED2(", "ftcas_vsel(",
                 "ftcas_vlt(", "ftcas_vle(", "ftcas_veq(", "ftcas_vne(", "ftcas_vand(", "ftcas_vor(", "ftcas_vnot(",
                 "ftcas_vsqrt(", "ftcas_vfabs(", "ftcas_vfmax(", "ftcas_vfmin(", "ftcas_vsign(", "ftcas_st4("):
        assert form in lane, form
    block, done = lane_block(body, ["every"])
    harness = """
int every_lanes(const double* a, const double* b, double* out, int n) {
  const double* arg[8]; double* res[4];
  for (int l = 0; l < 4; ++l) { arg[l] = a + l; arg[4 + l] = b + l; res[l] = out + l * n; }
  return every_x4(arg, res, 0, 0, 0);
}
int every_scalar(const double* a, const double* b, double* out) {
  const double* arg[2] = {a, b}; double* res[1] = {out};
  return every(arg, res, 0, 0, 0);
}
"""
    lib = ctypes.CDLL(str(build_shared({"every.c": body + block + harness}, "ftcas_lanes_every").library))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.every_lanes.argtypes = [dp, dp, dp, ctypes.c_int]
    lib.every_scalar.argtypes = [dp, dp, dp]
    n = fn.size1_out(0)
    specials = [0.7, -1.3, 0.0, -0.0, 2.0, np.inf, -np.inf, np.nan, 1e-300, 3.0, -2.5, 1e300]
    pairs = [(x, y) for x in specials for y in specials]
    # four lanes of different arguments, then all four alike (the costly functions are called once then)
    groups = [pairs[start:start + 4] for start in range(0, len(pairs), 4)] + [[p] * 4 for p in pairs]
    for group in groups:
        group += [group[-1]] * (4 - len(group))
        a = np.array([p[0] for p in group])
        b = np.array([p[1] for p in group])
        # lane l's arguments are the l-th entries: each lane pointer reads its own scalar (arg[l][0])
        out = np.zeros(4 * n)
        lib.every_lanes(a.ctypes.data_as(dp), b.ctypes.data_as(dp), out.ctypes.data_as(dp), n)
        for l in range(4):
            want = np.zeros(n)
            lib.every_scalar(a[l:].ctypes.data_as(dp), b[l:].ctypes.data_as(dp), want.ctypes.data_as(dp))
            assert _bits(out[l * n:(l + 1) * n]) == _bits(want), (group[l], out[l * n:(l + 1) * n], want)


def test_the_series_functions_on_four_lanes_are_the_scalar_ones():
    """ftcas_atan2, ftcas_sin and ftcas_cos on four lanes: their series where every lane lies in its range, lane by
    lane where one does not, the scalar functions' bits on each lane either way."""
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    fn = ca.Function("angle", [a, b], [ca.vertcat(ca.atan2(a, b), ca.sin(a), ca.cos(a))])
    cg = ca.CodeGenerator("angle.c", {"casadi_int": "int", "with_header": False, "with_mem": False,
                                       "verbose": False, "indent": 2})
    cg.add(fn)
    body = _inline_math(cg.dump())
    assert all(f"=ftcas_{f}(" in body for f in ("atan2", "sin", "cos"))
    lane = lane_function(body, "angle")
    assert all(f"ftcas_v{f}(" in lane for f in ("atan2", "sin", "cos"))
    block, _ = lane_block(body, ["angle"])
    harness = """
void angle_lanes(const double* y, const double* x, double* out) {
  const double* arg[8]; double* res[4];
  for (int l = 0; l < 4; ++l) { arg[l] = y + l; arg[4 + l] = x + l; res[l] = out + 3 * l; }
  angle_x4(arg, res, 0, 0, 0);
}
void angle_scalar(const double* y, const double* x, double* out) {
  const double* arg[2] = {y, x}; double* res[1] = {out};
  angle(arg, res, 0, 0, 0);
}
"""
    lib = ctypes.CDLL(str(build_shared({"angle.c": body + block + harness}, "ftcas_lanes_angle").library))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.angle_lanes.argtypes = lib.angle_scalar.argtypes = [dp, dp, dp]
    rng = np.random.default_rng(2)
    for steep in (0.0, 0.05, 0.5):             # none, some and most lanes outside the series' ranges
        for _ in range(500):
            x = rng.uniform(0.5, 2.0, 4)
            y = x * rng.uniform(-0.25, 0.25, 4)
            y[rng.random(4) < steep] *= 40.0
            out, want = np.zeros(12), np.zeros(12)
            lib.angle_lanes(y.ctypes.data_as(dp), x.ctypes.data_as(dp), out.ctypes.data_as(dp))
            for l in range(4):
                lib.angle_scalar(y[l:].ctypes.data_as(dp), x[l:].ctypes.data_as(dp), want[3 * l:].ctypes.data_as(dp))
            assert _bits(out) == _bits(want)


def test_an_unknown_line_leaves_the_scalar_function():
    """A function with a line the rewrite does not know has no four-lane form (its table entry stays 0)."""
    body = "\n".join([
        "static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {",
        "  casadi_real a00;",
        "  a00=arg[0]? arg[0][0] : 0;",
        "  casadi_copy(w, 3, res[0]);",
        "  return 0;",
        "}",
        "CASADI_SYMBOL_EXPORT int odd(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem){",
        "  return casadi_f0(arg, res, iw, w, mem);",
        "}"])
    assert lane_function(body, "odd") is None
    block, done = lane_block(body, ["odd"])
    assert done == set() and "odd_x4" not in block


def _lane_entries(model: CompiledModel) -> dict[str, tuple[bool, ...]]:
    n = ctypes.c_int()
    lib = model.lib
    lib.ftcas_generated_kernels.restype = ctypes.POINTER(KernelStruct)
    table = lib.ftcas_generated_kernels(ctypes.byref(n))
    return {table[i].name.decode() + f"#{i}": tuple(bool(getattr(table[i], f + "4")) for f in LANE_FUNCTIONS)
            for i in range(n.value)}


def test_a_tire_rolls_to_the_same_bits_four_elements_at_a_time():
    """The rt set rolling over the cleat (blocks touching down and lifting off, the side walls' sliders sticking
    and sliding) with the four-lane residuals, mode updates, outputs, and activity checks and group bounds at
    the steps' ends (the elements screened out of them: tread segments, side-wall nodes, rim flanges) and with
    the scalar functions alone (the library built with FTCAS_NO_LANES): the same hub wrench bits every step, the
    same state, per-element outputs and counts at the end."""
    case = prepare(PASSENGER, "rt", segments=60, shapes=3, blocks=15, strips=5, h=2.5e-4, duration=0.4)
    flat = case.tire.flat
    built = build_shared(library_sources(flat), f"ftcas_{flat.name}_scalar", extra_flags=("-DFTCAS_NO_LANES",),
                         host_only=True)
    scalar_model = CompiledModel(flat, built.library, built.cached, built.seconds)
    lanes = _lane_entries(case.inst.model)
    assert not any(any(v) for v in _lane_entries(scalar_model).values())
    tread = [v for k, v in lanes.items() if k.startswith("TreadBlock")]
    fused = [v for k, v in lanes.items() if k.startswith("belt+")]
    assert tread == [(True,) * 5] and fused and all(f[0] and f[2] for f in fused)
    walls = [v for k, v in lanes.items() if k.startswith("SidewallContact")]
    assert len(walls) == 2 and all(w[3] and w[4] for w in walls)
    # the lanes read a node's and its neighbours' dofs where they lie (no copy) at all but the ring's seam, and
    # a tread block's segment everywhere: the rolls below run those pointers and the seam's gathers side by side
    for lay in [*flat.fused, next(lay for lay in flat.arrays if lay.name == "tread")]:
        dofs = lay.xmap[:, :lay.kernel.nq].astype(int)
        in_one_piece = np.all(np.diff(dofs, axis=1) == 1, axis=1)
        assert 1.0 - 2.0 / 60 <= in_one_piece.mean() < 1.0, lay.name
    scalar = Rolling("scalar", case.tire, Instance(scalar_model), case.pressed, case.inputs, case.h)
    res_lanes, _, st_lanes = case.roll(1e-5)
    res_scalar, _, st_scalar = scalar.roll(1e-5)
    fz = res_scalar.output("hub_force_z")
    assert fz.max() - fz.min() > 500.0                    # the cleat was met
    assert st_lanes == st_scalar
    for k in HUB_WRENCH:
        assert np.array_equal(res_lanes.output(k), res_scalar.output(k)), k
    assert np.array_equal(case.inst.x, scalar.inst.x) and np.array_equal(case.inst.modes, scalar.inst.modes)
    y_lanes, g_lanes = case.inst.outputs()
    y_scalar, g_scalar = scalar.inst.outputs()
    assert np.array_equal(y_lanes, y_scalar) and np.array_equal(g_lanes, g_scalar, equal_nan=True)
    # ... with the parameters every element has alike read from the array's first element's (most of a tread
    # block's and a belt node's): model data in which one of those differs between elements are refused
    uniform = uniform_params(flat)
    tread = next(lay for lay in flat.arrays if lay.name == "tread")
    node = flat.fused[0]
    assert len(uniform[tread.kernel_index]) > tread.params.shape[1] // 2
    assert len(uniform[node.kernel_index]) > node.params.shape[1] // 2
    column = min(j for j in uniform[tread.kernel_index] if j < tread.params.shape[1])
    tread.params = tread.params.copy()
    tread.params[3, column] *= 1.5
    with pytest.raises(SimulationError, match=f"parameter {column} of array tread differs between elements 3 and 0"):
        Instance(CompiledModel(flat, case.inst.model.library, True, 0.0))
