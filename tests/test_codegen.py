"""Generated C against the symbolic model: residuals, exact Jacobians, mass, code size, determinism."""
import casadi as ca
import numpy as np
import pytest

from ftcas.generators.c_kernels import kernel_source
from ftcas.modeling.component import Component
from ftcas.modeling.elements import PointMass, SpringDamper
from ftcas.runtime.native import compile_model
from helpers import example, oscillator
from test_convergence import pendulum, series_springs, standard_linear_solid

class CrankSpring(Component):
    """A crank pin on a carriage, held by a stiffening spring-damper to a fixed point: a force at a point moved
    non-linearly by two ports' dofs (carriage x, y and turn; the crank's arc, length change and tilt)."""

    def define(self, e) -> None:
        r = e.parameter("r", 0.05, unit="m", positive=True)
        k = e.parameter("k", 4.0e3, unit="N/m", positive=True)
        k3 = e.parameter("k3", 2.0e7, unit="N/m^3", min=0.0)
        d = e.parameter("d", 3.0, unit="N s/m", min=0.0)
        a, b = e.port("a", 3), e.port("b", 3)
        q, v = ca.vertcat(a.q, b.q), ca.vertcat(a.v, b.v)
        turn = a.q[2] + b.q[0] / r
        arm = (r + b.q[1]) * ca.vertcat(ca.sin(turn), ca.cos(turn) * ca.cos(b.q[2]), ca.cos(turn) * ca.sin(b.q[2]))
        pin = ca.vertcat(a.q[0], a.q[1], 0.0) + arm
        s = pin - ca.DM([0.01, 0.04, 0.002])
        force = -(k + k3 * ca.sumsqr(s)) * s - d * ca.jtimes(pin, q, v)
        if self.options["at"]:
            e.apply_at((a, b), pin, force)
        else:
            for port in (a, b):
                e.apply(port, ca.mtimes(ca.jacobian(pin, port.q).T, force))


class ThreeDofs(Component):
    """Three dofs of mass m (nominal 10 mm), exposed as port x."""

    def define(self, e) -> None:
        m = e.parameter("m", 1.0, unit="kg", positive=True)
        e.expose("x", *[e.dof(f"x{i}", mass=m, nominal=1e-2) for i in range(3)])


def crank(at: bool = True):
    from ftcas.modeling.system import System
    sys_ = System("crank" if at else "crank_plain")
    pin = sys_.add("pin", CrankSpring(at=at))
    for name, m in (("a", 0.4), ("b", 0.1)):
        sys_.connect(pin.port(name), sys_.add(name, ThreeDofs(), m=m).port("x"))
    return sys_


SYSTEMS = {
    "point_force": crank,
    "chain": lambda: example("spring_chain", n=7, d=3.0, k3=2.0e9),
    "ring": lambda: example("ring_of_masses", n=12, d=0.2),
    "maxwell": standard_linear_solid,
    "algebraic": series_springs,
    "pendulum": pendulum,
    "duffing": lambda: oscillator(k3=1e6, d=0.1, name="duffing"),
}
BLOCKS = {"q": (1, 0, 0, 0, 0), "v": (0, 1, 0, 0, 0), "z": (0, 0, 0, 1, 0), "w": (0, 0, 0, 0, 1)}


def _point(flat, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(scale=0.005, size=flat.nx)
    v = rng.normal(scale=0.3, size=flat.nq)
    return x, v


def _dense(flat, values):
    out = np.zeros((flat.nx, flat.nx))
    out[np.repeat(np.arange(flat.nx), np.diff(flat.jac_rowptr)), flat.jac_colind] = values
    return out


@pytest.fixture(scope="module", params=sorted(SYSTEMS))
def model(request):
    flat = SYSTEMS[request.param]().flatten()
    return flat, compile_model(flat).instance()


def test_c_residual_matches_casadi(model):
    flat, inst = model
    for seed in range(3):
        x, v = _point(flat, seed)
        r_c, _ = inst.evaluate(x, v, t=0.3)
        r_sym = flat.evaluate(x, v, t=0.3)
        np.testing.assert_allclose(r_c, r_sym, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(r_sym).max()))
        # the residual-only kernels (the Newton iterations that keep their factors) give the same residual
        r_only, _ = inst.evaluate(x, v, t=0.3, jacobian=False)
        np.testing.assert_allclose(r_only, r_c, rtol=1e-14, atol=1e-14 * max(1.0, np.abs(r_c).max()))


