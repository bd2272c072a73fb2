"""Tread contact against closed forms: the brush model, the friction law, a pulled standing tire."""
import math

import numpy as np
import pytest

from ftcas.discretize.scheme import NewtonOptions
from ftcas.errors import ModelError
from ftcas.rigs.loading import RigError, footprint, load_deflection, press
from ftcas.rigs.rolling import RollingCase, free_rolling_radius, roll, trajectory
from ftcas.road import Cleat, road_from_spec
from ftcas.tire.friction import FrictionLaw
from ftcas.tire.model import Tire
from helpers import ROOT, rim_rotation

BRUSH = ROOT / "models" / "validation" / "brush_limit.tir"
PASSENGER = ROOT / "models" / "passenger_205_55R16.tir"
LOAD, SPEED, H, DURATION = 4000.0, 5.0, 2.5e-4, 0.2


def brush_fy(alpha_deg, mu_fz, theta):
    """Pacejka ch. 3, parabolic pressure: |F_y| = mu F_z (3 L - 3 L^2 + L^3), L = theta tan(alpha) <= 1."""
    lam = min(theta * math.tan(math.radians(alpha_deg)), 1.0)
    return mu_fz * (3 * lam - 3 * lam ** 2 + lam ** 3)


def _rolling_path(tire, case: RollingCase, n: int, h: float):
    """The tire's deflection under LOAD and the rim's path rolling ``case`` from there for n steps of h (the
    rim lifted by a third of the deflection over its first steps, as the rolling rigs do)."""
    deflection = load_deflection(tire, [LOAD])[0].deflection_m
    height = tire.unloaded_radius - deflection
    return deflection, trajectory(tire, case, height, tire.unloaded_radius - deflection / 3, n, h)


@pytest.fixture(scope="module")
def brush():
    tire = Tire.from_file(BRUSH)
    radius = free_rolling_radius(tire, SPEED, LOAD, duration=DURATION, h=H)
    return tire, radius


def test_brush_limit_side_force(brush):
    tire, radius = brush
    small = roll(tire, RollingCase(SPEED, alpha_deg=0.5, load=LOAD), DURATION, H, radius).steady()
    c_fa = -small["fy_n"] / math.radians(0.5)              # the model's own cornering stiffness
    mu_fz = 1.0 * small["fz_n"]
    theta = c_fa / (3 * mu_fz)
    for alpha in (1, 2, 4, 6, 8):
        fy = roll(tire, RollingCase(SPEED, alpha_deg=alpha, load=LOAD), DURATION, H, radius).steady()["fy_n"]
        assert fy < 0                                        # ISO: positive slip angle, negative side force
        assert abs(-fy - brush_fy(alpha, mu_fz, theta)) < 0.03 * mu_fz, alpha
    # and the worked example of validation.md: 751, 1401, 2432, 3149, 3608 N (a = 70 mm, c_p = 4.69e6)
    fy8 = roll(tire, RollingCase(SPEED, alpha_deg=8, load=LOAD), DURATION, H, radius).steady()["fy_n"]
    assert -fy8 == pytest.approx(3608, abs=0.03 * LOAD)


def test_brush_limit_trail_in_adhesion(brush):
    """Pneumatic trail at small angle: a/3 of the footprint half-length (no sliding: high friction).

    With mu = 1 the rigid wheel's own free-rolling longitudinal shear makes the low-pressure rear of
    the patch slide even at small slip angles, so its trail is some 10 % shorter than the flat-base
    brush model's; with enough friction to stay in adhesion the brush value is reached.
    """
    tire, radius = brush
    mus = {f"mu_{k}_at_{lvl}_p": 5.0 for k in ("adhesion", "max", "sliding", "blocking")
           for lvl in ("low", "med", "high")}
    grippy = Tire(tire.params.with_values(**mus), name="brush_grippy")
    a = footprint(tire, LOAD).length_m / 2
    r = roll(grippy, RollingCase(SPEED, alpha_deg=0.5, load=LOAD), DURATION, H, radius).steady()
    trail = r["mz_nm"] / -r["fy_n"]
    assert trail == pytest.approx(a / 3, rel=0.05)
    assert a == pytest.approx(0.070, rel=0.03)                # the example's contact half-length


