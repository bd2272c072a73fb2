"""Exact sensitivities of the static and modal rig results, with CasADi through the model.

The design variables are log-scale factors theta_g on groups of internal parameters. On the flat
model's per-element parameter vector p (``flat.param_vector()``) a group acts as

    p_i -> p_i (1 + k_ig s_g),   s = 0,       k_ig = d log p_i / d theta_g   (1 for a linear key)

so every derivative below is one of the symbolic residual r(x, v, a, u, m, p, t) of
:attr:`FlatModel.residual_function` (or its MX twin) with respect to s, taken by CasADi:

* a static equilibrium r(x*, u, m, p) = 0, modes m (tread tips, sliders) held as in the rig's last
  Newton solve: for a global output G(x, u, m, p) (road force, moment)

      dG/ds = G_s - lambda^T r_s,   dG/du = G_u - lambda^T r_u,   K^T lambda = G_x^T

  with K the compiled code's static Jacobian (plus the capacity sliver the static solver adds, which
  keeps a sticking slider where it is);
* the eigenvalues of the linearisation about the unloaded equilibrium x0, as the pencil
  A y = lambda B y with A = [[0, I, 0], [-J_q, -J_v, -J_z]], B = diag(I, M, D):

      dlambda = w^H (dA - lambda dB) y / (w^H B y),   w^H (dA - lambda dB) y = -d/ds [psi^T e(xi)]

  where e(xi) = r_x xi_x + r_v xi_v + r_a xi_a + M(p) xi_m is the residual's directional derivative
  along the mode and the total derivative runs through x0 too (dx0/ds from the static formula); a
  degenerate pair (n >= 1 on an axisymmetric tire) from the 2 x 2 projection onto its eigenspace.
"""
from __future__ import annotations

import ctypes
from contextlib import contextmanager
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ModelError
from ..modeling.kernel import ARG_NAMES
from ..analysis.linearize import linearize
from ..rigs.modes import _classify, equilibrium

STATIC_C = (1.0, 0.0, 0.0, 1.0, 1.0)     # the static solver's Jacobian: d/dq, d/dz, d/dw
SLIVER = 1e-6                            # capacity the static solver adds to the rows of the states
FORCES = ("road_force_x", "road_force_y", "road_force_z", "road_moment_z")


def exponents(p0: np.ndarray, p_scaled: np.ndarray, factor: float) -> np.ndarray:
    """k_i = d log p_i / d log(factor) of one group, from the parameter vectors at 1 and at ``factor``.

    Every group maps its factor onto p as a power (1 for a linear key); anything else is a mistake
    in the group's definition."""
    k = np.zeros_like(p0)
    changed = p_scaled != p0
    if np.any(p0[changed] == 0):
        raise ModelError("a design group changes a parameter that is zero at the start")
    k[changed] = np.log(p_scaled[changed] / p0[changed]) / np.log(factor)
    if not np.allclose(k[changed], np.round(k[changed]), atol=1e-9):
        raise ModelError("a design group does not scale its parameters by a power of its factor")
    return np.round(k)


def sparse_directions(columns: list[np.ndarray]) -> ca.DM:
    """The np x ng matrix of exponents k_ig as a sparse DM."""
    rows, cols, vals = [], [], []
    for g, k in enumerate(columns):
        nz = np.nonzero(k)[0]
        rows += nz.tolist()
        cols += [g] * nz.size
        vals += k[nz].tolist()
    return ca.DM(ca.Sparsity.triplet(len(columns[0]), len(columns), rows, cols), vals)


def static_jacobian(inst) -> sp.csc_matrix:
    """The Jacobian the compiled static solver factors at the instance's state (sliver included)."""
    f = inst.flat
    _, jac = inst.evaluate(inst.x, np.zeros(f.nq), u=inst.inputs, modes=inst.modes, c=STATIC_C)
    rows = np.repeat(np.arange(f.nq + f.nz), np.diff(f.mass_rowptr))
    sliver = np.where(rows >= f.nq, SLIVER, 0.0) * inst.mass_values()
    np.add.at(jac, f.mass_to_jac, sliver)
    return sp.csr_matrix((jac, f.jac_colind, f.jac_rowptr), shape=(f.nx, f.nx)).tocsc()


