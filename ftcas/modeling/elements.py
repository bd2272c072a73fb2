"""Generic one-dimensional mechanical elements: the smallest users of the component layer.

They serve the mechanism's tests (chains, rings of masses, oscillators) and are the building
blocks of lumped models such as a quarter car. Tire components live in their own stage.
"""
from __future__ import annotations

import casadi as ca

from .component import Component, ElementBuilder


class PointMass(Component):
    """One translational dof ``x`` (m) with mass ``m``, exposed as port ``x``."""

    def define(self, e: ElementBuilder) -> None:
        m = e.parameter("m", 1.0, unit="kg", positive=True, doc="mass")
        x = e.dof("x", mass=m, nominal=1e-3)
        e.expose("x", x)
        e.output("position", x.q)
        e.output("velocity", x.v)
        e.output("kinetic_energy", 0.5 * m * x.v ** 2)


class SpringDamper(Component):
    """Spring ``k`` (+ cubic ``k3``) and damper ``d`` between ports ``a`` and ``b``.

    Force on b is -(k s + k3 s^3 + d s'), s = x_b - x_a (an extension pulls b back).
    Option ``unilateral=True`` makes it a contact spring acting only in compression (s < 0).
    """

    def define(self, e: ElementBuilder) -> None:
        k = e.parameter("k", unit="N/m", min=0.0, doc="linear stiffness")
        k3 = e.parameter("k3", 0.0, unit="N/m^3", min=0.0, doc="cubic stiffening")
        d = e.parameter("d", 0.0, unit="N s/m", min=0.0, doc="viscous damping")
        length = e.parameter("length", 0.0, unit="m", doc="free length")
        a, b = e.port("a"), e.port("b")
        s = b.q - a.q - length
        sd = b.v - a.v
        force = k * s + k3 * s ** 3 + d * sd
        if self.options.get("unilateral"):
            force = ca.if_else(s < 0, force, 0)
        e.apply(a, force)
        e.apply(b, -force)
        e.output("force", force)
        e.output("potential_energy", 0.5 * k * s ** 2 + 0.25 * k3 * s ** 4)
        e.output("dissipation", d * sd ** 2)


class MaxwellElement(Component):
    """Spring ``k1`` in series with damper ``eta`` between ports ``a`` and ``b``.

    The damper elongation ``s`` is a first-order state: eta s' = k1 (delta - s); together with a
    parallel spring this is the standard linear solid used for dynamic stiffening.
    """

    def define(self, e: ElementBuilder) -> None:
        k1 = e.parameter("k1", unit="N/m", positive=True)
        eta = e.parameter("eta", unit="N s/m", positive=True)
        a, b = e.port("a"), e.port("b")
        s = e.state("s", nominal=1e-3, unit="m", doc="damper elongation")
        delta = b.q - a.q
        force = k1 * (delta - s.value)
        e.der(s, force / eta)
        e.apply(a, force)
        e.apply(b, -force)
        e.output("force", force)
        e.output("dissipation", force ** 2 / eta)


class InputForce(Component):
    """An input signal applied as a force on port ``a``; option ``input`` names the signal."""

    def define(self, e: ElementBuilder) -> None:
        f = e.input(self.options.get("input", "force"), 0.0, unit="N")
        a = e.port("a")
        gain = e.parameter("gain", 1.0)
        e.apply(a, gain * f)


class Pendulum(Component):
    """Planar pendulum angle ``phi`` (rad): m l^2 phi'' + m g l sin(phi) = 0 (a smooth non-linear oscillator)."""

    def define(self, e: ElementBuilder) -> None:
        m = e.parameter("m", 1.0, unit="kg", positive=True)
        length = e.parameter("l", 1.0, unit="m", positive=True)
        g = e.parameter("g", 9.81, unit="m/s^2")
        phi = e.dof("phi", mass=m * length ** 2, unit="rad", nominal=1.0)
        e.apply(phi, -m * g * length * ca.sin(phi.q))
        e.output("angle", phi.q)
        e.output("energy", 0.5 * m * length ** 2 * phi.v ** 2 + m * g * length * (1 - ca.cos(phi.q)))


class SeriesSprings(Component):
    """Two springs in series between ports ``a`` and ``b``; the massless middle node ``w`` is algebraic.

    Node balance k1 (w - x_a) + k13 (w - x_a)^3 = k2 (x_b - w): the prototype of a massless tread-block
    tip, whose position follows from a force balance instead of an equation of motion.
    """

    def define(self, e: ElementBuilder) -> None:
        k1 = e.parameter("k1", unit="N/m", positive=True)
        k13 = e.parameter("k13", 0.0, unit="N/m^3", min=0.0)
        k2 = e.parameter("k2", unit="N/m", positive=True)
        a, b = e.port("a"), e.port("b")
        w = e.algebraic("w", unit="m", nominal=1e-3, doc="middle node position")
        s1 = w.value - a.q
        f1 = k1 * s1 + k13 * s1 ** 3          # tension of the first spring
        f2 = k2 * (b.q - w.value)             # tension of the second spring
        e.residual(w, f1 - f2)
        e.apply(a, f1)
        e.apply(b, -f2)
        e.output("force", f2)
