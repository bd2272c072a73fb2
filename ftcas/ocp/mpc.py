"""Receding-horizon MPC of an active suspension, with its solver generated as C.

Prediction model: the linear quarter car on a point-contact tire (``ftcas.vehicle``), in the same
Newmark transcription as every OCP here (``ImplicitStep``), over ``horizon`` steps of ``h`` with
the road heights under the wheel as preview. At each call the controller gets the measured body
and wheel heights and velocities and the actuator force, fixes the accelerations by the model's
own residual, and returns the first command of the optimal sequence. The NLP is solved by
``sqpmethod`` with the ``qrqp`` active-set QP solver; ``generate()`` writes it as C (CasADi's code
generator), builds a shared library with gcc and loads it back, so the same solver runs without
CasADi's interpreter (on a target: the generated C alone).
"""
from __future__ import annotations

import os
import time
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import ModelError
from .problem import Limits, Weights, cost_names, stage_cost
from .transcription import ImplicitStep

STATE_SIGNALS = ("body_z", "body_velocity", "wheel_z", "wheel_velocity", "actuator_force")


class MpcController:
    """MPC on ``model`` (a point-contact VehicleModel: quarter car) with ``horizon`` steps of ``h``."""

    def __init__(self, model, h: float = 0.01, horizon: int = 30, weights: Weights | None = None,
                 limits: Limits | None = None, reference_load: float | None = None):
        if not model.point_contact or model.kind != "quarter_car":
            raise ModelError("the MPC's prediction model is a point-contact quarter car")
        if horizon < 2:
            raise ModelError(f"MPC horizon = {horizon}: needs at least 2 steps")
        self.model, self.h, self.N = model, float(h), int(horizon)
        self.weights, self.limits = weights or Weights(), limits or Limits()
        self.step = ImplicitStep(model.flat, h)
        f = model.flat
        self.names = cost_names(model, self.weights)
        self.outputs = self.step.outputs(self.names)
        d = model.flat.system.arrays
        data_load = None
        if reference_load is None:
            body, wheel = d["body"].params, d["wheel"].params
            data_load = (body["mass"][0] + wheel["mass"][0]) * body["gravity"][0]
        self.reference = {"tire_load": reference_load if reference_load is not None else data_load}
        self.index = {"body_z": model.var("body", "z"), "wheel_z": model.var("wheel", "z"),
                      "actuator_force": model.var("suspension", "actuator_force")}
        self.input = {n: f.input_names.index(n) for n in ("actuator_command", "road_height", "road_height_rate")}
        self._build()
        self.compiled = None

    # -- the NLP ---------------------------------------------------------------------------
    def _build(self) -> None:
        f, lay, N = self.model.flat, self.step.layout, self.N
        ns, nx, nq = lay.size, f.nx, f.nq
        # scaled unknowns and rows: qrqp factorises the KKT matrix as it comes, and metres, newtons and
        # 1/h^2-weighted rows side by side make it look singular to it
        self.state_scale = self._state_scale()
        S_scaled = ca.MX.sym("S", ns, N + 1)
        U_scaled = ca.MX.sym("U", 1, N)
        S = ca.diag(ca.DM(self.state_scale)) @ S_scaled
        U = U_scaled * 1000.0
        measured = ca.MX.sym("measured", nx + nq)
        u_prev = ca.MX.sym("u_prev")
        road = ca.MX.sym("road", 2, N + 1)                 # height and its rate at each node
        base = ca.DM(self.model.default_inputs())
        rows = []
        for n in range(N + 1):
            u = ca.MX(base)
            u[self.input["road_height"]] = road[0, n]
            u[self.input["road_height_rate"]] = road[1, n]
            u[self.input["actuator_command"]] = u_prev if n == 0 else U[0, n - 1]
            rows.append(u)
        u_all = ca.horzcat(*rows)
        t = ca.DM.zeros(1, N + 1)
        row_scale = ca.DM(1.0 / self._row_scale())
        g = [(S[:nx + nq, 0] - measured) / ca.DM(self.state_scale[:nx + nq]),
             self.step.consistency(S[:, 0], u_all[:, 0], 0.0) * row_scale[ns - nx:]]
        steps = self.step.constraint.map(N)(S[:, :-1], S[:, 1:], u_all[:, :-1], u_all[:, 1:], t[:, :-1])
        g.append(ca.vec(ca.diag(row_scale) @ steps))
        Y = self.outputs.map(N)(S[:, 1:], u_all[:, 1:], t[:, 1:])
        y = {name: Y[i, :] for i, name in enumerate(self.names)}
        lim = self.limits
        bounded = [("suspension_travel", lim.travel), ("actuator_force", lim.force), ("actuator_rate", lim.force_rate)]
        n_eq = sum(gi.numel() for gi in g)
        for name, bound in bounded:
            g.append(ca.vec(y[name]) / bound)
        # the force rate right after each command switch, (u_n - F_n) / tau: the plant steps much finer
        # than the controller, and its actuator sees the jump at once
        tau = float(self.model.flat.system.arrays["suspension"].params["actuator_time_constant"][0])
        force = S[self.index["actuator_force"], :N]
        g.append(ca.vec((U - force) / (tau * lim.force_rate)))
        bounded.append(("actuator_rate_at_switch", lim.force_rate))
        cost = ca.sum2(stage_cost(self.model, y, self.weights, self.reference)) / N
        self.n_eq, self.n_w = n_eq, ns * (N + 1) + N
        self.lbg = np.concatenate([np.zeros(n_eq)] + [np.full(N, -1.0) for _ in bounded])
        self.ubg = np.concatenate([np.zeros(n_eq)] + [np.full(N, 1.0) for _ in bounded])
        self.lbx = np.concatenate([np.full(ns * (N + 1), -np.inf), np.full(N, -lim.force / 1000.0)])
        self.ubx = np.concatenate([np.full(ns * (N + 1), np.inf), np.full(N, lim.force / 1000.0)])
        nlp = {"x": ca.vertcat(ca.vec(S_scaled), ca.vec(U_scaled)), "p": ca.vertcat(measured, u_prev, ca.vec(road)),
               "f": cost, "g": ca.vertcat(*g)}
        self.nlp = nlp
        opts = {"qpsol": "qrqp", "qpsol_options": {"print_iter": False, "print_header": False,
                                                   "error_on_fail": False},
                "print_time": False, "print_header": False, "print_iteration": False, "print_status": False,
                "max_iter": 20, "tol_pr": 1e-9, "tol_du": 1e-9, "error_on_fail": False}
        self.solver = ca.nlpsol("ftcas_mpc", "sqpmethod", nlp, opts)
        self.ns = ns

    def _state_scale(self) -> np.ndarray:
        """Typical magnitudes of x, v, acc: cm, dm/s and m/s^2 for the dofs, kN and kN/ms for the actuator."""
        f = self.model.flat
        kinds, names = np.array(f.var_kinds[:f.nx]), f.var_names[:f.nx]
        x = np.where(kinds == "state", 10.0 * np.asarray(f.nominal[:f.nx]), 0.01)    # dofs; filter states
        x[[i for i, n in enumerate(names) if n.endswith("actuator_force")]] = 1000.0
        v = np.full(f.nq, 0.1)
        acc = np.concatenate([np.full(f.nq, 1.0), x[f.nq:f.nq + f.nz] * 100.0])
        return np.concatenate([x, v, acc])

    def _row_scale(self) -> np.ndarray:
        """Typical magnitudes of the step rows: accelerations, force-rate, forces (see ImplicitStep)."""
        f = self.model.flat
        rates = self._state_scale()[f.nx + f.nq + f.nq:]          # z' scales
        return np.concatenate([np.full(f.nq, 1.0), np.full(f.nq, 1.0), rates,
                               np.full(f.nq, 1000.0), np.where(rates >= 1e5, 1000.0, rates), np.ones(f.nw)])

    def parameters(self, measured: dict, u_prev: float, road: np.ndarray) -> np.ndarray:
        """Parameter vector from measured signals (:data:`STATE_SIGNALS`), the last command and the
        road preview (2 x (N+1): height and rate under the wheel at the nodes)."""
        f = self.model.flat
        x, v = np.zeros(f.nx), np.zeros(f.nq)
        x[self.index["body_z"]] = measured["body_z"]
        x[self.index["wheel_z"]] = measured["wheel_z"]
        x[self.index["actuator_force"]] = measured["actuator_force"]
        v[self.index["body_z"]] = measured["body_velocity"]
        v[self.index["wheel_z"]] = measured["wheel_velocity"]
        road = np.asarray(road, float).reshape(2, self.N + 1)
        return np.concatenate([x, v, [u_prev], road.ravel(order="F")])

    def solve(self, p: np.ndarray, warm: np.ndarray | None = None, solver=None) -> dict:
        solver = solver or self.solver
        x0 = np.zeros(self.n_w) if warm is None else warm
        out = solver(x0=x0, p=p, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        w = np.asarray(out["x"]).ravel()
        controls = w[self.ns * (self.N + 1):] * 1000.0
        return {"w": w, "command": float(controls[0]), "cost": float(out["f"]), "controls": controls}

    def status(self) -> str:
        return self.solver.stats().get("return_status", "unknown")

    # -- C ------------------------------------------------------------------------------------
    def generate(self, directory: str | Path | None = None) -> ca.Function:
        """The solver as C (CasADi's code generator): compiled through the project's cached build
        (``FTCAS_OPT`` sets the -O level) and loaded; with ``directory``, also written there
        (ftcas_mpc.c / .h) for a target build."""
        from ..runtime.build import build_shared
        cg = ca.CodeGenerator("ftcas_mpc.c", {"with_header": True})
        cg.add(self.solver)
        if directory is not None:
            Path(directory).mkdir(parents=True, exist_ok=True)
            cg.generate(str(Path(directory)) + os.sep)
        built = build_shared({"ftcas_mpc.c": cg.dump()}, "ftcas_mpc")
        self.library = built.library
        self.compiled = ca.external("ftcas_mpc", str(built.library))
        return self.compiled


def time_solves(controller: MpcController, params: list[np.ndarray], solver=None) -> dict:
    """Wall time per solve over the given parameter vectors (warm-started as in closed loop)."""
    times, warm = [], None
    for p in params:
        start = time.perf_counter()
        sol = controller.solve(p, warm, solver)
        times.append(time.perf_counter() - start)
        warm = sol["w"]
    times = np.array(times) * 1e6
    return {"mean_us": float(times.mean()), "max_us": float(times.max()), "median_us": float(np.median(times)),
            "solves": len(times)}
