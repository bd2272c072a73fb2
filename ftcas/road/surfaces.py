"""Road surfaces as height fields z = H(x, y, t) in the global (ISO 8855, z up) frame."""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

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


@dataclass
class LocalPlane:
    """The road under one point: height, slopes, surface velocity and friction scaling there, the unit
    normal (n_z its vertical component), the point's penetration along the normal, and its vertical gap
    (height less the point's z: the penetration's sign and zeros, without the normal's slopes, square root
    and division: what a contact element's activity needs)."""
    height: ca.SX
    slope_x: ca.SX
    slope_y: ca.SX
    velocity: ca.SX
    friction: ca.SX
    normal: ca.SX
    n_z: ca.SX
    penetration: ca.SX
    gap: ca.SX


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

    def max_height(self) -> float | None:
        """The highest the road gets anywhere and at any time (m), or None where no bound is declared: a
        contact point above it cannot touch (the tread screens whole belt segments by it)."""
        return None

    def top_near(self, x, y, reach_x, reach_y):
        """An upper bound of the road's height at any time over the points (x + dx, y + dy) with |dx| <= reach_x
        and |dy| <= reach_y (SX expressions or numbers), or None where no bound is declared. By default the
        highest point anywhere (max_height); a road with local features bounds them where they are (a cleat:
        its height near it, the ground plane elsewhere), so that a contact element's group bound proves more
        elements off the road."""
        return self.max_height()

    def surface(self, x, y, t, e) -> Surface:
        height, velocity = self.shape(x, y, t, e)
        scale = e.input("road_friction_scale", 1.0) if "road_friction_scale" not in e.inputs \
            else e.inputs["road_friction_scale"][0]
        return Surface(height, ca.gradient(height, x), ca.gradient(height, y), velocity, scale)

    def local_plane(self, point, t, e) -> "LocalPlane":
        """The road's tangent plane under a point (global, SX): what a contact element pushes against."""
        X, Y = ca.SX.sym("X"), ca.SX.sym("Y")
        surf = self.surface(X, Y, t, e)
        H, Hx, Hy, velocity, friction = ca.substitute(
            [surf.height, surf.slope_x, surf.slope_y, surf.velocity, surf.friction], [X, Y], [point[0], point[1]])
        n_z = 1.0 / ca.sqrt(1 + Hx ** 2 + Hy ** 2)
        gap = H - point[2]
        return LocalPlane(H, Hx, Hy, velocity, friction, ca.vertcat(-Hx, -Hy, 1.0) * n_z, n_z, gap * n_z, gap)

    def height(self, x, y, t=0.0) -> float:
        """Numeric height (for rigs and plots)."""
        return float(self.profile(np.atleast_1d(float(x)), y, t)[0][0])

    def profile(self, x, y=0.0, t=0.0) -> tuple[np.ndarray, np.ndarray]:
        """Numeric heights and slopes dH/dx at the points ``x`` (one y and t): a road under a moving
        point-contact wheel, a preview for a controller. Inputs take their defaults."""
        X, Y, T = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("t")
        h, _ = self.shape(X, Y, T, _NoInputs())
        x = np.asarray(x, float).ravel()
        fn = ca.Function("profile", [X, Y, T], [h, ca.gradient(h, X)]).map(len(x))
        heights, slopes = fn(x.reshape(1, -1), y, t)
        return np.asarray(heights).ravel(), np.asarray(slopes).ravel()


class _NoInputs:
    """Stand-in builder for numeric height queries: inputs take their defaults."""
    inputs: dict = {}

    def input(self, name, default=0.0, unit=""):
        return ca.SX(default)


