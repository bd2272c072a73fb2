"""The flexible belt on its rim: segment nodes, sidewall couplings, belt links and joints.

Each belt node i (reference angle theta_i in the rim frame) carries 4 + x degrees of freedom

    u (tangential), v (lateral), w (radial), beta (rotation about the circumferential axis),
    a_1 .. a_x (coefficients of lateral bending shapes across the width)

with node position r = (R + w) e_r + u e_t + v e_y, where e_r = (cos t, 0, -sin t),
e_t = (-sin t, 0, -cos t) (direction of positive spin about +y) and (e_t, e_y, e_r) is right-handed.
The radial displacement across the width y in [-b/2, b/2] is

    w(y) = w + beta y + sum_k a_k psi_k(y),

psi_k the elastic free-free bending-beam eigenfunctions (orthonormal on the width, orthogonal
to the rigid modes, so the mass matrix stays diagonal; Ritz-Galerkin).

Elements (each one component, one kernel):
    BeltNode        masses, rim-frame inertial forces (Coriolis, centrifugal, frame acceleration), gravity
    Sidewall        belt-to-rim springs and dampers: radial at both belt edges (so radial stiffness also
                    resists torsion and lateral bending), tangential, lateral, torsion; pressure dependent
    SidewallMaxwell radial and tangential Maxwell arms (dynamic stiffening), one state each
    SidewallFriction radial and tangential friction elements (spring + Coulomb slider, hysteresis)
    RimContact      progressive unilateral springs between the rim flanges and the belt inner side
    BeltLink        between neighbours: extension (exact chord), inflation pressure as a follower load
                    on the deformed chord, twist
    BeltJoint       at each node with both neighbours: in-plane bending (exact chord angle),
                    out-of-plane bending (v'' - beta kappa, kappa the deformed in-plane curvature),
                    circumferential bending of the lateral shapes

On a round (motorcycle) belt the dofs describe its crown line, and the elements take the belt's drops
below it (options ``edge_drop``, ``centroid_drop``, ``flange_drop`` from
ftcas.tire.cross_section.belt_geometry): the side walls shear at the belt edges (v + d_e beta), the
belt bends out of plane and carries its mass at its centroid (v + d_c beta), the rim flanges meet the
belt d_f lower. A car tire has none of these options and builds the very same kernels as before.

Energies are written once and differentiated by CasADi, so the stiffness is exact and symmetric
where the physics is conservative; pressure and the frame's Coriolis terms are not.
"""
from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from ..modeling.component import Component, ElementBuilder
from ..modeling.smooth import smooth_relu
from .rim import rim_frame
from .thermal import add_heat_source, gas_law_pressure, thermal_gas_pressure

BASE_DOFS = ("u", "v", "w", "beta")


class BeltComponent(Component):
    """Options shared by the belt's components: ``shapes`` (lateral bending shapes), ``free_rim``."""

    @property
    def shapes(self) -> int:
        return self.options.get("shapes", 0)

    @property
    def free_rim(self) -> bool:
        return bool(self.options.get("free_rim", False))

    def build(self) -> ElementBuilder:
        builder = ElementBuilder(self.name)
        # option ``thermal``: the cavity pressure follows the thermal model's air (see cavity_pressure)
        builder.shared["thermal"] = bool(self.options.get("thermal", False))
        self.define(builder)
        return builder

    def segment_link(self, e: ElementBuilder):
        """The port to one belt node and the segment it stands for: (node, theta, radius, arc length)."""
        node = e.port("node", 4 + self.shapes)
        theta = e.parameter("theta", unit="rad")
        radius = e.parameter("radius", positive=True)
        length = e.parameter("length", positive=True, doc="segment arc length")
        return node, theta, radius, length


def dof_names(shapes: int) -> list[str]:
    return list(BASE_DOFS) + [f"a{k + 1}" for k in range(shapes)]


