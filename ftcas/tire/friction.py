"""Rubber-road friction mu(v, p, T) of the FTire kind.

Four friction values at each of three ground pressures, with the slip velocities where they hold:

    mu_adhesion  at v = 0                  (break-away of a sticking block)
    mu_max       at v = max_friction_velocity
    mu_sliding   at v = sliding_velocity
    mu_blocking  at v >= blocking_velocity (locked-wheel sliding)

Between the velocities the curve is a smoothstep (C1, flat at the nodes), so Newton sees a
continuous slope; between the pressures it is linear, clamped outside the low-high range.
Temperature shifts the velocity axis by the Williams-Landel-Ferry factor (a master curve of
log10(a_T v), Grosch 1963): log10 a_T = -C1 (T - T_ref) / (C2 + T - T_ref).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ModelError

LEVELS = ("low", "med", "high")
KINDS = ("adhesion", "max", "sliding", "blocking")


@dataclass(frozen=True)
class FrictionLaw:
    mu: dict                     # mu[kind] = (low, med, high)
    pressures: tuple             # ground pressures (Pa) of low, med, high
    velocities: tuple            # max_friction, sliding, blocking velocities (m/s)
    wlf_c1: float = 8.86
    wlf_c2: float = 101.6
    reference_temperature: float = 293.15
    temperature_sensitive: bool = False

    def __post_init__(self):
        v = self.velocities
        if not (0 < v[0] < v[1] < v[2]):
            raise ModelError(f"friction velocities must rise: max_friction {v[0]} < sliding {v[1]} < blocking {v[2]}")
        p = self.pressures
        if not (0 <= p[0] < p[1] < p[2]):
            raise ModelError(f"ground pressures must rise: low {p[0]} < med {p[1]} < high {p[2]}")
        for kind in KINDS:
            if any(m < 0 for m in self.mu[kind]):
                raise ModelError(f"mu_{kind}: friction coefficients must be >= 0")

    @classmethod
    def constant(cls, mu: float) -> "FrictionLaw":
        """The same mu at every velocity and pressure (brush-model validation)."""
        return cls({k: (mu, mu, mu) for k in KINDS}, (1e4, 1e5, 1e6), (0.5, 3.0, 30.0))

    def _levels(self, p, lib):
        """Interpolation weights (low, med, high) of ground pressure p."""
        p0, p1, p2 = self.pressures
        a = lib.fmin(lib.fmax((p - p0) / (p1 - p0), 0.0), 1.0)
        b = lib.fmin(lib.fmax((p - p1) / (p2 - p1), 0.0), 1.0)
        return (1 - a), a * (1 - b), a * b

    def __call__(self, v, p, temperature=None):
        """mu at slip speed v (m/s, >= 0), ground pressure p (Pa), tread temperature (K); SX or numbers."""
        lib = ca if isinstance(v, (ca.SX, ca.MX)) or isinstance(p, (ca.SX, ca.MX)) else np
        if self.temperature_sensitive and temperature is not None:
            dT = temperature - self.reference_temperature
            v = v * 10 ** (-self.wlf_c1 * dT / (self.wlf_c2 + dT))
        wl, wm, wh = self._levels(p, lib)
        mu = {k: wl * self.mu[k][0] + wm * self.mu[k][1] + wh * self.mu[k][2] for k in KINDS}
        nodes = [0.0, *self.velocities]
        values = [mu["adhesion"], mu["max"], mu["sliding"], mu["blocking"]]
        out = values[-1]
        # from the last interval down, so each segment overrides the tail beyond it
        for i in range(len(nodes) - 2, -1, -1):
            s = lib.fmin(lib.fmax((v - nodes[i]) / (nodes[i + 1] - nodes[i]), 0.0), 1.0)
            smooth = s * s * (3 - 2 * s)
            seg = values[i] + (values[i + 1] - values[i]) * smooth
            out = lib.if_else(v < nodes[i + 1], seg, out) if lib is ca else np.where(v < nodes[i + 1], seg, out)
        return out
