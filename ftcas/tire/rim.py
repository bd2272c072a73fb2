"""Rim motion: the frame the belt is described in.

Belt degrees of freedom are displacements in the rim frame (origin at the rim centre, y along
the axle), so a spinning wheel is an equilibrium problem there and the mass matrix stays
constant. The rim's motion enters as inputs in the global (ISO 8855, z up) frame: position,
rotation matrix (rim to global, rows), velocity, angular velocity, and their derivatives, which
give the frame's inertial forces on every belt mass:

    m (r'' + 2 w x r' + w x (w x r) + alpha x r + R^T (a_rim - g)) = F
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..modeling.component import Component, ElementBuilder

AXES = ("x", "y", "z")
ROT_NAMES = [f"rim_rot_{i}{j}" for i in range(1, 4) for j in range(1, 4)]
RIM_INPUTS = ([f"rim_pos_{a}" for a in AXES] + ROT_NAMES + [f"rim_vel_{a}" for a in AXES]
              + [f"rim_omega_{a}" for a in AXES] + [f"rim_acc_{a}" for a in AXES] + [f"rim_alpha_{a}" for a in AXES])


@dataclass
class RimFrame:
    """Symbolic rim motion seen by one element (all vectors in the rim frame unless named global)."""
    rotation: ca.SX          # rim -> global
    position: ca.SX          # global
    velocity: ca.SX          # global
    omega: ca.SX             # rim frame
    alpha: ca.SX             # rim frame
    acceleration: ca.SX      # rim frame, of the rim centre
    port: object = None      # the rim body's dofs (x, y, z, spin angle) when the rim is free

    def apply_reaction(self, e, force_global, moment_rim) -> None:
        """On a free rim: the force (global) and the spin moment (rim frame) an element exerts on it."""
        if self.port is not None:
            e.apply(self.port, ca.vertcat(force_global, moment_rim[1]))

    def to_global(self, vec: ca.SX) -> ca.SX:
        return ca.mtimes(self.rotation, vec)

    def to_rim(self, vec: ca.SX) -> ca.SX:
        return ca.mtimes(self.rotation.T, vec)

    def vertical(self, vec) -> ca.SX:
        """Global height (z) of rim-frame vector ``vec`` (the rotation's third row times it): what the
        activity bounds of road contacts need."""
        return ca.mtimes(self.rotation[2, :], ca.DM(vec) if isinstance(vec, (list, tuple)) else vec)

    def road_top(self, road, extent):
        """The road's top (Road.top_near) over the points no further than ``extent`` from the rim centre (a
        length in the rim frame): their global x and y lie within the rotation's first and second row's
        length times it of the centre's. None where the road declares no top."""
        return road.top_near(self.position[0], self.position[1], ca.norm_2(self.rotation[0, :]) * extent,
                             ca.norm_2(self.rotation[1, :]) * extent)


def rim_frame(e, free: bool = False) -> RimFrame:
    """Declare the rim-motion inputs on element builder ``e`` and return the rim frame.

    ``free``: the rim is a body of its own (port ``rim``: global position and spin angle about the
    axle); the rotation, angular velocity and acceleration inputs then describe its carrier
    (camber, steer and their rates), the spin comes from the rim's dofs.
    """
    if "rim_frame" in e.shared:            # already declared by this element
        return e.shared["rim_frame"]
    sym = {}
    for name in RIM_INPUTS:
        default = 1.0 if name in ("rim_rot_11", "rim_rot_22", "rim_rot_33") else 0.0
        unit = "1" if name.startswith("rim_rot") else ""
        sym[name] = e.input(name, default, unit)
    rot = ca.reshape(ca.vertcat(*[sym[n] for n in ROT_NAMES]), 3, 3).T   # row-major names
    vec = lambda prefix: ca.vertcat(*[sym[f"{prefix}_{a}"] for a in AXES])  # noqa: E731
    if not free:
        frame = RimFrame(rotation=rot, position=vec("rim_pos"), velocity=vec("rim_vel"),
                         omega=ca.mtimes(rot.T, vec("rim_omega")), alpha=ca.mtimes(rot.T, vec("rim_alpha")),
                         acceleration=ca.mtimes(rot.T, vec("rim_acc")))
    else:
        port = e.port("rim", 4, doc="rim body: x, y, z (global), spin angle")
        phi, dphi, ddphi = port.q[3], port.v[3], port.a[3]
        c, s_ = ca.cos(phi), ca.sin(phi)
        spin = ca.vertcat(ca.horzcat(c, 0, s_), ca.horzcat(0, 1, 0), ca.horzcat(-s_, 0, c))   # about +y
        full = ca.mtimes(rot, spin)
        e_y = ca.DM([0, 1, 0])
        carrier_w = ca.mtimes(spin.T, ca.mtimes(rot.T, vec("rim_omega")))
        carrier_a = ca.mtimes(spin.T, ca.mtimes(rot.T, vec("rim_alpha")))
        frame = RimFrame(rotation=full, position=port.q[:3], velocity=port.v[:3],
                         omega=carrier_w + dphi * e_y,
                         alpha=carrier_a - ca.cross(dphi * e_y, carrier_w) + ddphi * e_y,
                         acceleration=ca.mtimes(full.T, port.a[:3]), port=port)
    e.shared["rim_frame"] = frame
    return frame


class FreeRim(Component):
    """The rim as a body: position (global) and spin angle, under the tire's reactions, applied hub
    loads (inputs ``hub_load_x/y/z``, N, global) and a drive torque about the axle (``drive_torque``, N m)."""

    def define(self, e: ElementBuilder) -> None:
        m = e.parameter("mass", unit="kg", positive=True)
        inertia = e.parameter("spin_inertia", unit="kg m^2", positive=True)
        g = e.parameter("gravity", 9.81, unit="m/s^2")
        dofs = [e.dof(f"{a}", mass=m, nominal=1e-3) for a in AXES]
        dofs.append(e.dof("spin", mass=inertia, nominal=1e-2, unit="rad"))
        e.expose("rim", *dofs)
        load = [e.input(f"hub_load_{a}", 0.0, unit="N") for a in AXES]
        torque = e.input("drive_torque", 0.0, unit="N m")
        for dof, f in zip(dofs[:3], load):
            e.apply(dof, f)
        e.apply(dofs[2], -m * g)
        e.apply(dofs[3], torque)
        for dof in dofs:
            e.output(dof.name, dof.q)
        e.output("spin_rate", dofs[3].v)


def spin_inputs(omega_y: float = 0.0) -> dict[str, float]:
    """Input values of a rim at the origin, upright, spinning at omega_y (rad/s) about its axle."""
    values = {name: 0.0 for name in RIM_INPUTS}
    values.update(rim_rot_11=1.0, rim_rot_22=1.0, rim_rot_33=1.0, rim_omega_y=omega_y)
    return values
