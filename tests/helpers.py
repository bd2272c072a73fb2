"""Small builders shared by several test files."""
import math
from pathlib import Path

import numpy as np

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


# -- the command line, run as a user would (a subprocess) ----------------------------------
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
COARSE = ("--segments", "60", "--shapes", "3", "--blocks", "24")     # test numerics for tires on the CLI


def ftcas(*args, cache=None, timeout=180):
    """Run ``ftcas ARGS`` with -O1 builds and the tests' compile cache."""
    import os
    import subprocess
    import sys
    env = dict(os.environ)
    env["FTCAS_OPT"] = "-O1"
    env["FTCAS_CACHE"] = str(cache or ROOT / "build" / "test-cache")
    env.pop("FTCAS_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "ftcas.cli.main", *map(str, args)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def assert_user_error(proc):
    """Exit 2, an error line, and no traceback."""
    assert proc.returncode == 2, proc.stderr
    assert "error" in proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout


def rim_rotation(toe: float, camber: float, spin: float):
    """Rim to global rotation (rows): toe about z, camber about x, spin about the rim's y axis."""
    cz, sz, cx, sx, cy, sy = (f(a) for a in (toe, camber, spin) for f in (math.cos, math.sin))
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    return rz @ rx @ ry