def test_c_jacobian_matches_symbolic_and_finite_differences(model):
    flat, inst = model
    x, v = _point(flat, 7)
    X, V = ca.SX.sym("x", flat.nx), ca.SX.sym("v", flat.nq)
    r = flat.residual_function(X, V, np.zeros(flat.nq), flat.input_defaults, flat.mode_start, flat.param_vector(), 0.3)
    sym = {"q": ca.jacobian(r, X[: flat.nq]) if flat.nq else None, "v": ca.jacobian(r, V) if flat.nq else None,
           "z": ca.jacobian(r, X[flat.nq:flat.nq + flat.nz]) if flat.nz else None,
           "w": ca.jacobian(r, X[flat.nq + flat.nz:]) if flat.nw else None}
    cols = {"q": slice(0, flat.nq), "v": slice(0, flat.nq), "z": slice(flat.nq, flat.nq + flat.nz),
            "w": slice(flat.nq + flat.nz, flat.nx)}
    for name, c in BLOCKS.items():
        if sym[name] is None:
            continue
        _, jac = inst.evaluate(x, v, t=0.3, c=c)
        j_c = _dense(flat, jac)[:, cols[name]]
        j_sym = np.asarray(ca.Function("j", [X, V], [sym[name]])(x, v))
        scale = max(1.0, np.abs(j_sym).max())
        np.testing.assert_allclose(j_c, j_sym, rtol=1e-12, atol=1e-12 * scale)
        # central differences of the compiled residual itself
        fd = np.zeros_like(j_c)
        for k in range(j_c.shape[1]):
            xp, xm, vp, vm = x.copy(), x.copy(), v.copy(), v.copy()
            step = 1e-6
            if name == "v":
                vp[k] += step
                vm[k] -= step
            else:
                xp[cols[name].start + k] += step
                xm[cols[name].start + k] -= step
            fd[:, k] = (inst.evaluate(xp, vp, t=0.3, jacobian=False)[0]
                        - inst.evaluate(xm, vm, t=0.3, jacobian=False)[0]) / (2 * step)
        np.testing.assert_allclose(j_c, fd, rtol=1e-5, atol=1e-6 * scale)


def test_mass_values_match_symbolic(model):
    flat, inst = model
    dense = np.zeros((flat.nx, flat.nx))
    dense[np.repeat(np.arange(flat.nx), np.diff(flat.mass_rowptr)), flat.mass_colind] = inst.mass_values()
    nqz = flat.nq + flat.nz
    np.testing.assert_allclose(dense[:nqz, :nqz], flat.mass_matrix(), rtol=1e-15)


def test_generated_code_does_not_grow_with_element_count():
    small = example("ring_of_masses", n=60).flatten()
    large = example("ring_of_masses", n=360).flatten()
    assert kernel_source(small) == kernel_source(large)
    a, b = compile_model(small), compile_model(large)
    assert a.library == b.library and b.cached
    assert large.nx == 360 and small.nx == 60


def test_identical_inputs_give_identical_bits():
    flat = example("ring_of_masses", n=30, d=0.5).flatten()
    model = compile_model(flat)
    rng = np.random.default_rng(3)
    x0 = rng.normal(scale=1e-3, size=flat.nx)
    runs = []
    for _ in range(2):
        inst = model.instance()
        inst.reset(x=x0)
        inst.initialize()
        runs.append(inst.simulate(300, 1e-4))
    assert np.array_equal(runs[0].x, runs[1].x) and np.array_equal(runs[0].g, runs[1].g)
    # interleaved instances do not disturb each other
    i1, i2 = model.instance(), model.instance()
    for inst in (i1, i2):
        inst.reset(x=x0)
        inst.initialize()
    for _ in range(300):
        i1.step(1e-4)
        i2.step(1e-4)
    assert np.array_equal(i1.x, runs[0].x[-1]) and np.array_equal(i2.x, runs[0].x[-1])


class InertiaThroughAcceleration(Component):
    """A point mass whose inertia is written as a force -m a (the form rotating-frame inertia takes)."""

    def define(self, e):
        m = e.parameter("m", 1.0, positive=True)
        x = e.dof("x", nominal=1e-3)
        e.expose("x", x)
        e.apply(x, -m * x.a)
        e.output("kinetic_energy", 0.5 * m * x.v ** 2)


