"""Modal analysis of the tire structure: equilibrium, linearisation of the compiled code, modes.

Linearised about the equilibrium in the rim frame (unloaded on a fixed or spinning rim), the
eigenvalues are those of the rotating frame; each mode is classified by its dominant motion:

    in-plane      (u, w):   n = 0 rotation, n = 1 translation, n >= 2 bending, or extension
    out-of-plane  (v, beta): n = 0 lateral translation, n = 1 tilt, n >= 2 bending, or twist
    lateral bending (a_k):  cross-section shapes

with the circumferential wave number n from a DFT over the segments. On a spinning rim a wave
travelling with the rotation in the rim frame is seen at f + n Omega / 2 pi from the axle (fixed
frame), one travelling against it at |f - n Omega / 2 pi|.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..analysis.linearize import Linearization, linearize
from ..errors import SimulationError
from ..tire.model import Tire

IN_LABELS = {0: "rotation", 1: "translation"}
OUT_LABELS = {0: "lateral translation", 1: "tilt"}


@dataclass
class TireMode:
    frequency_hz: float            # in the rim frame
    damping_ratio: float
    plane: str                     # "in" | "out"
    n: int
    label: str
    direction: str                 # "forward" | "backward" | "standing" (travel in the rim frame)
    frequency_fixed_hz: float      # seen from the axle
    multiplicity: int = 1
    shape: np.ndarray | None = None   # segments x dofs, complex

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("shape")
        return d


def equilibrium(tire: Tire, speed: float = 0.0, pressure: float | None = None):
    """Instance at the unloaded equilibrium on a rim spinning at speed / belt_radius, clear of the road."""
    inst = tire.instance(pressure=pressure, omega=speed / tire.radius, rim_pos_z=tire.unloaded_radius + 0.1)
    r, jac = inst.evaluate(inst.x, inst.v, u=inst.inputs, c=(1, 0, 0, 0, 0))
    # out of balance by more than a nanometre of the stiffest dof's deflection: solve for equilibrium
    f = tire.flat
    diag = jac[[np.searchsorted(f.jac_colind[f.jac_rowptr[i]:f.jac_rowptr[i + 1]], i) + f.jac_rowptr[i]
                for i in range(f.nx)]]
    if np.max(np.abs(r)) > 1e-9 * np.max(np.abs(diag)):
        inst.static_equilibrium(max_iter=60)
    return inst


def _eigen(lin: Linearization, fmax_hz: float, dense_limit: int = 2400):
    nq, nz = lin.M.shape[0], lin.D.shape[0]
    n_state = 2 * nq + nz
    if n_state <= dense_limit or lin.J["w"].shape[1]:
        lam, vec = sla.eig(lin.state_matrix())
        return lam, vec[:nq]
    # sparse shift-invert around a few points of the band: A y = lambda B y, y = [q; v; z]
    Jq, Jv, Jz = (sp.csr_matrix(lin.J[k][: nq + nz]) for k in ("q", "v", "z"))
    eye = sp.identity(nq, format="csr")
    A = sp.bmat([[None, eye, None], [-Jq[:nq], -Jv[:nq], -Jz[:nq] if nz else None],
                 [-Jq[nq:] if nz else None, -Jv[nq:] if nz else None, -Jz[nq:] if nz else None]], format="csc")
    B = sp.block_diag([eye, sp.csr_matrix(lin.M)] + ([sp.csr_matrix(lin.D)] if nz else []), format="csc")
    lams, vecs = [], []
    shifts = np.linspace(0.1, 1.0, 6) * fmax_hz
    for f in shifts:
        sigma = 2j * np.pi * f
        lu = spla.splu((A - sigma * B).astype(complex).tocsc())
        op = spla.LinearOperator(A.shape, matvec=lambda x, lu=lu: lu.solve(B @ x), dtype=complex)
        k = min(60, n_state - 2)
        mu, v = spla.eigs(op, k=k, which="LM", tol=1e-10)
        lams.append(sigma + 1.0 / mu)
        vecs.append(v[:nq])
    lam = np.concatenate(lams)
    vec = np.hstack(vecs)
    # one copy of each eigenvalue
    order = np.argsort(lam.imag)
    keep, last = [], None
    for i in order:
        if last is None or abs(lam[i] - lam[last]) > 1e-7 * max(1.0, abs(lam[i])):
            keep.append(i)
            last = i
    return lam[keep], vec[:, keep]


def _classify(tire: Tire, shape_q: np.ndarray, omega_rim: float, f_hz: float) -> tuple:
    idx = tire.belt_dofs
    D = shape_q[idx]                         # segments x dofs
    p = tire.params
    n_seg = D.shape[0]
    m = p.belt_mass_per_length
    weights = np.array([m, m, m, p.belt_rotary_inertia_per_length] + [m] * p.shapes)
    energy = np.abs(D) ** 2 * weights
    groups = {"in": energy[:, [0, 2]].sum(), "out": energy[:, [1, 3]].sum(), "shape": energy[:, 4:].sum()}
    kind = max(groups, key=groups.get)
    theta = tire.theta
    wave = np.arange(-(n_seg // 2) + 1, n_seg // 2 + 1)
    phases = np.exp(-1j * np.outer(wave, theta))            # waves x segments
    cols = {"in": [0, 2], "out": [1, 3], "shape": list(range(4, D.shape[1]))}[kind]
    spectrum = np.abs(phases @ (D[:, cols] * np.sqrt(weights[cols]))) ** 2
    power = spectrum.sum(axis=1)
    best = int(np.argmax(power))
    n = abs(int(wave[best]))
    mirror = power[wave == -wave[best]]
    standing = n == 0 or omega_rim == 0 or (mirror.size and mirror[0] > 0.2 * power[best])
    # the DFT peaks at +n for a shape ~ exp(+i n theta): Re(exp(i(w t + n theta))) travels towards
    # -theta, against the spin, in the rim frame
    direction = "standing" if standing else ("forward" if wave[best] < 0 else "backward")
    dn = n * omega_rim / (2 * np.pi)
    fixed = f_hz + dn if direction == "forward" else abs(f_hz - dn) if direction == "backward" else f_hz
    if kind == "in":
        plane = "in"
        U = phases[best] @ D[:, 0]
        W = phases[best] @ D[:, 2]
        strain = abs(W + 1j * wave[best] * U) / max(abs(W) + n * abs(U), 1e-300)
        label = "extension" if (n >= 1 and strain > 0.5) or (n == 0 and abs(W) > abs(U)) else \
            IN_LABELS.get(n, "bending")
    elif kind == "out":
        plane = "out"
        v_part, b_part = energy[:, 1].sum(), energy[:, 3].sum()
        label = "twist" if b_part > 2 * v_part else OUT_LABELS.get(n, "bending")
    else:
        k = int(np.argmax(energy[:, 4:].sum(axis=0))) + 1
        plane = "in" if k % 2 == 1 else "out"          # odd shapes are symmetric across the width
        label = f"lateral bending {k}"
    return plane, n, label, direction, fixed, D


def loaded_equilibrium(tire: Tire, load: float, pressure: float | None = None):
    """Instance at the static equilibrium standing on the road under ``load`` (N): tread tips stuck."""
    from .loading import load_deflection, press
    deflection = load_deflection(tire, [load], pressure=pressure)[0].deflection_m
    return press(tire, deflection, increments=10, pressure=pressure)


def tire_modes(tire: Tire, speed: float = 0.0, fmax_hz: float = 250.0, pressure: float | None = None,
               inst=None, max_damping: float = 0.5, load: float | None = None) -> list[TireMode]:
    """Vibration modes up to ``fmax_hz`` (rim frame), sorted by frequency; degenerate pairs merged.

    ``load`` (N): about the loaded static equilibrium on the road (fixed rim, tread tips stuck) instead
    of the unloaded one; the speed must then be 0.

    Eigenvalues with a damping ratio above ``max_damping`` are relaxations of the first-order
    states (Maxwell arms, sliders) and are left out.
    """
    if load is not None:
        if speed:
            raise SimulationError("modes of the loaded tire are about the standing equilibrium: give speed 0")
        inst = inst or loaded_equilibrium(tire, load, pressure)
    inst = inst or equilibrium(tire, speed, pressure)
    lin = linearize(inst)
    lam, vecs = _eigen(lin, fmax_hz)
    omega_rim = speed / tire.radius
    found = []
    for i in np.argsort(lam.imag):
        s = lam[i]
        f = s.imag / (2 * np.pi)
        if f <= 1e-3 or f > fmax_hz:
            continue
        zeta = -s.real / abs(s)
        if zeta > max_damping:        # relaxation of Maxwell and friction states, not a vibration mode
            continue
        plane, n, label, direction, fixed, shape = _classify(tire, vecs[:, i], omega_rim, f)
        found.append(TireMode(f, zeta, plane, n, label, direction, fixed, 1, shape))
    merged: list[TireMode] = []
    for mode in found:
        prev = merged[-1] if merged else None
        if (prev and prev.plane == mode.plane and prev.n == mode.n and prev.label == mode.label
                and abs(prev.frequency_hz - mode.frequency_hz) <= 1e-6 * mode.frequency_hz):
            # a degenerate pair: the eigensolver may return any mix of its two travelling waves
            prev.multiplicity += 1
            if prev.direction != mode.direction:
                prev.direction, prev.frequency_fixed_hz = "standing", prev.frequency_hz
            continue
        merged.append(mode)
    if not merged:
        raise SimulationError(f"{tire.name}: no oscillatory mode below {fmax_hz} Hz")
    if omega_rim:
        # a pair not split in the rim frame (no gyroscopic coupling, e.g. out of plane) still travels
        # both ways: seen from the axle at f + n Omega and |f - n Omega|
        split = []
        for mode in merged:
            if mode.direction == "standing" and mode.n > 0 and mode.multiplicity > 1:
                dn = mode.n * omega_rim / (2 * np.pi)
                for direction, fixed in (("forward", mode.frequency_hz + dn), ("backward", abs(mode.frequency_hz - dn))):
                    split.append(TireMode(mode.frequency_hz, mode.damping_ratio, mode.plane, mode.n, mode.label,
                                          direction, fixed, mode.multiplicity // 2, mode.shape))
            else:
                split.append(mode)
        merged = split
    return merged


def find(modes: list[TireMode], plane: str, n: int, label: str | None = None, direction: str | None = None):
    for mode in modes:
        if mode.plane == plane and mode.n == n and (label is None or mode.label == label) \
                and (direction is None or mode.direction == direction):
            return mode
    raise KeyError(f"no {plane}-plane mode n={n} {label or ''} {direction or ''}")
