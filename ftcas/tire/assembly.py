"""Assemble the tire structure (belt on rim) as a system of element arrays from its parameters."""
from __future__ import annotations

import math

import numpy as np

from ..modeling.system import System
from ..road import FlatRoad
from .belt import (BeltJoint, BeltLink, BeltNode, RimContact, Sidewall, SidewallFriction, SidewallMaxwell,
                   lateral_shape_values, node_position)
from .cross_section import belt_geometry, block_contour
from .imperfections import add_imperfections
from .misuse import add_misuse_contact
from .parameters import StructureParameters
from .pattern import MIN_LAND
from .rim import FreeRim
from .thermal import add_thermal, thermal_on, tread_thermal_wear
from .tread import SmoothTreadBlock, TreadBlock

HUB_OUTPUTS = [f"hub_{kind}_{axis}" for kind in ("force", "moment") for axis in "xyz"]


def reference_geometry(radius: float, segments: int) -> dict:
    theta = 2 * math.pi * np.arange(segments) / segments
    chord = 2 * radius * math.sin(math.pi / segments)
    # the joint angle of the reference polygon, measured the way BeltJoint measures it
    import casadi as ca
    r = [np.asarray(node_position(ca.DM.zeros(4), th, radius)).ravel() for th in theta[:3]]
    c1, c2 = r[1] - r[0], r[2] - r[1]
    angle = math.atan2(c1[2] * c2[0] - c1[0] * c2[2], c1[0] * c2[0] + c1[2] * c2[2])
    return {"theta": theta, "arc": 2 * math.pi * radius / segments, "chord": chord, "joint_angle": angle}