class FlatRoad(Road):
    name = "flat"

    def max_height(self):
        return 0.0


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

    def max_height(self):
        return self.height_m

    def top_near(self, x, y, reach_x, reach_y):
        # the shape is exactly 0 where |s| >= top + edge; a point of the box has |s| >= |s_c| - the box's reach
        # along the cleat's direction
        a = math.radians(self.direction_deg)
        s_c = (x - self.x0) * math.cos(a) + y * math.sin(a)
        reach = abs(math.cos(a)) * reach_x + abs(math.sin(a)) * reach_y
        edge = self.ramp if self.ramp > 0 else 1e-3
        return ca.if_else(ca.fabs(s_c) - reach < 0.5 * self.width + edge, self.height_m, 0.0)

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

    def max_height(self):
        return abs(self.amplitude)

    def shape(self, x, y, t, e):
        return self.amplitude * ca.sin(2 * math.pi * x / self.wavelength), ca.SX.zeros(3)


@dataclass
class Drum(Road):
    """A test drum of ``radius`` turning at input ``drum_speed`` (surface speed, m/s, towards -x at the
    contact, so a tire on it rolls forward); ``outer``: tire on top, else inside at the bottom; centre
    below (outer) or above (inner) the origin so the surface passes through z = 0 at x = 0.

    With ``cleat_height`` > 0, ``cleats`` equally spaced cleats (top width ``cleat_width``, ramps
    ``cleat_ramp``, 1 mm rounding if 0) ride on the surface: cleat k sits at drum angle
    2 pi k / cleats + ``cleat_angle`` - drum_angle ahead of the contact point, with input
    ``drum_angle`` (rad) the drum's rotation (the integral of drum_speed / radius)."""
    radius: float = 1.0
    outer: bool = True
    cleat_height: float = 0.0
    cleat_width: float = 0.02
    cleat_ramp: float = 0.0
    cleats: int = 1
    cleat_angle: float = 0.0
    name: str = "drum"

    def __post_init__(self):
        if self.radius <= 0.3:
            raise ModelError(f"drum radius {self.radius} m is too small for a tire (> 0.3 m)")
        if self.cleat_height < 0 or self.cleat_width <= 0 or self.cleat_ramp < 0 or int(self.cleats) < 1:
            raise ModelError(f"drum cleats: height ({self.cleat_height}) >= 0, width ({self.cleat_width}) > 0, "
                             f"ramp ({self.cleat_ramp}) >= 0 and count ({self.cleats}) >= 1 please")

    def describe(self):
        return {"type": self.name, "radius": self.radius, "outer": self.outer, "cleat_height": self.cleat_height,
                "cleat_width": self.cleat_width, "cleat_ramp": self.cleat_ramp, "cleats": int(self.cleats),
                "cleat_angle": self.cleat_angle}

    @property
    def x0(self) -> float:
        """Arc distance of the first cleat ahead of the contact point at drum_angle = 0 (for the cleat rig)."""
        return self.radius * self.cleat_angle

    def shape(self, x, y, t, e):
        speed = e.input("drum_speed", 0.0, "m/s")
        R = self.radius
        xc = ca.fmin(ca.fmax(x, -0.9 * R), 0.9 * R)
        root = ca.sqrt(R * R - xc * xc)
        h = (root - R) if self.outer else (R - root)
        if self.cleat_height > 0:
            turned = e.input("drum_angle", 0.0, "rad")
            arc = R * ca.asin(xc / R)                       # along the surface from the contact point
            edge = self.cleat_ramp if self.cleat_ramp > 0 else 1e-3
            for k in range(int(self.cleats)):
                angle = 2 * math.pi * k / int(self.cleats) + self.cleat_angle - turned
                centre = R * ca.atan2(ca.sin(angle), ca.cos(angle))
                h = h + self.cleat_height * _smoothstep((0.5 * self.cleat_width + edge - ca.fabs(arc - centre)) / edge)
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


def _box(s, half, edge):
    """1 on |s| <= half, 0 beyond half + edge, a C1 smoothstep in between (the edge rounding of Cleat)."""
    return _smoothstep((half + edge - ca.fabs(s)) / edge)