@lru_cache(maxsize=None)
def free_free_roots(count: int) -> tuple[float, ...]:
    """Roots of cos(l) cosh(l) = 1 (elastic free-free beam modes), by Newton from the asymptote."""
    roots = []
    for k in range(1, count + 1):
        lam = (k + 0.5) * math.pi
        for _ in range(50):
            f = math.cos(lam) * math.cosh(lam) - 1.0
            df = -math.sin(lam) * math.cosh(lam) + math.cos(lam) * math.sinh(lam)
            step = f / df
            lam -= step
            if abs(step) < 1e-14 * lam:
                break
        roots.append(lam)
    return tuple(roots)


def shape_function(k: int, xi):
    """psi_k(xi), xi in [0, 1] across the width: free-free eigenfunction k (1-based), unit mean square."""
    lam = free_free_roots(k)[-1]
    sigma = (math.cosh(lam) - math.cos(lam)) / (math.sinh(lam) - math.sin(lam))
    lib = ca if isinstance(xi, (ca.SX, ca.MX)) else np
    return (lib.cosh(lam * xi) + lib.cos(lam * xi) - sigma * (lib.sinh(lam * xi) + lib.sin(lam * xi)))


def lateral_shape_values(shapes: int, y, width: float) -> np.ndarray:
    """psi_k at lateral positions y (m from the belt centre), shape (len(y), shapes)."""
    xi = (np.asarray(y, float) + 0.5 * width) / width
    return np.column_stack([shape_function(k + 1, xi) for k in range(shapes)]) if shapes else np.zeros((len(xi), 0))


def basis(theta, cos_sin=None):
    """(e_t, e_y, e_r) at angle theta, or from a precomputed (cos theta, sin theta)."""
    c, s = cos_sin if cos_sin is not None else (ca.cos(theta), ca.sin(theta))
    e_r = ca.vertcat(c, 0, -s)
    e_t = ca.vertcat(-s, 0, -c)
    e_y = ca.DM([0, 1, 0])
    return e_t, e_y, e_r


def node_position(dofs, theta, radius, cos_sin=None):
    """Rim-frame position of the belt centre line at a node."""
    e_t, e_y, e_r = basis(theta, cos_sin)
    return (radius + dofs[2]) * e_r + dofs[0] * e_t + dofs[1] * e_y


def polar(dofs, radius):
    """(radial, tangential arc) displacement of a node against the rim: rotation-exact."""
    rho = ca.sqrt((radius + dofs[2]) ** 2 + dofs[0] ** 2)
    return rho - radius, radius * ca.atan2(dofs[0], radius + dofs[2])


def radial_at(dofs, y, shapes: int, width: float, radius):
    """Radial displacement of the belt at lateral position y (numbers), from polar radius, torsion and shapes."""
    psi = lateral_shape_values(shapes, [y], width)[0]
    value = polar(dofs, radius)[0] + dofs[3] * y
    for k in range(shapes):
        value = value + dofs[4 + k] * float(psi[k])
    return value


def half_turn(beta):
    """cos(beta / 2), sin(beta / 2)."""
    return ca.cos(0.5 * beta), ca.sin(0.5 * beta)


def section_point(radial, lateral, beta, y, drop, c_phi, s_phi, bends):
    """(radial, lateral) rim-frame coordinates of a point of the belt's cross-section, radial counted from the
    reference radius and less its ``drop``: the point at lateral ``y``, ``drop`` below the crown line, with
    contour normal (c_phi, s_phi) against the radial, carried by the crown line's displacement (``radial``,
    ``lateral``), turned with the torsion beta as an exact rigid turn about the crown line (a linear turn
    would widen the section by y beta^2 / 2), and moved by the lateral bending shapes' displacements
    ``bends`` (a_k psi_k(y), one per shape) along its turned normal. A flat car belt has drop 0, c_phi 1,
    s_phi 0."""
    # from the half angle, which the tread block's tip lever turns by too: one sine and cosine per kernel
    c_half, s_half = half_turn(beta)
    c, s = 1 - 2 * s_half ** 2, 2 * s_half * c_half
    radial, lateral = radial + s * y + (1 - c) * drop, lateral + c * y + s * drop
    c_bend, s_bend = c_phi * c + s_phi * s, s_phi * c - c_phi * s
    for bend in bends:
        radial, lateral = radial + c_bend * bend, lateral + s_bend * bend
    return radial, lateral