def build_structure(params: StructureParameters, name: str = "tire", system: System | None = None,
                    free_rim: bool = False, road=None, prefix: str = "", smooth: bool = False) -> System:
    """The belt, sidewalls, dynamic stiffening, hysteresis and rim contact, on a rim moved by inputs
    or, with ``free_rim``, on a rim body with its own mass and inertia under applied hub loads.

    ``prefix`` names this tire's element arrays and outputs (several tires in one system, e.g. a half
    car); ``smooth`` replaces the non-smooth parts (stick/slip tread tips, Coulomb sliders in the
    side wall) by smooth approximations for gradient-based optimisation (see SmoothTreadBlock)."""
    v = params.values
    n, x = params.segments, params.shapes
    R, width = v["belt_radius"], v["belt_width"]
    geo = reference_geometry(R, n)
    theta, arc, chord = geo["theta"], geo["arc"], geo["chord"]
    sys = system or System(name)
    road = road or FlatRoad()
    # the thermal model's option: belt elements heat its structure and read its air (cavity pressure)
    thermal_opt = {"thermal": True} if thermal_on(params, smooth) else {}
    opts = {"shapes": x, "free_rim": free_rim, **thermal_opt}
    hysteresis_opts = {**opts, "smooth": True} if smooth else opts
    # a round (motorcycle) belt: where its edges, centroid and flange-side parts lie below the crown line
    # (options only where non-zero, so a car tire builds the very same kernels)
    drops = belt_geometry(params.cross_section, v.get("tread_height", 0.0), v["rim_width"])
    drop = lambda key: {key: drops[key]} if drops[key] else {}      # noqa: E731
    nodes = sys.add(prefix + "belt", BeltNode(**opts, **drop("centroid_drop")), count=n, mass=v["belt_mass_per_length"] * arc,
                    rotary_inertia=v["belt_rotary_inertia_per_length"] * arc, theta=theta, radius=R,
                    centrifugal_tension_share=v["centrifugal_tension_share"], gravity=v["gravity"])
    next_ = np.roll(np.arange(n), -1)
    prev_ = np.roll(np.arange(n), 1)

    sidewall = sys.add(prefix + "sidewall", Sidewall(belt_width=width, **opts, **drop("edge_drop")), count=n, theta=theta, radius=R, length=arc,
                       radial_stiffness=v["sidewall_radial_stiffness"],
                       radial_stiffness_per_pressure=v["sidewall_radial_stiffness_per_pressure"],
                       radial_progressivity=v["sidewall_radial_progressivity"],
                       tangential_stiffness=v["sidewall_tangential_stiffness"],
                       tangential_stiffness_per_pressure=v["sidewall_tangential_stiffness_per_pressure"],
                       lateral_stiffness=v["sidewall_lateral_stiffness"],
                       lateral_stiffness_per_pressure=v["sidewall_lateral_stiffness_per_pressure"],
                       torsion_stiffness=v["sidewall_torsion_stiffness"],
                       torsion_stiffness_per_pressure=v["sidewall_torsion_stiffness_per_pressure"],
                       radial_damping=v["sidewall_radial_damping"], tangential_damping=v["sidewall_tangential_damping"],
                       lateral_damping=v["sidewall_lateral_damping"], torsion_damping=v["sidewall_torsion_damping"])
    rim_side = [sidewall]
    sys.connect(sidewall.port("node"), nodes.port("node"))
    if v["radial_dynamic_stiffness"] > 0 or v["tangential_dynamic_stiffness"] > 0:
        maxwell = sys.add(prefix + "maxwell", SidewallMaxwell(**opts), count=n, theta=theta, radius=R, length=arc,
                          time_constant=v["dynamic_stiffening_time_constant"],
                          radial_stiffness=v["radial_dynamic_stiffness"],
                          tangential_stiffness=v["tangential_dynamic_stiffness"])
        sys.connect(maxwell.port("node"), nodes.port("node"))
        rim_side.append(maxwell)
    if v["radial_friction_force"] > 0 or v["tangential_friction_force"] > 0:
        friction = sys.add(prefix + "hysteresis", SidewallFriction(**hysteresis_opts), count=n, theta=theta, radius=R, length=arc,
                           relaxation_time=v["friction_relaxation_time"],
                           radial_stiffness=v["radial_friction_stiffness"], radial_force=v["radial_friction_force"],
                           tangential_stiffness=v["tangential_friction_stiffness"],
                           tangential_force=v["tangential_friction_force"])
        sys.connect(friction.port("node"), nodes.port("node"))
        rim_side.append(friction)
    if v["rim_contact_stiffness"] > 0:
        contact = sys.add(prefix + "rim_contact", RimContact(belt_width=width, rim_width=v["rim_width"], **opts,
                                                             **drop("flange_drop")), count=n,
                          theta=theta, radius=R, length=arc, rim_radius=v["rim_radius"],
                          seat_radius=v["rim_seat_radius"],
                          inner_offset=v["belt_inner_offset"], stiffness=v["rim_contact_stiffness"],
                          progressivity=v["rim_contact_progressivity"])
        sys.connect(contact.port("node"), nodes.port("node"))
        rim_side.append(contact)
        sys.output(prefix + "rim_contact_force", contact, "contact_force")

    # the inflated shape at nominal pressure is the reference: the chords are pre-stretched to carry it
    tension0 = v["nominal_pressure"] * v["pressurized_width"] * R * math.cos(math.pi / n)
    links = sys.add(prefix + "link", BeltLink(shapes=x, **thermal_opt), count=n, theta_a=theta, theta_b=theta[next_] + 2 * math.pi * (next_ == 0),
                    radius=R, reference_length=chord, rest_length=chord / (1 + tension0 / v["belt_extension_stiffness"]),
                    extension_stiffness=v["belt_extension_stiffness"], torsion_stiffness=v["belt_torsion_stiffness"],
                    pressurized_width=v["pressurized_width"])
    sys.connect(links.port("a"), nodes.port("node"))
    sys.connect(links.port("b"), nodes.port("node")[next_])
    joints = sys.add(prefix + "joint", BeltJoint(shapes=x, belt_width=width, **drop("centroid_drop")), count=n, theta_prev=theta[prev_], theta=theta,
                     theta_next=theta[next_], radius=R, reference_length=chord, reference_angle=geo["joint_angle"],
                     in_plane_bending_stiffness=v["belt_in_plane_bending_stiffness"],
                     out_of_plane_bending_stiffness=v["belt_out_of_plane_bending_stiffness"],
                     lateral_bending_stiffness=v["belt_lateral_bending_stiffness"])
    sys.connect(joints.port("prev"), nodes.port("node")[prev_])
    sys.connect(joints.port("node"), nodes.port("node"))
    sys.connect(joints.port("next"), nodes.port("node")[next_])
    imperfect_rim_side, imperfect_moving = add_imperfections(sys, params, prefix, opts, theta, tension0)
    rim_side += imperfect_rim_side

    if params.has_tread:
        add_tread(sys, params, nodes, road, free_rim, prefix, smooth)
    misuse_road = road.hard_ground if getattr(road, "deformable", False) else road   # soft soil: its bottom
    rim_side += add_misuse_contact(sys, params, nodes, misuse_road, free_rim, prefix)
    thermal = [add_thermal(sys, params, prefix, free_rim)] if thermal_opt else []
    if free_rim:
        rim = sys.add(prefix + "rim", FreeRim(), mass=v["rim_mass"], spin_inertia=v["rim_spin_inertia"], gravity=v["gravity"])
        rim.set_start("z", R + (v["tread_height"] if params.has_tread else 0.0))   # standing, unloaded
        frame_users = [nodes] + rim_side + imperfect_moving + ([sys.arrays[prefix + "tread"]] if params.has_tread else [])
        frame_users += thermal
        for arr in frame_users:
            sys.connect(arr.port("rim"), rim.port("rim")[np.zeros(arr.count, dtype=int)])
        for out in ("x", "y", "z", "spin", "spin_rate"):
            sys.output(prefix + f"rim_{out}", rim, out)
    sys.output(prefix + "kinetic_energy", nodes, "kinetic_energy_rim_frame")
    sys.output(prefix + "potential_energy", nodes, "frame_potential")
    for arr in [sidewall, links, joints] + imperfect_rim_side:
        sys.output(prefix + "potential_energy", arr, "potential_energy")
    sys.output(prefix + "sidewall_dissipation", sidewall, "dissipation")
    for arr in rim_side:
        if "damping_power" in arr.kernel.output_names:
            sys.output(prefix + "damping_power", arr, "damping_power")
    for out in HUB_OUTPUTS:
        for arr in rim_side:
            sys.output(prefix + out, arr, out, every_step=True)
    if system is None or free_rim:
        declare_ring_symmetry(sys, n, prefix, free_rim)
    return sys


