"""Linearise the compiled system about a point and compute its modes.

Everything comes from the generated C (its exact Jacobian and mass values), so the modes are the
modes of the code that runs, not of a separate derivation:

    M a + K dq + C dv + K_z dz + K_w dw = 0,   D dz' + ... = 0,   ... = 0 (algebraic rows)

The algebraic variables are condensed out, the rest is written in first-order form
y' = A y with y = [dq; dv; dz] and solved as a dense eigenproblem.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..runtime.native import Instance


@dataclass
class Linearization:
    M: np.ndarray       # nq x nq mass
    D: np.ndarray       # nz x nz capacity
    J: dict[str, np.ndarray]   # blocks of d r / d(q, v, z, w), full nx rows

    def state_matrix(self) -> np.ndarray:
        nq, nz = self.M.shape[0], self.D.shape[0]
        Jq, Jv, Jz, Jw = self.J["q"], self.J["v"], self.J["z"], self.J["w"]
        nw = Jw.shape[1]
        if nw:
            # condense algebraic variables: r_w + Jq_w dq + Jz_w dz + Jw_w dw = 0
            rows_w = slice(nq + nz, nq + nz + nw)
            solve = np.linalg.solve(Jw[rows_w], np.eye(nw))
            corr = Jw[: nq + nz] @ solve
            Jq = Jq[: nq + nz] - corr @ Jq[rows_w]
            Jv = Jv[: nq + nz] - corr @ Jv[rows_w]
            Jz = Jz[: nq + nz] - corr @ Jz[rows_w]
        else:
            Jq, Jv, Jz = Jq[: nq + nz], Jv[: nq + nz], Jz[: nq + nz]
        n = 2 * nq + nz
        A = np.zeros((n, n))
        A[:nq, nq:2 * nq] = np.eye(nq)
        Minv = np.linalg.inv(self.M) if nq else self.M
        A[nq:2 * nq, :nq] = -Minv @ Jq[:nq]
        A[nq:2 * nq, nq:2 * nq] = -Minv @ Jv[:nq]
        A[nq:2 * nq, 2 * nq:] = -Minv @ Jz[:nq]
        if nz:
            Dinv = np.linalg.inv(self.D)
            A[2 * nq:, :nq] = -Dinv @ Jq[nq:]
            A[2 * nq:, nq:2 * nq] = -Dinv @ Jv[nq:]
            A[2 * nq:, 2 * nq:] = -Dinv @ Jz[nq:]
        return A


def _dense(flat, values: np.ndarray) -> np.ndarray:
    out = np.zeros((flat.nx, flat.nx))
    rows = np.repeat(np.arange(flat.nx), np.diff(flat.jac_rowptr))
    out[rows, flat.jac_colind] = values
    return out


def linearize(inst: Instance, x=None, v=None, u=None, t: float = 0.0) -> Linearization:
    f = inst.flat
    x = inst.x if x is None else np.asarray(x, float)
    v = inst.v if v is None else np.asarray(v, float)
    u = inst.inputs if u is None else np.asarray(u, float)
    blocks = {}
    coefficients = {"q": (1, 0, 0, 0, 0), "v": (0, 1, 0, 0, 0), "a": (0, 0, 1, 0, 0), "z": (0, 0, 0, 1, 0),
                    "w": (0, 0, 0, 0, 1)}
    cols = {"q": slice(0, f.nq), "v": slice(0, f.nq), "a": slice(0, f.nq), "z": slice(f.nq, f.nq + f.nz),
            "w": slice(f.nq + f.nz, f.nx)}
    for name, c in coefficients.items():
        _, jac = inst.evaluate(x, v, u=u, modes=inst.modes, t=t, c=c)
        blocks[name] = _dense(f, jac)[:, cols[name]]
    mass = np.zeros((f.nx, f.nx))
    rows = np.repeat(np.arange(f.nx), np.diff(f.mass_rowptr))
    mass[rows, f.mass_colind] = inst.mass_values()
    # inertia that depends on the state (rotating frames) adds d r / d a to the constant mass
    M = mass[: f.nq, : f.nq] + blocks["a"][: f.nq]
    return Linearization(M=M, D=mass[f.nq:f.nq + f.nz, f.nq:f.nq + f.nz], J=blocks)


@dataclass
class Mode:
    frequency_hz: float      # damped frequency
    damping_ratio: float
    eigenvalue: complex
    shape: np.ndarray        # dof part of the eigenvector (complex)


def modes(lin: Linearization, fmin_hz: float = 1e-6) -> list[Mode]:
    """Oscillatory modes (one per conjugate pair), sorted by frequency."""
    A = lin.state_matrix()
    nq = lin.M.shape[0]
    lam, vec = sla.eig(A)
    out = []
    for i, s in enumerate(lam):
        if s.imag <= 0 or s.imag / (2 * np.pi) < fmin_hz:
            continue
        wn = abs(s)
        out.append(Mode(s.imag / (2 * np.pi), -s.real / wn if wn else 0.0, complex(s), vec[:nq, i]))
    out.sort(key=lambda m: m.frequency_hz)
    return out


def undamped_frequencies(lin: Linearization) -> np.ndarray:
    """sqrt(eig(K, M)) / 2 pi of the dof block (symmetric part), for conservative systems."""
    K = lin.J["q"][: lin.M.shape[0], : lin.M.shape[0]]
    w2 = sla.eigh(0.5 * (K + K.T), lin.M, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
