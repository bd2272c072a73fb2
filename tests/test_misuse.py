"""Misuse contact (rim flange on the road, side walls) and the misuse rig."""
import json
import math

import numpy as np
import pytest

from ftcas.modeling.elements import PointMass
from ftcas.modeling.system import System
from ftcas.road import FlatRoad
from ftcas.rigs.misuse import CASES, run_misuse
from ftcas.runtime.native import compile_model
from ftcas.tire.misuse import CREEP_SPEED, RimRoadContact
from ftcas.tire.parameters import load
from ftcas.tire.rim import spin_inputs

from helpers import ROOT, ftcas, rim_rotation

TIRE = ROOT / "models" / "passenger_205_55R16.tir"
NUMERICS = dict(belt_segments=60, shape_functions=3, blocks_per_segment=16, tread_strips=8)


def _flange_points(n=72, radius=0.2207, width=0.165, k=1e6, mu=0.5):
    """The flange points of a prescribed rim alone (and a lone mass: a model needs one unknown)."""
    sys_ = System("flange")
    sys_.add("dummy", PointMass())
    theta = np.tile(2 * math.pi * np.arange(n) / n, 2)
    arr = sys_.add("rim_road", RimRoadContact(road=FlatRoad()), count=2 * n, cos_theta=np.cos(theta),
                   sin_theta=np.sin(theta), y=np.repeat([-width / 2, width / 2], n), radius=radius, stiffness=k,
                   friction=mu)
    for out in ("contact_force", "hub_force_x", "hub_force_z", "hub_moment_y"):
        sys_.output(out, arr, out)
    return sys_.flatten(), theta


@pytest.mark.parametrize("depth", [0.002, 0.01])
def test_rim_flange_force_is_the_sum_of_its_penetrated_points(depth):
    flat, theta = _flange_points()
    inst = compile_model(flat).instance()
    u = flat.input_defaults.copy()
    values = spin_inputs(0.0)
    values.update(rim_pos_z=0.2207 - depth, rim_vel_x=2.0)          # sliding forward at 2 m/s
    for key, value in values.items():
        u[flat.input_names.index(key)] = value
    inst.reset(u=u)
    g = dict(zip(flat.global_output_names, inst.outputs()[1]))
    # a flange point at theta sits at radius * e_r(theta), e_r = (cos theta, 0, -sin theta): theta = 90 deg is down
    z = (0.2207 - depth) - 0.2207 * np.sin(theta)
    pen = np.maximum(-z, 0.0)
    expected = np.sum(1e6 * pen)
    assert g["contact_force"] == pytest.approx(expected, rel=1e-12)
    assert g["hub_force_z"] == pytest.approx(expected, rel=1e-12)
    # regularised Coulomb against the 2 m/s slide (the flange points' velocity is the rim's: no spin)
    assert g["hub_force_x"] == pytest.approx(-0.5 * expected * 2.0 / math.hypot(2.0, CREEP_SPEED), rel=1e-12)