def _check(road: str, **conditions):
    """Raise ModelError naming the first parameter whose condition (value, ok, rule) fails."""
    for key, (value, ok, rule) in conditions.items():
        if not ok:
            raise ModelError(f"{road}: {key} = {value!r} must be {rule}")


@dataclass
class Plank(Road):
    """A plank across the road: ``height_m`` high, flat top ``length`` long along x, centred at ``x0``;
    its edges are rounded over ``edge`` m outside the top (as Cleat's), so its foot is length + 2 edge."""
    x0: float = 0.0
    height_m: float = 0.02
    length: float = 0.3
    edge: float = 1e-3
    name: str = "plank"

    def __post_init__(self):
        _check("plank", height=(self.height_m, self.height_m > 0, "> 0 m"),
               length=(self.length, self.length > 0, "> 0 m"), edge=(self.edge, self.edge > 0, "> 0 m"))

    def describe(self):
        return {"type": self.name, "x0": self.x0, "height": self.height_m, "length": self.length, "edge": self.edge}

    def max_height(self):
        return self.height_m

    def shape(self, x, y, t, e):
        return self.height_m * _box(x - self.x0, 0.5 * self.length, self.edge), ca.SX.zeros(3)


@dataclass
class Pothole(Road):
    """A rectangular hole ``depth`` deep (height -depth), flat bottom ``length`` along x centred at ``x0``
    and ``width`` across y centred at ``y0`` (``width`` 0: across the whole road); edges rounded over
    ``edge`` m outside the bottom, so the opening is length + 2 edge (by width + 2 edge)."""
    x0: float = 0.0
    depth: float = 0.03
    length: float = 0.3
    width: float = 0.0
    y0: float = 0.0
    edge: float = 1e-3
    name: str = "pothole"

    def __post_init__(self):
        _check("pothole", depth=(self.depth, self.depth > 0, "> 0 m (the hole goes down by depth)"),
               length=(self.length, self.length > 0, "> 0 m"),
               width=(self.width, self.width >= 0, ">= 0 m (0: across the whole road)"),
               edge=(self.edge, self.edge > 0, "> 0 m"))

    def describe(self):
        return {"type": self.name, "x0": self.x0, "depth": self.depth, "length": self.length, "width": self.width,
                "y0": self.y0, "edge": self.edge}

    def max_height(self):
        return 0.0

    def shape(self, x, y, t, e):
        hole = _box(x - self.x0, 0.5 * self.length, self.edge)
        if self.width > 0:
            hole = hole * _box(y - self.y0, 0.5 * self.width, self.edge)
        return -self.depth * hole, ca.SX.zeros(3)


@dataclass
class Ramp(Road):
    """A smooth (C1) step up by ``height_m`` over ``length`` m from ``x0``, then level (negative: down)."""
    x0: float = 0.0
    height_m: float = 0.05
    length: float = 1.0
    name: str = "ramp"

    def __post_init__(self):
        _check("ramp", height=(self.height_m, self.height_m != 0, "non-zero (m; negative steps down)"),
               length=(self.length, self.length > 0, "> 0 m"))

    def describe(self):
        return {"type": self.name, "x0": self.x0, "height": self.height_m, "length": self.length}

    def max_height(self):
        return max(self.height_m, 0.0)

    def shape(self, x, y, t, e):
        return self.height_m * _smoothstep((x - self.x0) / self.length), ca.SX.zeros(3)


@dataclass
class Bump(Road):
    """A raised-cosine bump across the road: h = height (1 - cos(2 pi (x - x0) / length)) / 2 over
    x0 <= x <= x0 + length (C1, the classic ride-comfort test obstacle), flat elsewhere."""
    x0: float = 0.0
    height_m: float = 0.02
    length: float = 0.5
    name: str = "bump"

    def __post_init__(self):
        _check("bump", height=(self.height_m, self.height_m != 0, "non-zero (m; negative: a dip)"),
               length=(self.length, self.length > 0, "> 0 m"))

    def describe(self):
        return {"type": self.name, "x0": self.x0, "height": self.height_m, "length": self.length}

    def max_height(self):
        return max(self.height_m, 0.0)

    def shape(self, x, y, t, e):
        s = (x - self.x0) / self.length
        inside = ca.logic_and(s > 0, s < 1)
        return ca.if_else(inside, 0.5 * self.height_m * (1 - ca.cos(2 * math.pi * s)), 0.0), ca.SX.zeros(3)