def test_friction_law_shape():
    law = FrictionLaw({"adhesion": (1.1, 1.0, 0.9), "max": (1.3, 1.2, 1.0), "sliding": (1.0, 0.9, 0.8),
                       "blocking": (0.8, 0.7, 0.6)}, (1e5, 2e5, 4e5), (1.0, 5.0, 30.0))
    p_med = 2e5
    assert law(0.0, p_med) == pytest.approx(1.0)
    assert law(1.0, p_med) == pytest.approx(1.2)
    assert law(5.0, p_med) == pytest.approx(0.9)
    assert law(30.0, p_med) == pytest.approx(0.7) == law(80.0, p_med)
    assert law(1.0, 0.5e5) == pytest.approx(1.3) and law(1.0, 1e6) == pytest.approx(1.0)   # clamped
    assert law(1.0, 3e5) == pytest.approx(1.1)                                              # linear in p
    v = np.linspace(0, 1.0, 50)
    assert np.all(np.diff(law(v, p_med)) >= 0)                  # rises to the maximum, smoothly
    hot = FrictionLaw(law.mu, law.pressures, law.velocities, temperature_sensitive=True)
    # WLF: 10 K above reference shifts the velocity axis by a_T = 10^(-8.86*10/111.6)
    a_t = 10 ** (-8.86 * 10 / (101.6 + 10))
    assert hot(2.0, p_med, 303.15) == pytest.approx(law(2.0 * a_t, p_med))
    with pytest.raises(ModelError, match="velocities must rise"):
        FrictionLaw(law.mu, law.pressures, (5.0, 1.0, 30.0))


def test_pulled_standing_tire_sticks_breaks_away_and_slides(brush):
    """Rim pulled sideways at a slow ramp: every block's spring c y until it reaches mu F_n,i.

    Closed form from the blocks' own normal forces: F(y) = sum_i min(c_i y, mu F_n,i); once all
    slide the force is mu F_z; held still afterwards it neither creeps nor chatters.
    """
    tire, _ = brush
    f = tire.flat
    point = load_deflection(tire, [LOAD])[0]
    inst = press(tire, point.deflection_m, increments=10)
    y_out, _ = inst.outputs()
    contact = y_out[f.output_index("tread", "contact")] > 0.5
    fn = y_out[f.output_index("tread", "normal_force")][contact]
    c = tire.flat.layout("tread").params[0, tire.flat.layout("tread").kernel.param_names.index("tangential_stiffness")]
    inst.initialize()
    h, n_move, n_hold = 2.5e-4, 1200, 400
    travel = 3 * fn.max() / c                             # far enough for every block to slide
    speed = travel / (n_move * h)
    t = h * np.arange(1, n_move + n_hold + 1)
    ys = np.minimum(speed * t, travel)
    U = np.tile(inst.inputs, (len(t), 1))
    U[:, f.input_names.index("rim_pos_y")] = ys
    U[:, f.input_names.index("rim_vel_y")] = np.where(t <= n_move * h, speed, 0.0)
    res = inst.simulate(len(t), h, u=U, record_x=False, record_outputs="global")
    fy = -res.output("road_force_y")                      # the road holds the tire back
    expected = np.array([np.minimum(c * y, fn).sum() for y in ys])
    moving = t <= n_move * h
    assert np.max(np.abs(fy[moving] - expected[moving])) < 0.03 * fn.sum()
    assert fy[n_move - 1] == pytest.approx(fn.sum(), rel=0.02)       # full sliding: mu F_z
    held = fy[n_move + 50:]
    assert np.ptp(held) < 1e-3 * fn.sum()                   # no chatter at standstill
    sliding = res.output("sliding_blocks")[n_move + 50:]
    assert np.all(sliding == 0)                             # and it sticks again