def test_rim_flange_bound_proves_a_whole_flange_off_the_road():
    """On a road that declares its highest point (here a 10 mm cleat), the flange points declare one bound per
    flange (RimRoadContact's group bound): B <= 0 leaves all 72 points of that flange off the road, so a rolling
    tire's check is two calls a step instead of 144. Checked against every point's own penetration for 2000
    rim poses: any spin angle, camber up to 30 deg, toe up to 10 deg, the rim centre from 5 cm below the
    flange radius to 15 cm above it, over, beside and away from the cleat (where the bound takes the ground
    plane as the road's top, RimFrame.road_top); and the bound proves the flanges of a tire
    rolling at its loaded radius clear."""
    from ftcas.road import Cleat

    sys_ = System("flange_bound")
    sys_.add("dummy", PointMass())
    n, radius, width = 72, 0.2207, 0.165
    theta = np.tile(2 * math.pi * np.arange(n) / n, 2)
    sys_.add("rim_road", RimRoadContact(road=Cleat(x0=0.0, height_m=0.01, width=0.02)), count=2 * n,
             cos_theta=np.cos(theta), sin_theta=np.sin(theta), y=np.repeat([-width / 2, width / 2], n),
             radius=radius, stiffness=1e6)
    flat = sys_.flatten()
    lay = next(a for a in flat.arrays if a.name == "rim_road")
    k = lay.kernel
    assert k.bound is not None and {k.param_names[i] for i in k.bound_params} == {"radius", "y"}
    names = [flat.input_names[i] for i in lay.umap]
    rng = np.random.default_rng(11)
    proven = touching = 0
    for trial in range(2000):
        rot = rim_rotation(rng.uniform(-0.17, 0.17), rng.uniform(-0.52, 0.52), rng.uniform(0, 2 * math.pi))
        u = flat.input_defaults[lay.umap].copy()
        values = {"rim_pos_x": rng.uniform(-0.6, 0.6), "rim_pos_z": radius + rng.uniform(-0.05, 0.15)}
        values.update({f"rim_rot_{i + 1}{j + 1}": rot[i, j] for i in range(3) for j in range(3)})
        for key, value in values.items():
            u[names.index(key)] = value
        for flange in (0, 1):
            params = lay.params[flange * n:(flange + 1) * n]
            args = lambda p: [[], [], [], [], [], [], u, p, 0.0, [1, 1, 1, 1, 1, 2.5e-4]]  # noqa: E731
            bound = float(k.bound(*args(params[0])))
            pens = np.array([float(k.active(*args(p))) for p in params])
            touching += pens.max() > 0
            if bound <= 0:
                proven += 1
                assert pens.max() <= 0.0, (trial, flange, bound, pens.max())
    assert proven > 1000 and touching > 500, (proven, touching)
    # rolling at a loaded radius of 0.29 m, upright: both flanges proven clear
    u = flat.input_defaults[lay.umap].copy()
    u[names.index("rim_pos_z")] = 0.29
    for name, value in spin_inputs(0.0).items():
        if name in names and name.startswith("rim_rot"):
            u[names.index(name)] = value
    for flange in (0, 1):
        assert float(k.bound([], [], [], [], [], [], u, lay.params[flange * n], 0.0, [1, 1, 1, 1, 1, 0])) < 0


