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

    def to_global(self, vec: ca.SX) -> ca.SX:
        return ca.mtimes(self.rotation, vec)

    def to_rim(self, vec: ca.SX) -> ca.SX:
        return ca.mtimes(self.rotation.T, vec)


def rim_frame(e) -> RimFrame:
    """Declare the rim-motion inputs on element builder ``e`` and return the rim frame."""
    sym = {}
    for name in RIM_INPUTS:
        default = 1.0 if name in ("rim_rot_11", "rim_rot_22", "rim_rot_33") else 0.0
        unit = "1" if name.startswith("rim_rot") else ""
        sym[name] = e.input(name, default, unit)
    rot = ca.reshape(ca.vertcat(*[sym[n] for n in ROT_NAMES]), 3, 3).T   # row-major names
    vec = lambda prefix: ca.vertcat(*[sym[f"{prefix}_{a}"] for a in AXES])  # noqa: E731
    return RimFrame(rotation=rot, position=vec("rim_pos"), velocity=vec("rim_vel"),
                    omega=ca.mtimes(rot.T, vec("rim_omega")), alpha=ca.mtimes(rot.T, vec("rim_alpha")),
                    acceleration=ca.mtimes(rot.T, vec("rim_acc")))


def spin_inputs(omega_y: float = 0.0) -> dict[str, float]:
    """Input values of a rim at the origin, upright, spinning at omega_y (rad/s) about its axle."""
    values = {name: 0.0 for name in RIM_INPUTS}
    values.update(rim_rot_11=1.0, rim_rot_22=1.0, rim_rot_33=1.0, rim_omega_y=omega_y)
    return values