def global_selector(flat, names) -> ca.DM:
    """Sparse matrix summing the per-element outputs into the named global outputs."""
    rows, cols = [], []
    for j, name in enumerate(names):
        i = flat.global_output_names.index(name)
        idx = flat.gout_idx[flat.gout_ptr[i]:flat.gout_ptr[i + 1]]
        rows += [j] * len(idx)
        cols += list(idx)
    return ca.DM(ca.Sparsity.triplet(len(names), flat.ny, rows, cols), 1.0)


class StaticSensitivity:
    """Derivatives of the road forces at a static equilibrium of a tire with tread (MX: kernel by kernel)."""

    def __init__(self, flat, directions: ca.DM, input_name: str = "rim_pos_z"):
        self.flat = flat
        ng = directions.shape[1]
        x, u, m = ca.MX.sym("x", flat.nx), ca.MX.sym("u", flat.nu), ca.MX.sym("m", flat.nmode)
        p, s, du = ca.MX.sym("p", directions.shape[0]), ca.MX.sym("s", ng), ca.MX.sym("du")
        ps = p * (1 + ca.mtimes(directions, s))
        unit = np.zeros(flat.nu)
        unit[flat.input_names.index(input_name)] = 1.0
        ue = u + ca.DM(unit) * du
        zero = ca.DM.zeros(flat.nq)
        r = flat.residual_function_mx(x, zero, zero, ue, m, ps, 0)
        g = ca.mtimes(global_selector(flat, FORCES), flat.output_function_mx(x, zero, zero, ue, m, ps, 0))
        self.fn = ca.Function("static_sensitivity", [x, u, m, p, s, du],
                              [ca.jacobian(r, s), ca.jacobian(r, du), ca.jacobian(g, x), ca.jacobian(g, s),
                               ca.jacobian(g, du)])
        self.ng = ng

    def at(self, inst) -> "StaticDerivatives":
        """dG/ds and dG/du of the forces FORCES at the instance's (converged) static state."""
        p = inst.flat.param_vector()          # the instance's parameters (the functions take any p)
        r_s, r_u, g_x, g_s, g_u = (np.asarray(ca.DM(v)) for v in
                                  self.fn(inst.x, inst.inputs, inst.modes, p, np.zeros(self.ng), 0.0))
        lam = spla.splu(static_jacobian(inst)).solve(g_x.T, trans="T")         # K^T lambda = G_x^T
        return StaticDerivatives(g_s - lam.T @ r_s, (g_u - lam.T @ r_u).ravel())


@dataclass
class StaticDerivatives:
    ds: np.ndarray          # len(FORCES) x ng
    du: np.ndarray          # len(FORCES): d/d(input), e.g. the rim height

    def of(self, name: str) -> tuple[np.ndarray, float]:
        i = FORCES.index(name)
        return self.ds[i], float(self.du[i])


@contextmanager
def blas_threads(n: int = 1):
    """OpenBLAS on ``n`` threads inside the block: the fit's dense problems (about 1000 unknowns) run
    fastest on one, and a second BLAS thread pool on a busy machine makes an eigensolve up to ten times
    slower. Does nothing where no OpenBLAS (scipy's or numpy's wheels) is loaded."""
    with open("/proc/self/maps") as maps:
        paths = {line.split()[-1] for line in maps if "openblas" in line.lower() and ".so" in line}
    restore = []
    for path in sorted(paths):
        lib = ctypes.CDLL(path)
        for suffix in ("64_", ""):              # numpy's 64-bit-integer build, scipy's
            get = getattr(lib, f"scipy_openblas_get_num_threads{suffix}", None)
            set_ = getattr(lib, f"scipy_openblas_set_num_threads{suffix}", None)
            if get and set_:
                restore.append((set_, get()))
                set_(n)
                break
    try:
        yield
    finally:
        for set_, before in restore:
            set_(before)


# -- modes --------------------------------------------------------------------------------------
@dataclass
class ModeSensitivity:
    frequency_hz: float
    damping_ratio: float
    d_frequency: np.ndarray      # d f / d theta, Hz
    d_damping: np.ndarray