def cavity_pressure(e: ElementBuilder):
    """Gauge pressure in the cavity, from the operating-condition inputs.

    With ``cold_inflation_pressure`` > 0 (gauge, filled at ``cold_temperature``) the air follows the
    gas law in a rigid cavity, p_abs / T_air constant: p = (p_cold + p_atm) T_air / T_cold - p_atm,
    with ``air_temperature`` (K) the inflation air's temperature now (an input until the thermal
    model drives it). Otherwise ``inflation_pressure`` is the gauge pressure itself. All are run-time
    inputs: a step may change them at no cost. The cavity's volume change with deflection is not
    modelled (about 1 % at the rated load for a passenger tire).
    """
    if "cavity_pressure" not in e.shared:
        direct = e.input("inflation_pressure", 0.0, unit="Pa")
        cold = e.input("cold_inflation_pressure", 0.0, unit="Pa")
        fill = e.input("cold_temperature", 293.15, unit="K")
        if e.shared.get("thermal"):
            # thermal model on: the air temperature is its state (port cavity_air), read after each step
            # into a mode (one step behind: no Jacobian column for it), and the pressure always follows
            # the gas law from the cold fill (inflation_pressure read as the cold fill when
            # cold_inflation_pressure is 0)
            air = e.mode("cavity_air_temperature", 293.15)
            e.update(air, e.port("cavity_air", 1, kind="state").q[0])
            e.shared["cavity_pressure"] = thermal_gas_pressure(direct, cold, fill, air)
        else:
            air = e.input("air_temperature", 293.15, unit="K")
            e.shared["cavity_pressure"] = gas_law_pressure(direct, cold, fill, air)
    return e.shared["cavity_pressure"]


def apply_energy(e: ElementBuilder, port, energy, dissipation=None) -> None:
    """Forces -dU/dq (and -dD/dv for a Rayleigh dissipation function) on a port."""
    e.apply(port, -ca.gradient(energy, port.q))
    if dissipation is not None:
        e.apply(port, -ca.gradient(dissipation, port.v))


def rate(expr, port):
    """Time derivative of an expression of the port's positions."""
    return ca.jtimes(expr, port.q, port.v)


