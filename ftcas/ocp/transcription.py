"""The model's own implicit step as optimisation constraints (implicit multiple shooting).

Every step of the generalized-alpha family that the generated C takes,

    q1 = q0 + h v0 + h^2 [(1/2 - beta) a0 + beta a1]
    v1 = v0 + h [(1 - gamma) a0 + gamma a1]
    z1 = z0 + h [(1 - gamma) z'0 + gamma z'1]
    M [a; z']_(1-am) + r(x_(1-af), v_(1-af), a_(1-am), u_(1-af), t_(1-af)) = 0,

becomes one block of equality constraints between the node states s_n = [x; v; acc] (x = [q; z; w],
acc = [a; z']) of consecutive nodes, so the optimiser sees exactly the discrete dynamics the C
simulates, with exact (sparse) derivatives of the symbolic residual. The same step is also offered
as a differentiable function s1 = F(s0, u1) (a CasADi rootfinder: its sensitivities come from the
implicit function theorem) for shooting and for gradient checks.

The model must be smooth and mode-free for a gradient-based optimiser: tire models with their
stick/slip tread are built with ``smooth=True`` for optimisation (``ftcas.tire.tread.SmoothTreadBlock``).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import ModelError
from ..modeling.flat import FlatModel


@dataclass
class NodeLayout:
    """Where x, v and acc sit in a node state vector."""
    nx: int
    nq: int
    nz: int

    @property
    def size(self) -> int:
        return self.nx + self.nq + self.nq + self.nz

    def split(self, s):
        nx, nq, nz = self.nx, self.nq, self.nz
        return s[:nx], s[nx:nx + nq], s[nx + nq:nx + nq + nq + nz]


class ImplicitStep:
    """The discrete dynamics of ``flat`` with step ``h`` as symbolic constraint and step functions."""

    def __init__(self, flat: FlatModel, h: float):
        if flat.nmode:
            raise ModelError(f"{flat.name}: {flat.nmode} modes (stick/slip, contact history): an optimiser needs a "
                             "smooth model; build the tire with smooth=True for optimisation")
        if not h > 0:
            raise ModelError(f"step size h = {h}: must be > 0")
        self.flat, self.h = flat, float(h)
        self.layout = NodeLayout(flat.nx, flat.nq, flat.nz)
        mass = flat.mass_matrix()
        self.mass = ca.DM(ca.sparsify(ca.DM(mass))) if mass.size else ca.DM(0, 0)
        self.params = ca.DM(flat.param_vector())

    def residual(self, x, v, acc, u, t):
        """M acc + r(x, v, a, u, t): zero on the model's trajectories (SX or MX)."""
        f = self.flat
        fn = f.residual_function_mx if isinstance(x, ca.MX) else f.residual_function
        r = fn(x, v, acc[:f.nq], u, ca.DM(0, 1), self.params, t)
        nqz = f.nq + f.nz
        if nqz:
            r = r + ca.vertcat(ca.mtimes(self.mass, acc), ca.DM.zeros(f.nw))
        return r

    @cached_property
    def constraint(self) -> ca.Function:
        """g(s0, s1, u0, u1, t0) = 0: Newmark updates and the residual at the step's alpha point."""
        f, lay, h = self.flat, self.layout, self.h
        sc = f.scheme
        am, af, beta, gamma = sc.alpha_m, sc.alpha_f, sc.beta, sc.gamma
        # MX, not SX: the element kernels stay calls of their own small functions, so derivatives
        # (IPOPT's exact Hessian) are taken per element kernel instead of over one inlined expression
        s0, s1 = ca.MX.sym("s0", lay.size), ca.MX.sym("s1", lay.size)
        u0, u1, t0 = ca.MX.sym("u0", f.nu), ca.MX.sym("u1", f.nu), ca.MX.sym("t0")
        x0, v0, c0 = lay.split(s0)
        x1, v1, c1 = lay.split(s1)
        nq, nz = f.nq, f.nz
        q_upd = x1[:nq] - x0[:nq] - h * v0 - h * h * ((0.5 - beta) * c0[:nq] + beta * c1[:nq])
        v_upd = v1 - v0 - h * ((1 - gamma) * c0[:nq] + gamma * c1[:nq])
        z_upd = x1[nq:nq + nz] - x0[nq:nq + nz] - h * ((1 - gamma) * c0[nq:] + gamma * c1[nq:])
        mix = lambda a, b, w: (1 - w) * b + w * a          # noqa: E731  (value at n+1-w)
        r = self.residual(mix(x0, x1, af), mix(v0, v1, af), mix(c0, c1, am), mix(u0, u1, af), t0 + (1 - af) * h)
        # scale the kinematic rows like the residual's: divided by h^2 and h they compare with accelerations
        g = ca.vertcat(q_upd / (h * h), v_upd / h, z_upd / h, r)
        return ca.Function("step_constraint", [s0, s1, u0, u1, t0], [g], ["s0", "s1", "u0", "u1", "t0"], ["g"])

    @cached_property
    def consistency(self) -> ca.Function:
        """c(s, u, t) = residual at one node: fixes acc (and w) from x, v."""
        lay = self.layout
        s, u, t = ca.SX.sym("s", lay.size), ca.SX.sym("u", self.flat.nu), ca.SX.sym("t")
        x, v, acc = lay.split(s)
        return ca.Function("node_residual", [s, u, t], [self.residual(x, v, acc, u, t)])

    @cached_property
    def step_function(self) -> ca.Function:
        """s1 = F(s0, u0, u1, t0): one implicit step solved by Newton, differentiable in all its inputs."""
        lay, f = self.layout, self.flat
        s1 = ca.MX.sym("s1", lay.size)
        s0, u0, u1, t0 = ca.MX.sym("s0", lay.size), ca.MX.sym("u0", f.nu), ca.MX.sym("u1", f.nu), ca.MX.sym("t0")
        g = self.constraint(s0, s1, u0, u1, t0)
        root = ca.Function("step_residual", [s1, ca.vertcat(s0, u0, u1, t0)], [g])
        solver = ca.rootfinder("implicit_step", "newton", root, {"abstol": 1e-10, "max_iter": 30,
                                                                   "error_on_fail": True})
        S0, U0, U1, T0 = ca.MX.sym("s0", lay.size), ca.MX.sym("u0", f.nu), ca.MX.sym("u1", f.nu), ca.MX.sym("t0")
        guess = S0            # the previous state: Newton's start, as the C predictor's neighbourhood
        return ca.Function("step", [S0, U0, U1, T0], [solver(guess, ca.vertcat(S0, U0, U1, T0))],
                           ["s0", "u0", "u1", "t0"], ["s1"])

    def node_state(self, x, v, acc) -> np.ndarray:
        return np.concatenate([np.asarray(x, float), np.asarray(v, float), np.asarray(acc, float)])

    @cached_property
    def global_outputs(self) -> ca.Function:
        """y(s, u, t): every global output of the model at a node (sums of element outputs)."""
        f, lay = self.flat, self.layout
        s, u, t = ca.MX.sym("s", lay.size), ca.MX.sym("u", f.nu), ca.MX.sym("t")
        x, v, acc = lay.split(s)
        y = f.output_function_mx(x, v, acc[:f.nq], u, ca.DM(0, 1), self.params, t)
        rows = []
        for i in range(len(f.global_output_names)):
            idx = f.gout_idx[f.gout_ptr[i]:f.gout_ptr[i + 1]].tolist()
            rows.append(ca.sum1(y[idx]) if idx else ca.MX(0))
        return ca.Function("global_outputs", [s, u, t], [ca.vertcat(*rows)])

    def outputs(self, names: list[str]) -> ca.Function:
        """y(s, u, t) for the named global outputs only (the rest of the model's outputs pruned)."""
        f, lay = self.flat, self.layout
        missing = [n for n in names if n not in f.global_output_names]
        if missing:
            raise ModelError(f"{f.name}: no global output(s) {missing}; it has {f.global_output_names}")
        s, u, t = ca.MX.sym("s", lay.size), ca.MX.sym("u", f.nu), ca.MX.sym("t")
        y = self.global_outputs(s, u, t)
        sel = [f.global_output_names.index(n) for n in names]
        return ca.Function("selected_outputs", [s, u, t], [y[sel]])
