"""A closed ring of point masses, each tied to its neighbours and to ground (a foundation).

The prototype of the belt: ``n`` repeated segments, one kernel per element type, so the generated
code is the same for 60 or 360 segments. Frequencies: omega_j^2 = (k_f + 4 k sin^2(j pi / n)) / m.
"""
import numpy as np

from ftcas.modeling.elements import PointMass, SpringDamper
from ftcas.modeling.system import System


def build_system(n: int = 60, m: float = 0.05, k: float = 2.0e5, k_foundation: float = 1.0e4,
                 d: float = 0.0) -> System:
    ring = System("ring_of_masses")
    masses = ring.add("segment", PointMass(), count=n, m=m)
    links = ring.add("link", SpringDamper(), count=n, k=k, d=d)
    foundation = ring.add("foundation", SpringDamper(), count=n, k=k_foundation, d=d)
    ring.connect(links.port("a"), masses.port("x"))
    ring.connect(links.port("b"), masses.port("x")[np.roll(np.arange(n), -1)])
    ring.connect(foundation.port("b"), masses.port("x"))
    ring.ground(foundation.port("a"))
    ring.output("kinetic_energy", masses, "kinetic_energy")
    ring.output("potential_energy", links, "potential_energy")
    ring.output("foundation_energy", foundation, "potential_energy")
    return ring