class BeltNode(BeltComponent):
    """The masses of one belt segment, and the inertial forces of the rotating, moving rim frame."""

    def define(self, e: ElementBuilder) -> None:
        shapes = self.shapes
        m = e.parameter("mass", unit="kg", positive=True)
        inertia = e.parameter("rotary_inertia", unit="kg m^2", positive=True)
        theta = e.parameter("theta", unit="rad")
        radius = e.parameter("radius", unit="m", positive=True)
        share = e.parameter("centrifugal_tension_share", 1.0, min=0.0, max=1.0)
        g = e.parameter("gravity", 9.81, unit="m/s^2")
        dofs = [e.dof("u", mass=m, nominal=1e-3), e.dof("v", mass=m, nominal=1e-3), e.dof("w", mass=m, nominal=1e-3),
                e.dof("beta", mass=inertia, nominal=1e-2, unit="rad")]
        dofs += [e.dof(f"a{k + 1}", mass=m, nominal=1e-3) for k in range(shapes)]
        e.expose("node", *dofs)
        # a round (motorcycle) belt's mass centroid lies centroid_drop below the crown line: its sideways
        # velocity is v' + drop beta', which couples the lateral and torsional inertia (the rotary inertia
        # stays the one about the crown line, as the property file gives it)
        drop = self.options.get("centroid_drop", 0.0)
        if drop:
            e.mass([dofs[1], dofs[3]], ca.vertcat(ca.horzcat(0, m * drop), ca.horzcat(m * drop, 0)))
        rim = rim_frame(e, self.free_rim)
        q = ca.vertcat(*[d.q for d in dofs])
        v = ca.vertcat(*[d.v for d in dofs])
        e_t, e_y, e_r = basis(theta)
        r = node_position(q, theta, radius)
        r_dot = v[0] * e_t + v[1] * e_y + v[2] * e_r
        w, alpha = rim.omega, rim.alpha
        gravity = rim.to_rim(ca.vertcat(0, 0, -g))
        inertial = m * (2 * ca.cross(w, r_dot) + ca.cross(w, ca.cross(w, r)) + ca.cross(alpha, r)
                        + rim.acceleration - gravity)
        # the sidewalls carry (1 - kappa) of the centrifugal load at the reference shape (a dead load)
        r_ref = radius * e_r
        inertial -= (1 - share) * m * ca.cross(w, ca.cross(w, r_ref))
        for dof, direction in zip(dofs[:3], (e_t, e_y, e_r)):
            e.apply(dof, -ca.dot(inertial, direction))
        if drop:                                    # the sideways frame force acts at the centroid
            e.apply(dofs[3], -drop * ca.dot(inertial, e_y))
        e.output("kinetic_energy_rim_frame", 0.5 * m * ca.sumsqr(v[:3]) + 0.5 * inertia * v[3] ** 2
                 + 0.5 * m * ca.sumsqr(v[4:]) + (m * drop * v[1] * v[3] if drop else 0))
        # potential of the frame forces at constant spin (centrifugal, and the sidewalls' dead share):
        # with it, kinetic + potential energies form the rim frame's conserved Jacobi integral
        e.output("frame_potential", -0.5 * m * ca.sumsqr(ca.cross(w, r))
                 - (1 - share) * m * ca.dot(ca.cross(w, ca.cross(w, r_ref)), r) + m * ca.dot(rim.acceleration - gravity, r)
                 + (m * drop * q[3] * ca.dot(rim.acceleration - gravity, e_y) if drop else 0))
        e.output("radial", q[2])


def progressive_share(k0, kp, p):
    """Share of the radial side-wall spring's progressive (cubic) term that acts at gauge pressure p: the
    pneumatic share kp p / (k0 + kp p) of its linear stiffness (1 where the spring has no pressure part).

    The progression belongs to the inflated wall: the pressurised membrane stiffens as the wall bulges and
    the footprint grows. The structural part k0 is the carcass bending; a deflated wall buckles and folds
    under load, it does not stiffen, so a flat tire sinks onto its rim flanges (Rhyne's zero-pressure term
    of the vertical stiffness, 3.45 kgf/mm, is linear) instead of being held off by a cubic spring."""
    pneumatic = kp * ca.fmax(p, 0.0)
    return ca.if_else(kp > 0, pneumatic / ca.fmax(k0 + pneumatic, 1e-9), 1.0)