@dataclass
class SineSweep(Road):
    """A sine along x whose wavelength runs linearly from ``lambda_start`` at ``x0`` to ``lambda_end`` at
    ``x1``: h = amplitude sin(phase), phase = 2 pi int_x0^x dx / lambda(x) in closed form
    (2 pi / k ln(lambda(x) / lambda_start), k = d lambda / dx). Before x0 and after x1 the sine goes on
    at the end wavelengths (phase and its slope continuous: the height is C1)."""
    amplitude: float = 0.005
    lambda_start: float = 2.0
    lambda_end: float = 0.2
    x0: float = 0.0
    x1: float = 20.0
    name: str = "sine_sweep"

    def __post_init__(self):
        _check("sine_sweep", amplitude=(self.amplitude, self.amplitude > 0, "> 0 m"),
               lambda_start=(self.lambda_start, self.lambda_start > 0, "> 0 m"),
               lambda_end=(self.lambda_end, self.lambda_end > 0, "> 0 m"),
               x1=(self.x1, self.x1 > self.x0, f"> x0 = {self.x0}"))

    def describe(self):
        return {"type": self.name, "amplitude": self.amplitude, "lambda_start": self.lambda_start,
                "lambda_end": self.lambda_end, "x0": self.x0, "x1": self.x1}

    def wavelength(self, x: float) -> float:
        s = min(max((x - self.x0) / (self.x1 - self.x0), 0.0), 1.0)
        return self.lambda_start + s * (self.lambda_end - self.lambda_start)

    def _phase(self, x):
        ls, le, L = self.lambda_start, self.lambda_end, self.x1 - self.x0
        k = (le - ls) / L
        xs = ca.fmin(ca.fmax(x, self.x0), self.x1) - self.x0
        if abs(le - ls) < 1e-12 * max(ls, le):
            inside = 2 * math.pi * xs / ls
        else:
            inside = 2 * math.pi / k * ca.log1p(k * xs / ls)
        before = ca.fmin(x - self.x0, 0.0)
        after = ca.fmax(x - self.x1, 0.0)
        return inside + 2 * math.pi * before / ls + 2 * math.pi * after / le

    def phase(self, x: float) -> float:
        """Phase (rad) at x, numeric."""
        return float(self._phase(ca.DM(float(x))))

    def max_height(self):
        return self.amplitude

    def shape(self, x, y, t, e):
        return self.amplitude * ca.sin(self._phase(x)), ca.SX.zeros(3)


#: ISO 8608 displacement PSD G_d(n0) at n0 = 0.1 cycles/m, geometric class means (m^3)
ISO8608_GD0 = {c: 16e-6 * 4 ** i for i, c in enumerate("ABCDEFGH")}
ISO8608_N0 = 0.1


