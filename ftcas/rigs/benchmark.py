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

# reuse_steps (NewtonOptions): how many steps LU factors serve after the one they were made in, the cheapest for
# each set (twelfth session, from one pressed state at 1e-5: rt 3 / 4 / 6 -> 2.95 / 2.97 / 3.13 Newton iterations
# and 0.33 / 0.31 / 0.33 factorisations a step, standard 4 / 5 / 7 -> 2.81 / 2.85 / 3.13 and 0.20 / 0.17 / 0.18;
# the library's default is 4). Since the fourteenth session the tire's ring symmetry keeps factors far longer
# (NewtonOptions.cyclic_reuse_steps, 1000: rt 4 / 8 / 16 / 32 / 1000 -> 0.22 / 0.14 / 0.09 / 0.06 / 0.04
# factorisations a step at 3.00-3.05 iterations), and reuse_steps serves models without one
CONFIGS = {
    "standard": {"segments": 80, "shapes": 7, "blocks": 40, "strips": 8, "h": 2e-4, "reuse_steps": 5},
    "rt": {"segments": 60, "shapes": 3, "blocks": 15, "strips": 5, "h": 2.5e-4, "reuse_steps": 4},
}
# The tire is pressed onto the road with the library's Newton tolerance (1e-10 of each unknown's nominal, 1 mm
# for the belt's dofs) and rolls with STEP_TOL, as a host settles tight and steps looser. From the same
# pressed state, rolling at 1e-5 moves the hub forces by at most 0.48 N (rt) and 0.19 N (standard) against
# rolling at 1e-12 (`ftcas bench tolerance`, twelfth session; the eleventh session's step needed 1e-6 for
# 0.98 / 0.25 N: the side walls' friction sliders now converge far below the tolerance; a discrete stick /
# slide or contact decision going the other way can make it a few N: README), far below
# what the step size itself moves them (36 N at the cleat against h / 4). (The press itself must stay tight:
# the side walls' friction sliders stick wherever its iterations leave them, and a looser press shifts F_z
# by 5-20 N for the whole run, which is what once looked like the rolling tolerance's error.)
STEP_TOL = 1e-5
PRESS_TOL = NewtonOptions().tol
TOLERANCES = (1e-12, 1e-10, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4)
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
    repeats: int = 1
    activity_checks_per_step: float = 0.0   # contact elements' activity and group bounds evaluated (screening)
    screening_redos: int = 0                # steps redone without screening (a screened element came into action)
    reuse_steps: int = NewtonOptions().reuse_steps   # steps LU factors serve after their own (NewtonOptions)
    # steps they serve while the model's cyclic symmetry keeps them in step with the contact patch, 0: none
    cyclic_reuse_steps: int = 0


@dataclass
class Rolling:
    """A pressed tire ready to roll over the cleat: the instance, its pressed state and the rim inputs."""
    name: str
    tire: Tire
    inst: object
    pressed: tuple
    inputs: np.ndarray
    h: float

    def roll(self, newton_tol: float):
        """Roll from the pressed state with ``newton_tol``: (hub wrench result, wall seconds, stats delta)."""
        inst = self.inst
        t, x, v, modes, u = self.pressed
        inst.reset(t=t, x=x, v=v, modes=modes, u=u)
        inst.initialize()
        inst.set_newton_tolerance(newton_tol)
        before = inst.stats()
        start = time.perf_counter()
        # what a vehicle model reads from its tire every step: the hub wrench (the contact-patch outputs of
        # every block, energies and the like are left out, as the C API's ftcas_tire_hub_wrench leaves them)
        res = inst.simulate(len(self.inputs), self.h, u=self.inputs, record_x=False, record_outputs=list(HUB_WRENCH))
        wall = time.perf_counter() - start
        after = inst.stats()
        counts = ("steps", "newton_iterations", "factorizations", "halvings", "activity_checks", "screening_redos")
        return res, wall, {k: after[k] - before[k] for k in counts}


def prepare(path: str | Path, name: str, segments: int, shapes: int, blocks: int, strips: int, h: float,
            duration: float = 1.0, reuse_steps: int = NewtonOptions().reuse_steps) -> Rolling:
    """The set's tire pressed to LOAD (tight tolerance) and the rim's path at SPEED over the cleat."""
    base = Tire.from_file(path, segments=segments, shapes=shapes, blocks=blocks, strips=strips)
    cleat_x = 0.5 * SPEED * duration                       # met half way
    tire = Tire(base.params, name=f"bench_{name}_{segments}_{shapes}_{blocks}",
                road=Cleat(x0=cleat_x, height_m=0.01, width=0.02),
                newton=NewtonOptions(tol=PRESS_TOL, rtol=PRESS_TOL, reuse_steps=reuse_steps))
    point = load_deflection(tire, [LOAD])[0]
    height = tire.unloaded_radius - point.deflection_m
    inst = press(tire, point.deflection_m, increments=10)
    inst.initialize()
    n = int(round(duration / h))
    U = trajectory(tire, RollingCase(SPEED, load=LOAD), height, tire.unloaded_radius - point.deflection_m / 3, n, h)
    return Rolling(name, tire, inst, (inst.time, inst.x, inst.v, inst.modes, inst.inputs), U, h)