def declare_ring_symmetry(sys: System, segments: int, prefix: str = "", free_rim: bool = False) -> None:
    """The tire looks the same rolled on by one segment, with each per-segment array's elements one segment
    further round: its phase is the angle at which the road's downward normal meets the belt, atan2(R33, -R31)
    with the rim rotation's rows R (the node angle theta of ``basis``: e_r = (cos, 0, -sin)), which falls by the
    rim's rotation as it rolls forward; on a free rim R is the carrier's rotation times the spin about the
    axle, and the phase the carrier's less the rim's spin angle (an unknown the symmetry leaves in place).
    Arrays of other counts stay as they are (a vehicle's body and suspension too); where an array breaks the
    symmetry (a tread pattern, imperfection masses at some nodes) flatten leaves it out (FlatModel.symmetry_note).
    A second tire in the same system takes the symmetry away again: one system has one (a half car's or twin
    tires' two rings would need one each)."""
    if sum(name.endswith("belt") for name in sys.arrays) > 1:
        sys.symmetry = None
        return
    shifts = {name: arr.count // segments for name, arr in sys.arrays.items()
              if name.startswith(prefix) and arr.count % segments == 0}
    spin = {f"{prefix}rim[0].spin": -1.0} if free_rim else {}
    sys.cyclic_symmetry(segments, shifts, phase_y={"rim_rot_33": 1.0}, phase_x={"rim_rot_31": -1.0}, required=False,
                        phase_unknowns=spin)


