"""Misuse contact: the rim flange against the road, and contact elements on the side walls.

Both are point contacts against the road's local tangent plane (height, normal and surface
velocity at the point), with a progressive penalty force normal to the road,

    F_n = k pen + k3 pen^3  (pen > 0),

and regularised Coulomb friction against the point's sliding velocity v_t on the road plane,
F_t = -mu F_n v_t / sqrt(|v_t|^2 + v_c^2) (v_c = 0.1 m/s: a steel flange or a side wall scraping
along a kerb slides; it has no stick phase worth a history). Points more than a few centimetres
off the road are screened out of a step.

* :class:`RimRoadContact`: points around both rim flange tips (radius ``rim_radius``, at
  +-``rim_width``/2), fixed to the rim: the rim takes the whole force.
* :class:`SidewallContact`: points over the outer half of each side wall, between the flange tip and
  the belt edge (rows at fractions s = 0.5 and 0.7 from the flange, bulged outward by ``bulge``
  sin(pi s)); on a round (motorcycle) tread contour ([FTCAS_CROSS_SECTION]) the wall ends at the
  tread edge's base instead (inside the contour's edge, below the crown line, moving with the belt
  as the blocks' bases do), so the points lie on the tire's flank and not on a phantom square
  shoulder outside the round tread; the belt
  node takes the share s of the force through its dofs, the rim the rest. For kerb strikes and
  roll-over; off unless ``sidewall_contact_stiffness`` > 0.

A road is a height field: a kerb is a steep ramp, so a side wall reaching over its top edge is
pushed up and sideways along the ramp's normal, as far as a height field can say.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..modeling.component import Component
from .belt import BeltComponent, basis, lateral_shape_values, polar, section_point
from .rim import rim_frame

CREEP_SPEED = 0.1        # m/s
RIM_POINTS = 72          # per flange: 5 degrees, about 19 mm on a 16 inch rim


def road_point_contact(e, road, point, velocity, stiffness, progressivity, friction):
    """Force of the road on a point (global position and velocity): (force, normal force, vertical gap: the
    penetration's sign, the element's activity)."""
    plane = road.local_plane(point, e.time, e)
    pen, normal = plane.penetration, plane.normal
    f_n = ca.if_else(pen > 0, stiffness * pen + progressivity * pen ** 3, 0.0)
    v_rel = velocity - plane.velocity
    v_t = v_rel - ca.dot(v_rel, normal) * normal
    f_t = -friction * plane.friction * f_n * v_t / ca.sqrt(ca.sumsqr(v_t) + CREEP_SPEED ** 2)
    return f_n * normal + f_t, f_n, plane.gap


def bound_by_road_top(e, road, rim, lowest, extent) -> None:
    """Declare the group bound of points lying no lower than ``lowest()`` (a global height) and no further
    than ``extent()`` from the rim centre: none of them touches a road whose top there (RimFrame.road_top) is
    below that. Roads without a declared highest point get none."""
    if road.max_height() is not None:
        e.group_bound(rim.road_top(road, extent()) - lowest())


def rim_takes(e, rim, force, lever):
    """The rim takes ``force`` (global) at rim-frame point ``lever``: on a free rim as a load, and as the
    element's hub force and moment outputs (global, about the rim centre)."""
    moment_rim = ca.cross(lever, rim.to_rim(force))
    rim.apply_reaction(e, force, moment_rim)
    moment = rim.to_global(moment_rim)
    for i, axis in enumerate("xyz"):
        e.output(f"hub_force_{axis}", force[i])
        e.output(f"hub_moment_{axis}", moment[i])