class Sidewall(BeltComponent):
    """Belt-to-rim springs and dampers of one segment (stiffness per length times segment length).

    The radial spring's cubic term (``radial_progressivity``) acts with the pneumatic share of the
    radial stiffness (:func:`progressive_share`): in full on the inflated tire, not at all on a flat one.
    Option ``edge_drop`` (m): the belt edges' drop below the crown line on a round belt (the lateral spring
    and damper act there)."""

    def define(self, e: ElementBuilder) -> None:
        shapes, width = self.shapes, self.options["belt_width"]
        node, theta, radius, length = self.segment_link(e)
        p = cavity_pressure(e)
        stiff, split = {}, {}
        for name in ("radial", "tangential", "lateral", "torsion"):
            k0 = e.parameter(f"{name}_stiffness", 0.0, min=0.0)
            kp = e.parameter(f"{name}_stiffness_per_pressure", 0.0, min=0.0)
            stiff[name], split[name] = (k0 + kp * p) * length, (k0, kp)
        cubic = progressive_share(*split["radial"], p) * e.parameter("radial_progressivity", 0.0, min=0.0) * length
        damp = {name: e.parameter(f"{name}_damping", 0.0, min=0.0) * length
                for name in ("radial", "tangential", "lateral", "torsion")}
        q = node.q
        edges = [radial_at(q, side * 0.5 * width, shapes, width, radius) for side in (-1.0, 1.0)]
        _, tangential = polar(q, radius)
        energy = sum(0.25 * stiff["radial"] * d ** 2 + 0.125 * cubic * d ** 4 for d in edges)
        # the walls shear laterally between the rim and the belt edges; on a round (motorcycle) belt the edges
        # lie edge_drop below the crown line, so the belt's torsion about it moves them sideways too
        # (kinematic coupling of torsion and lateral displacement, ftcas.tire.cross_section.belt_geometry)
        drop = self.options.get("edge_drop", 0.0)
        lateral, lateral_rate = (q[1] + drop * q[3], node.v[1] + drop * node.v[3]) if drop else (q[1], node.v[1])
        energy += 0.5 * stiff["tangential"] * tangential ** 2 + 0.5 * stiff["lateral"] * lateral ** 2
        energy += 0.5 * stiff["torsion"] * q[3] ** 2
        rates = [rate(d, node) for d in edges] + [rate(tangential, node)]
        dissipation = (0.25 * damp["radial"] * (rates[0] ** 2 + rates[1] ** 2) + 0.5 * damp["tangential"] * rates[2] ** 2
                       + 0.5 * damp["lateral"] * lateral_rate ** 2 + 0.5 * damp["torsion"] * node.v[3] ** 2)
        apply_energy(e, node, energy, dissipation)
        add_hub_outputs(e, node, -ca.gradient(energy, q) - ca.gradient(dissipation, node.v), theta, radius,
                        self.free_rim)
        e.output("potential_energy", energy)
        e.output("dissipation", 2 * dissipation)
        add_heat_source(e, 2 * dissipation, e.shared.get("thermal", False))
        e.output("deflection", 0.5 * (edges[0] + edges[1]))


def add_hub_outputs(e: ElementBuilder, node, generalized_force, theta, radius, free_rim: bool = False) -> None:
    """Force and moment this element exerts on the rim (global frame, at the rim centre).

    The element's energy depends on the belt only through its rim-frame position, so the rim takes
    the opposite of the force on the belt node and its moment about the centre (Noether). A free
    rim receives them as forces on its dofs.
    """
    rim = rim_frame(e, free_rim)
    e_t, e_y, e_r = basis(theta)
    q = generalized_force
    force_on_belt = q[0] * e_t + q[1] * e_y + q[2] * e_r
    r = node_position(node.q, theta, radius)
    moment_on_belt = ca.cross(r, force_on_belt) + q[3] * e_t
    f_rim, m_rim = rim.to_global(-force_on_belt), rim.to_global(-moment_on_belt)
    rim.apply_reaction(e, f_rim, -moment_on_belt)
    for i, axis in enumerate("xyz"):
        e.output(f"hub_force_{axis}", f_rim[i])
        e.output(f"hub_moment_{axis}", m_rim[i])


