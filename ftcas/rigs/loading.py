"""Quasi-static rigs: vertical load-deflection (flat plate or cleat) and the footprint.

The rim is lowered onto the road in small steps, each a static equilibrium of the compiled model
(tread tips stick where they touched down, as on a real plate), so the result follows the same
loading path a test machine takes. Deflection is measured from the unloaded outer radius.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import FtcasError, SimulationError
from ..tire.assembly import tread_layout
from ..tire.model import Tire


class RigError(FtcasError, ValueError):
    """A rig cannot do what it was asked (a load the tire cannot carry, a bad slip list...)."""


def _require_tread(tire: Tire) -> None:
    if not tire.params.has_tread:
        raise RigError(f"{tire.source}: no [FTCAS_TREAD] section: this tire has no contact with the road")


def global_output(tire: Tire, inst, name: str) -> float:
    _, g = inst.outputs()
    return float(g[tire.flat.global_output_names.index(name)])


def press(tire: Tire, deflection: float, inst=None, increments: int = 8, pressure: float | None = None,
          **inputs):
    """Static equilibrium with the rim ``deflection`` below the unloaded radius; returns the instance.

    Pass the instance of a previous, smaller deflection to continue the loading path from there.
    """
    _require_tread(tire)
    r0 = tire.unloaded_radius
    if inst is None:
        inst = tire.instance(pressure=pressure, **{**inputs, "rim_pos_z": r0 + 0.005})
        inst.update_modes()
        start = -0.005
    else:
        start = r0 - inst.inputs[tire.flat.input_names.index("rim_pos_z")]
    for d in np.linspace(start, deflection, increments + 1)[1:]:
        u = tire.inputs(pressure=pressure, **{**inputs, "rim_pos_z": r0 - d})
        inst.reset(t=inst.time, x=inst.x, modes=inst.modes, u=u)
        try:
            inst.static_equilibrium(max_iter=60)
        except SimulationError as exc:
            raise SimulationError(f"{tire.name}: no static equilibrium at {1e3 * d:.1f} mm deflection: {exc}") from None
        inst.update_modes()
    return inst


@dataclass
class LoadPoint:
    load_n: float
    deflection_m: float
    rim_contact_n: float


def load_deflection(tire: Tire, loads, road=None, max_deflection: float | None = None,
                    pressure: float | None = None) -> list[LoadPoint]:
    """Deflections at the requested vertical loads (N), by following the loading curve."""
    loads = sorted(float(x) for x in loads)
    if not loads or loads[0] <= 0:
        raise RigError(f"loads must be positive numbers (N), got {loads}")
    section = tire.unloaded_radius - tire.params.rim_radius
    max_deflection = max_deflection or 0.9 * section
    names = tire.flat.global_output_names
    inst, d, step = None, 0.0, 0.002
    curve = [(0.0, 0.0, 0.0)]
    points = []
    for target in loads:
        while curve[-1][1] < target:
            if d + step > max_deflection:
                raise RigError(f"{tire.name}: cannot carry {target:.0f} N: at {1e3 * d:.0f} mm deflection (rim flange "
                               f"{1e3 * section:.0f} mm away) it carries {curve[-1][1]:.0f} N")
            d += step
            inst = press(tire, d, inst, increments=2, pressure=pressure)
            fz = global_output(tire, inst, "road_force_z")
            rim = global_output(tire, inst, "rim_contact_force") if "rim_contact_force" in names else 0.0
            curve.append((d, fz, rim))
        d0, f0, _ = curve[-2]
        d1, f1, rim1 = curve[-1]
        points.append(LoadPoint(target, d0 + (target - f0) / (f1 - f0) * (d1 - d0), rim1))
    return points


@dataclass
class Footprint:
    load_n: float
    deflection_m: float
    length_m: float
    width_m: float
    area_m2: float
    x: np.ndarray           # contact positions of touching blocks (m, road frame)
    y: np.ndarray
    pressure: np.ndarray    # Pa


def footprint(tire: Tire, load: float, pressure: float | None = None) -> Footprint:
    point = load_deflection(tire, [load], pressure=pressure)[0]
    inst = press(tire, point.deflection_m, pressure=pressure, increments=12)
    f = tire.flat
    y_out, _ = inst.outputs()
    contact = y_out[f.output_index("tread", "contact")] > 0.5
    xs = y_out[f.output_index("tread", "x")][contact]
    ys = y_out[f.output_index("tread", "y")][contact]
    ps = y_out[f.output_index("tread", "pressure")][contact]
    lay = tread_layout(tire.params)
    v = tire.params.values
    block_len = 2 * np.pi * v["belt_radius"] / tire.params.segments / (v["blocks_per_segment"] / v["tread_strips"])
    block_w = v["tread_width"] / v["tread_strips"]
    length = (xs.max() - xs.min() + block_len) if xs.size else 0.0
    width = (ys.max() - ys.min() + block_w) if ys.size else 0.0
    fz = global_output(tire, inst, "road_force_z")
    # with a tread pattern a block stands for its land only (grooves carry nothing)
    land = np.broadcast_to(lay.get("land", 1.0), contact.shape)
    area = float(np.sum(land[contact]) * lay["area"])
    return Footprint(fz, point.deflection_m, float(length), float(width), area, xs, ys, ps)


@dataclass
class Stiffness:
    load_n: float
    longitudinal_n_per_m: float
    lateral_n_per_m: float
    torsional_nm_per_rad: float
    vertical_n_per_m: float


def stiffness(tire: Tire, load: float = 4000.0, displacement: float = 1e-3, angle: float = 0.01) -> Stiffness:
    """Static stiffnesses of the standing, loaded tire: force over a small rim displacement (tips stick)."""
    points = load_deflection(tire, [0.9 * load, load, 1.1 * load])
    d = points[1].deflection_m
    height = tire.unloaded_radius - d
    results = {}
    for name, inputs in (("x", {"rim_pos_x": displacement}), ("y", {"rim_pos_y": displacement}),
                         ("yaw", {"rim_rot_11": np.cos(angle), "rim_rot_12": -np.sin(angle),
                                  "rim_rot_21": np.sin(angle), "rim_rot_22": np.cos(angle)})):
        inst = press(tire, d, increments=10)
        u = tire.inputs(rim_pos_z=height, **inputs)
        inst.reset(t=inst.time, x=inst.x, modes=inst.modes, u=u)
        inst.static_equilibrium(max_iter=60)
        key = {"x": "road_force_x", "y": "road_force_y", "yaw": "road_moment_z"}[name]
        results[name] = abs(global_output(tire, inst, key))
    vertical = (points[2].load_n - points[0].load_n) / (points[2].deflection_m - points[0].deflection_m)
    return Stiffness(load, results["x"] / displacement, results["y"] / displacement, results["yaw"] / angle, vertical)
