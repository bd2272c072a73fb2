"""Independent reference solutions with SUNDIALS (IDAS through CasADi).

The flattened system's symbolic residual (the same equations, none of the generated C, none of
the Newmark discretisation) is written as a semi-explicit DAE and handed to IDAS:

    q' = v,   v' = -M^-1 r_q(x, v),   z' = -D^-1 r_z(x, v),   0 = r_w(x, v)

Inputs and modes are held constant. Tolerances stay at 1e-9 or looser (IDAS's own limit for
trustworthy results on these problems).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..modeling.flat import FlatModel


def idas_reference(flat: FlatModel, t_grid, x0=None, v0=None, u=None, modes=None, tol: float = 1e-9) -> dict:
    """Solve from t_grid[0]; returns {"t", "x" (len(t) x nx), "v" (len(t) x nq)}."""
    nq, nz, nw = flat.nq, flat.nz, flat.nw
    x0 = flat.x_start if x0 is None else np.asarray(x0, float)
    v0 = np.zeros(nq) if v0 is None else np.asarray(v0, float)
    u = flat.input_defaults if u is None else np.asarray(u, float)
    modes = flat.mode_start if modes is None else np.asarray(modes, float)
    mass = flat.mass_matrix()
    m_inv = np.linalg.inv(mass) if mass.size else mass

    q, v = ca.SX.sym("q", nq), ca.SX.sym("v", nq)
    z, w = ca.SX.sym("z", nz), ca.SX.sym("w", nw)
    t = ca.SX.sym("t")
    x = ca.vertcat(q, z, w)
    if flat.depends_on_acceleration:
        raise NotImplementedError("IDAS reference for state-dependent inertia: use the acceleration-free form")
    r = flat.residual_function(x, v, ca.DM.zeros(nq), u, modes, flat.param_vector(), t)
    rate = -ca.mtimes(ca.DM(m_inv), r[: nq + nz])
    ode = [v, rate[:nq]] + ([rate[nq:nq + nz]] if nz else [])   # (a 1x1 sliced past its end is 1x0)
    dae = {"x": ca.vertcat(q, v, z), "ode": ca.vertcat(*ode), "t": t}
    if nw:
        dae["z"] = w
        dae["alg"] = r[nq + nz:]
    t_grid = np.asarray(t_grid, float)
    opts = {"abstol": tol, "reltol": tol, "max_num_steps": 200000}
    sim = ca.integrator("reference", "idas", dae, float(t_grid[0]), t_grid[1:].tolist(), opts)
    args = {"x0": np.concatenate([x0[:nq], v0, x0[nq:nq + nz]])}
    if nw:
        args["z0"] = x0[nq + nz:]
    out = sim(**args)
    xf = np.asarray(out["xf"]).T
    states = np.vstack([args["x0"], xf])
    qs, vs, zs = states[:, :nq], states[:, nq:2 * nq], states[:, 2 * nq:]
    if nw:
        ws = np.vstack([x0[nq + nz:], np.asarray(out["zf"]).T])
    else:
        ws = np.zeros((len(t_grid), 0))
    return {"t": t_grid, "x": np.hstack([qs, zs, ws]), "v": vs}
