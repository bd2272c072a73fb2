"""Optimal control with the flexible tire: Gauss-Newton SQP over the compiled implicit step.

The transcribed problem (``problem.SuspensionOcp``) hands IPOPT every node state and exact
Hessians; for a vehicle on an ftcas tire (hundreds of belt and tread states, steps of 0.5 ms)
that is measured at about a minute per IPOPT iteration for ten steps. This solver keeps the same
discrete dynamics, every step of the model's own Newmark scheme, but eliminates the states
(single shooting with condensing):

1. simulate the smooth model in the generated C with the current commands U;
2. linearise every step with the C's exact sparse Jacobians: with the Newmark relations the step
   is K dx1 = -(J_v Q_v + (J_a + M) P_a + C P_z + R_u du), K the C's own Newton matrix, so the
   sensitivities of all states to all commands follow by one sparse solve per step;
3. take the Gauss-Newton step of the least-squares cost (``problem.stage_cost``) subject to the
   linearised travel, force and force-rate limits (a dense QP in the commands, qpOASES), with a
   backtracking line search on the simulated cost.

Commands are piecewise constant over ``control_every`` steps. Derivatives are exact (the step's
own Jacobians), the Hessian is the Gauss-Newton one (exact for the quadratic cost's outputs).
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ModelError
from .problem import (SCALES, Limits, OcpResult, Weights, constraint_violation, cost_names, diagnose,
                      trajectory_cost)
from .replay import node_state
from .transcription import ImplicitStep


class ShootingOcp:
    """Optimal actuator commands for a smooth VehicleModel ``model`` from a compiled start instance."""

    def __init__(self, model, h: float, steps: int, control_every: int = 10, weights: Weights | None = None,
                 limits: Limits | None = None):
        if steps % control_every:
            raise ModelError(f"OCP horizon: steps = {steps} must be a multiple of control_every = {control_every}")
        f = model.flat
        if f.nmode:
            raise ModelError(f"{f.name}: the OCP needs the smooth model (build it with smooth=True)")
        sc = f.scheme
        if sc.alpha_m or sc.alpha_f:
            raise ModelError(f"{f.name}: the shooting OCP linearises Newmark steps; scheme {sc.name} is not one")
        self.model, self.h, self.N, self.every = model, float(h), int(steps), int(control_every)
        self.weights, self.limits = weights or Weights(), limits or Limits()
        self.names = cost_names(model, self.weights)
        self.step = ImplicitStep(f, h)
        self.nc = len(model.control_inputs)
        self.n_free = self.nc * (self.N // self.every)
        self.control_index = [f.input_names.index(n) for n in model.control_inputs]
        self._output_jacobian = self._make_output_jacobian()
        mass = sp.csr_matrix(f.mass_matrix())
        nq, nz, nx = f.nq, f.nz, f.nx
        self.mass_q = mass[:nq, :nq]
        self.cap_z = mass[nq:nq + nz, nq:nq + nz]
        # constant pieces of every step's linearisation, built once (the loop runs for every step)
        self.mass_q_rows = sp.vstack([self.mass_q, sp.csr_matrix((nx - nq, nq))], format="csr")
        self.zero_tail = sp.csr_matrix((nx, nx - nq))
        sc = f.scheme
        self.newton_mass = sp.block_diag([self.mass_q / (sc.beta * h * h), self.cap_z / (sc.gamma * h),
                                          sp.csr_matrix((f.nw, f.nw))], format="csr")

    # -- pieces ---------------------------------------------------------------------------
    def expand(self, U: np.ndarray) -> np.ndarray:
        """Per-step commands (N x nc) from per-interval ones (N/every x nc)."""
        return np.repeat(np.asarray(U, float).reshape(-1, self.nc), self.every, axis=0)

    def _make_output_jacobian(self) -> ca.Function:
        f, lay = self.model.flat, self.step.layout
        s, u, t = ca.SX.sym("s", lay.size), ca.SX.sym("u", f.nu), ca.SX.sym("t")
        x, v, acc = lay.split(s)
        y_all = f.output_function(x, v, acc[:f.nq], u, ca.DM(0, 1), self.step.params, t)
        rows = []
        for name in self.names:
            i = f.global_output_names.index(name)
            idx = f.gout_idx[f.gout_ptr[i]:f.gout_ptr[i + 1]].tolist()
            rows.append(ca.sum1(y_all[idx]))
        y = ca.vertcat(*rows)
        uc = u[self.control_index]
        return ca.Function("output_jacobian", [s, u, t], [y, ca.jacobian(y, s), ca.jacobian(y, uc)])

    def simulate(self, start, U: np.ndarray):
        """Run the compiled smooth model from a copy of ``start`` (instance state) with commands U."""
        inst, t0 = start()
        commands = self.expand(U)
        t = t0 + self.h * np.arange(1, self.N + 1)
        rows = self.model.input_rows(t, commands)
        states = [node_state(inst)]
        for k in range(self.N):
            inst.step(self.h, rows[k])
            states.append(node_state(inst))
        return np.array(states), rows, t

    def _evaluate_outputs(self, S, rows, t):
        fn = self._output_jacobian.map(self.N)
        y, jy_s, jy_u = fn(S[1:].T, rows.T, t.reshape(1, -1))
        return np.asarray(y), np.asarray(jy_s), np.asarray(jy_u)

    def sensitivities(self, inst, S: np.ndarray, rows: np.ndarray, t: np.ndarray) -> np.ndarray:
        """d s_n / d U for n = 0..N: (N+1) x ns x n_free, by the linearised Newmark steps."""
        f, h = self.model.flat, self.h
        sc = f.scheme
        beta, gamma = sc.beta, sc.gamma
        nx, nq, nz = f.nx, f.nq, f.nz
        ns = self.step.layout.size
        pattern = (f.jac_rowptr, f.jac_colind)

        def csr(values):
            return sp.csr_matrix((values, pattern[1], pattern[0]), shape=(nx, nx))
        D = np.zeros((self.N + 1, ns, self.n_free))
        for n in range(self.N):
            s1, u1 = S[n + 1], rows[n]
            x1, v1, acc1 = s1[:nx], s1[nx:nx + nq], s1[nx + nq:]
            r1, jx = inst.evaluate(x1, v1, acc1[:nq], u1, None, t[n], c=(1, 0, 0, 1, 1), h=h)
            _, jv = inst.evaluate(x1, v1, acc1[:nq], u1, None, t[n], c=(0, 1, 0, 0, 0), h=h)
            _, ja = inst.evaluate(x1, v1, acc1[:nq], u1, None, t[n], c=(0, 0, 1, 0, 0), h=h)
            Jx, Jv, Ja = csr(jx), csr(jv)[:, :nq], csr(ja)[:, :nq]
            # the C's own Newton matrix: d r / d x1 with v1, a1 (and z1') following x1 by Newmark
            K = Jx + sp.hstack([Jv * (gamma / (beta * h)) + Ja / (beta * h * h), self.zero_tail]) + self.newton_mass
            d0 = D[n]
            dq0, dz0 = d0[:nq], d0[nq:nq + nz]
            dv0 = d0[nx:nx + nq]
            da0, dzd0 = d0[nx + nq:nx + 2 * nq], d0[nx + 2 * nq:]
            P = dq0 + h * dv0 + h * h * (0.5 - beta) * da0
            Qv = dv0 + h * (1 - gamma) * da0 - (gamma / (beta * h)) * P
            Pa = -P / (beta * h * h)
            Pz = -(dz0 + h * (1 - gamma) * dzd0) / (gamma * h)
            rhs = Jv @ Qv + (Ja + self.mass_q_rows) @ Pa
            if nz:
                rhs[nq:nq + nz] += self.cap_z @ Pz
            # the commands enter the residual linearly (actuator lag): d r / d u by one difference
            k = n // self.every
            for j, i in enumerate(self.control_index):
                bumped = u1.copy()
                bumped[i] += 1.0
                r_bumped, _ = inst.evaluate(x1, v1, acc1[:nq], bumped, None, t[n], jacobian=False, h=h)
                rhs[:, k * self.nc + j] += (r_bumped - r1)
            dx1 = spla.splu(K.tocsc()).solve(-rhs)
            dq1, dz1 = dx1[:nq], dx1[nq:nq + nz]
            D[n + 1, :nx] = dx1
            D[n + 1, nx:nx + nq] = Qv + (gamma / (beta * h)) * dq1
            D[n + 1, nx + nq:nx + 2 * nq] = dq1 / (beta * h * h) + Pa
            if nz:
                D[n + 1, nx + 2 * nq:] = dz1 / (gamma * h) + Pz
        return D

    # -- the iteration ----------------------------------------------------------------------
    def solve(self, start, U0: np.ndarray | None = None, reference: dict | None = None, max_iter: int = 12,
              tol: float = 1e-4, progress=None) -> OcpResult:
        """``start() -> (instance, t0)`` gives a fresh compiled instance of the smooth model in its start
        state (called once per simulation). Returns the optimal per-step commands and predicted cost."""
        U = np.zeros(self.n_free) if U0 is None else np.asarray(U0, float).ravel()
        lim, w = self.limits, self.weights
        began = time.perf_counter()
        S, rows, t = self.simulate(start, U)
        inst, _ = start()
        if reference is None:
            y0 = np.asarray(self._output_jacobian(S[0], inst.inputs, t[0] - self.h)[0]).ravel()
            reference = {f"{c}tire_load": y0[self.names.index(f"{c}tire_load")] for c in self.model.corners}
        self.reference = reference

        def cost_of(y):
            return trajectory_cost(self.model, dict(zip(self.names, y)), self.h, w, reference)
        y, jy_s, jy_u = self._evaluate_outputs(S, rows, t)
        cost = cost_of(y)
        status, history = "Maximum_Iterations_Exceeded", [cost]
        for it in range(1, max_iter + 1):
            D = self.sensitivities(inst, S, rows, t)
            dU = self._gauss_newton_step(y, jy_s, jy_u, D, U, reference)
            if dU is None:                      # the linearised limits cannot hold
                status = "Infeasible_Problem_Detected"
                break
            accepted = False
            for alpha in (1.0, 0.5, 0.25, 0.125, 0.0625):
                trial = U + alpha * dU
                S_t, rows_t, _ = self.simulate(start, trial)
                y_t, jy_s_t, jy_u_t = self._evaluate_outputs(S_t, rows_t, t)
                c_t = cost_of(y_t)
                worst = constraint_violation(self.model, dict(zip(self.names, y_t)), lim)
                if c_t < cost and max(worst.values()) <= 1e-6 * max(lim.force, 1.0):
                    accepted = True
                    break
            if progress:
                progress(it, c_t if accepted else cost, alpha if accepted else 0.0)
            if not accepted:
                status = "Solved_To_Acceptable_Level" if it > 1 else "Search_Direction_Becomes_Too_Small"
                break
            change = (cost - c_t) / max(cost, 1e-12)
            U, S, rows, y, jy_s, jy_u, cost = trial, S_t, rows_t, y_t, jy_s_t, jy_u_t, c_t
            history.append(cost)
            if change < tol:
                status = "Solve_Succeeded"
                break
        outputs = dict(zip(self.names, y))
        result = OcpResult(status=status, success=status in ("Solve_Succeeded", "Solved_To_Acceptable_Level"),
                         cost=cost, controls=self.expand(U), t=np.concatenate([[t[0] - self.h], t]),
                         outputs=outputs, iterations=len(history) - 1, solve_s=time.perf_counter() - began,
                         states=S)
        if not result.success:
            result.diagnosis = diagnose(status, self.model, outputs, lim)
        return result

    def _gauss_newton_step(self, y, jy_s, jy_u, D, U, reference):
        """The QP: min |R + J dU|^2 subject to the linearised limits, in the commands."""
        K, N, ns = len(self.names), self.N, self.step.layout.size
        lim = self.limits
        # output sensitivities per node: dy_n/dU = dy/ds D_n + dy/du (own interval's command)
        G = np.zeros((N, K, self.n_free))
        for n in range(N):
            G[n] = jy_s[:, n * ns:(n + 1) * ns] @ D[n + 1]
            k = n // self.every
            G[n][:, k * self.nc:(k + 1) * self.nc] += jy_u[:, n * self.nc:(n + 1) * self.nc]
        weight, offset = self._residual_weights(reference)
        R = (y - offset[:, None]) * weight[:, None]                # K x N
        J = G * weight[None, :, None]                              # N x K x n_free
        R, J = R.T.reshape(-1), J.reshape(N * K, self.n_free)
        keep = weight > 0
        mask = np.tile(keep, N)
        R, J = R[mask], J[mask]
        H = J.T @ J / N + 1e-12 * np.eye(self.n_free)
        g = J.T @ R / N
        opti = ca.Opti("conic")
        dU = opti.variable(self.n_free)
        opti.minimize(0.5 * ca.dot(dU, ca.mtimes(ca.DM(H), dU)) + ca.dot(ca.DM(g), dU))
        for c in self.model.corners:
            for name, bound in ((f"{c}suspension_travel", lim.travel), (f"{c}actuator_force", lim.force),
                                (f"{c}actuator_rate", lim.force_rate)):
                i = self.names.index(name)
                A = ca.DM(G[:, i, :])
                opti.subject_to(opti.bounded(-bound, ca.DM(y[i]) + ca.mtimes(A, dU), bound))
        opti.subject_to(opti.bounded(-lim.force, ca.DM(U) + dU, lim.force))
        opti.solver("daqp", {"error_on_fail": False})
        try:
            sol = opti.solve()
        except RuntimeError:            # Opti raises when the QP solver reports failure (infeasible)
            return None
        return np.asarray(sol.value(dU)).ravel()

    def _residual_weights(self, reference):
        """sqrt(weight)/scale and offset of each cost output (the Gauss-Newton residual rows)."""
        w = self.weights
        weight, offset = np.zeros(len(self.names)), np.zeros(len(self.names))
        for i, name in enumerate(self.names):
            if name.startswith("body_acceleration") or name.endswith("pitch_acceleration"):
                weight[i] = np.sqrt(w.comfort) / SCALES["comfort"]
            elif name.endswith("tire_load"):
                weight[i], offset[i] = np.sqrt(w.road_holding) / SCALES["road_holding"], reference[name]
            elif name.endswith("suspension_travel"):
                weight[i] = np.sqrt(w.travel) / SCALES["travel"]
            elif name.endswith("actuator_force"):
                weight[i] = np.sqrt(w.effort) / SCALES["effort"]
        return weight, offset
