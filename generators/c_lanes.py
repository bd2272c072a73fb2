"""Four elements at once: the generated kernel functions rewritten for GCC's vector types.

CasADi writes each function as one operation a line on scalar locals. The same lines on
``double __attribute__((vector_size(32)))`` locals evaluate four elements of an array in one pass:
lane l reads its arguments from ``arg[4 i + l]`` and writes its results to ``res[4 o + l]``; the inputs,
time and coefficients (arguments 6, 8, 9) are every lane's, read from lane 0's, and the parameters every element
has alike from the array's first element's (``arg[40]``). Every
operation is IEEE double arithmetic lane by lane; the inline series of atan2, sin and cos, sqrt (correctly
rounded in either form), fabs, sign, fmax and fmin run four lanes at once; the other functions (pow, exp,
floor, ...) are called lane by lane, or once where all four lanes hold the same arguments, so each lane
computes the bits the scalar function does: the step driver may take either (``ftcas_kernel.residual4``,
``update4``, ``output4``, ``active4``, ``bound4``, 0 where a function has a line this rewrite does not know).
Compilers without GCC's vector extensions leave the table's entries 0.
"""
from __future__ import annotations

import re

LANES = 4
# the functions the step driver evaluates lane-wise: its hot loops (Newton iterations with their activity checks,
# mode updates, outputs) and the step's end check of the elements screened out of it (activity checks and group
# bounds), the checks a list at a time. The Jacobian's functions run once a factorisation and stay scalar
FUNCTIONS = ("residual", "update", "output", "active", "bound")

_VAR = r"[ar]\d+"
_NUM = r"-?(?:\d+\.\d*(?:e[-+]\d+)?|\d+e[-+]\d+|\d+\.?)"
_OPD = rf"(?:{_VAR}|{_NUM})"
_DECL = re.compile(r"^  casadi_real ([ar0-9, ]+);$")
_LOAD = re.compile(rf"^  ({_VAR})=arg\[(\d+)\]\? arg\[\2\]\[(\d+)\] : 0;$")
_CONST = re.compile(rf"^  ({_VAR})=({_NUM});$")
_ARITH = re.compile(rf"^  ({_VAR})=\(({_OPD})([-+*/])({_OPD})\);$")
_LOGIC = re.compile(rf"^  ({_VAR})=\(({_OPD})(<|<=|==|!=|&&|\|\|)({_OPD})\);$")
_NOT = re.compile(rf"^  ({_VAR})=\(!({_VAR})\);$")
_NEG = re.compile(rf"^  ({_VAR})=\(-({_VAR})\);$")
_SELECT = re.compile(rf"^  ({_VAR})=\(({_VAR})\?({_OPD}):({_OPD})\);$")
_CALL1 = re.compile(rf"^  ({_VAR})=(casadi_sq|ftcas_sin|ftcas_cos|sqrt|fabs|casadi_fabs|sin|cos|tan|asin|acos|atan|exp|log|tanh|sinh|"
                    rf"cosh|floor|ceil|erf|casadi_sign)\(({_VAR})\);$")
_CALL2 = re.compile(rf"^  ({_VAR})=(atan2|ftcas_atan2|casadi_fmax|casadi_fmin|pow|fmod|copysign)\(({_OPD}),({_OPD})\);$")
_STORE = re.compile(rf"^  if \(res\[(\d+)\]!=0\) res\[\1\]\[(\d+)\]=({_VAR});$")
# the arguments every lane shares (the step driver's convention: one array's inputs u, one call's time t and
# Jacobian coefficients c): read once and broadcast
SHARED_ARGS = (6, 8, 9)
# the parameters p: per element, but those every element of the kernel's arrays has alike (a ring's stiffnesses,
# a tread's friction law) are read once from the array's first element (the driver's arg[4 * 10]: one row for
# every call, which stays in the cache, instead of four rows a call; c_kernels.uniform_params)
PARAMS_ARG = 7
ALIKE_PARAMS_SLOT = LANES * 10
_LOGIC_NAMES = {"<": "lt", "<=": "le", "==": "eq", "!=": "ne", "&&": "and", "||": "or"}
# the functions with a four-lane form in the prelude (the same bits lane by lane: fmax / fmin as ftcas_fmax /
# ftcas_fmin, CasADi's casadi_fmax and casadi_fabs as C99's inside): each was called lane by lane before, some
# 20 of them in a tread block's residual
_VECTOR1 = {"sqrt": "ftcas_vsqrt", "fabs": "ftcas_vfabs", "casadi_fabs": "ftcas_vfabs", "casadi_sign": "ftcas_vsign"}
_VECTOR2 = {"casadi_fmax": "ftcas_vfmax", "casadi_fmin": "ftcas_vfmin"}
# libm's costly ones: called once where all lanes hold the same arguments
_COSTLY = {"pow", "exp", "log", "tanh", "sinh", "cosh", "erf", "tan", "asin", "acos", "atan", "sin", "cos", "atan2",
           "fmod"}