def test_state_dependent_inertia_through_accelerations():
    """Inertia given through a (not the constant mass matrix) gives the same motion and an exact d/da block."""
    from ftcas.modeling.system import System

    def chain(mass_component):
        s = System("chain_a" if mass_component is InertiaThroughAcceleration else "chain_m")
        masses = s.add("mass", mass_component(), count=3, m=0.7)
        springs = s.add("spring", SpringDamper(), count=4, k=900.0, k3=1e7)
        s.connect(springs.port("a")[1:], masses.port("x"))
        s.connect(springs.port("b")[:-1], masses.port("x"))
        s.ground(springs.port("a")[0])
        s.ground(springs.port("b")[-1])
        return s

    results = []
    for comp in (PointMass, InertiaThroughAcceleration):
        flat = chain(comp).flatten()
        inst = compile_model(flat).instance()
        inst.reset(x=[0.01, -0.004, 0.002])
        inst.initialize()
        results.append(inst.simulate(500, 1e-3).x)
        if comp is InertiaThroughAcceleration:
            assert flat.depends_on_acceleration
            a = np.array([0.3, -0.2, 0.5])
            _, jac = inst.evaluate(np.zeros(3), np.zeros(3), a=a, c=(0, 0, 1, 0, 0))
            np.testing.assert_allclose(_dense(flat, jac), 0.7 * np.eye(3), rtol=1e-14)
    np.testing.assert_allclose(results[1], results[0], rtol=1e-10, atol=1e-14)


def test_selected_global_outputs_alone():
    """ftcas_select_outputs: recording some global outputs evaluates only the elements that feed them
    (the others come out NaN), and those recorded are the same bits as with everything recorded."""
    from ftcas.errors import SimulationError
    flat = oscillator(k3=1e6, d=0.1, name="duffing").flatten()
    model = compile_model(flat)
    runs = {}
    for record in ("global", ["kinetic_energy"]):
        inst = model.instance()
        inst.reset(x=np.full(flat.nx, 0.01))
        inst.initialize()
        runs[str(record)] = inst.simulate(200, 1e-3, record_x=False, record_outputs=record)
    full, some = runs["global"], runs["['kinetic_energy']"]
    assert np.array_equal(full.output("kinetic_energy"), some.output("kinetic_energy"))
    assert np.all(np.isnan(some.output("potential_energy"))) and np.all(np.isfinite(full.output("potential_energy")))
    assert np.ptp(full.output("kinetic_energy")) > 0
    # the selection holds for that run only
    _, g = inst.outputs()
    assert np.all(np.isfinite(g))
    with pytest.raises(SimulationError, match="no global output"):
        inst.simulate(1, 1e-3, record_outputs=["kinetic_energy", "nonsense"])


class Stop(Component):
    """A contact spring under a mass: pushes up with k pen once the mass is ``gap`` below its start, with
    activity screening (option ``margin``: 0, none)."""

    def define(self, e):
        gap = e.parameter("gap", 0.01, unit="m")
        k = e.parameter("k", 2e5, unit="N/m", positive=True)
        x = e.port("x")
        pen = -x.q - gap
        e.active_when(pen, margin=float(self.options.get("margin", 0.0)), vanishing="all")
        force = ca.if_else(pen > 0, k * pen, 0.0)
        e.apply(x, force)                                        # pen grows downwards: the force pushes up
        e.output("force", force)


def test_activity_screening_is_exact():
    """Elements screened out of a step (further than their margin from contact at its start) are looked
    at again at its end, and the step is redone with everyone if one came into action: masses falling at
    up to 8 m/s, 8 mm per step against a 1 mm margin, onto stops at different gaps, bounce exactly as
    without screening (same bits), and the contact forces recorded as global sums too."""
    from ftcas.modeling.system import System

    def drop(margin):
        s = System(f"drops_{int(margin * 1e6)}")
        masses = s.add("mass", PointMass(), count=6, m=0.5)
        stops = s.add("stop", Stop(margin=margin), count=6, gap=np.linspace(0.002, 0.03, 6))
        s.connect(stops.port("x"), masses.port("x"))
        s.output("stop_force", stops, "force")
        return s.flatten()

    runs = []
    for margin in (0.0, 1e-3):
        flat = drop(margin)
        inst = compile_model(flat).instance()
        inst.reset(x=np.zeros(6), v=-np.linspace(1.0, 8.0, 6))
        inst.initialize()
        runs.append((inst.simulate(400, 1e-3, record_outputs="global"), inst.stats()))
    (plain, _), (screened, stats) = runs
    assert np.array_equal(plain.x, screened.x) and np.array_equal(plain.g, screened.g)
    assert stats["screening_redos"] > 0                          # the redo is what keeps it exact
    assert plain.output("stop_force").max() > 1000.0            # every mass hits its stop and bounces
    assert np.all(plain.x.min(axis=0) < -np.linspace(0.002, 0.03, 6))
    assert np.all(plain.x[-1] > plain.x.min(axis=0)) and np.all(plain.x[-1] - plain.x[-2] > 0)