def _mass_times(flat, p, xi_m):
    """M(p) xi over the [q; z] rows: the kernels' constant mass and capacity, symbolic in p."""
    nqz = flat.nq + flat.nz
    out = ca.SX.zeros(nqz)
    offset = 0
    for lay in flat.arrays:
        k, npar = lay.kernel, lay.params.shape[1]
        p_loc = ca.reshape(p[offset:offset + npar * lay.count], npar, lay.count) if npar else ca.SX(0, lay.count)
        offset += npar * lay.count
        rows, cols = k.mass_pattern()
        if rows.size == 0:
            continue
        fn = k.mass.map(lay.count, "serial")
        args = [ca.SX.zeros(fn.sparsity_in(i)) for i in range(fn.n_in())]
        args[ARG_NAMES.index("p")] = p_loc
        vals = fn(*args).nz[:]                          # element by element, each in CCS order
        gr, gc = lay.xmap[:, rows].ravel(), lay.xmap[:, cols].ravel()
        keep = np.nonzero((gr >= 0) & (gc >= 0) & ((gr < flat.nq) == (gc < flat.nq)))[0]  # no q-z coupling
        if keep.size == 0:
            continue
        gather = ca.DM(ca.Sparsity.triplet(keep.size, nqz, list(range(keep.size)), gc[keep].tolist()), 1.0)
        scatter = ca.DM(ca.Sparsity.triplet(nqz, keep.size, gr[keep].tolist(), list(range(keep.size))), 1.0)
        out += ca.mtimes(scatter, vals[keep.tolist()] * ca.mtimes(gather, xi_m))
    return out


class ModalSensitivity:
    """Eigenvalue derivatives of a tire structure without tread (its unloaded modes are those of the
    tire with tread: the blocks are massless and out of contact). SX: one direction xi per call."""

    def __init__(self, flat, directions: ca.DM):
        if flat.nw:
            raise ModelError(f"{flat.name}: modal sensitivities need a model without algebraic variables")
        self.flat = flat
        f, ng = flat, directions.shape[1]
        x, u, m = ca.SX.sym("x", f.nx), ca.SX.sym("u", f.nu), ca.SX.sym("m", f.nmode)
        v, a = ca.SX.sym("v", f.nq), ca.SX.sym("a", f.nq)
        p, s = ca.SX.sym("p", directions.shape[0]), ca.SX.sym("s", ng)
        xi_x, xi_v, xi_a = ca.SX.sym("xi_x", f.nx), ca.SX.sym("xi_v", f.nq), ca.SX.sym("xi_a", f.nq + f.nz)
        dx0 = ca.SX.sym("dx0", f.nx, ng)
        ps = p * (1 + ca.mtimes(directions, s))
        r = f.residual_function(x, v, a, u, m, ps, 0)
        e = ca.jtimes(r, x, xi_x) + ca.jtimes(r, v, xi_v) + ca.jtimes(r, a, xi_a[:f.nq]) + \
            ca.vertcat(_mass_times(f, ps, xi_a), ca.SX.zeros(f.nw))
        total = ca.jtimes(e, ca.vertcat(s, x), ca.vertcat(ca.DM.eye(ng), dx0))    # nx x ng
        total = ca.substitute(total, ca.vertcat(v, a), ca.DM.zeros(2 * f.nq))      # about rest: v = a = 0
        self.second = ca.Function("mode_second", [x, u, m, p, s, xi_x, xi_v, xi_a, dx0], [total])
        r0 = ca.substitute(r, ca.vertcat(v, a), ca.DM.zeros(2 * f.nq))
        self.first = ca.Function("equilibrium_first", [x, u, m, p, s], [ca.jacobian(r0, s)])
        self.ng = ng

    def equilibrium_derivative(self, inst) -> np.ndarray:
        """dx0/ds of the static equilibrium at the instance's state, nx x ng."""
        r_s = np.asarray(ca.DM(self.first(inst.x, inst.inputs, inst.modes, inst.flat.param_vector(),
                                          np.zeros(self.ng))))
        return -spla.splu(static_jacobian(inst)).solve(r_s)

    def projected(self, inst, dx0, lam, psi, right) -> np.ndarray:
        """w_a^H (dA - lambda dB) y_b for the eigenvectors given (columns), per design variable: k x k x ng.

        ``psi`` holds conj(w) over the residual's rows (see :func:`pencil_left`)."""
        nq = self.flat.nq
        p = inst.flat.param_vector()
        out = np.zeros((psi.shape[1], right.shape[1], self.ng), dtype=complex)
        for b in range(right.shape[1]):
            y = right[:, b]
            xi = (np.concatenate([y[:nq], y[2 * nq:]]), y[nq:2 * nq], lam * np.concatenate([y[nq:2 * nq], y[2 * nq:]]))
            parts = [np.asarray(ca.DM(self.second(inst.x, inst.inputs, inst.modes, p, np.zeros(self.ng),
                                                  *(take(c) for c in xi), dx0)))
                     for take in (np.real, np.imag)]        # e is linear in xi: real and imaginary parts apart
            out[:, b, :] = -(psi.T @ (parts[0] + 1j * parts[1]))
        return out