# the lane helpers: a comparison's lanes are 1.0 or 0.0 as CasADi's scalar ones, a select takes the lane of its
# first operand where the condition's lane is non-zero (NaN included, as C's ?:)
PRELUDE = r"""
#if defined(__GNUC__) && !defined(FTCAS_NO_LANES)
typedef double ftcas_vd __attribute__((vector_size(32)));
typedef long long ftcas_vm __attribute__((vector_size(32)));
static inline ftcas_vd ftcas_splat(double c) { return (ftcas_vd){c, c, c, c}; }
/* every lane's argument is there or none is (the driver sets them alike) */
static inline ftcas_vd ftcas_ld4(const double* const* p, int j) {
  if (!p[0]) return ftcas_splat(0.0);
  return (ftcas_vd){p[0][j], p[1][j], p[2][j], p[3][j]};
}
/* an argument all four lanes share (SHARED_ARGS) */
static inline ftcas_vd ftcas_ld1(const double* const* p, int j) { return ftcas_splat(p[0] ? p[0][j] : 0.0); }
static inline void ftcas_st4(double* const* p, int j, ftcas_vd v) {
  p[0][j] = v[0]; p[1][j] = v[1]; p[2][j] = v[2]; p[3][j] = v[3];
}
static inline ftcas_vd ftcas_truth(ftcas_vm m) { return (ftcas_vd)(m & (ftcas_vm)ftcas_splat(1.0)); }
static inline ftcas_vd ftcas_vlt(ftcas_vd a, ftcas_vd b) { return ftcas_truth(a < b); }
static inline ftcas_vd ftcas_vle(ftcas_vd a, ftcas_vd b) { return ftcas_truth(a <= b); }
static inline ftcas_vd ftcas_veq(ftcas_vd a, ftcas_vd b) { return ftcas_truth(a == b); }
static inline ftcas_vd ftcas_vne(ftcas_vd a, ftcas_vd b) { return ftcas_truth(a != b); }
static inline ftcas_vd ftcas_vand(ftcas_vd a, ftcas_vd b) { return ftcas_truth((a != 0.0) & (b != 0.0)); }
static inline ftcas_vd ftcas_vor(ftcas_vd a, ftcas_vd b) { return ftcas_truth((a != 0.0) | (b != 0.0)); }
static inline ftcas_vd ftcas_vnot(ftcas_vd a) { return ftcas_truth(a == 0.0); }
/* a's lanes where the mask m is set, b's elsewhere */
static inline ftcas_vd ftcas_vpick(ftcas_vm m, ftcas_vd a, ftcas_vd b) {
  return (ftcas_vd)(((ftcas_vm)a & m) | ((ftcas_vm)b & ~m));
}
static inline ftcas_vd ftcas_vsel(ftcas_vd c, ftcas_vd a, ftcas_vd b) { return ftcas_vpick(c != 0.0, a, b); }
/* C99's fmax / fmin as the scalar ftcas_fmax / ftcas_fmin (the other operand where one is NaN), fabs (the sign bit
   cleared) and CasADi's sign on all lanes at once: the same comparisons and selections lane by lane */
static inline ftcas_vd ftcas_vfmax(ftcas_vd x, ftcas_vd y) { return ftcas_vpick((x > y) | (y != y), x, y); }
static inline ftcas_vd ftcas_vfmin(ftcas_vd x, ftcas_vd y) { return ftcas_vpick((x < y) | (y != y), x, y); }
static inline ftcas_vd ftcas_vfabs(ftcas_vd x) { return (ftcas_vd)((ftcas_vm)x & ~(ftcas_vm)ftcas_splat(-0.0)); }
static inline ftcas_vd ftcas_vsign(ftcas_vd x) {
  return ftcas_vpick(x < 0.0, ftcas_splat(-1.0), ftcas_vpick(x > 0.0, ftcas_splat(1.0), x));
}
/* sqrt is correctly rounded (IEEE 754) in its vector instructions as in the scalar one: the same bits */
#if defined(__AVX__)
#include <immintrin.h>
static inline ftcas_vd ftcas_vsqrt(ftcas_vd x) { return (ftcas_vd)_mm256_sqrt_pd((__m256d)x); }
#elif defined(__SSE2__)
#include <emmintrin.h>
static inline ftcas_vd ftcas_vsqrt(ftcas_vd x) {
  const __m128d lo = _mm_sqrt_pd(_mm_set_pd(x[1], x[0])), hi = _mm_sqrt_pd(_mm_set_pd(x[3], x[2]));
  return (ftcas_vd){lo[0], lo[1], hi[0], hi[1]};
}
#else
static inline ftcas_vd ftcas_vsqrt(ftcas_vd x) { return (ftcas_vd){sqrt(x[0]), sqrt(x[1]), sqrt(x[2]), sqrt(x[3])}; }
#endif
FTCAS_SERIES_FUNCTIONS
#define FTCAS_LANES1(r, f, a) do { const ftcas_vd a_ = (a); \
  r = (ftcas_vd){f(a_[0]), f(a_[1]), f(a_[2]), f(a_[3])}; } while (0)
#define FTCAS_LANES2(r, f, a, b) do { const ftcas_vd a_ = (a), b_ = (b); \
  r = (ftcas_vd){f(a_[0], b_[0]), f(a_[1], b_[1]), f(a_[2], b_[2]), f(a_[3], b_[3])}; } while (0)
/* a costly function (pow, exp, ...) whose lanes all hold the same bits, as where its arguments are parameters and
   inputs every element shares (the tread's temperature shift), called once for all four */
static inline int ftcas_same4(ftcas_vd a) {
  const ftcas_vm m = (ftcas_vm)a;
  return m[0] == m[1] && m[0] == m[2] && m[0] == m[3];
}
#define FTCAS_SHARED1(r, f, a) do { const ftcas_vd s_ = (a); \
  if (ftcas_same4(s_)) r = ftcas_splat(f(s_[0])); else FTCAS_LANES1(r, f, s_); } while (0)
#define FTCAS_SHARED2(r, f, a, b) do { const ftcas_vd s_ = (a), t_ = (b); \
  if (ftcas_same4(s_) && ftcas_same4(t_)) r = ftcas_splat(f(s_[0], t_[0])); else FTCAS_LANES2(r, f, s_, t_); } while (0)
#define FTCAS_X4(f) f
"""
EPILOGUE = """#else
#define FTCAS_X4(f) 0
#endif
"""