def test_elements_dropped_from_the_iterations_change_no_bit():
    """A near element found more than a twentieth of its margin out of action leaves the rest of the step's
    iterations and is looked at again at its end with the far ones: masses on stiff cubic springs (several
    Newton iterations a step) swing to within 0.1-0.9 mm of their stops (inside the 1 mm margin, well out of
    action: dropped) or onto them (contact), and every state bit and contact force is the one of the run
    without screening, with fewer activity checks."""
    from ftcas.modeling.system import System

    amplitude = 5e-3
    gaps = amplitude + np.array([-2e-3, -0.5e-3, 0.1e-3, 0.3e-3, 0.6e-3, 0.9e-3, 4e-3, 8e-3])

    def swings(margin):
        s = System(f"swings_{int(margin * 1e6)}")
        masses = s.add("mass", PointMass(), count=len(gaps), m=0.2)
        springs = s.add("spring", SpringDamper(), count=len(gaps), k=2e4, k3=4e9)
        stops = s.add("stop", Stop(margin=margin), count=len(gaps), gap=gaps, k=5e5)
        s.ground(springs.port("a"))
        s.connect(springs.port("b"), masses.port("x"))
        s.connect(stops.port("x"), masses.port("x"))
        s.output("stop_force", stops, "force")
        return s.flatten()

    runs = []
    for margin in (0.0, 1e-3):
        inst = compile_model(swings(margin)).instance()
        inst.reset(x=amplitude * np.ones(len(gaps)), v=np.zeros(len(gaps)))      # let go above: swings to -5 mm
        inst.initialize()
        inst.set_newton_tolerance(1e-10)
        runs.append((inst.simulate(600, 2e-4, record_outputs=["stop_force"]), inst.stats()))
    (plain, plain_stats), (screened, stats) = runs
    assert np.array_equal(plain.x, screened.x) and np.array_equal(plain.g, screened.g)
    assert plain_stats["newton_iterations"] >= 3 * plain_stats["steps"]     # the iterations the drop spares
    closest = plain.x.min(axis=0) + gaps                       # > 0: the mass stayed this far from its stop
    assert np.all(closest[:2] < 0) and np.all((closest[2:6] > 5e-5) & (closest[2:6] < 1e-3))
    # the two that touch press in as deep as the swing's energy takes them: U(A) = U(-gap - pen) + k pen^2 / 2
    from scipy.optimize import brentq
    spring_energy = lambda x: 0.5 * 2e4 * x ** 2 + 0.25 * 4e9 * x ** 4
    for i in (0, 1):
        deepest = brentq(lambda pen: spring_energy(-gaps[i] - pen) + 0.5 * 5e5 * pen ** 2 - spring_energy(amplitude),
                         0.0, amplitude)
        assert -closest[i] == pytest.approx(deepest, rel=0.05)
    assert stats["activity_checks"] < 0.75 * plain_stats["activity_checks"]


class LatchedStop(Component):
    """The stop, but once it has touched (a mode, set after each step) it stays in action: declared with
    ``active_if`` (option ``by_mode``) or by the same rule written into the activity expression."""

    def define(self, e):
        gap = e.parameter("gap", 0.01, unit="m")
        k = e.parameter("k", 2e5, unit="N/m", positive=True)
        x = e.port("x")
        touched = e.mode("touched", 0.0)
        pen = -x.q - gap
        if self.options.get("by_mode"):
            e.active_when(pen, margin=1e-3, vanishing="all", active_if=touched)
        else:
            e.active_when(ca.if_else(touched > 0.5, 1.0, pen), margin=1e-3, vanishing="all")
        force = ca.if_else(pen > 0, k * pen, 0.0)
        e.update(touched, ca.if_else(pen > 0, 1.0, touched))
        e.apply(x, force)
        e.output("force", force)


