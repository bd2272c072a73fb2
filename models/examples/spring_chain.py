"""Fixed-fixed chain of point masses and springs: the mechanism's first example.

Eigenfrequencies: omega_j = 2 sqrt(k/m) sin(j pi / (2 (n + 1))), j = 1..n.
"""
from ftcas.modeling.elements import PointMass, SpringDamper
from ftcas.modeling.system import System


def build_system(n: int = 10, m: float = 1.0, k: float = 1.0e4, d: float = 0.0, k3: float = 0.0) -> System:
    chain = System("spring_chain")
    masses = chain.add("mass", PointMass(), count=n, m=m)
    springs = chain.add("spring", SpringDamper(), count=n + 1, k=k, d=d, k3=k3)
    chain.connect(springs.port("a")[1:], masses.port("x"))
    chain.connect(springs.port("b")[:-1], masses.port("x"))
    chain.ground(springs.port("a")[0])
    chain.ground(springs.port("b")[-1])
    chain.output("kinetic_energy", masses, "kinetic_energy")
    chain.output("potential_energy", springs, "potential_energy")
    chain.output("wall_force", springs, "force", elements=[0])
    return chain