def test_side_wall_bound_proves_a_node_s_wall_off_the_road():
    """On a road that declares its highest point (a 10 mm cleat), the side-wall contact points of one node (its two
    points on each wall, next to each other in the array) declare one bound: B <= 0 leaves both off the road.
    Checked against every point's own penetration for 1500 random rim poses (camber to 30 deg, toe to 10 deg, any
    spin, the rim centre 0.15-0.32 m above the road, over, beside and away from the cleat) and belt states (radial deflection to 5 cm, lateral to 2 cm,
    torsion to 0.15 rad, bending to 1 cm); and in the tire rolling at its loaded radius the bound proves all but
    the walls next to the contact patch clear (the end-of-step check and the outputs: a call per node)."""
    from ftcas.road import Cleat
    from ftcas.tire.model import Tire

    params, _ = load(TIRE)
    flat = Tire(params.with_values(**NUMERICS), name="wall_bound", road=Cleat(x0=0.0, height_m=0.01, width=0.02)).flat
    rng = np.random.default_rng(5)
    proven = touching = 0
    for side in ("right", "left"):
        lay = next(a for a in flat.arrays if a.name == f"sidewall_contact_{side}")
        k = lay.kernel
        assert k.bound is not None and "s" not in {k.param_names[i] for i in k.bound_params}
        names = [flat.input_names[i] for i in lay.umap]
        rows = lay.count // 60
        assert np.all(lay.xmap[::rows] == lay.xmap[rows - 1::rows])          # a node's points follow each other
        for trial in range(750):
            rot = rim_rotation(rng.uniform(-0.17, 0.17), rng.uniform(-0.52, 0.52), rng.uniform(0, 2 * math.pi))
            u = flat.input_defaults[lay.umap].copy()
            values = {"rim_pos_x": rng.uniform(-0.6, 0.6), "rim_pos_z": rng.uniform(0.15, 0.32)}
            values.update({f"rim_rot_{i + 1}{j + 1}": rot[i, j] for i in range(3) for j in range(3)})
            for key, value in values.items():
                u[names.index(key)] = value
            q = np.zeros(k.nq)
            q[:4] = rng.uniform(-1, 1, 4) * [0.02, 0.02, 0.05, 0.15]       # u, v, w, torsion
            q[4:] = rng.uniform(-0.01, 0.01, k.nq - 4)                    # lateral bending
            node = rng.integers(60)
            args = lambda p: [q, [], [], [], [], [], u, p, 0.0, [1, 1, 1, 1, 1, 2.5e-4]]  # noqa: E731
            group = lay.params[node * rows:(node + 1) * rows]
            bound = float(k.bound(*args(group[0])))
            pens = np.array([float(k.active(*args(p))) for p in group])
            touching += pens.max() > 0
            if bound <= 0:
                proven += 1
                assert pens.max() <= 0.0, (side, trial, bound, pens)
    assert proven > 1000 and touching > 150, (proven, touching)
    # upright at the loaded radius (0.29 m): the walls away from the patch are proven clear
    lay = next(a for a in flat.arrays if a.name == "sidewall_contact_right")
    names = [flat.input_names[i] for i in lay.umap]
    u = flat.input_defaults[lay.umap].copy()
    u[names.index("rim_pos_z")] = 0.29
    for name, value in spin_inputs(0.0).items():
        if name in names and name.startswith("rim_rot"):
            u[names.index(name)] = value
    rows = lay.count // 60
    bounds = [float(lay.kernel.bound(np.zeros(lay.kernel.nq), [], [], [], [], [], u, lay.params[i * rows], 0.0,
                                     [1, 1, 1, 1, 1, 0])) for i in range(60)]
    assert sum(b <= 0 for b in bounds) >= 50


@pytest.fixture(scope="module")
def misuse_runs():
    params, _ = load(TIRE)
    params = params.with_values(**NUMERICS)
    return {case: run_misuse(params, case) for case in (*CASES, "normal")}


def test_every_misuse_case_completes(misuse_runs):
    for case in CASES:
        result = misuse_runs[case]
        assert result.completed, (case, result.message)
        assert result.min_step_s > 0
        assert result.peak_force_n > 4000.0


def test_rim_contact_in_pothole_bottoming_and_runflat_not_in_normal_rolling(misuse_runs):
    assert misuse_runs["bottoming"].as_dict()["rim_contact_peak_n"] > 1000.0
    # the 120 mm deep, 1.2 m long pothole at 60 km/h: the tire bottoms on the far edge (belt on the rim)
    pothole = misuse_runs["pothole"]
    assert pothole.peaks["rim_belt"][0] > 1000.0 and pothole.as_dict()["rim_contact_peak_n"] > 5000.0
    far_edge = 1.8 + 0.6
    t_strike = pothole.peaks["rim_belt"][1]
    x_strike = np.interp(t_strike, pothole.t, pothole.outputs["rim_x"])
    assert far_edge - 0.35 < x_strike < far_edge + 0.1          # at the far edge, not in the hole or after it
    # run-flat: once the pressure is gone (0.2 s) the belt rests on the rim flanges and the run goes on
    runflat = misuse_runs["runflat"]
    late = np.asarray(runflat.outputs["rim_contact_force"])[runflat.t > 0.35]
    assert np.mean(late > 0.0) > 0.9 and np.mean(late) > 300.0
    assert runflat.peaks["rim_belt"][0] > 500.0
    normal = misuse_runs["normal"].as_dict()
    assert normal["rim_contact_peak_n"] == 0.0
    assert normal["contacts"]["sidewall_road"]["peak_n"] == 0.0