class BadLatch(Component):
    """active_if given a symbol that is not one of its modes."""

    def define(self, e):
        x = e.port("x")
        e.active_when(-x.q, active_if=ca.SX.sym("not_a_mode"))
        e.apply(x, -x.q)


def test_activity_by_mode_is_the_activity_expression():
    """An element active by a mode (a tread block that touched the road) is not checked while that mode is
    set; the run is the same, bit for bit, as with the rule inside the activity expression. The kernel
    tells the step which rates it reads (a stop reads neither velocities nor accelerations, a damper the
    velocities); a non-mode active_if is a ModelError."""
    from ftcas.errors import ModelError
    from ftcas.modeling.system import System

    runs = []
    for by_mode in (False, True):
        s = System(f"latched_{int(by_mode)}")
        masses = s.add("mass", PointMass(), count=4, m=0.5)
        stops = s.add("stop", LatchedStop(by_mode=by_mode), count=4, gap=np.linspace(0.002, 0.02, 4))
        s.connect(stops.port("x"), masses.port("x"))
        s.output("stop_force", stops, "force")
        flat = s.flatten()
        kernel = next(k for k in flat.kernels if k.name == "LatchedStop")
        assert kernel.active_mode == (kernel.mode_names.index("touched") if by_mode else -1)
        assert kernel.rates_read == 0
        inst = compile_model(flat).instance()
        inst.reset(x=np.zeros(4), v=-np.linspace(1.0, 4.0, 4))
        inst.initialize()
        runs.append(inst.simulate(300, 1e-3, record_outputs="global"))
    assert np.array_equal(runs[0].x, runs[1].x) and np.array_equal(runs[0].g, runs[1].g)
    assert runs[0].output("stop_force").max() > 1000.0
    damped = oscillator(d=1.0, name="damped").flatten()
    assert next(k for k in damped.kernels if k.name == "SpringDamper").rates_read == 1
    with pytest.raises(ModelError, match="active_if"):
        bad = System("bad")
        bad.add("stop", BadLatch())
        bad.flatten()


class BadBound(Component):
    """group_bound declared wrongly (option ``what``: before active_when, or reading a velocity / a mode)."""

    def define(self, e):
        x = e.port("x")
        what = self.options["what"]
        if what == "first":
            e.group_bound(-x.q)
        e.active_when(-x.q)
        e.group_bound(x.v if what == "rate" else e.mode("held", 0.0))
        e.apply(x, -x.q)


@pytest.mark.parametrize("what, message", [("first", "needs active_when"), ("rate", "velocities"),
                                           ("mode", "modes")])
def test_group_bound_declaration_errors(what, message):
    from ftcas.errors import ModelError
    from ftcas.modeling.system import System
    with pytest.raises(ModelError, match=message):
        s = System(f"bad_bound_{what}")
        s.add("stop", BadBound(what=what))
        s.flatten()


class Bar(Component):
    """A bar to ground of axial stiffness EA (N) and length L (m), L = 0 meaning none: the parameter-only
    EA / L is infinite where the if_else leaves it unused."""

    def define(self, e):
        ea = e.parameter("axial_stiffness", 1.0, unit="N", positive=True)
        length = e.parameter("length", 0.0, unit="m", min=0.0)
        x = e.port("x")
        force = ca.if_else(length > 0, ea / length * x.q, 0.0)
        e.apply(x, -force)
        e.output("force", force)