def pencil_left(left: np.ndarray, mass: np.ndarray, capacity: np.ndarray) -> np.ndarray:
    """conj(w) over the residual's rows [q; z] from left eigenvectors u of the state matrix:
    w^H = u^H B^-1 with B = diag(I, M, D)."""
    nq = mass.shape[0]
    w_v = sla.lu_solve(sla.lu_factor(mass.conj().T), left[nq:2 * nq])
    w_z = sla.lu_solve(sla.lu_factor(capacity.conj().T), left[2 * nq:]) if capacity.size else left[2 * nq:]
    return np.conj(np.vstack([w_v, w_z]))


# the modes of the user data: plane, circumferential wave number, label (rigs.modes classification)
MODE_CLASSES = {"f1": ("in", 0, "rotation"), "f2": ("in", 1, "translation"), "f4": ("out", 1, "tilt"),
                "f5": ("in", 2, "bending"), "f6": ("out", 2, "bending")}
DAMPING_OF = {"d1": "f1", "d2": "f2", "d4": "f4"}


@dataclass
class _Eigen:
    lam: np.ndarray
    left: np.ndarray
    right: np.ndarray
    lin: object


def _eigen(inst, left: bool = True) -> _Eigen:
    lin = linearize(inst)
    if not left:
        lam, right = sla.eig(lin.state_matrix())
        return _Eigen(lam, None, right, lin)
    lam, vl, vr = sla.eig(lin.state_matrix(), left=True, right=True)
    return _Eigen(lam, vl, vr, lin)


def select_modes(tire, eig: _Eigen, fmax_hz: float = 250.0, max_damping: float = 0.5) -> dict[str, list[int]]:
    """Eigenvalue indices of f1 f2 f4 f5 f6 as ``rigs.modes.tire_modes`` finds them (lowest of each
    class, rim frame, not spinning), each with its degenerate partner where there is one."""
    nq = tire.flat.nq
    found = {}
    order = np.argsort(eig.lam.imag)
    classes = {}
    for i in order:
        s = eig.lam[i]
        f = s.imag / (2 * np.pi)
        if f <= 1e-3 or f > fmax_hz or -s.real / abs(s) > max_damping:
            continue
        plane, n, label, *_ = _classify(tire, eig.right[:nq, i], 0.0, f)
        classes[i] = (plane, n, label)
    for name, cls in MODE_CLASSES.items():
        members = [i for i in order if classes.get(i) == cls]
        if not members:
            continue
        first = members[0]
        pair = [j for j in members[1:2] if abs(eig.lam[j] - eig.lam[first]) <= 1e-4 * abs(eig.lam[first])]
        found[name] = [first] + pair
    return found


def mode_sensitivities(tire, sens: ModalSensitivity | None, pressure: float | None = None,
                       gradients: bool = True) -> dict[str, ModeSensitivity]:
    """f1 f2 f4 f5 f6 (Hz) with their damping ratios and, with ``gradients``, their exact derivatives."""
    inst = equilibrium(tire, 0.0, pressure)
    eig = _eigen(inst, left=gradients)
    chosen = select_modes(tire, eig)
    if gradients:
        dx0 = sens.equilibrium_derivative(inst)
        every = [i for idx in chosen.values() for i in idx]
        psi = dict(zip(every, pencil_left(eig.left[:, every], eig.lin.M, eig.lin.D).T))
    out = {}
    for name, idx in chosen.items():
        lam = eig.lam[idx[0]]
        dlam = np.zeros(0, dtype=complex)
        if gradients:
            left, right = eig.left[:, idx], eig.right[:, idx]
            n = sens.projected(inst, dx0, lam, np.column_stack([psi[i] for i in idx]), right)
            c = left.conj().T @ right                                 # w^H B y = u^H y
            dlam = np.array([np.trace(np.linalg.solve(c, n[:, :, g])) / len(idx) for g in range(sens.ng)])
        out[name] = _frequency_and_damping(lam, dlam)
    return out


def _frequency_and_damping(lam: complex, dlam: np.ndarray) -> ModeSensitivity:
    mag = abs(lam)
    d_mag = np.real(np.conj(lam) * dlam) / mag
    d_zeta = -(np.real(dlam) * mag - lam.real * d_mag) / mag ** 2
    return ModeSensitivity(lam.imag / (2 * np.pi), -lam.real / mag, np.imag(dlam) / (2 * np.pi), d_zeta)
