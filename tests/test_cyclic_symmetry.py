"""The tire ring's cyclic symmetry: rolled on by one segment the tire is the same model with every
per-segment element one segment further round (physics: rotational invariance of the discretised tire on a
flat road), and the compiled step's use of it (LU factors kept while the contact patch moves on, solved in the
shifted numbering) changes the rolling result only within the Newton tolerance."""
import dataclasses
import math

import numpy as np
import pytest

from ftcas.discretize.scheme import NewtonOptions
from ftcas.errors import ModelError, SimulationError
from ftcas.rigs.benchmark import HUB_WRENCH, Rolling, prepare
from ftcas.rigs.loading import load_deflection, press
from ftcas.runtime.native import CompiledModel, Instance, compile_model
from ftcas.tire.model import Tire
from helpers import ROOT

PASSENGER = ROOT / "models" / "passenger_205_55R16.tir"


def _dense(flat, values):
    out = np.zeros((flat.nx, flat.nx))
    out[np.repeat(np.arange(flat.nx), np.diff(flat.jac_rowptr)), flat.jac_colind] = values
    return out


def _rotation_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _with_rotation(flat, u, rot):
    u = u.copy()
    for i in range(3):
        for j in range(3):
            u[flat.input_names.index(f"rim_rot_{i + 1}{j + 1}")] = rot[i, j]
    return u


@pytest.fixture(scope="module")
def loaded():
    """The passenger tire pressed onto a flat road under 4.5 kN (the tread in contact, the side walls' sliders
    where the press left them), rolling velocities at random."""
    tire = Tire.from_file(PASSENGER, segments=60, shapes=2, blocks=24, strips=8)
    d = load_deflection(tire, [4500.0])[0].deflection_m
    inst = press(tire, d, increments=8)
    rng = np.random.default_rng(11)
    x = inst.x + rng.normal(scale=2e-5, size=tire.flat.nx) * tire.flat.nominal   # a state of no symmetry
    v = rng.normal(scale=0.05, size=tire.flat.nq)
    u = tire.inputs(rim_pos_z=tire.unloaded_radius - d, rim_vel_x=3.0, rim_omega_y=10.0)
    return tire, inst, x, v, u


def test_the_tire_declares_its_ring_symmetry(loaded):
    tire = loaded[0]
    f = tire.flat
    sym = f.symmetry
    assert sym is not None and sym.period == 60, f.symmetry_note
    names = f.var_names
    assert names[sym.perm[names.index("belt[0].w")]] == "belt[1].w"
    assert names[sym.perm[names.index("belt[59].a2")]] == "belt[0].a2"
    assert names[sym.perm[names.index("hysteresis[7].radial_slider")]] == "hysteresis[8].radial_slider"
    assert sorted(sym.perm) == list(range(f.nx))
    assert f.layout("tread").sym_shift == 24 and f.layout("belt").sym_shift == 1
    assert all(lay.sym_shift == 1 for lay in f.fused)
    # the phase: where the road's downward normal meets the belt, at node angle pi / 2 for an upright rim
    assert sym.phase_of(loaded[4]) == pytest.approx(math.pi / 2, abs=1e-12)