def test_parameter_only_values_are_computed_once_per_element():
    """The C functions read the parameter-only subexpressions (a node's cos(theta), EA / L) from the element's
    data instead of computing them in every call: the same values as the symbolic functions on the tire's
    kernels, no trigonometry left in the belt's per-iteration residuals, an infinite value written as valid
    C, and a mass on a bar oscillating at sqrt(EA / (L m))."""
    from ftcas.generators.c_model_data import standalone_sources
    from ftcas.modeling.kernel import ARG_NAMES
    from ftcas.modeling.system import System
    from ftcas.runtime.build import build_shared
    from ftcas.tire.model import Tire

    s = System("bar_oscillator")
    mass = s.add("mass", PointMass(), m=1.0)
    bars = s.add("bar", Bar(), count=2, axial_stiffness=2e3, length=np.array([0.2, 0.0]))
    for e in range(2):
        s.connect(bars.port("x")[e], mass.port("x"))
    flat = s.flatten()
    lay = next(lay for lay in flat.arrays if lay.name == "bar")
    extended = lay.kernel.c_params(lay.params)
    assert 1e4 in extended[0] and np.isinf(extended[1]).any()
    assert "INFINITY" in standalone_sources(flat)["ftcas_model_data.c"]
    build_shared(standalone_sources(flat), "bar_oscillator_data")      # compiles as C
    inst = compile_model(flat).instance()
    inst.reset(x=np.array([1e-3]))
    inst.initialize()
    h = 2e-5
    result = inst.simulate(int(round(2 * np.pi / 100.0 / h)), h)                 # one period of omega = 100
    t = h * np.arange(1, result.x.shape[0] + 1)
    np.testing.assert_allclose(result.x[:, 0], 1e-3 * np.cos(100.0 * t), atol=2e-6)

    tire = Tire.from_file("models/passenger_205_55R16.tir", segments=24, shapes=2, blocks=15, strips=3)
    rng = np.random.default_rng(5)
    hoisted = set()
    for lay in tire.flat.arrays:
        k = lay.kernel
        extended = k.c_params(lay.params)
        for fn, c_fn in zip(k.functions(), k.c_functions()):
            for e in (0, lay.count - 1):
                args = [rng.normal(scale=0.01, size=fn.size1_in(i)) for i in range(fn.n_in())]
                args[ARG_NAMES.index("m")] = modes = tire.flat.mode_start[
                    lay.mode_off + e * len(k.mode_names): lay.mode_off + (e + 1) * len(k.mode_names)]
                args[ARG_NAMES.index("u")] = tire.inputs()[lay.umap]
                args[ARG_NAMES.index("c")] = np.array([1.0, 2e3, 4e6, 1.0, 1.0, 2.5e-4])
                args[ARG_NAMES.index("p")] = lay.params[e]
                want = fn.call(args)
                args[ARG_NAMES.index("p")] = extended[e]
                got = c_fn.call(args)
                for a, b in zip(want, got):
                    a, b = np.asarray(a).ravel(), np.asarray(b).ravel()
                    np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(a).max(initial=0.0)),
                                               err_msg=f"{lay.name} {fn.name()} element {e} (modes {modes})")
        if k.derive is not None:
            hoisted.add(lay.name)
            residual = k.c_funcs[k.residual.name()]
            ops = {residual.instruction_id(i) for i in range(residual.n_instructions())}
            if lay.name in ("belt", "link", "joint"):
                assert not ops & {ca.OP_SIN, ca.OP_COS}, f"{lay.name}: trigonometry of parameters in every call"
    assert {"belt", "link", "joint", "tread"} <= hoisted


def test_force_at_a_point_is_the_plain_product_with_a_smaller_jacobian():
    """apply_at (the chain rule through the force) gives the residual and step Jacobian of applying
    (d point / d q)^T force on each port, with fewer instructions for the Jacobian."""
    at, plain = crank(True).flatten(), crank(False).flatten()
    i_at, i_plain = compile_model(at).instance(), compile_model(plain).instance()
    for seed in range(3):
        x, v = _point(at, seed)
        for c in ((1.0, 0.7, 0.3, 0, 0), (0.5, 30.0, 900.0, 0, 0)):
            r1, j1 = i_at.evaluate(x, v, t=0.3, c=c)
            r2, j2 = i_plain.evaluate(x, v, t=0.3, c=c)
            np.testing.assert_allclose(r1, r2, rtol=1e-13, atol=1e-13 * np.abs(r2).max())
            np.testing.assert_allclose(_dense(at, j1), _dense(plain, j2), rtol=1e-12,
                                       atol=1e-12 * np.abs(j2).max())
    n_at, n_plain = ([f.kernels[a.kernel_index].eval.n_instructions() for a in f.arrays if a.name == "pin"][0]
                     for f in (at, plain))
    assert n_at < n_plain             # 561 against 579 here; a tread block 4912 against 6454


class _BadPointForce(Component):
    def define(self, e) -> None:
        a = e.port("a")
        if self.options["what"] == "size":
            e.apply_at((a,), ca.vertcat(a.q, a.q), ca.vertcat(1.0, 2.0, 3.0))
        else:
            e.apply_at((e.port("t", kind="state"),), a.q, a.q)


@pytest.mark.parametrize("what, message", [("size", "point has 2 coordinates, its force 3"),
                                           ("kind", "apply_at acts on dof ports")])