def test_road_specs_and_bad_input():
    cleat = road_from_spec("cleat:height=0.01,width=0.02,x0=0.5")
    assert isinstance(cleat, Cleat)
    assert cleat.height(0.5, 0.0) == pytest.approx(0.01)
    assert cleat.height(0.52, 0.0) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ModelError, match="unknown road 'moon'"):
        road_from_spec("moon")
    with pytest.raises(ModelError, match="is not a number"):
        road_from_spec("cleat:height=tall")
    with pytest.raises(ModelError, match="must be > 0"):
        road_from_spec("cleat:height=-0.01")


def test_a_load_the_tire_cannot_carry_is_a_clear_error():
    tire = Tire.from_file(PASSENGER, segments=60, shapes=0, blocks=24)
    with pytest.raises(RigError, match="cannot carry 200000 N"):
        load_deflection(tire, [200000.0])
    with pytest.raises(RigError, match="no \\[FTCAS_TREAD\\] section"):
        load_deflection(Tire.from_file(ROOT / "models" / "validation" / "ring_foundation.tir"), [1000.0])


def _one_block(R, height, mu, c, d, c_n, d_n=0.0):
    """One tread block on a stiff belt piece (two nodes at the bottom of the rim, nearly rigid side walls)
    on a flat road with friction mu: (flat model, instance)."""
    from ftcas.modeling.system import System
    from ftcas.runtime.native import compile_model
    from ftcas.tire.belt import BeltNode, Sidewall
    from ftcas.tire.tread import TreadBlock, friction_parameter_names
    from ftcas.road import FlatRoad

    s = System("one_block")
    half = 0.01
    theta = np.array([math.pi / 2 - half, math.pi / 2 + half])          # around the bottom of the rim
    nodes = s.add("belt", BeltNode(), count=2, mass=0.05, rotary_inertia=1e-4, theta=theta, radius=R, gravity=0.0)
    side = s.add("sidewall", Sidewall(belt_width=0.1), count=2, theta=theta, radius=R, length=0.01,
                 radial_stiffness=1e10, tangential_stiffness=1e10, lateral_stiffness=1e10, torsion_stiffness=1e8,
                 radial_damping=1e4, tangential_damping=1e4, lateral_damping=1e4)
    s.connect(side.port("node"), nodes.port("node"))
    friction = {n: mu for n in friction_parameter_names() if n.startswith("mu_")}
    friction.update(low_ground_pressure=1e4, med_ground_pressure=1e5, high_ground_pressure=1e6,
                    max_friction_velocity=0.5, sliding_velocity=3.0, blocking_velocity=30.0)
    angles = {"theta": theta.mean(), "theta_a": theta[0], "theta_b": theta[1]}
    trig = {f"{f}_{k}": fn(a) for k, a in angles.items() for f, fn in (("cos", math.cos), ("sin", math.sin))}
    block = s.add("block", TreadBlock(belt_width=0.1, road=FlatRoad()), **trig, xi=0.5,
                  y=0.0, radius=R, height=height, area=1e-4, normal_stiffness=c_n, normal_damping=d_n,
                  tangential_stiffness=c, tangential_damping=d, stick_speed=0.005, **friction)
    s.connect(block.port("a"), nodes.port("node")[[0]])
    s.connect(block.port("b"), nodes.port("node")[[1]])
    for out in ("force_y", "normal_force", "sliding", "contact"):
        s.output(out, block, out)
    flat = s.flatten()
    return flat, compile_model(flat).instance()


