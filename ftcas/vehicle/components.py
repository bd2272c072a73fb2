"""Lumped vehicle components for suspension studies, in the same component layer as the tire.

Coordinates: global z up (ISO 8855), heave in metres from the road datum, pitch about +y (nose
down positive, so a point at x = lever moves by -lever sin(pitch)). A suspension joins a body
attachment point to a wheel: either a point-mass wheel (1 dof: z) or the free rim of an ftcas tire
(4 dofs: x, y, z, spin), whose belt then carries the wheel load into the road.
"""
from __future__ import annotations

import casadi as ca

from ..modeling.component import Component, ElementBuilder


class VehicleBody(Component):
    """The sprung mass: heave ``z`` and, with option ``pitch=True``, pitch angle, under gravity."""

    def define(self, e: ElementBuilder) -> None:
        m = e.parameter("mass", unit="kg", positive=True)
        g = e.parameter("gravity", 9.81, unit="m/s^2")
        z = e.dof("z", mass=m, nominal=1e-3)
        e.apply(z, -m * g)
        dofs = [z]
        if self.options.get("pitch"):
            inertia = e.parameter("pitch_inertia", unit="kg m^2", positive=True)
            dofs.append(e.dof("pitch", mass=inertia, nominal=1e-3, unit="rad"))
            e.output("pitch", dofs[1].q)
            e.output("pitch_acceleration", dofs[1].a)
        e.expose("body", *dofs)
        e.output("z", z.q)
        e.output("velocity", z.v)
        e.output("acceleration", z.a)


class Wheel(Component):
    """A point-mass wheel (unsprung mass) for point-contact tire models: one vertical dof ``z``."""

    def define(self, e: ElementBuilder) -> None:
        m = e.parameter("mass", unit="kg", positive=True)
        g = e.parameter("gravity", 9.81, unit="m/s^2")
        z = e.dof("z", mass=m, nominal=1e-3)
        e.apply(z, -m * g)
        e.expose("wheel", z)
        e.output("z", z.q)
        e.output("velocity", z.v)


class Suspension(Component):
    """Spring, damper and force actuator between a body attachment point and a wheel.

    With travel d = z_attachment - z_wheel - design_length (extension positive) the body is pushed up by

        F = preload - k d - c d' + F_act,        tau F_act' = command - F_act

    and the wheel down by the same force. The actuator is a first-order lag of bandwidth 1/(2 pi tau)
    on the command input (option ``command``, default ``actuator_command``, N). Options: ``pitch``
    (the body port carries heave and pitch; parameter ``lever`` is the attachment's x from the centre
    of gravity), ``wheel_dofs`` 1 (point-mass wheel) or 4 (free rim: x, y, z, spin).
    """

    def define(self, e: ElementBuilder) -> None:
        pitch = bool(self.options.get("pitch"))
        wheel_dofs = int(self.options.get("wheel_dofs", 1))
        command = e.input(self.options.get("command", "actuator_command"), 0.0, unit="N")
        k = e.parameter("stiffness", unit="N/m", min=0.0)
        c = e.parameter("damping", unit="N s/m", min=0.0)
        preload = e.parameter("preload", 0.0, unit="N", doc="spring force at design length (static load)")
        length = e.parameter("design_length", 0.0, unit="m", doc="attachment height over wheel centre at preload")
        tau = e.parameter("actuator_time_constant", 0.005, unit="s", positive=True)
        lever = e.parameter("lever", 0.0, unit="m") if pitch else 0.0
        body = e.port("body", 2 if pitch else 1)
        wheel = e.port("wheel", wheel_dofs)
        z_w, v_w = wheel.q[2 if wheel_dofs == 4 else 0], wheel.v[2 if wheel_dofs == 4 else 0]
        if pitch:
            theta, dtheta = body.q[1], body.v[1]
            z_att = body.q[0] - lever * ca.sin(theta)
            v_att = body.v[0] - lever * ca.cos(theta) * dtheta
        else:
            z_att, v_att = body.q[0], body.v[0]
        actuator = e.state("actuator_force", capacity=tau, nominal=100.0, unit="N")
        e.der(actuator, command - actuator.value)
        travel = z_att - z_w - length
        rate = v_att - v_w
        spring = preload - k * travel
        damper = -c * rate
        force = spring + damper + actuator.value
        body_force = ca.vertcat(force, -lever * ca.cos(body.q[1]) * force) if pitch else force
        e.apply(body, body_force)
        wheel_force = ca.SX.zeros(wheel_dofs)
        wheel_force[2 if wheel_dofs == 4 else 0] = -force
        e.apply(wheel, wheel_force)
        e.output("travel", travel)
        e.output("travel_rate", rate)
        e.output("wheel_velocity", v_w)
        e.output("force", force)
        e.output("spring_force", spring)
        e.output("damper_force", damper)
        e.output("actuator_force", actuator.value)
        e.output("actuator_rate", (command - actuator.value) / tau)
        e.output("actuator_power", actuator.value * rate)


