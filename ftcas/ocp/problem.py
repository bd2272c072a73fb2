"""Optimal control of a suspension with the vehicle's own discrete dynamics (tire included).

The cost is a mean over the horizon T of weighted, normalised squares, per corner:

    J = 1/T sum_n h [ w_comfort (a_body / 1 m/s^2)^2 + w_road_holding ((F_tire - F_static) / 1 kN)^2
                      + w_travel (travel / 1 cm)^2 + w_effort (F_actuator / 1 kN)^2 ]

(a half car adds its pitch acceleration, in rad/s^2, to the comfort term), so each weight says what
one unit of that quantity's RMS costs. Constraints at every node: |travel| <= travel limit,
|F_actuator| <= force limit, |dF_actuator/dt| <= rate limit; the command is bounded by the force
limit. The optimal control is piecewise constant over the steps (the C's input of each step).
IPOPT solves the problem with exact Hessians of the transcribed dynamics.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np

from ..errors import FtcasError, ModelError
from .transcription import ImplicitStep

#: normalisation of each cost term: the value that costs its weight when held for the whole horizon
SCALES = {"comfort": 1.0, "road_holding": 1000.0, "travel": 0.01, "effort": 1000.0}


class OcpError(FtcasError):
    """An optimal-control problem that cannot be set up or solved, with the solver's diagnosis."""


@dataclass(frozen=True)
class Weights:
    comfort: float = 1.0
    road_holding: float = 0.5
    travel: float = 0.0
    effort: float = 0.01
    iso2631: bool = False        # comfort on the Wk-weighted body acceleration (the model needs the filter)

    def __post_init__(self):
        for key, value in asdict(self).items():
            if key == "iso2631":
                continue
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ModelError(f"cost weight {key} = {value!r}: must be a finite number >= 0")


@dataclass(frozen=True)
class Limits:
    travel: float = 0.08          # m, either way from the design position
    force: float = 2500.0         # N, actuator force and command
    force_rate: float = 2.0e5     # N/s

    def __post_init__(self):
        for key, value in asdict(self).items():
            if not (isinstance(value, (int, float)) and value > 0):
                raise ModelError(f"limit {key} = {value!r}: must be a number > 0")


@dataclass
class OcpResult:
    status: str                  # IPOPT's return status
    success: bool
    cost: float                  # optimal (predicted) cost
    controls: np.ndarray         # N x n_controls: the command of each step
    t: np.ndarray                # node times (N + 1)
    outputs: dict                # name -> N values at nodes 1..N (prediction)
    iterations: int
    solve_s: float
    diagnosis: str = ""
    states: np.ndarray = field(default=None, repr=False)


def comfort_output(model, weights: "Weights | None" = None) -> str:
    """The body acceleration the comfort term uses: Wk-weighted (ISO 2631-1) where asked for."""
    if weights is not None and weights.iso2631:
        if "body_acceleration_weighted" not in model.flat.global_output_names:
            raise ModelError(f"{model.flat.name}: ISO 2631 comfort weighting needs the set-up built with "
                             "comfort_filter=True")
        return "body_acceleration_weighted"
    return "body_acceleration"


def cost_names(model, weights: "Weights | None" = None) -> list[str]:
    names = [comfort_output(model, weights)] + (["body_pitch_acceleration"] if model.kind == "half_car" else [])
    for c in model.corners:
        names += [f"{c}tire_load", f"{c}suspension_travel", f"{c}actuator_force", f"{c}actuator_rate"]
    return names


def stage_cost(model, y: dict, weights: Weights, reference: dict):
    """Integrand at one node from its outputs ``y`` (numbers or symbols)."""
    comfort = "body_acceleration_weighted" if weights.iso2631 else "body_acceleration"
    cost = weights.comfort * (y[comfort] / SCALES["comfort"]) ** 2
    if model.kind == "half_car":
        cost = cost + weights.comfort * (y["body_pitch_acceleration"] / SCALES["comfort"]) ** 2
    for c in model.corners:
        load = (y[f"{c}tire_load"] - reference[f"{c}tire_load"]) / SCALES["road_holding"]
        cost = cost + weights.road_holding * load ** 2 + weights.travel * (y[f"{c}suspension_travel"] /
                                                                           SCALES["travel"]) ** 2
        cost = cost + weights.effort * (y[f"{c}actuator_force"] / SCALES["effort"]) ** 2
    return cost


def trajectory_cost(model, outputs: dict, h: float, weights: Weights, reference: dict) -> float:
    """The cost of a simulated run: ``outputs`` name -> values at nodes 1..N."""
    y = {k: np.asarray(v, float) for k, v in outputs.items()}
    return float(np.mean(stage_cost(model, y, weights, reference)))       # h sum / (N h): the mean


def constraint_violation(model, outputs: dict, limits: Limits) -> dict:
    """Largest excess over each limit (<= 0: the limit holds)."""
    worst = {}
    for c in model.corners:
        for key, name, lim in (("travel", f"{c}suspension_travel", limits.travel),
                               ("force", f"{c}actuator_force", limits.force),
                               ("force_rate", f"{c}actuator_rate", limits.force_rate)):
            excess = float(np.max(np.abs(outputs[name])) - lim)
            worst[key] = max(worst.get(key, -np.inf), excess)
    return worst