def test_single_friction_element_closed_form():
    """One block on a stiff belt piece, pressed to F_n and pulled sideways at speed v, then held.

    Stick: F = c v t + d v (spring and damper of the block); break-away when that reaches mu F_n;
    sliding at mu F_n; held still: it sticks at once, the force stays, the state does not chatter.
    """
    R, height, mu = 0.3, 0.01, 0.8
    c, d, c_n = 1.0e5, 20.0, 1.0e6
    flat, inst = _one_block(R, height, mu, c, d, c_n)
    z = R + height - 1e-3                                  # about 1 mm compression at the block
    u = inst.inputs
    u[flat.input_names.index("rim_pos_z")] = z
    inst.reset(u=u)
    inst.update_modes()
    inst.static_equilibrium()
    inst.update_modes()
    f_n = inst.outputs()[1][flat.global_output_names.index("normal_force")]
    assert f_n == pytest.approx(c_n * 1e-3, rel=0.02)
    inst.initialize()
    h, v, n_move, n_hold = 1e-4, 0.2, 1500, 500
    t = h * np.arange(1, n_move + n_hold + 1)
    U = np.tile(inst.inputs, (len(t), 1))
    U[:, flat.input_names.index("rim_pos_y")] = v * np.minimum(t, n_move * h)
    U[:, flat.input_names.index("rim_vel_y")] = np.where(t <= n_move * h, v, 0.0)
    res = inst.simulate(len(t), h, u=U, record_x=False, record_outputs="global")
    fy = -res.output("force_y")
    sliding = res.output("sliding")
    limit = mu * f_n
    t_break = (limit - d * v) / (c * v)
    stick = t < 0.9 * t_break
    np.testing.assert_allclose(fy[stick], c * v * t[stick] + d * v, rtol=2e-3, atol=1e-3 * limit)
    first_slide = t[np.argmax(sliding > 0.5)]
    assert first_slide == pytest.approx(t_break, abs=3 * h)
    sliding_phase = (t > 1.2 * t_break) & (t < n_move * h)
    np.testing.assert_allclose(fy[sliding_phase], limit, rtol=5e-3)
    held = t > n_move * h + 20 * h
    assert np.all(sliding[held] == 0)
    assert np.ptp(fy[held]) < 1e-6 * limit


def test_block_forces_start_from_zero_at_touch_down():
    """The rim lowered at constant speed v onto the road: the block's normal force is Kelvin-Voigt,
    F_n = c_n pen + d_n v, once its damping force is below the elastic one (pen > d_n v / c_n), and
    2 c_n pen before, so it grows from zero at touch-down instead of jumping to d_n v (Hunt & Crossley's
    objection to the plain law; the jump stalled Newton at blocks entering the patch). Moving sideways as
    well, the tip's pull stays within mu F_n from the first contact on."""
    R, height = 0.3, 0.01
    c_n, d_n, v, h = 1.0e5, 1.0e2, 0.1, 1e-5          # the damping force reaches the elastic one at 0.1 mm
    flat, inst = _one_block(R, height, 0.8, 1.0e5, 20.0, c_n, d_n)
    iz, ivz = flat.input_names.index("rim_pos_z"), flat.input_names.index("rim_vel_z")
    z0 = R + height + 2e-4                                 # the tip 0.2 mm above the road (about: the chord)
    u = inst.inputs
    u[iz], u[ivz] = z0, -v
    inst.reset(u=u)
    inst.initialize()
    n = 600                                                # 6 ms: 0.6 mm down, so 0.4 mm into the road
    t = h * np.arange(1, n + 1)
    U = np.tile(inst.inputs, (n, 1))
    U[:, iz] = z0 - v * t
    res = inst.simulate(n, h, u=U, record_x=False, record_outputs="global")
    f_n, contact = res.output("normal_force"), res.output("contact")
    assert 0 < contact.sum() < n and np.all(np.diff(contact) >= 0)
    # the Kelvin-Voigt phase: F_n = c_n pen + d_n pen', pen' = (k / c_n) v, the stiff belt piece taking a part
    # (1 - k / c_n, some 5e-4) of the rim's travel
    late = t > t[np.argmax(contact > 0.5)] + 3 * d_n / c_n
    slope, offset = np.polyfit(t[late], f_n[late], 1)
    assert slope == pytest.approx(c_n * v, rel=0.01)
    assert np.abs(f_n[late] - (slope * t[late] + offset)).max() < 1e-3 * d_n * v
    pen_rate = slope / c_n
    t0 = (d_n * pen_rate - offset) / slope                 # touch-down
    pen = pen_rate * (t - t0)
    np.testing.assert_allclose(f_n, np.where(pen > 0, np.minimum(c_n * pen + d_n * pen_rate, 2 * c_n * pen), 0.0),
                               atol=2e-3 * d_n * v)
    first = np.argmax(contact > 0.5)
    assert f_n[first] <= 2 * c_n * v * h < 0.05 * d_n * v  # no jump to d_n v = 10 N at touch-down
    # the same while the rim moves sideways: the sticking tip's pull starts from zero too, held within the
    # adhesion limit in every step (unbounded it would jump to its damper's d v_y = 2 N at touch-down)
    mu, v_y = 0.8, 0.1
    inst.reset(u=u)
    inst.initialize()
    U[:, flat.input_names.index("rim_pos_y")] = v_y * t
    U[:, flat.input_names.index("rim_vel_y")] = v_y
    res = inst.simulate(n, h, u=U, record_x=False, record_outputs="global")
    f_n, f_y = res.output("normal_force"), np.abs(res.output("force_y"))
    first = np.argmax(res.output("contact") > 0.5)
    assert f_y[first] <= mu * 2 * c_n * v * h < 0.2 * 20.0 * v_y
    touching = slice(first, first + 10)
    assert np.all(f_y[touching] <= mu * f_n[touching] * (1 + 1e-9))
    # (outputs are evaluated after the step's mode update, statically: a tip that has just stuck again shows
    # its pull G from where it came to rest, up to about 1 % above mu F_n here until the next step)
    assert np.all(f_y <= 1.02 * mu * f_n + 1e-12)
    assert f_y[-1] == pytest.approx(mu * f_n[-1], rel=1e-6)   # sliding by now at mu F_n