def tread_layout(params: StructureParameters) -> dict:
    """Where the blocks sit: per block its segment, fraction along it, lateral position; ``area`` of one cell
    of the block grid. With a tread pattern also per block its ``land`` fraction of the cell and its
    ``height_loss``; cells without land have no block."""
    v = params.values
    n = params.segments
    per, strips = int(v["blocks_per_segment"]), int(v["tread_strips"])
    along = per // strips
    width = v["tread_width"]
    # strips across the tread: evenly over its width, or over the arc length of a round (motorcycle) contour
    # with their base points, drops and normal angles from it (ftcas.tire.cross_section)
    contour = block_contour(params.cross_section, strips, width, v["tread_height"])
    y_strip = contour["y"]
    xi_along = (np.arange(along) + 0.5) / along
    seg = np.repeat(np.arange(n), per)
    xi = np.tile(np.repeat(xi_along, strips), n)
    y = np.tile(np.tile(y_strip, along), n)
    arc = 2 * math.pi * v["belt_radius"] / n
    area = contour["width"] * (arc / along)
    lay = {"segment": seg, "xi": xi, "y": y, "area": area, "count": n * per}
    if params.cross_section is not None:
        strip = lambda values: np.tile(np.tile(values, along), n)   # noqa: E731
        lay.update(s=strip(contour["s"]), contour_drop=strip(contour["drop"]), cos_contour=strip(contour["cos"]),
                   sin_contour=strip(contour["sin"]))
        # a base below the crown runs on a smaller circle: its cell is shorter along the circumference
        lay["area_scale"] = (v["belt_radius"] - lay["contour_drop"]) / v["belt_radius"]
        if "height" in contour:                  # a belt contour of its own: the tread's thickness varies
            lay["height_scale"] = strip(contour["height"]) / v["tread_height"]
        width = 2 * params.cross_section.half_arc_length
    return lay if params.pattern is None else _patterned(lay, params.pattern, arc, along, contour["width"], width)


def _patterned(lay: dict, pattern, arc: float, along: int, strip_width: float, width: float) -> dict:
    """The layout's blocks on land only, with their land fraction and height loss."""
    s = arc * (lay["segment"] + lay["xi"])                     # arc position along the belt line
    land, loss = pattern.cells(s, arc / along, lay.get("s", lay["y"]), strip_width, width)
    keep = land > MIN_LAND
    out = {key: lay[key][keep] for key in ("segment", "xi", "y", "s", "contour_drop", "cos_contour", "sin_contour",
                                           "area_scale", "height_scale") if key in lay}
    return {**out, "area": lay["area"], "land": land[keep], "height_loss": loss[keep], "count": int(keep.sum())}


def _per_segment_max(values: np.ndarray, segment: np.ndarray) -> np.ndarray:
    """Each block's value replaced by the largest of its segment's blocks (blocks stored segment by segment)."""
    starts = np.flatnonzero(np.r_[True, np.diff(segment) != 0])
    return np.repeat(np.maximum.reduceat(values, starts), np.diff(np.r_[starts, len(segment)]))


