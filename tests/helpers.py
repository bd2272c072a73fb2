"""Small builders shared by several test files."""
import math
from pathlib import Path

from ftcas.io.model_files import load_system
from ftcas.modeling.elements import PointMass, SpringDamper
from ftcas.modeling.system import System
from ftcas.runtime.native import compile_model

ROOT = Path(__file__).resolve().parents[1]


def example(name: str, **options) -> System:
    """System of one of the example set-ups in models/examples."""
    return load_system(ROOT / "models" / "examples" / f"{name}.py", **options)


def compiled(system: System, **flatten_options):
    return compile_model(system.flatten(**flatten_options))


def oscillator(m: float = 1.0, k: float = 4 * math.pi ** 2, d: float = 0.0, k3: float = 0.0,
               name: str = "oscillator") -> System:
    """One mass on a spring to ground: omega = sqrt(k/m)."""
    s = System(name)
    mass = s.add("mass", PointMass(), m=m)
    spring = s.add("spring", SpringDamper(), k=k, d=d, k3=k3)
    s.ground(spring.port("a"))
    s.connect(spring.port("b"), mass.port("x"))
    s.output("kinetic_energy", mass, "kinetic_energy")
    s.output("potential_energy", spring, "potential_energy")
    return s
