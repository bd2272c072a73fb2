"""Optimal control through the model's own implicit step: LQR equivalence, derivatives, the tire OCP."""
import numpy as np
import pytest

from ftcas.ocp.problem import Limits, SuspensionOcp, Weights
from ftcas.ocp.replay import node_state, run_controls
from ftcas.ocp.transcription import ImplicitStep
from ftcas.vehicle.setups import QuarterCarData, quarter_car

H = 0.005
WEIGHTS = Weights(comfort=1.0, road_holding=0.5, travel=0.2, effort=0.01)
LOOSE = Limits(travel=1.0, force=1e6, force_rate=1e9)       # never active


def _linear_car():
    car = quarter_car(None, QuarterCarData())
    inst = car.compiled.instance()
    inst.reset(u=car.input_rows(np.zeros(1))[0])
    inst.static_equilibrium()
    return car, inst


def _disturbed_start(car, inst, dz=0.02):
    """The body lifted by dz from its static position, at rest, with consistent accelerations."""
    x = inst.x.copy()
    x[car.var("body", "z")] += dz
    inst.reset(t=0.0, x=x, v=np.zeros(car.flat.nq), modes=inst.modes, u=inst.inputs)
    inst.initialize()
    return node_state(inst), inst.inputs.copy()


def _hand_newmark(data: QuarterCarData, h: float):
    """The linear quarter car written out by hand and stepped with Newmark (beta 1/4, gamma 1/2):
    y = [zb, zw, F, vb, vw, ab, aw, dF] about the static state; y1 = A y0 + B u1."""
    mb, mw, ks, cs = data.body_mass, data.unsprung_mass, data.suspension_stiffness, data.suspension_damping
    kt, ct, tau = data.point_tire_stiffness, data.point_tire_damping, data.actuator_time_constant
    E, A0, b = np.zeros((8, 8)), np.zeros((8, 8)), np.zeros(8)
    for i, (q, v, a) in enumerate(((0, 3, 5), (1, 4, 6))):           # Newmark position and velocity rows
        E[2 * i, q], E[2 * i, a] = 1.0, -h * h / 4
        A0[2 * i, q], A0[2 * i, v], A0[2 * i, a] = 1.0, h, h * h / 4
        E[2 * i + 1, v], E[2 * i + 1, a] = 1.0, -h / 2
        A0[2 * i + 1, v], A0[2 * i + 1, a] = 1.0, h / 2
    E[4, 2], E[4, 7] = 1.0, -h / 2                                     # trapezoidal actuator force
    A0[4, 2], A0[4, 7] = 1.0, h / 2
    E[5, [0, 1, 2, 3, 4, 5]] = [ks, -ks, -1.0, cs, -cs, mb]            # body
    E[6, [0, 1, 2, 3, 4, 6]] = [-ks, ks + kt, 1.0, -cs, cs + ct, mw]   # wheel on the point tire
    E[7, [2, 7]] = [1.0, tau]                                          # tau F' = u - F
    b[7] = 1.0
    A, B = np.linalg.solve(E, A0), np.linalg.solve(E, b).reshape(8, 1)
    outputs = np.zeros((4, 8))                  # body acceleration, tire load change, travel, actuator force
    outputs[0, 5] = 1.0
    outputs[1, [1, 4]] = [-kt, -ct]
    outputs[2, [0, 1]] = [1.0, -1.0]
    outputs[3, 2] = 1.0
    return A, B, outputs


def _finite_horizon_lqr(A, B, Q, x0, N):
    """min sum_{n=1..N} x_n' Q x_n (no command weight) by the backward Riccati recursion."""
    P, gains = Q.copy(), []
    for n in range(N - 1, -1, -1):
        K = np.linalg.solve(B.T @ P @ B, B.T @ P @ A)
        P = A.T @ P @ (A - B @ K) + (Q if n >= 1 else 0.0)
        gains.append(K)
    gains.reverse()
    x, u = x0.copy(), []
    for K in gains:
        u.append(float(-(K @ x)[0]))
        x = A @ x + B[:, 0] * u[-1]
    return np.array(u), float(x0 @ P @ x0) / N