class SuspensionOcp:
    """Optimal actuator commands for ``model`` (a VehicleModel, smooth if it has a tire) over
    ``steps`` steps of ``h`` from a given node state."""

    def __init__(self, model, h: float, steps: int, weights: Weights | None = None, limits: Limits | None = None):
        if steps < 1:
            raise ModelError(f"OCP horizon: steps = {steps} must be >= 1")
        self.model, self.h, self.N = model, float(h), int(steps)
        self.weights, self.limits = weights or Weights(), limits or Limits()
        self.step = ImplicitStep(model.flat, h)
        self.names = cost_names(model, self.weights)
        self.output_fn = self.step.outputs(self.names)
        f = model.flat
        self.control_index = [f.input_names.index(n) for n in model.control_inputs]

    def node_outputs(self, s: np.ndarray, u: np.ndarray, t: float) -> dict:
        y = np.asarray(self.output_fn(s, u, t)).ravel()
        return dict(zip(self.names, y))

    def reference(self, s0: np.ndarray, u0: np.ndarray, t0: float) -> dict:
        """Static tire loads: their values in the start state (steady running before the obstacle)."""
        y = self.node_outputs(s0, u0, t0)
        return {f"{c}tire_load": y[f"{c}tire_load"] for c in self.model.corners}

    def solve(self, s0: np.ndarray, u0: np.ndarray, t0: float, guess: np.ndarray | None = None,
              guess_controls: np.ndarray | None = None, reference: dict | None = None, max_iter: int = 300,
              verbose: bool = False, fixed_controls: np.ndarray | None = None) -> OcpResult:
        """From node state ``s0`` with inputs ``u0`` at time ``t0``. ``guess``: (N+1) x ns states
        (e.g. a simulated passive run); ``fixed_controls`` turns the problem into a simulation."""
        N, h, lay = self.N, self.h, self.step.layout
        ns, nc = lay.size, len(self.control_index)
        t = t0 + h * np.arange(N + 1)
        base = self.model.input_rows(t[1:]).T                       # nu x N, controls zero
        opti = ca.Opti()
        S = opti.variable(ns, N + 1)
        U = opti.variable(nc, N) if fixed_controls is None else ca.DM(np.asarray(fixed_controls, float).T)
        select = np.zeros((self.model.flat.nu, nc))
        for j, i in enumerate(self.control_index):
            select[i, j] = 1.0
            base[i, :] = 0.0
        u_all = ca.horzcat(ca.DM(u0), ca.DM(base) + ca.DM(select) @ U)
        opti.subject_to(S[:, 0] == ca.DM(s0))
        g = self.step.constraint.map(N, "thread", 2)(S[:, :-1], S[:, 1:], u_all[:, :-1], u_all[:, 1:],
                                                     ca.DM(t[:-1]).T)
        opti.subject_to(ca.vec(g) == 0)
        Y = self.output_fn.map(N, "thread", 2)(S[:, 1:], u_all[:, 1:], ca.DM(t[1:]).T)
        y = {name: Y[i, :] for i, name in enumerate(self.names)}
        reference = reference or self.reference(s0, u0, t0)
        cost = ca.sum2(stage_cost(self.model, y, self.weights, reference)) / N
        opti.minimize(cost)
        lim = self.limits
        if fixed_controls is None:
            for c in self.model.corners:
                opti.subject_to(opti.bounded(-lim.travel, y[f"{c}suspension_travel"], lim.travel))
                opti.subject_to(opti.bounded(-lim.force, y[f"{c}actuator_force"], lim.force))
                opti.subject_to(opti.bounded(-lim.force_rate, y[f"{c}actuator_rate"], lim.force_rate))
            opti.subject_to(opti.bounded(-lim.force, ca.vec(U), lim.force))
            if guess_controls is not None:
                opti.set_initial(U, np.asarray(guess_controls, float).T)
        if guess is not None:
            opti.set_initial(S, np.asarray(guess, float).T)
        else:
            opti.set_initial(S, np.tile(np.asarray(s0, float).reshape(-1, 1), (1, N + 1)))
        opti.solver("ipopt", {"print_time": False},
                    {"print_level": 5 if verbose else 0, "max_iter": max_iter, "tol": 1e-8,
                     "acceptable_tol": 1e-6, "sb": "yes", "mu_strategy": "adaptive"})
        start = time.perf_counter()
        try:
            sol = opti.solve()
            stats, success = sol.stats(), True
            value = sol.value
        except RuntimeError as exc:
            stats, success = opti.stats(), False
            value = opti.debug.value
            if "return_status" not in stats:
                raise OcpError(f"IPOPT could not start: {exc}") from None
        elapsed = time.perf_counter() - start
        status = stats.get("return_status", "unknown")
        controls = np.atleast_2d(np.asarray(value(U) if fixed_controls is None else U)).reshape(nc, N).T
        outs = {name: np.asarray(value(y[name])).ravel() for name in self.names}
        result = OcpResult(status=status, success=success and status in ("Solve_Succeeded", "Solved_To_Acceptable_Level"),
                           cost=float(value(cost)), controls=controls, t=t, outputs=outs,
                           iterations=int(stats.get("iter_count", -1)), solve_s=elapsed,
                           states=np.asarray(value(S)).T)
        if not result.success:
            result.diagnosis = diagnose(status, self.model, outs, self.limits)
        return result


def diagnose(status: str, model, outputs: dict, limits: Limits) -> str:
    """A readable reason for a failed solve."""
    if status == "Infeasible_Problem_Detected":
        worst = constraint_violation(model, outputs, limits)
        bad = ", ".join(f"{k} by {v:.3g}" for k, v in worst.items() if v > 0) or "the dynamics"
        return (f"the constraints cannot all hold ({status}); at the last iterate the limits are exceeded: "
                f"{bad}. Relax the travel, force or force-rate limits, or slow down")
    if status == "Maximum_Iterations_Exceeded":
        return f"the solver stopped at its iteration limit ({status}): raise max_iter or shorten the horizon"
    return f"the solver returned {status}"
