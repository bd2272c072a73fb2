"""Second-order convergence and agreement with an independent SUNDIALS (IDAS) solution."""

import numpy as np
import pytest

from ftcas.analysis.reference import idas_reference
from ftcas.discretize.scheme import generalized_alpha, newmark
from ftcas.modeling.elements import MaxwellElement, Pendulum, PointMass, SeriesSprings, SpringDamper
from ftcas.modeling.system import System
from helpers import oscillator
from ftcas.runtime.native import compile_model


def pendulum() -> System:
    s = System("pendulum")
    s.add("pendulum", Pendulum(), m=2.0, l=0.5)
    return s


def standard_linear_solid() -> System:
    """Mass on a spring in parallel with a Maxwell arm: a dof plus a first-order state."""
    s = System("sls")
    mass = s.add("mass", PointMass(), m=0.5)
    spring = s.add("spring", SpringDamper(), k=2.0e3, k3=4.0e7)
    arm = s.add("maxwell", MaxwellElement(), k1=1.0e3, eta=20.0)
    for el in (spring, arm):
        s.ground(el.port("a"))
        s.connect(el.port("b"), mass.port("x"))
    return s


def series_springs() -> System:
    """Mass held by two springs in series whose middle node is massless (algebraic), cubic stiffening."""
    s = System("series")
    mass = s.add("mass", PointMass(), m=0.3)
    pair = s.add("pair", SeriesSprings(), k1=3.0e3, k13=5.0e8, k2=1.0e4)
    s.ground(pair.port("a"))
    s.connect(pair.port("b"), mass.port("x"))
    return s


CASES = {
    "pendulum": (pendulum, np.array([1.2]), 2.0),
    "duffing": (lambda: oscillator(k=400.0, k3=4.0e8, d=0.5, name="duffing"), np.array([0.002]), 1.0),
    "maxwell": (standard_linear_solid, np.array([0.01, 0.0]), 0.5),
    "algebraic": (series_springs, np.array([0.01, 0.0]), 0.5),
}


def _errors(case: str, scheme, steps_list):
    build, x0, t_end = CASES[case]
    flat = build().flatten(scheme=scheme)
    ref = idas_reference(flat, [0.0, t_end], x0=x0)["x"][-1]
    inst = compile_model(flat).instance()
    errs = []
    for nsteps in steps_list:
        inst.reset(x=x0)
        inst.initialize()
        inst.simulate(nsteps, t_end / nsteps, record_outputs=False, record_x=False)
        errs.append(np.max(np.abs(inst.x[: flat.nq + flat.nz] - ref[: flat.nq + flat.nz])) / np.max(np.abs(x0)))
    return np.array(errs)


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("scheme", [newmark(), generalized_alpha(0.7)], ids=["newmark", "galpha"])
def test_second_order_convergence_against_idas(case, scheme):
    steps = [800, 1600, 3200, 6400]
    errs = _errors(case, scheme, steps)
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all(orders > 1.85) and np.all(orders < 2.2), (errs, orders)
    assert errs[-1] < 2e-4


def test_idas_reference_matches_closed_form():
    """The reference itself: a linear oscillator against cos(omega t)."""
    flat = oscillator(k=100.0).flatten()
    t = np.linspace(0, 1, 11)
    ref = idas_reference(flat, t, x0=[0.01])
    np.testing.assert_allclose(ref["x"][:, 0], 0.01 * np.cos(10 * t), atol=1e-8)   # 1e-6 of the amplitude
