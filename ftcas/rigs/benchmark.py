"""The real-time benchmark: the default tire rolling at 60 km/h under about 4 kN over a flat road with
a 10 mm x 20 mm cleat, single thread, in a standard and a real-time numerics set, and the scaling of
the cost with segments and blocks per segment.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..discretize.scheme import NewtonOptions
from ..road import Cleat
from ..tire.model import Tire
from .loading import load_deflection, press
from .rolling import RollingCase, trajectory

CONFIGS = {
    "standard": {"segments": 80, "shapes": 7, "blocks": 40, "strips": 8, "h": 2e-4},
    "rt": {"segments": 60, "shapes": 3, "blocks": 15, "strips": 5, "h": 2.5e-4},
}
# Newton's tolerance of the sets, in each unknown's nominal (1 mm for the belt's dofs): the library's default.
# Looser ones are cheaper (rt: 1e-6 some 10 % per step) but not free: the stick / slide decisions of the blocks
# then differ, and over the cleat the hub force F_z strays from the run at h / 4 by rms 10 N instead of 4.7 N
# (standard set; README)
NEWTON_TOL = NewtonOptions().tol
SPEED, LOAD = 60 / 3.6, 4000.0
HUB_WRENCH = tuple(f"hub_{kind}_{axis}" for kind in ("force", "moment") for axis in "xyz")


@dataclass
class BenchResult:
    name: str
    segments: int
    shapes: int
    blocks: int
    h: float
    newton_tol: float
    steps: int
    unknowns: int
    wall_s: float
    rtf: float
    us_per_step: float
    newton_per_step: float
    factorizations_per_step: float
    halvings: int
    peak_fz_n: float


def run_config(path: str | Path, name: str, segments: int, shapes: int, blocks: int, strips: int, h: float,
               duration: float = 1.0, newton_tol: float = NEWTON_TOL) -> BenchResult:
    base = Tire.from_file(path, segments=segments, shapes=shapes, blocks=blocks, strips=strips)
    cleat_x = 0.5 * SPEED * duration                       # met half way
    tire = Tire(base.params, name=f"bench_{name}_{segments}_{shapes}_{blocks}",
                road=Cleat(x0=cleat_x, height_m=0.01, width=0.02),
                newton=NewtonOptions(tol=newton_tol, rtol=newton_tol))
    point = load_deflection(tire, [LOAD])[0]
    height = tire.unloaded_radius - point.deflection_m
    inst = press(tire, point.deflection_m, increments=10)
    inst.initialize()
    n = int(round(duration / h))
    U = trajectory(tire, RollingCase(SPEED, load=LOAD), height, tire.unloaded_radius - point.deflection_m / 3, n, h)
    before = inst.stats()
    start = time.perf_counter()
    # what a vehicle model reads from its tire every step: the hub wrench (the contact-patch outputs of
    # every block, energies and the like are left out, as the C API's ftcas_tire_hub_wrench leaves them)
    res = inst.simulate(n, h, u=U, record_x=False, record_outputs=list(HUB_WRENCH))
    wall = time.perf_counter() - start
    stats = inst.stats()
    steps = stats["steps"] - before["steps"]
    newton = stats["newton_iterations"] - before["newton_iterations"]
    fz = res.output("hub_force_z")
    return BenchResult(name, segments, shapes, blocks, h, newton_tol, n, tire.flat.nx, wall, wall / (n * h), 1e6 * wall / n,
                       newton / max(steps, 1), (stats["factorizations"] - before["factorizations"]) / max(steps, 1),
                       stats["halvings"] - before["halvings"], float(fz.max() - fz[0]))


def slope(xs, ys) -> float:
    """Log-log slope of cost against size."""
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def benchmark(path: str | Path, duration: float = 1.0, scaling_duration: float = 0.2, progress=None,
              newton_tol: float = NEWTON_TOL) -> dict:
    configs = []
    for name, c in CONFIGS.items():
        configs.append(run_config(path, name, duration=duration, newton_tol=newton_tol, **c))
        if progress:
            progress(name)
    scaling = []
    rt = CONFIGS["rt"]
    for segments in (60, 120, 240):
        scaling.append(run_config(path, "segments", segments, rt["shapes"], rt["blocks"], rt["strips"], rt["h"],
                                  scaling_duration, newton_tol))
        if progress:
            progress(f"{segments} segments")
    for blocks in (15, 40, 80):
        strips = 5 if blocks % 5 == 0 else 4
        scaling.append(run_config(path, "blocks", rt["segments"], rt["shapes"], blocks, strips, rt["h"],
                                  scaling_duration, newton_tol))
        if progress:
            progress(f"{blocks} blocks")
    seg = [r for r in scaling if r.name == "segments"]
    blk = [r for r in scaling if r.name == "blocks"]
    return {
        "scenario": {"model": str(path), "speed_mps": SPEED, "load_n": LOAD, "cleat_mm": [10, 20],
                     "duration_s": duration, "threads": 1, "newton_tol": newton_tol,
                     "outputs": list(HUB_WRENCH)},
        "configs": [asdict(r) for r in configs],
        "scaling": [asdict(r) for r in scaling],
        "slopes": {"segments": slope([r.segments for r in seg], [r.us_per_step for r in seg]),
                   "blocks": slope([r.blocks for r in blk], [r.us_per_step for r in blk])},
        "targets": {"standard_rtf": 1.0, "rt_rtf": 0.25, "slope": 1.1},
    }