@dataclass
class StochasticRoad(Road):
    """An ISO 8608 road of class ``road_class`` (A..H), a 2D profile along x (constant across y): a fixed
    sum of ``n_waves`` cosines h = sum_i A_i cos(2 pi n_i x + phi_i), random phases from ``seed``, spatial
    frequencies n_i log-spaced over [n_min, n_max] (cycles/m; ISO 8608 band 0.011 .. 2.83). The PSD is
    G_d(n) = G_d(n0) (n / n0)^-2, n0 = 0.1 cycles/m, G_d(n0) the class mean (A 16e-6 m^3, x4 per class);
    A_i = sqrt(2 G_d(n_i) dn_i) with G_d(n_i) dn_i the exact integral of the PSD over the i-th log bin,
    so the profile's variance equals the PSD integral over the band. ``n_waves`` cos terms are compiled
    into every block kernel: keep it at a few hundred."""
    road_class: str = "C"
    seed: int = 0
    n_waves: int = 200
    n_min: float = 0.011
    n_max: float = 2.83
    name: str = "stochastic"

    def __post_init__(self):
        cls = str(self.road_class).strip().upper()
        _check("stochastic", road_class=(self.road_class, cls in ISO8608_GD0, "an ISO 8608 class A..H"),
               n_waves=(self.n_waves, float(self.n_waves) == int(self.n_waves) and 1 <= int(self.n_waves) <= 5000,
                        "an integer in 1..5000"),
               seed=(self.seed, float(self.seed) == int(self.seed) and int(self.seed) >= 0, "an integer >= 0"),
               n_min=(self.n_min, self.n_min > 0, "> 0 cycles/m"),
               n_max=(self.n_max, self.n_max > self.n_min, f"> n_min = {self.n_min} cycles/m"))
        self.road_class, self.n_waves, self.seed = cls, int(self.n_waves), int(self.seed)

    def describe(self):
        return {"type": self.name, "class": self.road_class, "seed": self.seed, "n_waves": self.n_waves,
                "n_min": self.n_min, "n_max": self.n_max}

    def psd(self, n):
        """G_d(n), m^3."""
        return ISO8608_GD0[self.road_class] * (np.asarray(n, dtype=float) / ISO8608_N0) ** -2

    def band_variance(self) -> float:
        """Integral of G_d over [n_min, n_max] (m^2): the profile's variance."""
        return ISO8608_GD0[self.road_class] * ISO8608_N0 ** 2 * (1 / self.n_min - 1 / self.n_max)

    def waves(self):
        """(n_i cycles/m, A_i m, phi_i rad) of the cosines."""
        edges = np.geomspace(self.n_min, self.n_max, self.n_waves + 1)
        n = np.sqrt(edges[:-1] * edges[1:])
        power = ISO8608_GD0[self.road_class] * ISO8608_N0 ** 2 * (1 / edges[:-1] - 1 / edges[1:])
        phase = np.random.default_rng(self.seed).uniform(0.0, 2 * math.pi, self.n_waves)
        return n, np.sqrt(2 * power), phase

    def profile(self, x):
        """Numeric heights at positions x (numpy, for plots and checks)."""
        n, amp, phase = self.waves()
        x = np.asarray(x, dtype=float)
        return (amp * np.cos(2 * math.pi * n * x[..., None] + phase)).sum(-1)

    def max_height(self):
        """No higher than its amplitudes' sum (a hair above it for rounding): loose, all crests never line up,
        but it lets the tread screen the belt segments far above the road."""
        _, amp, _ = self.waves()
        top = float(np.sum(amp))
        return top + 1e-9 * (1.0 + top)

    def shape(self, x, y, t, e):
        n, amp, phase = self.waves()
        h = ca.SX(0.0)
        for ni, ai, pi in zip(n, amp, phase):
            h = h + float(ai) * ca.cos(float(2 * math.pi * ni) * x + float(pi))
        return h, ca.SX.zeros(3)


@dataclass
class HydropulserFunction(Road):
    """A flat plate moving vertically with a built-in time function: h = offset + amplitude sin(2 pi f t +
    phase), surface velocity its derivative (0, 0, dh/dt)."""
    amplitude: float = 0.005
    frequency: float = 10.0
    offset: float = 0.0
    phase_deg: float = 0.0
    name: str = "hydropulser_function"

    def __post_init__(self):
        _check("hydropulser_function", amplitude=(self.amplitude, self.amplitude >= 0, ">= 0 m"),
               frequency=(self.frequency, self.frequency >= 0, ">= 0 Hz"))

    def describe(self):
        return {"type": self.name, "amplitude": self.amplitude, "frequency": self.frequency, "offset": self.offset,
                "phase_deg": self.phase_deg}

    def shape(self, x, y, t, e):
        w = 2 * math.pi * self.frequency
        arg = w * t + math.radians(self.phase_deg)
        h = self.offset + self.amplitude * ca.sin(arg) + 0 * x
        return h, ca.vertcat(0, 0, self.amplitude * w * ca.cos(arg))