def test_force_at_a_point_declaration_errors(what, message):
    from ftcas.errors import ModelError
    with pytest.raises(ModelError, match=message):
        _BadPointForce(what=what).build()


def test_inline_math_follow_c99():
    """The kernels' fmax / fmin are inline (generators/c_kernels.py): C99's values, the other operand where one
    is NaN (numpy's fmax / fmin), on ordinary numbers, infinities and NaNs."""
    import ctypes

    from ftcas.generators.c_kernels import _INLINE_MATH
    from ftcas.runtime.build import build_shared

    src = "#include <math.h>\n" + _INLINE_MATH + (
        "double call_max(double x, double y) { return ftcas_fmax(x, y); }\n"
        "double call_min(double x, double y) { return ftcas_fmin(x, y); }\n")
    lib = ctypes.CDLL(str(build_shared({"minmax.c": src}, "ftcas_minmax_test").library))
    for name in ("call_max", "call_min"):
        getattr(lib, name).restype = ctypes.c_double
        getattr(lib, name).argtypes = [ctypes.c_double, ctypes.c_double]
    values = [-2.5, -0.0, 1.0, 3.0, np.inf, -np.inf, np.nan]
    for x in values:
        for y in values:
            for name, ref in (("call_max", np.fmax), ("call_min", np.fmin)):
                got, want = getattr(lib, name)(x, y), float(ref(x, y))
                assert got == want or (np.isnan(got) and np.isnan(want)), (name, x, y, got, want)


class MaxStop(Component):
    """A one-sided spring written with fmax / fmin: k max(pen, 0), at most k gap."""

    def define(self, e):
        k, gap = e.parameter("k", 1e4, positive=True), e.parameter("gap", 0.01)
        x = e.port("x")
        e.apply(x, ca.fmin(k * ca.fmax(-x.q - gap, 0.0), k * gap))


def test_kernel_source_calls_the_inline_math():
    """The generated kernels' casadi_fmax / casadi_fmin call the inline versions, not libm's."""
    from ftcas.modeling.system import System

    s = System("max_stop")
    mass = s.add("mass", PointMass(), m=1.0)
    stop = s.add("stop", MaxStop())
    s.connect(stop.port("x"), mass.port("x"))
    src = kernel_source(s.flatten())
    assert "return ftcas_fmax(x, y);" in src and "return ftcas_fmin(x, y);" in src
    assert "return fmax(" not in src and "return fmin(" not in src


def test_shared_reciprocals_follow_each_value_between_its_assignments():
    """Divisions by one value, two or more in a generated function, become a reciprocal and products
    (generators/c_kernels.py); a variable assigned again between divisions by it is another value, and a value
    divided by once keeps its division."""
    from ftcas.generators.c_kernels import _shared_reciprocals

    body = "\n".join([
        "static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {",
        "  casadi_real a00, a01, a02, a03;",
        "  a00=arg[0]? arg[0][0] : 0;",
        "  a01=arg[0]? arg[0][1] : 0;",
        "  a02=(a00/a01);",
        "  a03=(a02/a01);",
        "  a01=(a00+a01);",
        "  a00=(a02/a01);",
        "  a03=(a02/a03);",
        "  a00=(a00/a03);",
        "  if (res[0]!=0) res[0][0]=a00;",
        "  return 0;",
        "}",
        ""])
    out = _shared_reciprocals(body).split("\n")
    assert out[1] == "  casadi_real r00;"
    assert out[5:9] == ["  r00=(1./a01);", "  a02=(a00*r00);", "  a03=(a02*r00);", "  a01=(a00+a01);"]
    assert out[9] == "  a00=(a02/a01);"             # the new a01: divided by once
    # a03 divides once and is the quotient: the next division is by the new a03, once
    assert out[10:13] == ["  a03=(a02/a03);", "  a00=(a00/a03);", "  if (res[0]!=0) res[0][0]=a00;"]
    assert out[-3:] == ["  return 0;", "}", ""]
    # the Maxwell arm's kernel has one, which test_c_residual_matches_casadi and the Jacobian test check in C
    assert "=(1./" in kernel_source(standard_linear_solid().flatten())