class NotVectorisable(ValueError):
    """A line of a generated function the lane rewrite does not know."""


def _series_functions() -> str:
    """ftcas_atan2, ftcas_sin and ftcas_cos (generators/c_kernels.py) on four lanes: their series where every
    lane lies in its range, the scalar function lane by lane elsewhere (the same operations: the same bits)."""
    from ftcas.generators.c_kernels import ATAN_SERIES, COS_SERIES, SIN_SERIES, horner as scalar_horner

    def horner(coefficients):
        return scalar_horner(coefficients, "    ", "ftcas_vd p = ftcas_splat({!r});")

    magnitude = "ftcas_vfabs({v})"
    lanes = "in[0] && in[1] && in[2] && in[3]"
    return f"""static inline ftcas_vd ftcas_vatan2(ftcas_vd y, ftcas_vd x) {{
  const ftcas_vd t = y / x, u = t * t;
  const ftcas_vm in = (x > 0.0) & (t != 0.0) & ({magnitude.format(v="t")} <= 0.25);
  if ({lanes}) {{
{horner(ATAN_SERIES)}    return t + t * (u * p);
  }}
  return (ftcas_vd){{ftcas_atan2(y[0], x[0]), ftcas_atan2(y[1], x[1]), ftcas_atan2(y[2], x[2]), ftcas_atan2(y[3], x[3])}};
}}
static inline ftcas_vd ftcas_vsin(ftcas_vd x) {{
  const ftcas_vd u = x * x;
  const ftcas_vm in = (x != 0.0) & ({magnitude.format(v="x")} <= 0.25);
  if ({lanes}) {{
{horner(SIN_SERIES)}    return x + x * (u * p);
  }}
  return (ftcas_vd){{ftcas_sin(x[0]), ftcas_sin(x[1]), ftcas_sin(x[2]), ftcas_sin(x[3])}};
}}
static inline ftcas_vd ftcas_vcos(ftcas_vd x) {{
  const ftcas_vd u = x * x;
  const ftcas_vm in = {magnitude.format(v="x")} <= 0.25;
  if ({lanes}) {{
{horner(COS_SERIES)}    return 1.0 + u * p;
  }}
  return (ftcas_vd){{ftcas_cos(x[0]), ftcas_cos(x[1]), ftcas_cos(x[2]), ftcas_cos(x[3])}};
}}
"""


def _prelude() -> str:
    return PRELUDE.replace("FTCAS_SERIES_FUNCTIONS\n", _series_functions())


def _operand(o: str) -> str:
    return o if re.fullmatch(_VAR, o) else f"ftcas_splat({o})"