def test_rim_contact_activity_is_exact_for_belt_states_near_and_on_the_rim():
    """The rim contact declares its activity (the belt's inner side at the flanges or the well against the
    rim): wherever that is <= 0 its residual and every output are exactly zero (the step skips it), and
    wherever it is > 0 a flange or the well carries force. Belt states from clear of the rim to 3 cm on it,
    with torsion and lateral bending."""
    from ftcas.tire.model import Tire

    tire = Tire.from_file(TIRE, segments=60, shapes=3, blocks=15, strips=5)
    arr = next(a for a in tire.flat.arrays if a.name == "rim_contact")
    k = arr.kernel
    u = tire.flat.input_defaults[arr.umap]
    rng = np.random.default_rng(7)
    gap = arr.params[0][k.param_names.index("radius")] - arr.params[0][k.param_names.index("inner_offset")] \
        - arr.params[0][k.param_names.index("rim_radius")]
    hits = misses = 0
    for _ in range(400):
        q = np.zeros(k.nq)
        q[0], q[1] = rng.uniform(-0.01, 0.01, 2)
        q[2] = -gap + rng.uniform(-0.03, 0.03)              # radial: across the flanges' radius
        q[3] = rng.uniform(-0.2, 0.2)                        # torsion
        q[4:] = rng.uniform(-0.01, 0.01, k.nq - 4)           # lateral bending shapes
        args = [q, np.zeros(k.nq), np.zeros(k.nq), [], [], [], u, arr.params[0], 0.0, [1, 1, 1, 1, 1, 2.5e-4]]
        active = float(k.active(*args))
        residual = np.asarray(k.residual(*args)).ravel()
        outputs = dict(zip(k.output_names, np.asarray(k.output(*args)).ravel()))
        if active <= 0:
            misses += 1
            assert not residual.any() and not any(outputs.values())
        else:
            hits += 1
            assert outputs["contact_force"] > 0 and np.abs(residual).max() > 0
    assert hits > 50 and misses > 50
    assert k.active_margin > 0 and set(k.vanishing) == set(k.output_names)


def test_kerb_strike_loads_the_side_wall_sideways(misuse_runs):
    """Side-wall contact on: the kerb (met at 10 deg from the -y side) presses the outer side wall, mostly
    from its top edge (peak 7.3 kN) and sideways from its face (side-wall force towards -y, about 0.6 kN), and
    pushes the wheel back out (hub force towards -y). Off: no side-wall force, and the kerb reaches the rim
    flange instead (measured: 4.5 kN of the hub's 7.6 kN lateral force)."""
    curb = misuse_runs["curb"]
    assert curb.peaks["sidewall_road"][0] > 3000.0
    assert np.min(curb.outputs["sidewall_contact_force_y"]) < -300.0
    assert np.min(curb.outputs["hub_force_y"]) < -300.0
    assert curb.peaks["rim_road"][0] == 0.0
    params, _ = load(TIRE)
    bare = run_misuse(params.with_values(**NUMERICS, sidewall_contact_stiffness=0.0), "curb")
    assert bare.completed and "sidewall_contact_force" not in bare.outputs
    assert bare.peaks["sidewall_road"][0] == 0.0 and bare.peaks["rim_road"][0] > 1000.0


def test_misuse_command_json_and_bad_case(tmp_path):
    proc = ftcas("rig", "misuse", TIRE, "--case", "runflat", "--segments", "60", "--shapes", "3", "--blocks", "16",
                 "--json", "--plot", tmp_path / "runflat.png", timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for key in ("case", "completed", "peak_force_n", "rim_contact_peak_n", "min_step_s"):
        assert key in out
    assert out["completed"] is True
    assert (tmp_path / "runflat.png").read_bytes()[:4] == b"\x89PNG"
    bad = ftcas("rig", "misuse", TIRE, "--case", "sinkhole")
    assert bad.returncode == 2 and "invalid choice" in bad.stderr