def test_inline_atan2_is_libms_within_an_ulp_near_the_x_axis():
    """The kernels' ftcas_atan2 (generators/c_kernels.py): atan's series where x > 0 and 0 < |y / x| <= 1/4, within
    an ulp of libm's atan2 there (a million points, uniform in the angle: three in four the same bits), and libm's
    very bits elsewhere: zeros of either sign, infinities, NaNs, the negative x axis, steep angles."""
    import ctypes

    from ftcas.generators.c_kernels import _INLINE_MATH
    from ftcas.runtime.build import build_shared

    src = "#include <math.h>\n#include <stddef.h>\n" + _INLINE_MATH + (
        "void both(const double* y, const double* x, double* ours, double* libm, size_t n) {\n"
        "  for (size_t i = 0; i < n; ++i) { ours[i] = ftcas_atan2(y[i], x[i]); libm[i] = atan2(y[i], x[i]); }\n"
        "}\n")
    lib = ctypes.CDLL(str(build_shared({"atan2.c": src}, "ftcas_atan2_test").library))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.both.argtypes = [dp, dp, dp, dp, ctypes.c_size_t]

    def run(y, x):
        y, x = np.ascontiguousarray(y, float), np.ascontiguousarray(x, float)
        ours, libm = np.empty_like(y), np.empty_like(y)
        lib.both(y.ctypes.data_as(dp), x.ctypes.data_as(dp), ours.ctypes.data_as(dp), libm.ctypes.data_as(dp), y.size)
        return ours, libm

    rng = np.random.default_rng(5)
    angle = rng.uniform(-np.arctan(0.25), np.arctan(0.25), 1_000_000)
    scale = 10.0 ** rng.uniform(-6, 6, angle.size)
    ours, libm = run(scale * np.sin(angle), scale * np.cos(angle))
    ulps = np.abs(ours - libm) / np.spacing(np.abs(libm))
    assert ulps.max() <= 1.0 and np.mean(ours == libm) > 0.7
    specials = np.array([0.0, -0.0, 1.0, -1.0, 0.3, -0.3, 5.0, np.inf, -np.inf, np.nan, 1e-310, -1e-310, 1e300])
    y, x = np.meshgrid(specials, specials)
    with np.errstate(all="ignore"):
        t = y.ravel() / x.ravel()
    ours, libm = run(y.ravel(), x.ravel())
    outside = ~((x.ravel() > 0) & (t != 0) & (np.abs(t) <= 0.25))
    assert np.array_equal(ours[outside].view(np.int64), libm[outside].view(np.int64))
    inside = ~outside
    assert np.all(np.abs(ours[inside] - libm[inside]) <= np.spacing(np.abs(libm[inside])))


def test_inline_sin_and_cos_are_libms_within_an_ulp_for_small_angles():
    """The kernels' ftcas_sin and ftcas_cos (generators/c_kernels.py): their series where 0 < |x| <= 1/4 (cos:
    |x| <= 1/4), within an ulp of libm's there (a million angles, most of them the same bits), and libm's very
    bits elsewhere: zeros of either sign, infinities, NaN, large angles."""
    import ctypes

    from ftcas.generators.c_kernels import _INLINE_MATH
    from ftcas.runtime.build import build_shared

    src = "#include <math.h>\n#include <stddef.h>\n" + _INLINE_MATH + (
        "void both(const double* x, double* ours, double* libm, size_t n) {\n"
        "  for (size_t i = 0; i < n; ++i) {\n"
        "    ours[2 * i] = ftcas_sin(x[i]); libm[2 * i] = sin(x[i]);\n"
        "    ours[2 * i + 1] = ftcas_cos(x[i]); libm[2 * i + 1] = cos(x[i]);\n"
        "  }\n"
        "}\n")
    lib = ctypes.CDLL(str(build_shared({"sincos.c": src}, "ftcas_sincos_test").library))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.both.argtypes = [dp, dp, dp, ctypes.c_size_t]

    def run(x):
        x = np.ascontiguousarray(x, float)
        ours, libm = np.empty(2 * x.size), np.empty(2 * x.size)
        lib.both(x.ctypes.data_as(dp), ours.ctypes.data_as(dp), libm.ctypes.data_as(dp), x.size)
        return ours, libm

    x = np.random.default_rng(6).uniform(-0.25, 0.25, 1_000_000)
    ours, libm = run(x)
    assert np.all(np.abs(ours - libm) <= np.spacing(np.abs(libm))) and np.mean(ours == libm) > 0.9
    ours, libm = run([0.0, -0.0, np.inf, -np.inf, np.nan, 0.3, -0.3, 3.0, 1e6])
    assert np.array_equal(ours.view(np.int64), libm.view(np.int64))