class RimRoadContact(Component):
    """One point of a rim flange tip against the road. Options: ``road``, ``free_rim``."""

    def define(self, e) -> None:
        rim = rim_frame(e, bool(self.options.get("free_rim")))
        cos_t, sin_t = e.parameter("cos_theta"), e.parameter("sin_theta")
        y = e.parameter("y", unit="m", doc="flange position across the rim")
        radius = e.parameter("radius", unit="m", positive=True, doc="flange tip radius")
        k = e.parameter("stiffness", unit="N/m", min=0.0)
        k3 = e.parameter("progressivity", 0.0, unit="N/m^3", min=0.0)
        mu = e.parameter("friction", 0.5, min=0.0)
        _, e_y, e_r = basis(None, (cos_t, sin_t))
        r = radius * e_r + y * e_y
        point = rim.position + rim.to_global(r)
        velocity = rim.velocity + rim.to_global(ca.cross(rim.omega, r))
        road = self.options["road"]
        force, f_n, gap = road_point_contact(e, road, point, velocity, k, k3, mu)
        e.active_when(gap, margin=0.03, vanishing="all")
        # all points of a flange at once (the same radius and y, any angle): their lowest is the rim centre less
        # radius |((R e_x)_z, (R e_z)_z)| (e_r = cos e_x - sin e_z) and |y| |(R e_y)_z|
        bound_by_road_top(e, road, rim, lambda: rim.position[2] - radius * ca.norm_2(
            ca.vertcat(rim.vertical([1, 0, 0]), rim.vertical([0, 0, 1]))) - ca.fabs(y) * ca.fabs(rim.vertical([0, 1, 0])),
            lambda: ca.sqrt(radius ** 2 + y ** 2))
        rim_takes(e, rim, force, r)
        e.output("contact_force", f_n)


class SidewallContact(BeltComponent):
    """One point on a side wall between the rim flange and the belt edge of one node.
    Options: ``shapes``, ``free_rim``, ``road``, ``belt_width``, ``side`` (+1 or -1). On a road with a declared
    highest point, the points of one node (consecutive elements) share one activity bound."""

    def define(self, e) -> None:
        shapes, width, side = self.shapes, self.options["belt_width"], float(self.options["side"])
        rim = rim_frame(e, self.free_rim)
        node = e.port("node", 4 + shapes)
        cos_t, sin_t = e.parameter("cos_theta"), e.parameter("sin_theta")
        radius = e.parameter("radius", positive=True)
        rim_radius = e.parameter("rim_radius", positive=True)
        flange_y = e.parameter("flange_y", unit="m", doc="|y| of the flange")
        s = e.parameter("s", 0.75, min=0.0, max=1.0, doc="fraction of the way from flange to belt edge")
        bulge = e.parameter("bulge", 0.0, unit="m", min=0.0, doc="outward bulge at mid side wall")
        k = e.parameter("stiffness", unit="N/m", min=0.0)
        k3 = e.parameter("progressivity", 0.0, unit="N/m^3", min=0.0)
        mu = e.parameter("friction", 0.8, min=0.0)
        e_t, e_y, e_r = basis(None, (cos_t, sin_t))
        q = node.q
        # the wall's outer end moves with the belt as the tread blocks' bases do (ftcas.tire.belt.section_point):
        # the car's square shoulder is the belt edge on the belt radius; a round (motorcycle) contour ends at
        # the base of the tread edge (ftcas.tire.cross_section), drop below the crown line
        contour = self.options.get("contour")
        if contour is None:
            y_edge, drop, c_phi, s_phi = side * 0.5 * width, 0.0, 1.0, 0.0
        else:
            y_edge, drop, c_phi, s_phi = side * contour[0], contour[1], contour[2], side * contour[3]
        psi = lateral_shape_values(shapes, [y_edge], width)[0]
        bends = [q[4 + j] * float(psi[j]) for j in range(shapes)]
        radial, lateral = section_point(polar(q, radius)[0], q[1], q[3], y_edge, drop, c_phi, s_phi, bends)
        r_edge = (radius + radial - drop) * e_r + q[0] * e_t + lateral * e_y
        r_flange = rim_radius * e_r + side * flange_y * e_y
        r = (1 - s) * r_flange + s * r_edge + side * bulge * ca.sin(math.pi * s) * e_y
        r_dot = ca.jtimes(r, q, node.v)
        point = rim.position + rim.to_global(r)
        velocity = rim.velocity + rim.to_global(r_dot + ca.cross(rim.omega, r))
        road = self.options["road"]
        force, f_n, gap = road_point_contact(e, road, point, velocity, k, k3, mu)
        e.active_when(gap, margin=0.03, vanishing="all")
        # the points of one node's wall at once (any s: add_misuse_contact lays them out node by node): each lies
        # on the chord from flange to belt edge, bulged by at most the bulge across, so none is lower than the
        # chord's lower end less bulge |(R e_y)_z|, and none further from the rim centre than the chord's further
        # end and the bulge
        bound_by_road_top(e, road, rim, lambda: rim.position[2] + ca.fmin(rim.vertical(r_flange), rim.vertical(r_edge))
                          - bulge * ca.fabs(rim.vertical(e_y)),
                          lambda: ca.fmax(ca.norm_2(r_flange), ca.norm_2(r_edge)) + bulge)
        f_rim = rim.to_rim(force)
        e.apply(node, ca.mtimes(ca.jacobian(r, q).T, f_rim))
        # the flange end of the wall is the rim's: it takes the share (1 - s) at the flange point
        rim_takes(e, rim, (1 - s) * force, r_flange)
        e.output("contact_force", f_n)
        e.output("contact_force_y", force[1])              # global lateral part (curb strikes)