def _lane_line(line: str, uniform: frozenset[int] = frozenset()) -> str:
    if m := _DECL.match(line):
        return f"  ftcas_vd {m[1]};"
    if m := _LOAD.match(line):
        if int(m[2]) == PARAMS_ARG and int(m[3]) in uniform:
            return f"  {m[1]}=ftcas_ld1(arg + {ALIKE_PARAMS_SLOT}, {m[3]});"
        load = "ftcas_ld1" if int(m[2]) in SHARED_ARGS else "ftcas_ld4"
        return f"  {m[1]}={load}(arg + {LANES * int(m[2])}, {m[3]});"
    if m := _CONST.match(line):
        return f"  {m[1]}=ftcas_splat({m[2]});"
    if m := _ARITH.match(line):
        if not (re.fullmatch(_VAR, m[2]) or re.fullmatch(_VAR, m[4])):
            raise NotVectorisable(line)     # two constants: CasADi folds those; keep the rule simple
        return f"  {m[1]}=({m[2]}{m[3]}{m[4]});"
    if m := _LOGIC.match(line):
        return f"  {m[1]}=ftcas_v{_LOGIC_NAMES[m[3]]}({_operand(m[2])},{_operand(m[4])});"
    if m := _NOT.match(line):
        return f"  {m[1]}=ftcas_vnot({m[2]});"
    if m := _NEG.match(line):
        return f"  {m[1]}=(-{m[2]});"
    if m := _SELECT.match(line):
        return f"  {m[1]}=ftcas_vsel({m[2]},{_operand(m[3])},{_operand(m[4])});"
    if m := _CALL1.match(line):
        if m[2] == "casadi_sq":
            return f"  {m[1]}=({m[3]}*{m[3]});"
        if m[2] in ("ftcas_sin", "ftcas_cos"):
            return f"  {m[1]}=ftcas_v{m[2][6:]}({m[3]});"
        if m[2] in _VECTOR1:
            return f"  {m[1]}={_VECTOR1[m[2]]}({m[3]});"
        if m[2] in _COSTLY:
            return f"  FTCAS_SHARED1({m[1]}, {m[2]}, {m[3]});"
        return f"  FTCAS_LANES1({m[1]}, {m[2]}, {m[3]});"
    if m := _CALL2.match(line):
        if m[2] == "ftcas_atan2":
            return f"  {m[1]}=ftcas_vatan2({_operand(m[3])},{_operand(m[4])});"
        if m[2] in _VECTOR2:
            return f"  {m[1]}={_VECTOR2[m[2]]}({_operand(m[3])},{_operand(m[4])});"
        if m[2] in _COSTLY:
            return f"  FTCAS_SHARED2({m[1]}, {m[2]}, {_operand(m[3])}, {_operand(m[4])});"
        return f"  FTCAS_LANES2({m[1]}, {m[2]}, {_operand(m[3])}, {_operand(m[4])});"
    if m := _STORE.match(line):
        o = LANES * int(m[1])
        return f"  if (res[{o}]!=0) ftcas_st4(res + {o}, {m[2]}, {m[3]});"
    if line.strip() == "return 0;":
        return line
    raise NotVectorisable(line)


def _function_lines(body: str, wrapper: str) -> list[str] | None:
    """The lines of the casadi_fN function the exported `wrapper` calls (None: not that shape)."""
    m = re.search(rf"\bint {re.escape(wrapper)}\(const casadi_real\*\* arg[^{{]*\{{\n  return (casadi_f\d+)\(", body)
    if not m:
        return None
    f = re.search(rf"^static int {m[1]}\(const casadi_real\*\* arg[^\n]*\{{\n(.*?)\n\}}$", body, re.S | re.M)
    return f[1].split("\n") if f else None


def lane_function(body: str, wrapper: str, uniform: frozenset[int] = frozenset()) -> str | None:
    """C of `wrapper`_x4, the four-lane form of the generated function `wrapper`, or None where its body has a
    line the rewrite does not know (the driver takes the scalar function there). `uniform`: the parameters (of p
    as the C functions read it) every element of the kernel's arrays has alike, read from the array's first
    element's (arg[40])."""
    lines = _function_lines(body, wrapper)
    if lines is None:
        return None
    try:
        lane = [_lane_line(line, uniform) for line in lines]
    except NotVectorisable:
        return None
    head = f"static int {wrapper}_x4(const double** arg, double** res, int* iw, double* w, int mem) {{"
    return "\n".join([head, "  (void)iw; (void)w; (void)mem;"] + lane + ["}"])


def lane_block(body: str, wrappers: list[str], uniform: dict[str, frozenset[int]] | None = None) -> tuple[str, set[str]]:
    """C of the four-lane functions of `wrappers` that have one, inside the compiler guard, and their names;
    `uniform`: per wrapper, the parameters its lanes read from the array's first element's (lane_function)."""
    functions = {w: lane_function(body, w, (uniform or {}).get(w, frozenset())) for w in wrappers}
    done = {w for w, f in functions.items() if f is not None}
    text = _prelude() + "\n".join(f for f in functions.values() if f is not None) + "\n" + EPILOGUE
    return text, done