def test_ocp_optimum_equals_the_lqr_solution_of_the_same_problem():
    data = QuarterCarData()
    car, inst = _linear_car()
    s0, u0 = _disturbed_start(car, inst)
    N = 120
    ocp = SuspensionOcp(car, H, N, WEIGHTS, LOOSE)
    reference = {"tire_load": (data.body_mass + data.unsprung_mass) * data.gravity}
    result = ocp.solve(s0, u0, 0.0, reference=reference)
    assert result.success, result.status

    A, B, C = _hand_newmark(data, H)
    w = np.array([WEIGHTS.comfort, WEIGHTS.road_holding / 1e6, WEIGHTS.travel / 1e-4, WEIGHTS.effort / 1e6])
    Q = C.T @ np.diag(w) @ C
    ks = data.suspension_stiffness
    x0 = np.array([0.02, 0, 0, 0, 0, -ks * 0.02 / data.body_mass, ks * 0.02 / data.unsprung_mass, 0])
    u_lqr, cost_lqr = _finite_horizon_lqr(A, B, Q, x0, N)
    scale = np.max(np.abs(u_lqr))
    assert np.max(np.abs(result.controls[:, 0] - u_lqr)) / scale < 1e-6
    assert result.cost == pytest.approx(cost_lqr, rel=1e-8)


def test_the_compiled_simulation_satisfies_the_transcribed_steps():
    car, inst = _linear_car()
    s0, u0 = _disturbed_start(car, inst)
    commands = 300.0 * np.sin(np.arange(40) * 0.3).reshape(-1, 1)
    run = run_controls(car, inst, H, 40, commands, record_states=True)
    step = ImplicitStep(car.flat, H)
    rows = car.input_rows(run.t, commands)
    u_prev = np.vstack([u0, rows[:-1]])
    g = step.constraint.map(40)(run.states[:-1].T, run.states[1:].T, u_prev.T, rows.T,
                                (run.t - H).reshape(1, -1))
    assert np.max(np.abs(np.asarray(g))) < 1e-7


def test_step_function_derivatives_match_finite_differences():
    car, inst = _linear_car()
    s0, u0 = _disturbed_start(car, inst)
    step = ImplicitStep(car.flat, H)
    u1 = u0.copy()
    i = car.flat.input_names.index("actuator_command")
    u1[i] = 200.0
    import casadi as ca
    s, u = ca.MX.sym("s", len(s0)), ca.MX.sym("u", len(u1))
    out = step.step_function(s, u0, u, 0.0)
    jac = ca.Function("j", [s, u], [ca.jacobian(out, s), ca.jacobian(out, u)])
    js, ju = (np.asarray(m) for m in jac(s0, u1))
    f = lambda s_, u_: np.asarray(step.step_function(s_, u0, u_, 0.0)).ravel()  # noqa: E731
    for k in range(len(s0)):
        d = np.zeros(len(s0))
        d[k] = 1e-6 * max(1.0, abs(s0[k]))
        fd = (f(s0 + d, u1) - f(s0 - d, u1)) / (2 * d[k])
        assert np.allclose(js[:, k], fd, rtol=1e-5, atol=1e-6 * np.max(np.abs(js)))
    du = np.zeros(len(u1))
    du[i] = 1.0
    fd = (f(s0, u1 + du) - f(s0, u1 - du)) / 2.0
    assert np.allclose(ju[:, i], fd, rtol=1e-6, atol=1e-12)


def test_infeasible_limits_return_a_status_and_a_diagnosis():
    car, inst = _linear_car()
    s0, u0 = _disturbed_start(car, inst, dz=0.05)
    # a 5 cm lift with 1 mm of travel allowed cannot hold from the first node on
    ocp = SuspensionOcp(car, H, 30, WEIGHTS, Limits(travel=0.001, force=100.0, force_rate=1e4))
    result = ocp.solve(s0, u0, 0.0)
    assert not result.success
    assert result.status in ("Infeasible_Problem_Detected", "Restoration_Failed", "Maximum_Iterations_Exceeded")
    assert "travel" in result.diagnosis or "iteration" in result.diagnosis


def test_iso_2631_weighted_comfort_optimum_beats_passive():
    car = quarter_car(None, QuarterCarData(), comfort_filter=True)
    inst = car.compiled.instance()
    inst.reset(u=car.input_rows(np.zeros(1))[0])
    inst.static_equilibrium()
    s0, u0 = _disturbed_start(car, inst)
    weights = Weights(comfort=1.0, road_holding=0.1, travel=0.0, effort=0.01, iso2631=True)
    ocp = SuspensionOcp(car, H, 100, weights, Limits())
    reference = {"tire_load": (400.0 + 40.0) * 9.81}
    best = ocp.solve(s0, u0, 0.0, reference=reference)
    passive = ocp.solve(s0, u0, 0.0, reference=reference, fixed_controls=np.zeros((100, 1)))
    assert best.success, best.status
    assert "body_acceleration_weighted" in best.outputs
    assert best.cost < 0.8 * passive.cost


def test_iso_2631_weighting_needs_the_filter():
    car, _ = _linear_car()
    from ftcas.errors import ModelError
    with pytest.raises(ModelError, match="comfort_filter=True"):
        SuspensionOcp(car, H, 10, Weights(iso2631=True))