def add_tread(sys: System, params: StructureParameters, nodes, road, free_rim: bool, prefix: str = "",
              smooth: bool = False):
    v = params.values
    n = params.segments
    lay = tread_layout(params)
    theta = 2 * math.pi * np.arange(n) / n
    seg = lay["segment"]
    nxt = (seg + 1) % n
    area = lay["area"] * lay["land"] if "land" in lay else lay["area"]
    if "area_scale" in lay:                      # round contour (ftcas.tire.cross_section)
        area = area * lay["area_scale"]
    friction = {}
    for kind in ("adhesion", "max", "sliding", "blocking"):
        for lvl in ("low", "med", "high"):
            friction[f"mu_{kind}_{lvl}"] = v[f"mu_{kind}_at_{lvl}_p"]
    for lvl in ("low", "med", "high"):
        friction[f"{lvl}_ground_pressure"] = v[f"{lvl}_ground_pressure"]
    for key in ("max_friction_velocity", "sliding_velocity", "blocking_velocity"):
        friction[key] = v[key]
    theta_a, theta_b = theta[seg], theta[seg] + 2 * math.pi / n
    theta_block = theta_a + lay["xi"] * (theta_b - theta_a)
    trig = {f"{f}_{name}": fn(angle) for name, angle in (("theta", theta_block), ("theta_a", theta_a),
                                                           ("theta_b", theta_b)) for f, fn in (("cos", np.cos),
                                                                                              ("sin", np.sin))}
    height = v["tread_height"]
    # a belt contour of its own (ftcas.tire.cross_section): each strip's rubber is as thick as the gap, and a
    # rubber layer's compression and shear stiffness and damping go with 1 / its thickness (c = G A / H)
    thin = 1.0 / lay["height_scale"] if "height_scale" in lay else 1.0
    if "height_scale" in lay:
        height = height * lay["height_scale"]
    if params.imperfections is not None:
        height = height * params.imperfections.factor("tread_gauge_var_vs_angle_spline", theta_block)
    if "height_loss" in lay:
        height = height - lay["height_loss"]
    psi = lateral_shape_values(params.shapes, lay["y"], v["belt_width"])
    shapes = {f"psi_{k + 1}": psi[:, k] for k in range(params.shapes)}
    shapes.update({key: lay[key] for key in ("contour_drop", "cos_contour", "sin_contour") if key in lay})
    # per segment, for the blocks' group bound (TreadBlock._segment_bound): how far any of its blocks' tips
    # reaches from the crown line (in any direction, and along the section's lateral and radial directions
    # apart), and its largest lateral shape values
    drop = lay.get("contour_drop", np.zeros(len(seg)))
    ones = np.ones(len(seg))
    reach = np.sqrt(lay["y"] ** 2 + drop ** 2) + height
    bound = {"segment_reach": _per_segment_max(reach * ones, seg), "segment_angle": 2 * math.pi / n,
             "segment_y_max": _per_segment_max(np.abs(lay["y"]) * ones, seg),
             "segment_drop_max": _per_segment_max(np.abs(drop) * ones, seg),
             "segment_height_max": _per_segment_max(height * ones, seg)}
    bound.update({f"segment_psi_max_{k + 1}": _per_segment_max(np.abs(psi[:, k]), seg) for k in range(params.shapes)})
    block_type = SmoothTreadBlock if smooth else TreadBlock
    soil = road.block_parameters(v["tread_width"]) if getattr(road, "deformable", False) else {}
    if soil:                     # soft soil: blocks in series with the soil (ftcas.tire.soil_contact)
        from .soil_contact import SoilBlock
        block_type, soil = SoilBlock, {**soil, "soil_width": v["tread_width"]}
    block_opts, block_extra = tread_thermal_wear(v, height, smooth or bool(soil))
    if block_type is TreadBlock and road.max_height() is not None:
        block_opts, block_extra = {**block_opts, "segment_bound": True}, {**block_extra, **bound}
    blocks = sys.add(prefix + "tread", block_type(shapes=params.shapes, belt_width=v["belt_width"],
                                                   free_rim=free_rim, road=road, **block_opts), count=lay["count"],
                     **trig, **shapes, **block_extra,
                     xi=lay["xi"], y=lay["y"],
                     radius=v["belt_radius"], height=height, area=area,
                     normal_stiffness=v["tread_normal_stiffness"] * area * thin,
                     normal_damping=v["tread_normal_damping"] * area * thin,
                     tangential_stiffness=v["tread_tangential_stiffness"] * area * thin,
                     tangential_damping=v["tread_tangential_damping"] * area * thin,
                     normal_progressivity=v["tread_normal_progressivity"] * area * thin ** 3,
                     wlf_c1=v["friction_wlf_c1"], wlf_c2=v["friction_wlf_c2"],
                     wlf_reference_temperature=v["friction_reference_temperature"],
                     stick_speed=v["stick_speed"], **friction, **soil)
    if soil:
        from .soil_contact import add_soil_outputs
        add_soil_outputs(sys, blocks, prefix)
    sys.connect(blocks.port("a"), nodes.port("node")[seg])
    sys.connect(blocks.port("b"), nodes.port("node")[nxt])
    for out in ("force_x", "force_y", "force_z", "moment_x", "moment_y", "moment_z"):
        sys.output(prefix + f"road_{out}", blocks, out)
    sys.output(prefix + "contact_blocks", blocks, "contact")
    sys.output(prefix + "sliding_blocks", blocks, "sliding")
    sys.output(prefix + "friction_power", blocks, "friction_power")
    for out in ("surface_temperature", "road_heat", "worn_volume"):
        if out in blocks.kernel.output_names:
            sys.output(prefix + out, blocks, out)
    return blocks