def test_friction_power_is_part_of_the_power_the_rim_puts_in():
    """Energy: in steady braking the rim puts in P = -(F_x V + M_y omega) (hub force and moment on the rim),
    and the tread's friction is one of its sinks (with the tread's and side walls' damping), so the reported
    friction power lies below P; at large slip nearly everything slides, and it is most of P. The output is the
    power of each step with the stick/slide state the step used (before, the state after the step: under
    stick-slip it reported 1.5-2.1 times the input power, measured)."""
    tire = Tire.from_file(PASSENGER, segments=60, shapes=3, blocks=24, strips=8)
    f = tire.flat
    share = {}
    for kappa in (-0.05, -0.3):
        n = int(0.3 / 2e-4)
        deflection, U = _rolling_path(tire, RollingCase(10.0, kappa=kappa, load=LOAD), n, 2e-4)
        inst = press(tire, deflection, increments=10)
        inst.initialize()
        res = inst.simulate(n, 2e-4, u=U, record_x=False, record_outputs="global")
        g = {name: res.g[n // 2:, i] for i, name in enumerate(f.global_output_names)}
        col = {name: U[n // 2:, i] for i, name in enumerate(f.input_names)}
        p_in = -(g["hub_force_x"] * col["rim_vel_x"] + g["hub_moment_y"] * col["rim_omega_y"])
        assert np.mean(p_in) > 0
        share[kappa] = np.mean(g["friction_power"]) / np.mean(p_in)
    assert 0.3 < share[-0.05] < 1.0 and 0.85 < share[-0.3] < 1.0, share
    assert share[-0.3] > share[-0.05]


def test_inactive_blocks_outputs_vanish_and_global_sums_skip_them():
    """With only the global sums recorded, the step skips the output kernel of every element its activity
    check finds inactive (ftcas.modeling.component.active_when(vanishing=...)). That is exact only where the
    declared outputs really are zero off the road: rolling on its patch (blocks touching down and lifting
    off every step), each block that neither touches now nor touched in the step before reports zero
    force, moment, contact, sliding, pressure and friction power, and the global sums recorded with and
    without the skip are the same bits."""
    from ftcas.tire.tread import VANISHING_OUTPUTS
    tire = Tire.from_file(PASSENGER, segments=60, shapes=3, blocks=24, strips=8)
    f = tire.flat
    n, h = 400, 2e-4
    deflection, U = _rolling_path(tire, RollingCase(10.0, alpha_deg=2.0, load=LOAD), n, h)
    runs = {}
    for mode in (True, "global"):
        inst = press(tire, deflection, increments=10)
        inst.initialize()
        runs[mode] = inst.simulate(n, h, u=U, record_x=False, record_outputs=mode)
    assert np.array_equal(runs[True].g, runs["global"].g)
    contact = runs[True].y[:, f.output_index("tread", "contact")] > 0.5
    idle = ~contact[1:] & ~contact[:-1]                   # neither now nor in the step before
    assert idle.sum() > 0.5 * idle.size and (~idle).sum() > 10 * n     # most idle, some ten touching per step
    for name in VANISHING_OUTPUTS:
        values = runs[True].y[1:, f.output_index("tread", name)]
        assert np.all(values[idle] == 0.0), name
        if name in ("force_z", "contact"):
            assert np.any(values[~idle] != 0.0), name


def test_rolling_step_tolerance_converges_from_one_pressed_state():
    """The step's Newton tolerance is a per-instance setting (Instance.set_newton_tolerance, C
    ftcas_set_newton_tolerance): pressed once at the library's tolerance and rolled from that same state
    over a cleat with slip, the hub wrench at 1e-6 agrees with the one at 1e-12 to well under a newton (the
    benchmark's rolling tolerance; `ftcas bench tolerance` measures it on the full sets), for fewer
    iterations; 1e-8 agrees closer still. Keeping LU factors from step to step (NewtonOptions.reuse_factors,
    the default) factors a fraction as often and lands on the same forces as factoring every step.
    Out-of-range tolerances are clear errors."""
    from ftcas.errors import SimulationError
    tire = Tire(Tire.from_file(PASSENGER, segments=60, shapes=3, blocks=24, strips=8).params,
                name="tolerance_roll", road=Cleat(x0=0.6, height_m=0.01, width=0.02))
    n, h = 400, 2.5e-4
    deflection, U = _rolling_path(tire, RollingCase(10.0, alpha_deg=2.0, load=LOAD), n, h)
    inst = press(tire, deflection, increments=10)
    pressed = (inst.time, inst.x, inst.v, inst.modes, inst.inputs)
    wrench = [f"hub_{k}_{a}" for k in ("force", "moment") for a in "xyz"]
    runs = {}
    for tol in (1e-12, 1e-8, 1e-6):
        t, x, v, modes, u = pressed
        inst.reset(t=t, x=x, v=v, modes=modes, u=u)
        inst.initialize()
        inst.set_newton_tolerance(tol)
        before = inst.stats()
        res = inst.simulate(n, h, u=U, record_x=False, record_outputs=wrench)
        runs[tol] = (np.column_stack([res.output(w) for w in wrench]),
                     inst.stats()["newton_iterations"] - before["newton_iterations"],
                     inst.stats()["factorizations"] - before["factorizations"])
    ref, iterations, factorizations = runs[1e-12]
    assert np.ptp(ref[:, 2]) > 200.0                      # the cleat was met: F_z swings by hundreds of N
    diff = {tol: np.abs(w - ref).max() for tol, (w, _, _) in runs.items()}
    assert 0.0 < diff[1e-6] < 0.5, diff                  # a different solve, the same forces
    assert diff[1e-8] < 1e-3 and diff[1e-8] <= diff[1e-6], diff
    assert runs[1e-6][1] < 0.75 * iterations
    # blocks touch down without a force jump, so no step of the three rolls was halved (with a plain
    # c pen + d pen' normal force 6 to 8 in each, Newton stalling at blocks entering the patch)
    assert inst.stats()["halvings"] == 0
    # the same run factoring every step
    fresh = Tire(tire.params, name=tire.name, road=tire.road, newton=NewtonOptions(reuse_factors=False))
    inst_fresh = fresh.compiled.instance()
    t, x, v, modes, u = pressed
    inst_fresh.reset(t=t, x=x, v=v, modes=modes, u=u)
    inst_fresh.initialize()
    inst_fresh.set_newton_tolerance(1e-12)
    before = inst_fresh.stats()["factorizations"]
    res = inst_fresh.simulate(n, h, u=U, record_x=False, record_outputs=wrench)
    assert np.abs(np.column_stack([res.output(w) for w in wrench]) - ref).max() < 1e-6
    assert factorizations < 0.5 * (inst_fresh.stats()["factorizations"] - before)
    for bad in ((0.0, 0.0), (1.0, 0.0), (float("nan"), 0.0), (1e-6, -1.0)):
        with pytest.raises(SimulationError, match="Newton tolerance"):
            inst.set_newton_tolerance(*bad)


@pytest.mark.parametrize("rim_x", [0.3, 1.0])
def test_segment_bound_proves_every_block_of_a_segment_off_the_road(rim_x):
    """The tread's group bound (TreadBlock._segment_bound): one value B per belt segment such that B <= 0
    leaves every block of that segment off the road, so the step looks at a far segment once instead of at
    each of its blocks. Checked against each block's own penetration on a cleat for 3000 random states: the
    two nodes deflected by up to 30 mm radially, 10 mm along and across, 0.15 rad of torsion and 8 mm of
    lateral bending, the rim turned to any spin angle, up to 12 deg of camber and 5 deg of toe, at heights
    that put the segment from well clear of the road to pressed into it, the rim within ``rim_x`` of the cleat
    (1 m: often beyond the tips' reach of it, where the bound takes the ground plane as the road's top,
    Road.top_near). Never B <= 0 with a block on the road, and the bound is useful: most segments clear of the
    road by more than 5 cm are proven clear; away from the cleat the bound is the one with the cleat's top
    everywhere less the cleat's height, near it that one."""
    tire = Tire(Tire.from_file(PASSENGER, segments=60, shapes=3, blocks=15, strips=5).params, name="bound_cleat",
                road=Cleat(x0=0.0, height_m=0.01, width=0.02))
    arr = next(a for a in tire.flat.arrays if a.name == "tread")
    k = arr.kernel
    assert k.bound is not None and "segment_reach" in [k.param_names[i] for i in k.bound_params]

    class EverywhereTop(Cleat):                  # the cleat's height as the road's top anywhere (Road's default)
        def top_near(self, x, y, reach_x, reach_y):
            return self.max_height()

    everywhere = Tire(tire.params, name="bound_cleat_everywhere", road=EverywhereTop(x0=0.0, height_m=0.01, width=0.02))
    k_everywhere = next(a for a in everywhere.flat.arrays if a.name == "tread").kernel
    per = arr.count // 60
    names = [tire.flat.input_names[i] for i in arr.umap]
    u0 = tire.flat.input_defaults[arr.umap].copy()
    rng = np.random.default_rng(3)
    radius = tire.unloaded_radius
    proven = clear = clear_proven = near = near_proven = away = 0
    for _ in range(3000):
        seg = int(rng.integers(60))
        q = np.zeros(k.nq)
        for node in (0, 7):
            q[node:node + 3] = rng.uniform(-0.01, 0.01, 3)
            q[node + 2] = rng.uniform(-0.03, 0.01)
            q[node + 3] = rng.uniform(-0.15, 0.15)
            q[node + 4:node + 7] = rng.uniform(-0.008, 0.008, 3)
        rot = rim_rotation(rng.uniform(-0.09, 0.09), rng.uniform(-0.21, 0.21), rng.uniform(0, 2 * math.pi))
        u = u0.copy()
        values = {"rim_pos_x": rng.uniform(-rim_x, rim_x), "rim_pos_y": 0.0,
                  "rim_pos_z": radius + rng.uniform(-0.04, 0.3)}
        values.update({f"rim_rot_{i + 1}{j + 1}": rot[i, j] for i in range(3) for j in range(3)})
        for key, value in values.items():
            u[names.index(key)] = value
        params = arr.params[seg * per:(seg + 1) * per]
        args = lambda p: [q, np.zeros(k.nq), np.zeros(k.nq), [], [], np.zeros(len(k.mode_names)), u, p, 0.0,  # noqa: E731
                          [1, 1, 1, 1, 1, 2.5e-4]]
        bound = float(k.bound(*args(params[0])))
        bound_everywhere = float(k_everywhere.bound(*args(params[0])))
        if abs(values["rim_pos_x"]) > 0.6:            # the tips cannot reach the cleat: the ground is the top
            away += 1
            assert bound == pytest.approx(bound_everywhere - 0.01, abs=1e-12)
        elif abs(values["rim_pos_x"]) < 0.3:
            assert bound == bound_everywhere
        pens = np.array([float(k.active(*args(p))) for p in params])
        if bound <= 0:
            proven += 1
            assert pens.max() <= 0.0, (bound, pens.max())
        if pens.max() < -0.1:
            clear += 1
            clear_proven += bound <= 0
        elif pens.max() < -0.05:
            near += 1
            near_proven += bound <= 0
    assert proven > 1000 and clear > 500 and clear_proven > 0.8 * clear, (proven, clear, clear_proven)
    assert away > (1000 if rim_x > 0.6 else -1)
    # along the section's own axes the shoulders' lateral offset counts with the torsion and camber: segments
    # 5-10 cm off the road are proven too (with the offsets counted in any direction: 34 of 150)
    assert near > 100 and near_proven > 0.8 * near, (near, near_proven)


@pytest.mark.parametrize("kind", ["cleat", "grid"])
def test_segment_bound_leaves_the_rolling_tire_the_same_bits(kind):
    """Rolled over a cleat, or a bilinear grid road with a 10 mm step of the cleat's width, the tire whose
    blocks are screened a segment at a time (the road declares its highest point, and the cleat its height
    where it is) gives the same hub wrench and block outputs, bit for bit, as the one that checks every block
    (a road without a declared maximum)."""
    from ftcas.road import GridRoad

    class UnboundedCleat(Cleat):
        def max_height(self):
            return None

    class UnboundedGrid(GridRoad):
        def max_height(self):
            return None

    x_grid = np.arange(0.0, 1.5, 0.005)
    step = {"heights": np.where(np.abs(x_grid - 0.5) < 0.011, 0.01, 0.0)[:, None], "x0": 0.0, "dx": 0.005}
    roads = {"cleat": (Cleat(x0=0.5, height_m=0.01, width=0.02), UnboundedCleat(x0=0.5, height_m=0.01, width=0.02)),
             "grid": (GridRoad(**step), UnboundedGrid(**step))}[kind]
    base = Tire.from_file(PASSENGER, segments=60, shapes=3, blocks=15, strips=5).params
    results = []
    for road, name in zip(roads, (f"{kind}_by_segment", f"{kind}_by_block")):
        tire = Tire(base, name=name, road=road)
        assert (next(a for a in tire.flat.arrays if a.name == "tread").kernel.bound is None) == (road.max_height() is None)
        n, h = 300, 2.5e-4
        deflection, U = _rolling_path(tire, RollingCase(10.0, alpha_deg=1.0, load=LOAD), n, h)
        inst = press(tire, deflection, increments=10)
        inst.initialize()
        pressed = (inst.time, inst.x, inst.v, inst.modes, inst.inputs)
        results.append(inst.simulate(n, h, u=U, record_x=True, record_outputs=True))
        if name.endswith("by_segment"):
            # the hub wrench alone, as a host reads it (the far elements' activity from the step's end check)
            hub = [o for o in tire.flat.global_output_names if o.startswith("hub_")]
            t, x, v, modes, u = pressed
            inst.reset(t=t, x=x, v=v, modes=modes, u=u)
            inst.initialize()
            alone = inst.simulate(n, h, u=U, record_x=False, record_outputs=hub)
    by_segment, by_block = results
    assert np.array_equal(by_segment.x, by_block.x) and np.array_equal(by_segment.y, by_block.y)
    for o in hub:
        assert np.array_equal(alone.output(o), by_block.output(o)), o
    assert np.ptp(by_segment.output("hub_force_z")) > 100.0       # the cleat was met