def run_config(path: str | Path, name: str, segments: int, shapes: int, blocks: int, strips: int, h: float,
               duration: float = 1.0, newton_tol: float = STEP_TOL, repeats: int = 1,
               reuse_steps: int = NewtonOptions().reuse_steps) -> BenchResult:
    """The set rolled ``repeats`` times from its pressed state (the same steps each time): the fastest run's
    wall time, which a busy or shared machine stretches least."""
    case = prepare(path, name, segments, shapes, blocks, strips, h, duration, reuse_steps)
    res, wall, d = case.roll(newton_tol)
    for _ in range(repeats - 1):
        wall = min(wall, case.roll(newton_tol)[1])
    n = len(case.inputs)
    fz = res.output("hub_force_z")
    return BenchResult(name, segments, shapes, blocks, h, newton_tol, n, case.tire.flat.nx, wall, wall / (n * h),
                       1e6 * wall / n, d["newton_iterations"] / max(d["steps"], 1),
                       d["factorizations"] / max(d["steps"], 1), d["halvings"], float(fz.max() - fz[0]), repeats,
                       d["activity_checks"] / max(d["steps"], 1), d["screening_redos"], reuse_steps,
                       case.tire.flat.newton.cyclic_reuse_steps if case.tire.flat.symmetry is not None else 0)


def tolerance_study(path: str | Path, name: str = "rt", tolerances=TOLERANCES, duration: float = 1.0,
                    progress=None) -> dict:
    """Accuracy per microsecond of the rolling step's Newton tolerance: the set rolled over the cleat from one
    pressed state at each tolerance; cost, and the largest hub force and moment differences against the
    tightest tolerance."""
    c = CONFIGS[name]
    case = prepare(path, name, duration=duration, **c)
    runs = []
    for tol in sorted(tolerances):
        res, wall, d = case.roll(tol)
        runs.append((tol, res, wall, d))
        if progress:
            progress(f"{tol:g}")
    ref = runs[0][1]

    def largest_difference(res, kind: str) -> float:
        return max(float(np.max(np.abs(res.output(f"hub_{kind}_{a}") - ref.output(f"hub_{kind}_{a}")))) for a in "xyz")

    rows = []
    for tol, res, wall, d in runs:
        steps = max(d["steps"], 1)
        force, moment = largest_difference(res, "force"), largest_difference(res, "moment")
        rows.append({"newton_tol": tol, "us_per_step": 1e6 * wall / len(case.inputs),
                     "newton_per_step": d["newton_iterations"] / steps,
                     "factorizations_per_step": d["factorizations"] / steps, "halvings": d["halvings"],
                     "max_force_diff_n": force, "max_moment_diff_nm": moment})
    return {"set": name, **c, "duration_s": duration, "reference_tol": runs[0][0], "press_tol": PRESS_TOL,
            "rows": rows}


def slope(xs, ys) -> float:
    """Log-log slope of cost against size."""
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def benchmark(path: str | Path, duration: float = 1.0, scaling_duration: float = 0.2, progress=None,
              newton_tol: float = STEP_TOL) -> dict:
    configs = []
    # the fastest of three rolls, as the scaling's: this 2-core machine slows now and then for a few seconds (one
    # run in eight of the twenty-first session's took 76 instead of 60-62 us a step for the rt set's both rolls)
    for name, c in CONFIGS.items():
        configs.append(run_config(path, name, duration=duration, newton_tol=newton_tol, repeats=3, **c))
        if progress:
            progress(name)
    scaling = []
    rt = CONFIGS["rt"]
    for segments in (60, 120, 240):
        scaling.append(run_config(path, "segments", segments, rt["shapes"], rt["blocks"], rt["strips"], rt["h"],
                                  scaling_duration, newton_tol, repeats=3, reuse_steps=rt["reuse_steps"]))
        if progress:
            progress(f"{segments} segments")
    for blocks in (15, 40, 80):
        strips = 5 if blocks % 5 == 0 else 4
        scaling.append(run_config(path, "blocks", rt["segments"], rt["shapes"], blocks, strips, rt["h"],
                                  scaling_duration, newton_tol, repeats=3, reuse_steps=rt["reuse_steps"]))
        if progress:
            progress(f"{blocks} blocks")
    seg = [r for r in scaling if r.name == "segments"]
    blk = [r for r in scaling if r.name == "blocks"]
    return {
        "scenario": {"model": str(path), "speed_mps": SPEED, "load_n": LOAD, "cleat_mm": [10, 20],
                     "duration_s": duration, "threads": 1, "newton_tol": newton_tol, "press_tol": PRESS_TOL,
                     "outputs": list(HUB_WRENCH)},
        "configs": [asdict(r) for r in configs],
        "scaling": [asdict(r) for r in scaling],
        "slopes": {"segments": slope([r.segments for r in seg], [r.us_per_step for r in seg]),
                   "blocks": slope([r.blocks for r in blk], [r.us_per_step for r in blk])},
        "targets": {"standard_rtf": 1.0, "rt_rtf": 0.25, "slope": 1.1},
    }