class SidewallMaxwell(BeltComponent):
    """Radial and tangential Maxwell arms (spring k in series with a damper k tau) from belt to rim."""

    def define(self, e: ElementBuilder) -> None:
        node, theta, radius, length = self.segment_link(e)
        tau = e.parameter("time_constant", 1e-3, positive=True)
        radial, tangential = polar(node.q, radius)
        force, power = [], 0.0
        for name, delta in (("radial", radial), ("tangential", tangential)):
            k = e.parameter(f"{name}_stiffness", 0.0, min=0.0) * length
            s = e.state(f"{name}_damper", nominal=1e-3, unit="m", doc="damper elongation")
            f = k * (delta - s.value)
            e.der(s, (delta - s.value) / tau)
            force.append(f)
            power = power + f * (delta - s.value) / tau       # damper force times its rate
            e.output(f"{name}_force", f)
        add_heat_source(e, power, e.shared.get("thermal", False))
        gen = -(force[0] * ca.gradient(radial, node.q) + force[1] * ca.gradient(tangential, node.q))
        e.apply(node, gen)
        add_hub_outputs(e, node, gen, theta, radius, self.free_rim)


class SidewallFriction(BeltComponent):
    """Radial and tangential friction elements: spring k in series with a Coulomb slider of limit F.

    The slider position is a state; its mode is 0 (stick) or +-1 (sliding in that direction). Sliding
    relaxes the spring force onto the limit within ``relaxation_time``; the mode switches after each
    step: stick -> slide when |F| > limit, slide -> stick when the force falls back below it.
    Sticking, the slider relaxes within the same time towards where the last step left it (a mode): it
    stays there, and its equation has the same form in both modes, so that the step's Jacobian stays
    a good iteration matrix across the switches (the solver keeps LU factors from step to step). In
    static solves, and before the first step has set that position, a sticking slider's rate is zero.
    Option ``smooth=True``: no modes, a smooth creep law instead (for optimisation only).
    """

    def define(self, e: ElementBuilder) -> None:
        node, theta, radius, length = self.segment_link(e)
        relax = e.parameter("relaxation_time", 1e-4, positive=True)
        radial, tangential = polar(node.q, radius)
        gen = ca.SX.zeros(node.size)
        power = 0.0
        for name, delta in (("radial", radial), ("tangential", tangential)):
            k = e.parameter(f"{name}_stiffness", 0.0, min=0.0) * length
            limit = e.parameter(f"{name}_force", 0.0, min=0.0) * length
            s = e.state(f"{name}_slider", nominal=1e-3, unit="m")
            f = k * (delta - s.value)
            if self.options.get("smooth"):
                # for optimisation: the slider creeps at the rate sliding would give, (|f| - limit) /
                # (k relax), with the switch rounded over 5 % of the limit: no modes, smooth in f
                eps = 0.05 * limit + 1e-9
                over = smooth_relu(f - limit, eps) - smooth_relu(-f - limit, eps)
                e.der(s, over / (ca.fmax(k, 1e-30) * relax))
                power = power + f * over / (ca.fmax(k, 1e-30) * relax)
            else:
                mode = e.mode(f"{name}_sliding", 0.0)
                held = e.mode(f"{name}_held", 0.0)
                hold_on = e.mode(f"{name}_held_valid", 0.0)
                # sliding: the slider follows so that the force relaxes to mode * limit
                target = delta - mode * limit / ca.fmax(k, 1e-30)
                hold = ca.logic_and(hold_on > 0.5, e.step_size > 0)   # a step, with a held position
                slide = ca.if_else(mode == 0, ca.if_else(hold, (held - s.value) / relax, 0.0),
                                   (target - s.value) / relax)
                e.update(held, s.value)
                e.update(hold_on, 1.0)
                e.der(s, slide)
                power = power + f * slide                      # slider force times its rate
                e.update(mode, ca.if_else(mode == 0,
                                          ca.if_else(ca.fabs(f) > limit, ca.sign(f), 0.0),
                                          ca.if_else(mode * f < limit, 0.0, mode)))
            gen -= f * ca.gradient(delta, node.q)
            e.output(f"{name}_force", f)
        add_heat_source(e, power, e.shared.get("thermal", False))
        e.apply(node, gen)
        add_hub_outputs(e, node, gen, theta, radius, self.free_rim)