def test_rolled_on_by_one_segment_the_tire_is_the_same(loaded):
    """With the rim turned by one segment angle about its axis and every element's unknowns, velocities and
    modes taken from its neighbour one segment ahead, every node sits where its neighbour sat: the residual and
    step Jacobian are the original ones in the permuted numbering (to rounding), and the declared phase has
    fallen by one step, as the compiled step assumes."""
    tire, inst, x, v, u = loaded
    f = tire.flat
    sym = f.symmetry
    seg = 2 * math.pi / sym.period
    perm = sym.perm
    x_b, v_b = x[perm], v[perm[: f.nq]]
    modes = inst.modes
    modes_b = modes.copy()
    for lay in f.arrays:
        nm = len(lay.kernel.mode_names)
        if nm and lay.sym_shift:
            block = modes[lay.mode_off: lay.mode_off + lay.count * nm].reshape(lay.count, nm)
            modes_b[lay.mode_off: lay.mode_off + lay.count * nm] = np.roll(block, -lay.sym_shift, axis=0).ravel()
    contact = [i for i, n in enumerate(f.mode_names) if n.endswith(".contact")]
    assert (modes[contact] > 0).sum() > 20
    u_b = _with_rotation(f, u, _rotation_y(seg))
    c = (1.0, 2e3, 0.0, 1.0, 1.0)
    r_a, j_a = inst.evaluate(x, v, u=u, modes=modes, t=0.1, c=c, h=2e-4)
    r_b, j_b = inst.evaluate(x_b, v_b, u=u_b, modes=modes_b, t=0.1, c=c, h=2e-4)
    # rounding: at each node the belt links' tensions of some 800 N cancel to a few newton (the last link's
    # angle is 2 pi, not 0), which leaves 2e-7 N; a one-segment slip of anything would leave newtons
    assert np.abs(r_a).max() > 5.0
    np.testing.assert_allclose(r_b, r_a[perm], rtol=1e-9, atol=1e-6)
    J_a, J_b = _dense(f, j_a), _dense(f, j_b)
    np.testing.assert_allclose(J_b, J_a[np.ix_(perm, perm)], rtol=1e-8, atol=1e-10 * np.abs(J_a).max())
    d = sym.phase_of(u_b) - sym.phase_of(u)
    assert d == pytest.approx(-seg, abs=1e-12)
    assert not np.allclose(r_b, r_a, atol=1e-3)               # the state itself is no symmetric one


def test_kept_factors_follow_the_patch_and_the_result_stays():
    """The rt set rolling over the cleat for 0.4 s from one pressed state: with the symmetry the step keeps its
    factors until the cleat or the start's transient wears them out (a factorisation in 17 steps instead of one in
    4), with the hub forces as close to a 1e-12 roll as without it (0.48 against 0.76 N)."""
    case = prepare(PASSENGER, "rt", segments=60, shapes=3, blocks=15, strips=5, h=2.5e-4, duration=0.4)
    flat = case.tire.flat
    assert flat.symmetry is not None
    plain = dataclasses.replace(flat, newton=dataclasses.replace(flat.newton, cyclic_reuse_steps=0))
    other = Rolling("plain", case.tire, Instance(compile_model(plain)), case.pressed, case.inputs, case.h)
    res_sym, _, st_sym = case.roll(1e-5)
    res_plain, _, st_plain = other.roll(1e-5)
    ref, _, _ = other.roll(1e-12)
    steps = st_sym["steps"]
    assert steps == st_plain["steps"] == len(case.inputs)
    # (0.060 against 0.24 factorisations a step, 3.05 against 3.04 iterations)
    assert st_sym["factorizations"] < 0.4 * st_plain["factorizations"]
    assert st_sym["newton_iterations"] / steps < 1.05 * st_plain["newton_iterations"] / steps

    def worst(res):
        return max(float(np.max(np.abs(res.output(k) - ref.output(k)))) for k in HUB_WRENCH[:3])

    fz = ref.output("hub_force_z")
    assert fz.max() - fz.min() > 500.0                        # the cleat was met
    assert worst(res_sym) < 1.2 and worst(res_plain) < 1.2