def _spec_value(spec, key, value):
    key = key.strip()
    if key in _STRING_KEYS:
        return value.strip()
    try:
        return float(value)
    except ValueError:
        raise ModelError(f"road spec {spec!r}: {key} = {value!r} is not a number") from None


_STRING_KEYS = {"class", "file", "path", "method"}


def road_from_spec(spec: str) -> Road:
    """'flat', 'cleat:height=0.01,width=0.02,x0=0.5[,ramp=..,direction_deg=..]', 'sine:amplitude=..,wavelength=..',
    'drum:radius=1.0[,outer=0]', 'hydropulser', 'flat_belt',
    'plank:height=0.02,length=0.3,x0=1[,edge=..]', 'pothole:depth=0.03,length=0.3,x0=1[,width=..,y0=..,edge=..]',
    'ramp:height=0.05,length=1,x0=1', 'bump:height=0.02,length=0.5,x0=1', 'sine_sweep:amplitude=..,lambda_start=..,lambda_end=..,x0=..,x1=..',
    'stochastic:class=C[,seed=0,n=200,n_min=0.011,n_max=2.83]' (also 'iso8608:...'),
    'grid:file=road.csv|road.npz[,method=linear|bspline]', 'crg:file=road.crg[,method=..]',
    'hydropulser_function:amplitude=..,frequency=..[,offset=..,phase_deg=..]'."""
    name, _, args = spec.partition(":")
    kwargs = {}
    for item in filter(None, args.split(",")):
        key, eq, value = item.partition("=")
        if not eq:
            raise ModelError(f"road spec {spec!r}: expected key=value, got {item!r}")
        kwargs[key.strip()] = _spec_value(spec, key, value)
    from .crg import CrgRoad
    from .grid import GridRoad
    table = {"flat": FlatRoad, "cleat": Cleat, "sine": Sine, "drum": Drum, "hydropulser": Hydropulser,
             "flat_belt": FlatBelt, "plank": Plank, "pothole": Pothole, "ramp": Ramp, "sine_sweep": SineSweep,
             "bump": Bump, "stochastic": StochasticRoad, "iso8608": StochasticRoad, "grid": GridRoad.from_file,
             "crg": CrgRoad.from_file, "hydropulser_function": HydropulserFunction}
    key = name.strip().lower()
    cls = table.get(key)
    if cls is None:
        raise ModelError(f"unknown road {name!r}; roads: {sorted(table)}")
    if "height" in kwargs:
        kwargs["height_m"] = kwargs.pop("height")
    if "outer" in kwargs:
        kwargs["outer"] = bool(kwargs["outer"])
    if key in ("stochastic", "iso8608"):
        if "class" in kwargs:
            kwargs["road_class"] = kwargs.pop("class")
        if "n" in kwargs:
            kwargs["n_waves"] = kwargs.pop("n")
        for k in ("seed", "n_waves"):
            if k in kwargs:
                if kwargs[k] != int(kwargs[k]):
                    raise ModelError(f"road spec {spec!r}: {k} = {kwargs[k]} must be an integer")
                kwargs[k] = int(kwargs[k])
    if key in ("grid", "crg"):
        if "path" in kwargs:
            kwargs["file"] = kwargs.pop("path")
        if "file" not in kwargs:
            raise ModelError(f"road spec {spec!r}: {key} needs file=PATH")
        kwargs["path"] = kwargs.pop("file")
    for k, v in kwargs.items():
        if isinstance(v, str) and k not in ("road_class", "path", "method"):
            raise ModelError(f"road spec {spec!r}: {k} = {v!r} is not a number")
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ModelError(f"road spec {spec!r}: {exc}") from None
