"""Road surfaces as height fields z = H(x, y, t) in the global (ISO 8855, z up) frame."""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from ..errors import ModelError


@dataclass
class Surface:
    height: ca.SX
    slope_x: ca.SX          # dH/dx
    slope_y: ca.SX          # dH/dy
    velocity: ca.SX         # surface velocity (3), global
    friction: ca.SX         # friction scaling factor

    @property
    def normal(self) -> ca.SX:
        n = ca.vertcat(-self.slope_x, -self.slope_y, 1.0)
        return n / ca.norm_2(n)


def _smoothstep(s):
    s = ca.fmin(ca.fmax(s, 0.0), 1.0)
    return s * s * (3 - 2 * s)


class Road:
    """Base: a flat road with friction scaling input ``road_friction_scale``; subclasses add shape."""
    name = "flat"

    def describe(self) -> dict:
        return {"type": self.name}

    def shape(self, x, y, t, e):
        """Height above the ground plane, and the surface velocity (3)."""
        return ca.SX(0.0), ca.SX.zeros(3)

    def surface(self, x, y, t, e) -> Surface:
        height, velocity = self.shape(x, y, t, e)
        scale = e.input("road_friction_scale", 1.0) if "road_friction_scale" not in e.inputs \
            else e.inputs["road_friction_scale"][0]
        return Surface(height, ca.gradient(height, x), ca.gradient(height, y), velocity, scale)

    def height(self, x, y, t=0.0) -> float:
        """Numeric height (for rigs and plots)."""
        X, Y, T = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("t")
        h, _ = self.shape(X, Y, T, _NoInputs())
        return float(ca.Function("h", [X, Y, T], [h])(x, y, t))


class _NoInputs:
    """Stand-in builder for numeric height queries: inputs take their defaults."""
    inputs: dict = {}

    def input(self, name, default=0.0, unit=""):
        return ca.SX(default)


class FlatRoad(Road):
    name = "flat"


@dataclass
class Cleat(Road):
    """A cleat across the road: rectangular (edge 1 mm rounded) or trapezoidal (ramps of ``ramp`` m).

    ``x0`` centre position along ``direction_deg`` (0 = across the x axis), ``height`` and top ``width``.
    """
    x0: float = 0.0
    height_m: float = 0.01
    width: float = 0.02
    ramp: float = 0.0
    direction_deg: float = 0.0
    name: str = "cleat"

    def __post_init__(self):
        if self.height_m <= 0 or self.width <= 0 or self.ramp < 0:
            raise ModelError(f"cleat: height ({self.height_m}) and width ({self.width}) must be > 0, ramp >= 0")

    def describe(self):
        return {"type": self.name, "x0": self.x0, "height": self.height_m, "width": self.width, "ramp": self.ramp,
                "direction_deg": self.direction_deg}

    def shape(self, x, y, t, e):
        a = math.radians(self.direction_deg)
        s = (x - self.x0) * math.cos(a) + y * math.sin(a)
        edge = self.ramp if self.ramp > 0 else 1e-3
        top = 0.5 * self.width
        return self.height_m * _smoothstep((top + edge - ca.fabs(s)) / edge), ca.SX.zeros(3)


@dataclass
class Sine(Road):
    """A sine wave along x: amplitude (m) and wavelength (m)."""
    amplitude: float = 0.005
    wavelength: float = 1.0
    name: str = "sine"

    def describe(self):
        return {"type": self.name, "amplitude": self.amplitude, "wavelength": self.wavelength}

    def shape(self, x, y, t, e):
        return self.amplitude * ca.sin(2 * math.pi * x / self.wavelength), ca.SX.zeros(3)


@dataclass
class Drum(Road):
    """A test drum of ``radius`` turning at input ``drum_speed`` (surface speed, m/s, towards -x at the
    contact, so a tire on it rolls forward); ``outer``: tire on top, else inside at the bottom; centre
    below (outer) or above (inner) the origin so the surface passes through z = 0 at x = 0."""
    radius: float = 1.0
    outer: bool = True
    name: str = "drum"

    def __post_init__(self):
        if self.radius <= 0.3:
            raise ModelError(f"drum radius {self.radius} m is too small for a tire (> 0.3 m)")

    def describe(self):
        return {"type": self.name, "radius": self.radius, "outer": self.outer}

    def shape(self, x, y, t, e):
        speed = e.input("drum_speed", 0.0, "m/s")
        R = self.radius
        xc = ca.fmin(ca.fmax(x, -0.9 * R), 0.9 * R)
        root = ca.sqrt(R * R - xc * xc)
        h = (root - R) if self.outer else (R - root)
        # surface velocity: tangent to the drum, speed at the contact along -x
        tangent = ca.vertcat(root, 0, -xc) / R if self.outer else ca.vertcat(root, 0, xc) / R
        return h, -speed * tangent


@dataclass
class Hydropulser(Road):
    """A flat plate moved vertically by inputs ``plate_height`` (m) and ``plate_velocity`` (m/s)."""
    name: str = "hydropulser"

    def shape(self, x, y, t, e):
        return e.input("plate_height", 0.0, "m") + 0 * x, ca.vertcat(0, 0, e.input("plate_velocity", 0.0, "m/s"))


@dataclass
class FlatBelt(Road):
    """A flat-track belt moving at input ``belt_speed`` (m/s) towards -x (tire rolls forward on it)."""
    name: str = "flat_belt"

    def shape(self, x, y, t, e):
        return ca.SX(0.0) + 0 * x, ca.vertcat(-e.input("belt_speed", 0.0, "m/s"), 0, 0)


def road_from_spec(spec: str) -> Road:
    """'flat', 'cleat:height=0.01,width=0.02,x0=0.5[,ramp=..,direction_deg=..]', 'sine:amplitude=..,wavelength=..',
    'drum:radius=1.0[,outer=0]', 'hydropulser', 'flat_belt'."""
    name, _, args = spec.partition(":")
    kwargs = {}
    for item in filter(None, args.split(",")):
        key, eq, value = item.partition("=")
        if not eq:
            raise ModelError(f"road spec {spec!r}: expected key=value, got {item!r}")
        try:
            kwargs[key.strip()] = float(value)
        except ValueError:
            raise ModelError(f"road spec {spec!r}: {key} = {value!r} is not a number") from None
    table = {"flat": FlatRoad, "cleat": Cleat, "sine": Sine, "drum": Drum, "hydropulser": Hydropulser,
             "flat_belt": FlatBelt}
    cls = table.get(name.strip().lower())
    if cls is None:
        raise ModelError(f"unknown road {name!r}; roads: {sorted(table)}")
    if "height" in kwargs:
        kwargs["height_m"] = kwargs.pop("height")
    if "outer" in kwargs:
        kwargs["outer"] = bool(kwargs["outer"])
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ModelError(f"road spec {spec!r}: {exc}") from None