class RimContact(BeltComponent):
    """Progressive unilateral springs along both rim flanges, against the belt's inner side, and on
    the rim's well in the middle (bead seat radius ``seat_radius``), which a belt cupped by a deep
    deflection reaches first (misuse)."""

    def define(self, e: ElementBuilder) -> None:
        shapes, width, flanges = self.shapes, self.options["belt_width"], self.options["rim_width"]
        node, theta, radius, length = self.segment_link(e)
        rim_radius = e.parameter("rim_radius", positive=True)
        seat_radius = e.parameter("seat_radius", 0.0, min=0.0, doc="0: no contact in the middle")
        offset = e.parameter("inner_offset", 0.0, min=0.0)
        k = e.parameter("stiffness", 0.0, min=0.0) * length
        k3 = e.parameter("progressivity", 0.0, min=0.0) * length
        energy, total, closest = 0, 0, -ca.inf
        # a round (motorcycle) belt is flange_drop lower over the flanges than at its crown
        drop = self.options.get("flange_drop", 0.0)
        for y, limit, below in ((-0.5 * flanges, rim_radius, drop), (0.5 * flanges, rim_radius, drop),
                                (0.0, seat_radius, 0.0)):
            inner = radius + radial_at(node.q, y, shapes, width, radius) - offset
            if below:
                inner = inner - below
            overlap = limit - inner
            closest = ca.fmax(closest, overlap)
            pen = ca.fmax(overlap, 0.0)
            energy += 0.5 * k * pen ** 2 + 0.25 * k3 * pen ** 4
            total += k * pen + k3 * pen ** 3
        # misuse only: in normal running the belt's inner side stays centimetres off the rim, so the step
        # skips the element (its force and outputs are zero) and looks at it once a step, cheaply, while it
        # is more than 5 mm away (a belt slamming onto the rim moves a few mm per step at most)
        e.active_when(closest, margin=5e-3, vanishing="all")
        apply_energy(e, node, energy)
        add_hub_outputs(e, node, -ca.gradient(energy, node.q), theta, radius, self.free_rim)
        e.output("contact_force", total)


class BeltLink(BeltComponent):
    """Between neighbouring nodes a and b: extension, inflation pressure on the chord, twist."""

    def define(self, e: ElementBuilder) -> None:
        shapes = self.shapes
        a, b = e.port("a", 4 + shapes), e.port("b", 4 + shapes)
        theta_a, theta_b = e.parameter("theta_a"), e.parameter("theta_b")
        radius = e.parameter("radius", positive=True)
        ref_length = e.parameter("reference_length", positive=True, doc="chord length at the reference shape")
        rest_length = e.parameter("rest_length", positive=True, doc="unstressed chord length")
        ea = e.parameter("extension_stiffness", positive=True)
        gj = e.parameter("torsion_stiffness", 0.0, min=0.0)
        width_p = e.parameter("pressurized_width", 0.0, min=0.0)
        p = cavity_pressure(e)
        ra, rb = node_position(a.q, theta_a, radius), node_position(b.q, theta_b, radius)
        chord = rb - ra
        length = ca.norm_2(chord)
        twist = (b.q[3] - a.q[3]) / ref_length + (b.q[1] - a.q[1]) / (ref_length * radius)
        energy = 0.5 * ea / rest_length * (length - rest_length) ** 2 + 0.5 * gj * ref_length * twist ** 2
        apply_energy(e, a, energy)
        apply_energy(e, b, energy)
        # follower pressure: p b times the in-plane normal of the deformed chord, half to each node
        in_plane = ca.vertcat(chord[0], 0, chord[2])
        load = p * width_p * ca.cross(in_plane, ca.DM([0, 1, 0]))
        for port, theta in ((a, theta_a), (b, theta_b)):
            e_t, e_y, e_r = basis(theta)
            half = 0.5 * load
            e.apply(port, ca.vertcat(ca.dot(half, e_t), 0, ca.dot(half, e_r), ca.SX.zeros(port.size - 3)))
        e.output("tension", ea * (length - rest_length) / rest_length)
        # pressure potential -p b (area of the triangle centre, a, b): summed, -p b times the enclosed area
        area = 0.5 * (ra[2] * rb[0] - ra[0] * rb[2])
        e.output("potential_energy", energy - p * width_p * area)