def test_a_fine_ring_keeps_one_set_of_factors():
    """The rt set at 120 segments over the cleat (0.2 s): a step is never more than half a segment, 1.5 degrees of
    the ring, from a set's phase, so factors that stop serving are stale and replaced, not kept as a second set
    (NewtonOptions.cyclic_second_set_angle). With a second set a quarter segment off, the steps, a quarter segment
    apart, alternate between the sets, and past the cleat each stale set is refactored in turn: 0.100 against
    0.153 factorisations a step and 3.05 against 3.10 iterations, the hub forces 0.05 against 0.10 N from a 1e-12
    roll."""
    case = prepare(PASSENGER, "rt", segments=120, shapes=3, blocks=15, strips=5, h=2.5e-4, duration=0.2)
    flat = case.tire.flat
    assert flat.newton.cyclic_second_set_angle == pytest.approx(2 * math.pi / 240)

    def rolling(**newton):
        model = dataclasses.replace(flat, newton=dataclasses.replace(flat.newton, **newton))
        return Rolling("variant", case.tire, Instance(compile_model(model)), case.pressed, case.inputs, case.h)

    res_one, _, st_one = case.roll(1e-5)
    res_two, _, st_two = rolling(cyclic_second_set_angle=0.25 * 2 * math.pi / 120).roll(1e-5)
    ref, _, _ = rolling(cyclic_reuse_steps=0).roll(1e-12)
    assert st_one["factorizations"] < 0.8 * st_two["factorizations"]
    assert st_one["newton_iterations"] < 1.02 * st_two["newton_iterations"]

    def worst(res):
        return max(float(np.max(np.abs(res.output(k) - ref.output(k)))) for k in HUB_WRENCH[:3])

    fz = ref.output("hub_force_z")
    assert fz.max() - fz.min() > 500.0                        # the cleat was met
    assert worst(res_one) < 1.2 and worst(res_two) < 1.2, (worst(res_one), worst(res_two))


def test_a_second_set_angle_must_be_an_angle(loaded):
    for bad in (-0.01, float("nan"), float("inf"), True, "0.02"):
        with pytest.raises(ModelError, match="cyclic_second_set_angle"):
            NewtonOptions(cyclic_second_set_angle=bad)
    # model data built past the options' check (a host's own C data) are refused when an instance is made
    tire, inst = loaded[:2]
    newton = NewtonOptions()
    object.__setattr__(newton, "cyclic_second_set_angle", float("nan"))
    flat = dataclasses.replace(tire.flat, newton=newton)
    with pytest.raises(SimulationError, match="newton_cyclic_second_set_angle must be a finite angle"):
        Instance(CompiledModel(flat, inst.model.library, True, 0.0))


def test_a_symmetry_the_arrays_do_not_have_is_refused(loaded):
    tire = loaded[0]
    system = Tire(tire.params, name="broken").system
    with pytest.raises(ModelError, match=r"does not carry sidewall\[0\] onto sidewall\[0\]"):
        system.cyclic_symmetry(60, {"belt": 1}, {"rim_rot_33": 1.0}, {"rim_rot_31": -1.0})
        system.flatten()
    system.cyclic_symmetry(60, {"belt": 1}, {"rim_rot_33": 1.0}, {"rim_rot_31": -1.0}, required=False)
    flat = system.flatten()
    assert flat.symmetry is None and "sidewall[0]" in flat.symmetry_note
    with pytest.raises(ModelError, match="reads 'rim_angle', which is no input"):
        system.cyclic_symmetry(60, {}, {"rim_angle": 1.0}, {"": 1.0})
        system.flatten()
    with pytest.raises(ModelError, match="tread has 1440 elements, not 2 per period step x 60"):
        system.cyclic_symmetry(60, {"tread": 2}, {"rim_rot_33": 1.0}, {"rim_rot_31": -1.0})
    with pytest.raises(ModelError, match="cyclic_reuse_steps"):
        NewtonOptions(cyclic_reuse_steps=-1)


