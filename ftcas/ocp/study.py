"""The quarter-car controller study: passive, tuned passive, skyhook, groundhook, the OCP bound
(replayed in the full tire simulation) and a receding-horizon MPC in closed loop with the tire.

Everything is costed the same way (``problem.stage_cost``) on the full, non-smooth ftcas tire
model over the same window, which opens after a run-in over a flat stretch.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

from ..errors import ModelError
from ..road import Bump, road_from_spec
from ..vehicle.setups import QuarterCarData, quarter_car, study_tire
from .mpc import MpcController, time_solves
from .problem import Limits, Weights, constraint_violation, trajectory_cost
from .replay import run_controls
from .shooting import ShootingOcp


@dataclass
class StudyOptions:
    tire: str
    road: str | None = None          # road spec; None: a 20 mm x 1 m bump 0.5 m ahead of the window
    speed: float = 40 / 3.6
    horizon: float = 0.3             # s, the optimisation and cost window
    h: float = 5e-4                  # s, the tire's step
    control_every: int = 10          # steps per OCP command
    run_in: float = 0.2              # s, flat rolling before the window
    segments: int = 24
    blocks: int = 10
    weights: Weights = field(default_factory=Weights)
    limits: Limits = field(default_factory=Limits)
    data: QuarterCarData = field(default_factory=QuarterCarData)
    mpc: bool = True
    mpc_step: float = 0.01
    mpc_horizon: int = 30

    def road_model(self):
        if self.road is None:
            return Bump(x0=self.speed * self.run_in + 0.5, height_m=0.02, length=1.0)
        return road_from_spec(self.road)

    def steps(self) -> int:
        n = int(round(self.horizon / self.h))
        return n - n % self.control_every


class Study:
    def __init__(self, opts: StudyOptions, progress=None):
        if not opts.speed > 0:
            raise ModelError(f"speed = {opts.speed}: must be > 0")
        if not 0 < opts.h <= 2e-3:
            raise ModelError(f"step h = {opts.h}: the tire needs 0 < h <= 2 ms")
        self.opts, self.progress = opts, progress or (lambda *a: None)
        self.params = study_tire(opts.tire, opts.segments, opts.blocks)
        self.road = opts.road_model()
        wk = opts.weights.iso2631
        self.full = quarter_car(self.params, opts.data, self.road, opts.speed, comfort_filter=wk)
        self.smooth = quarter_car(self.params, opts.data, self.road, opts.speed, smooth=True, comfort_filter=wk)
        self.N = opts.steps()

    def _start(self, model):
        inst = model.start(self.opts.h, self.opts.run_in)
        return inst

    def smooth_start(self):
        """``fresh() -> (instance, t0)``: new instances of the smooth model in its run-in state (one run-in)."""
        start = self._start(self.smooth)
        _, x, v, _, modes, u = start._state()
        t_start = start.time

        def fresh():
            inst = self.smooth.compiled.instance()
            inst.reset(t=t_start, x=x, v=v, modes=modes, u=u)
            inst.initialize()
            return inst, t_start
        return fresh

    def cost(self, outputs) -> float:
        return trajectory_cost(self.full, outputs, self.opts.h, self.opts.weights, self.reference)

    def run(self) -> dict:
        """The whole study: the optimum and its replay, the tuned baselines and the MPC."""
        t0 = time.perf_counter()
        out, series = self.optimal()
        if out["solver_status"].startswith("Solve"):
            out["controllers"] = self.baselines(series)
            if self.opts.mpc:
                self.progress("MPC in closed loop (generated C solver)")
                out["controllers"]["mpc"], series["mpc"] = self.mpc_loop()
        out["wall_s"] = time.perf_counter() - t0
        self.series = series
        return out

    def optimal(self) -> tuple[dict, dict]:
        """The OCP on the smooth model, its replay and the passive run in the full model."""
        o, out, series = self.opts, {}, {}
        self.progress("run-in of the smooth model")
        fresh = self.smooth_start()
        ocp = ShootingOcp(self.smooth, o.h, self.N, o.control_every, o.weights, o.limits)
        self.progress("optimal control (Gauss-Newton over the tire's implicit step)")
        result = ocp.solve(fresh, progress=lambda it, c, a: self.progress(f"  iteration {it}: cost {c:.4f}"))
        self.reference = ocp.reference
        passive_smooth = run_controls(self.smooth, fresh()[0], o.h, self.N)
        out["solver_status"] = result.status
        out["diagnosis"] = result.diagnosis
        out["optimal_cost"] = result.cost
        out["optimal_iterations"] = result.iterations
        out["optimal_solve_s"] = result.solve_s
        out["passive_cost_smooth_model"] = trajectory_cost(self.smooth, passive_smooth.outputs, o.h, o.weights,
                                                           self.reference)
        self.progress("replay in the full tire model")
        passive = run_controls(self.full, self._start(self.full), o.h, self.N)
        replay = run_controls(self.full, self._start(self.full), o.h, self.N, result.controls)
        out["passive_cost"] = self.cost(passive.outputs)
        out["replay_cost"] = self.cost(replay.outputs)
        out["replay_constraint_margin"] = {k: -v for k, v in constraint_violation(self.full, replay.outputs,
                                                                                   o.limits).items()}
        series["passive"], series["optimal (replay)"] = passive, replay
        out["t"] = passive.t - passive.t[0]
        self.result = result
        return out, series

    def baselines(self, series: dict) -> dict:
        """Passive damping, skyhook and groundhook gains tuned on the full model."""
        o = self.opts
        controllers = {}
        for name, signal, bounds in (("passive_tuned", "travel_rate", (-0.9 * o.data.suspension_damping,
                                                                       4 * o.data.suspension_damping)),
                                     ("skyhook", "body_velocity", (0.0, 2.0e4)),
                                     ("groundhook", "wheel_velocity", (0.0, 2.0e4))):
            self.progress(f"tuning {name}")
            gain, run = self.tune(signal, bounds)
            controllers[name] = {"gain_n_s_per_m": gain, "cost": self.cost(run.outputs),
                                 "constraint_margin": {k: -v for k, v in constraint_violation(
                                     self.full, run.outputs, o.limits).items()}}
            series[name] = run
        return controllers

    def feedback(self, signal: str, gain: float):
        limit = self.opts.limits.force

        def law(t, y):
            return [float(np.clip(-gain * y[signal], -limit, limit))]
        return law

    def tune(self, signal: str, bounds) -> tuple[float, object]:
        """The gain minimising the full-model cost of u = -gain * signal (bounded scalar search)."""
        o = self.opts
        runs = {}

        def cost(gain):
            runs[gain] = run_controls(self.full, self._start(self.full), o.h, self.N,
                                      feedback=self.feedback(signal, gain))
            return self.cost(runs[gain].outputs)
        best = minimize_scalar(cost, bounds=bounds, method="bounded", options={"xatol": 20.0, "maxiter": 25})
        return float(best.x), runs[best.x]           # the bounded search returns a point it evaluated

    def mpc_loop(self):
        """MPC every mpc_step on the point-contact design model, the plant the full ftcas tire model."""
        o = self.opts
        plant = self._start(self.full)
        names = self.full.flat.global_output_names
        y0 = dict(zip(names, plant.outputs()[1]))
        deflection = self.params.belt_radius + self.params.tread_height - y0["rim_z"]
        k_secant = y0["tire_load"] / deflection
        data = QuarterCarData(**{**o.data.__dict__, "point_tire_stiffness": k_secant,
                                 "point_tire_radius": y0["rim_z"] + y0["tire_load"] / k_secant})
        design = quarter_car(None, data, self.road, o.speed, comfort_filter=o.weights.iso2631)
        ctrl = MpcController(design, o.mpc_step, o.mpc_horizon, o.weights, o.limits,
                             reference_load=(data.body_mass + data.unsprung_mass) * data.gravity)
        compiled = ctrl.generate()
        every = int(round(o.mpc_step / o.h))
        x_wheel0 = self.full.wheel_x0[""] + o.speed * plant.time
        t_win0 = plant.time
        # the design model's body sits design_length above its wheel at static load, the plant's where
        # its run-in left it: measure the body from there
        offsets = {"body_z": y0["body_z"] - (y0["rim_z"] + data.design_length)}
        state = {"command": 0.0, "warm": None, "params": [], "solves": []}

        def law(t, y):
            k = int(round((t - t_win0) / o.h))
            if k % every == 0:
                meas = {"body_z": y["body_z"] - offsets["body_z"], "body_velocity": y["body_velocity"],
                        "wheel_z": y["rim_z"], "wheel_velocity": y["wheel_velocity"],
                        "actuator_force": y["actuator_force"]}
                x_now = x_wheel0 + o.speed * (t - t_win0)
                xs = x_now + o.speed * o.mpc_step * np.arange(o.mpc_horizon + 1)
                heights, slopes = self.road.profile(xs)
                p = ctrl.parameters(meas, state["command"], np.vstack([heights, slopes * o.speed]))
                sol = ctrl.solve(p, state["warm"], compiled)
                state["params"].append(p)
                state["warm"], state["command"] = sol["w"], float(np.clip(sol["command"], -o.limits.force,
                                                                           o.limits.force))
            return [state["command"]]
        run = run_controls(self.full, plant, o.h, self.N, feedback=law)
        sample = state["params"][:: max(1, len(state["params"]) // 8)]
        python = [ctrl.solve(p)["command"] for p in sample]
        generated = [ctrl.solve(p, None, compiled)["command"] for p in sample]
        timing = time_solves(ctrl, state["params"], compiled)
        info = {"cost": self.cost(run.outputs), "solves": len(state["params"]),
                "solve_us_mean": timing["mean_us"], "solve_us_max": timing["max_us"],
                "control_period_ms": o.mpc_step * 1e3, "horizon_steps": o.mpc_horizon,
                "c_vs_python_max_diff_n": float(np.max(np.abs(np.subtract(python, generated)))),
                "design_tire_stiffness_n_per_m": k_secant,
                "constraint_margin": {k: -v for k, v in constraint_violation(self.full, run.outputs,
                                                                             o.limits).items()}}
        return info, run
