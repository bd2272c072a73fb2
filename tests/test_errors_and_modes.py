"""Bad input gives clear errors naming the culprit; discrete modes update between steps."""
import math

import casadi as ca
import numpy as np
import pytest

from ftcas.discretize.scheme import NewtonOptions
from ftcas.errors import ModelError, SimulationError
from ftcas.modeling.component import Component
from ftcas.modeling.elements import InputForce, PointMass, SpringDamper
from ftcas.modeling.system import System
from ftcas.runtime.native import compile_model
from helpers import example, oscillator
from test_convergence import pendulum


def test_negative_mass_names_the_element():
    masses = np.ones(10)
    masses[3] = -2.0
    with pytest.raises(ModelError, match=r"mass\[3\]\.m = -2 kg: must be > 0"):
        example("spring_chain", n=10, m=masses)


def test_nan_parameter_names_the_element():
    k = np.full(11, 1e4)
    k[5] = np.nan
    with pytest.raises(ModelError, match=r"spring\[5\]\.k: parameter is not a finite number"):
        example("spring_chain", n=10, k=k)


def test_unknown_parameter_and_unconnected_port():
    s = System("bad")
    with pytest.raises(ModelError, match="unknown parameter.*'stiffness'"):
        s.add("spring", SpringDamper(), stiffness=1.0)
    s.add("mass", PointMass())
    spring = s.add("spring", SpringDamper(), k=1.0)
    s.connect(spring.port("b"), s.arrays["mass"].port("x"))
    with pytest.raises(ModelError, match=r"port spring\[0\]\.a is not connected"):
        s.flatten()
    with pytest.raises(ModelError, match="no port 'c'"):
        spring.port("c")


class FreeNode(Component):
    """A dof with neither mass nor stiffness: a modelling mistake the solver must name."""

    def define(self, e):
        e.expose("x", e.dof("x"))


def test_singular_jacobian_names_the_variable():
    s = System("singular")
    s.add("node", FreeNode())
    mass = s.add("mass", PointMass())
    spring = s.add("spring", SpringDamper(), k=10.0)
    s.ground(spring.port("a"))
    s.connect(spring.port("b"), mass.port("x"))
    inst = compile_model(s.flatten()).instance()
    with pytest.raises(SimulationError, match=r"singular Jacobian.*node\[0\]\.x") as err:
        inst.initialize()
    assert err.value.status == 3


def test_newton_failure_after_halving_is_reported():
    flat = pendulum().flatten(newton=NewtonOptions(max_iter=1, max_halvings=2))
    inst = compile_model(flat).instance()
    inst.reset(x=[1.0])
    inst.initialize()
    with pytest.raises(SimulationError, match=r"Newton did not converge in 1 iterations.*pendulum\[0\]\.phi") as err:
        inst.step(1e-2)
    assert err.value.status == 2
    assert inst.stats()["halvings"] == 2          # h, then h/2, then h/4 failed: two halvings
    # the failed step left the state where it was
    assert inst.time == 0.0 and inst.x[0] == 1.0


def test_step_halving_rescues_a_hard_step():
    """Too few iterations for a big step, enough for its halves: the run goes on."""
    flat = oscillator(k=100.0, k3=1.0e7, name="hard").flatten(newton=NewtonOptions(max_iter=4, max_halvings=6))
    inst = compile_model(flat).instance()
    inst.reset(x=[0.05])
    inst.initialize()
    inst.step(0.05)
    stats = inst.stats()
    assert stats["halvings"] >= 1 and stats["min_step"] < 0.05 and inst.time == pytest.approx(0.05)


def _forced_mass():
    s = System("forced")
    mass = s.add("mass", PointMass(), m=2.0)
    force = s.add("push", InputForce(input="push_force"))
    spring = s.add("spring", SpringDamper(), k=50.0)
    s.connect(force.port("a"), mass.port("x"))
    s.ground(spring.port("a"))
    s.connect(spring.port("b"), mass.port("x"))
    return s


def test_nan_input_and_bad_step_return_status():
    inst = compile_model(_forced_mass().flatten()).instance()
    inst.initialize()
    with pytest.raises(SimulationError, match="input push_force is not finite") as err:
        inst.step(1e-3, [math.nan])
    assert err.value.status == 1
    with pytest.raises(SimulationError, match="time step must be a positive number") as err:
        inst.step(-1e-3)
    assert err.value.status == 5
    with pytest.raises(SimulationError, match="no input 'pressure'"):
        inst.set_inputs(pressure=1.0)


class SqrtSpring(Component):
    """Force k sqrt(x): not defined for x < 0, so the kernel produces NaN there."""

    def define(self, e):
        a = e.port("a")
        e.apply(a, -e.parameter("k", 1.0) * ca.sqrt(a.q))


def test_nan_residual_names_the_element():
    s = System("nan")
    mass = s.add("mass", PointMass())
    sq = s.add("root", SqrtSpring())
    s.connect(sq.port("a"), mass.port("x"))
    inst = compile_model(s.flatten()).instance()
    inst.reset(x=[-1.0])
    with pytest.raises(SimulationError, match=r"non-finite residual in element root\[0\]"):
        inst.initialize()


class Latch(Component):
    """Adds a stiff spring once the port has passed ``x_on``: a discrete mode switched between steps."""

    def define(self, e):
        a = e.port("a")
        x_on = e.parameter("x_on", 0.01)
        k = e.parameter("k", 1.0e4)
        latched = e.mode("latched", 0.0)
        e.apply(a, -latched * k * (a.q - x_on))
        e.update(latched, ca.if_else(a.q >= x_on, 1.0, latched))
        e.output("latched", latched)


def test_mode_switches_after_the_step_that_crosses():
    """Constant force F on a free mass: x = F t^2 / (2 m) crosses x_on at t = sqrt(2 m x_on / F)."""
    s = System("latch")
    mass = s.add("mass", PointMass(), m=2.0)
    push = s.add("push", InputForce(input="push_force"))
    latch = s.add("latch", Latch())
    s.connect(push.port("a"), mass.port("x"))
    s.connect(latch.port("a"), mass.port("x"))
    s.output("latched", latch, "latched")
    inst = compile_model(s.flatten()).instance()
    inst.reset(u=[4.0])
    inst.initialize()
    h = 1e-4
    res = inst.simulate(2000, h)
    t_cross = math.sqrt(2 * 2.0 * 0.01 / 4.0)
    first = res.t[np.argmax(res.output("latched") > 0.5)]
    assert t_cross <= first < t_cross + h + 1e-12
    assert np.all(res.output("latched")[res.t >= first] == 1.0)    # stays latched while the spring pushes back
    assert inst.stats()["mode_changes"] == 1