def test_a_free_rim_turned_by_one_segment_is_the_same():
    """On a free rim (a vehicle's wheel) the phase takes the rim's spin angle, an unknown the symmetry leaves in
    place: the tire pressed into the road (the rim 15 mm down from its start, a random state about it), its spin
    turned on by one segment angle and every element's unknowns from its neighbour, has the same residual and
    Jacobian in the permuted numbering and a phase one step lower; in a quarter car the tire keeps it (the body,
    suspension and guide stay in place), in a half car (two rings in one system) the system has none."""
    from ftcas.vehicle.setups import half_car, quarter_car, study_tire
    params = study_tire(PASSENGER, segments=60, blocks=15)
    tire = Tire(params, free_rim=True)
    f = tire.flat
    sym = f.symmetry
    assert sym is not None, f.symmetry_note
    spin = f.var_names.index("rim[0].spin")
    assert list(sym.phase_unknowns) == [spin] and sym.perm[spin] == spin
    rng = np.random.default_rng(3)
    x = f.x_start + rng.normal(scale=1e-5, size=f.nx) * f.nominal
    x[f.var_names.index("rim[0].z")] -= 0.015
    x[spin] = 0.3
    seg = 2 * math.pi / sym.period
    x_b = x[sym.perm]
    x_b[spin] = x[spin] + seg
    v = rng.normal(scale=0.05, size=f.nq)
    u = f.input_defaults.copy()
    inst = tire.compiled.instance()
    modes = f.mode_start.copy()
    r_a, j_a = inst.evaluate(x, v, u=u, modes=modes, t=0.0)
    r_b, j_b = inst.evaluate(x_b, v[sym.perm[: f.nq]], u=u, modes=modes, t=0.0)
    assert np.abs(r_a).max() > 100.0                         # pressed into the road
    np.testing.assert_allclose(r_b, r_a[sym.perm], rtol=1e-9, atol=1e-6)
    J_a, J_b = _dense(f, j_a), _dense(f, j_b)
    np.testing.assert_allclose(J_b, J_a[np.ix_(sym.perm, sym.perm)], rtol=1e-8, atol=1e-10 * np.abs(J_a).max())
    assert sym.phase_of(u, x_b) - sym.phase_of(u, x) == pytest.approx(-seg, abs=1e-12)
    quarter = quarter_car(params).flat
    assert quarter.symmetry is not None and quarter.symmetry.period == 60
    assert half_car(study_tire(PASSENGER, segments=24, blocks=10)).flat.symmetry is None


def test_a_quarter_car_keeps_two_sets_of_factors():
    """A quarter car over a cleat at 60 km/h: on its free rim the kept factors stop contracting half a segment
    from their phase, so the step keeps the set it replaced as a second one, which serves the phases between;
    with the symmetry fewer factorisations and iterations, the body's acceleration as close to a 1e-12 run as
    without (0.2 s: 0.14 against 0.36 factorisations a step, 3.24 against 3.52 iterations, 1.6e-5 against
    3.7e-5 m/s^2 of a 2.5 m/s^2 swing)."""
    from ftcas.road import Cleat
    from ftcas.vehicle.setups import quarter_car, study_tire
    vm = quarter_car(study_tire(PASSENGER, segments=60, blocks=15), road=Cleat(x0=1.5, height_m=0.01, width=0.02),
                     speed=60 / 3.6)
    f = vm.flat
    assert f.symmetry is not None
    h, n = 2.5e-4, 800
    inst = vm.start(h, run_in=0.02)
    state = (inst.time, inst.x.copy(), inst.v.copy(), inst.modes.copy(), inst.inputs.copy())
    rows = vm.input_rows(state[0] + h * np.arange(1, n + 1))
    plain = Instance(compile_model(dataclasses.replace(f, newton=dataclasses.replace(f.newton, cyclic_reuse_steps=0))))

    def run(instance, tol):
        instance.reset(t=state[0], x=state[1], v=state[2], modes=state[3], u=state[4])
        instance.initialize()
        instance.set_newton_tolerance(tol)
        before = instance.stats()
        res = instance.simulate(n, h, u=rows, record_x=False, record_outputs=["body_acceleration"])
        after = instance.stats()
        return res.output("body_acceleration"), {k: after[k] - before[k] for k in ("factorizations", "newton_iterations")}

    acc_sym, st_sym = run(inst, 1e-5)
    acc_plain, st_plain = run(plain, 1e-5)
    acc_ref, _ = run(plain, 1e-12)
    assert np.ptp(acc_ref) > 1.0                              # the cleat shook the body (m/s^2)
    assert st_sym["factorizations"] < 0.5 * st_plain["factorizations"]
    assert st_sym["newton_iterations"] < 0.95 * st_plain["newton_iterations"]
    err_sym, err_plain = np.abs(acc_sym - acc_ref).max(), np.abs(acc_plain - acc_ref).max()
    assert err_sym < 2 * err_plain + 1e-4, (err_sym, err_plain)