def add_misuse_contact(sys, params, nodes, road, free_rim: bool, prefix: str = "") -> list:
    """Rim-flange and side-wall contact arrays where their stiffnesses are > 0 (the rim's new users)."""
    v = params.values
    added = []
    n_points = RIM_POINTS
    if v.get("rim_road_contact_stiffness", 0.0) > 0:
        theta = np.tile(2 * math.pi * np.arange(n_points) / n_points, 2)
        y = np.repeat([-0.5 * v["rim_width"], 0.5 * v["rim_width"]], n_points)
        arc = 2 * math.pi * v["rim_radius"] / n_points
        rim_points = sys.add(prefix + "rim_road", RimRoadContact(road=road, free_rim=free_rim), count=2 * n_points,
                             cos_theta=np.cos(theta), sin_theta=np.sin(theta), y=y, radius=v["rim_radius"],
                             stiffness=v["rim_road_contact_stiffness"] * arc,
                             progressivity=v["rim_road_contact_progressivity"] * arc,
                             friction=v["rim_road_friction"])
        sys.output(prefix + "rim_road_contact_force", rim_points, "contact_force")
        added.append(rim_points)
    if v.get("sidewall_contact_stiffness", 0.0) > 0:
        n = params.segments
        contour = None
        if params.cross_section is not None:     # the wall's outer end: the tread edge's base on the round contour
            cs = params.cross_section
            edge = np.array([cs.half_arc_length])
            phi = float(cs.at(edge)[2][0])
            y_base, d_base, _ = (float(a[0]) for a in cs.tread_base(edge, v["tread_height"]))
            # (|y|, drop, cos, sin) of the edge base: a tuple, so the kernel's structure key stays hashable
            contour = (y_base, d_base, math.cos(phi), math.sin(phi))
        theta = 2 * math.pi * np.arange(n) / n
        # the wall's outer half, short of its shoulder: the last part next to the belt edge is the
        # tread's to carry (and a belt edge bending down past the road would drag points below it)
        rows = (0.5, 0.7)
        wall = v["belt_radius"] - v["rim_radius"]
        area = (2 * math.pi * v["belt_radius"] / n) * (0.5 * wall / len(rows))
        # node by node (the points of one node follow each other): one group bound covers a node's wall
        for side, name in ((-1, "right"), (1, "left")):
            arr = sys.add(prefix + f"sidewall_contact_{name}",
                          SidewallContact(shapes=params.shapes, free_rim=free_rim, road=road,
                                          belt_width=v["belt_width"], side=side,
                                          **({"contour": contour} if contour is not None else {})),
                          count=n * len(rows), cos_theta=np.repeat(np.cos(theta), len(rows)),
                          sin_theta=np.repeat(np.sin(theta), len(rows)), radius=v["belt_radius"],
                          rim_radius=v["rim_radius"], flange_y=0.5 * v["rim_width"],
                          s=np.tile(rows, n), bulge=v["sidewall_bulge"],
                          stiffness=v["sidewall_contact_stiffness"] * area,
                          progressivity=v["sidewall_contact_progressivity"] * area,
                          friction=v["sidewall_contact_friction"])
            sys.connect(arr.port("node"), nodes.port("node")[np.repeat(np.arange(n), len(rows))])
            sys.output(prefix + "sidewall_contact_force", arr, "contact_force")
            sys.output(prefix + "sidewall_contact_force_y", arr, "contact_force_y")
            added.append(arr)
    return added