class BeltJoint(BeltComponent):
    """At a node with neighbours: in-plane bending, out-of-plane bending, bending of the lateral shapes."""

    def define(self, e: ElementBuilder) -> None:
        shapes = self.shapes
        prev, node, nxt = (e.port(n, 4 + shapes) for n in ("prev", "node", "next"))
        thetas = [e.parameter(n) for n in ("theta_prev", "theta", "theta_next")]
        radius = e.parameter("radius", positive=True)
        ref_length = e.parameter("reference_length", positive=True)
        ref_angle = e.parameter("reference_angle", doc="chord angle change at the reference shape")
        ei_in = e.parameter("in_plane_bending_stiffness", 0.0, min=0.0)
        ei_out = e.parameter("out_of_plane_bending_stiffness", 0.0, min=0.0)
        r = [node_position(port.q, th, radius) for port, th in zip((prev, node, nxt), thetas)]
        c1, c2 = r[1] - r[0], r[2] - r[1]
        # signed angle between successive chords projected on the wheel plane (about +y)
        cross_y = c1[2] * c2[0] - c1[0] * c2[2]
        angle = ca.atan2(cross_y, c1[0] * c2[0] + c1[2] * c2[2])
        energy = 0.5 * ei_in / ref_length * (angle - ref_angle) ** 2
        # out-of-plane (edgewise) bending: the lateral curvature v'' less the one the twist gives a belt that
        # is curved in its plane. A cross-section turned by beta about the centre line of a belt of in-plane
        # curvature kappa stretches the band's line at y by y beta kappa (a coned ring: v'' - beta / R, zero for
        # a rigid tilt of the whole ring), so kappa is the deformed curvature, the chord angle against the
        # reference polygon's times 1 / R (exactly 1 / R at the reference: modes unchanged). Where the belt
        # lies flat on the road (kappa ~ 0) it twists without bending edgewise; the reference 1 / R there bent
        # the centre line of a cambered tire's patch by beta / R towards the lean side, which sheared the tread
        # away from it (the passenger tire's camber thrust had the wrong sign, tests/test_camber.py).
        # On a round (motorcycle) belt the centroid line lies centroid_drop below the crown line the dofs
        # describe, and the torsion moves it sideways (v + drop beta): the kinematic coupling of belt
        # torsion and out-of-plane bending
        drop = self.options.get("centroid_drop", 0.0)
        lateral = [port.q[1] + drop * port.q[3] if drop else port.q[1] for port in (prev, node, nxt)]
        kappa = angle / ref_angle / radius
        curvature_out = (lateral[2] - 2 * lateral[1] + lateral[0]) / ref_length ** 2 - node.q[3] * kappa
        energy += 0.5 * ei_out * ref_length * curvature_out ** 2
        # the shapes bend along the circumference like the belt, and across the width with their own
        # stiffness: int psi_k''^2 = lambda_k^4 on the unit width
        ei_lat = e.parameter("lateral_bending_stiffness", 0.0, min=0.0)
        width = self.options.get("belt_width", 1.0)
        for k in range(shapes):
            second = (nxt.q[4 + k] - 2 * node.q[4 + k] + prev.q[4 + k]) / ref_length ** 2
            energy += 0.5 * ei_in * ref_length * second ** 2
            lam = free_free_roots(k + 1)[-1]
            energy += 0.5 * ei_lat * lam ** 4 / width ** 3 * ref_length * node.q[4 + k] ** 2
        for port in (prev, node, nxt):
            apply_energy(e, port, energy)
        e.output("bending_moment", ei_in * (angle - ref_angle) / ref_length)
        e.output("potential_energy", energy)
