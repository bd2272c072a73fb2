"""The OCP with the ftcas tire in the loop, the generated MPC solver, and the 'ftcas ocp' command."""
import json

import numpy as np
import pytest

from ftcas.ocp.mpc import MpcController
from ftcas.ocp.shooting import ShootingOcp
from ftcas.ocp.study import Study, StudyOptions
from ftcas.road import Bump
from ftcas.vehicle.setups import QuarterCarData, quarter_car

from helpers import ROOT, assert_user_error, ftcas

TIRE = ROOT / "models" / "passenger_205_55R16.tir"


@pytest.fixture(scope="module")
def bump_study():
    """20 mm x 1 m bump at 40 km/h, 0.3 s window after 0.2 s of flat rolling (the CLI's default)."""
    study = Study(StudyOptions(tire=str(TIRE), mpc=False))
    out, series = study.optimal()
    return study, out, series


def test_optimal_control_beats_passive_and_its_replay_in_the_full_model_agrees(bump_study):
    study, out, _ = bump_study
    assert out["solver_status"] == "Solve_Succeeded"
    # the bound is at least 30 % below the passive suspension, in the optimiser's model and in the full one
    assert out["optimal_cost"] <= 0.7 * out["passive_cost_smooth_model"]
    assert out["optimal_cost"] <= 0.7 * out["passive_cost"]
    # the smooth model's prediction and the full non-smooth tire's replay: within 5 % (measured 1.1 %)
    assert out["replay_cost"] == pytest.approx(out["optimal_cost"], rel=0.05)
    assert all(margin >= 0 for margin in out["replay_constraint_margin"].values())
    # and the bump did excite the tire: the passive run's wheel load swings by more than 1 kN
    assert np.ptp(bump_study[2]["passive"].outputs["tire_load"]) > 1000.0


def test_tire_step_sensitivities_match_finite_differences(bump_study):
    study = bump_study[0]
    o = study.opts
    fresh = study.smooth_start()
    ocp = ShootingOcp(study.smooth, o.h, 40, 10, o.weights, o.limits)
    U = np.array([300.0, -200.0, 500.0, 100.0])
    S, rows, t = ocp.simulate(fresh, U)
    D = ocp.sensitivities(fresh()[0], S, rows, t)
    for k in range(len(U)):
        dU = np.zeros(len(U))
        dU[k] = 1.0
        fd = (ocp.simulate(fresh, U + dU)[0] - ocp.simulate(fresh, U - dU)[0]) / 2.0
        for n in (10, 25, 40):
            scale = np.max(np.abs(fd[n])) + 1e-12
            assert np.max(np.abs(D[n][:, k] - fd[n])) / scale < 1e-4, (k, n)


def _design_mpc():
    car = quarter_car(None, QuarterCarData(), road=Bump(x0=1.0, height_m=0.02, length=1.0))
    return car, MpcController(car, 0.01, 30)


def test_generated_mpc_solver_gives_the_python_solvers_control(tmp_path):
    car, mpc = _design_mpc()
    compiled = mpc.generate(tmp_path)
    inst = car.compiled.instance()
    inst.reset(u=car.input_rows(np.zeros(1))[0])
    inst.static_equilibrium()
    g = dict(zip(car.flat.global_output_names, inst.outputs()[1]))
    rng = np.random.default_rng(1)
    for _ in range(5):
        meas = {"body_z": g["body_z"] + rng.normal(0, 0.01), "body_velocity": rng.normal(0, 0.1),
                "wheel_z": inst.x[car.var("wheel", "z")] + rng.normal(0, 0.003), "wheel_velocity": rng.normal(0, 0.2),
                "actuator_force": rng.normal(0, 200.0)}
        road = np.vstack([0.01 * np.sin(np.arange(31) * 0.3), 0.1 * np.cos(np.arange(31) * 0.3)])
        p = mpc.parameters(meas, 0.0, road)
        python = mpc.solve(p)
        assert mpc.status() == "Solve_Succeeded"
        c = mpc.solve(p, solver=compiled)
        assert abs(c["command"] - python["command"]) <= 1e-6 * max(1.0, abs(python["command"]))
        assert np.max(np.abs(c["controls"] - python["controls"])) <= 1e-6 * max(1.0, np.max(np.abs(python["controls"])))


def test_mpc_holds_its_limits_and_beats_doing_nothing():
    car, mpc = _design_mpc()
    inst = car.compiled.instance()
    inst.reset(u=car.input_rows(np.zeros(1))[0])
    inst.static_equilibrium()
    g = dict(zip(car.flat.global_output_names, inst.outputs()[1]))
    meas = {"body_z": g["body_z"] + 0.03, "body_velocity": 0.0, "wheel_z": inst.x[car.var("wheel", "z")],
            "wheel_velocity": 0.0, "actuator_force": 0.0}
    sol = mpc.solve(mpc.parameters(meas, 0.0, np.zeros((2, 31))))
    assert np.max(np.abs(sol["controls"])) <= mpc.limits.force * (1 + 1e-9)
    passive = mpc.solve(mpc.parameters(meas, 0.0, np.zeros((2, 31))), None, None)
    assert sol["cost"] <= passive["cost"] + 1e-12
    assert abs(sol["command"]) > 10.0          # a 3 cm lift is worth acting on


def test_ocp_command_reports_costs_as_json():
    proc = ftcas("ocp", "quarter-car", "--horizon", "0.05", "--no-mpc", "--json", timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for key in ("passive_cost", "optimal_cost", "replay_cost", "solver_status"):
        assert key in out
    assert out["solver_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert out["optimal_cost"] < out["passive_cost"]
    assert set(out["controllers"]) == {"passive_tuned", "skyhook", "groundhook"}


def test_ocp_command_bad_input():
    assert_user_error(ftcas("ocp", "quarter-car", "--tire", "no/such.tir"))
    assert_user_error(ftcas("ocp", "quarter-car", "--road", "bump:height=zero"))
    # 1 mm of travel over a 20 mm bump with 500 N of actuator: no command can do it
    proc = ftcas("ocp", "quarter-car", "--horizon", "0.1", "--max-travel", "0.001", "--max-force", "500", "--no-mpc",
                 timeout=600)
    assert proc.returncode == 1
    assert "Infeasible" in proc.stderr and "travel" in proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