class PointContactTire(Component):
    """A point-contact tire: radial spring and damper between a point-mass wheel and the road height
    under it (input ``road_height``, m; ``road_height_rate``, m/s). ``unilateral=True`` lets it lift
    off; the linear form (default) is the textbook quarter-car tire."""

    def define(self, e: ElementBuilder) -> None:
        k = e.parameter("stiffness", unit="N/m", positive=True)
        c = e.parameter("damping", 0.0, unit="N s/m", min=0.0)
        radius = e.parameter("radius", unit="m", positive=True, doc="wheel centre height at zero load")
        road = e.input(self.options.get("road_input", "road_height"), 0.0, unit="m")
        road_rate = e.input(self.options.get("road_input", "road_height") + "_rate", 0.0, unit="m/s")
        wheel = e.port("wheel")
        deflection = road + radius - wheel.q
        force = k * deflection + c * (road_rate - wheel.v)
        if self.options.get("unilateral"):
            force = ca.fmax(force, 0.0)
        e.apply(wheel, force)
        e.output("deflection", deflection)
        e.output("load", force)


class WheelGuide(Component):
    """Stiff longitudinal and lateral guidance of a free rim along x = x0 + speed t,
    y = lateral_speed t: the suspension's links, which carry the tire's horizontal forces to the
    body (here: to ground)."""

    def define(self, e: ElementBuilder) -> None:
        x0 = e.parameter("x0", 0.0, unit="m")
        speed = e.parameter("speed", 0.0, unit="m/s")
        lateral_speed = e.parameter("lateral_speed", 0.0, unit="m/s")
        k = e.parameter("stiffness", 2.0e6, unit="N/m", positive=True)
        c = e.parameter("damping", 1.0e4, unit="N s/m", min=0.0, doc="about half critical with the wheel")
        rim = e.port("rim", 4)
        t = e.time
        fx = -k * (rim.q[0] - x0 - speed * t) - c * (rim.v[0] - speed)
        fy = -k * (rim.q[1] - lateral_speed * t) - c * (rim.v[1] - lateral_speed)
        e.apply(rim, ca.vertcat(fx, fy, 0, 0))
        e.output("force_x", fx)
        e.output("force_y", fy)


# ISO 2631-1:1997 Annex A, weighting Wk (vertical whole-body vibration, seated): band limiting
# high pass f1 and low pass f2 (Q = 1/sqrt 2), acceleration-velocity transition f3, f4, Q4 and
# upward step f5, Q5, f6, Q6
WK = {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63, "f5": 2.37, "Q5": 0.91, "f6": 3.35, "Q6": 0.91}


def wk_sections(p: dict = WK) -> list[tuple[tuple[float, float, float], tuple[float, float]]]:
    """The Wk filter as four second-order sections ((b2, b1, b0), (a1, a0)) of
    (b2 s^2 + b1 s + b0) / (s^2 + a1 s + a0), in the order high pass, low pass, transition, step."""
    import math
    w = {k: 2 * math.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6")}
    q = 1 / math.sqrt(2)
    return [((1.0, 0.0, 0.0), (w["f1"] / q, w["f1"] ** 2)),
            ((0.0, 0.0, w["f2"] ** 2), (w["f2"] / q, w["f2"] ** 2)),
            # (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2) = w4^2 (s/w3 + 1) / (s^2 + w4/Q4 s + w4^2)
            ((0.0, w["f4"] ** 2 / w["f3"], w["f4"] ** 2), (w["f4"] / p["Q4"], w["f4"] ** 2)),
            # (s^2 + w5/Q5 s + w5^2) / (s^2 + w6/Q6 s + w6^2): 1 at high frequency, (f5/f6)^2 at 0
            ((1.0, w["f5"] / p["Q5"], w["f5"] ** 2), (w["f6"] / p["Q6"], w["f6"] ** 2))]


class ComfortFilter(Component):
    """The body acceleration weighted by ISO 2631-1 Wk (output ``weighted_acceleration``): four
    second-order sections in controllable canonical form, eight first-order states driven by the
    body's heave acceleration (port ``body``; with option ``pitch`` the port carries heave and pitch)."""

    def define(self, e: ElementBuilder) -> None:
        body = e.port("body", 2 if self.options.get("pitch") else 1)
        signal = body.a[0]
        for k, ((b2, b1, b0), (a1, a0)) in enumerate(wk_sections()):
            x1 = e.state(f"s{k}_1", nominal=1e-3)
            x2 = e.state(f"s{k}_2", nominal=1e-2)
            e.der(x1, x2.value)
            e.der(x2, -a0 * x1.value - a1 * x2.value + signal)
            signal = (b0 - b2 * a0) * x1.value + (b1 - b2 * a1) * x2.value + b2 * signal
        e.output("weighted_acceleration", signal)
