"""Belt elements one at a time: Maxwell arms (standard linear solid), friction elements, bad data."""
import math
import shutil

import numpy as np
import pytest

from ftcas.analysis.linearize import linearize
from ftcas.errors import ModelError
from ftcas.io.tir import PropertyFileError
from ftcas.modeling.component import Component
from ftcas.modeling.system import System
from ftcas.runtime.native import compile_model
from ftcas.tire.belt import BeltNode, Sidewall, SidewallFriction, SidewallMaxwell
from ftcas.tire.model import Tire
from helpers import ROOT

ARC = 0.02          # segment length (m)
R = 0.3


class RadialDrive(Component):
    """Test rig: a very stiff spring pulling the node's radial dof to the input ``drive_w``."""

    def define(self, e):
        node = e.port("node", 4)
        target = e.input("drive_w", 0.0, unit="m")
        k = e.parameter("k", 1e10)
        e.apply(node[2], -k * (node.q[2] - target))


def single_node(*elements) -> System:
    s = System("node_rig")
    node = s.add("belt", BeltNode(), mass=3.7 * ARC, rotary_inertia=1e-4, theta=0.0, radius=R, gravity=0.0)
    for name, comp, params in elements:
        geometry = {} if isinstance(comp, RadialDrive) else {"theta": 0.0, "radius": R, "length": ARC}
        arr = s.add(name, comp, **geometry, **params)
        s.connect(arr.port("node"), node.port("node"))
    return s


def sls(k_inf, k1, tau, w):
    """Standard linear solid (validation.md section 7): storage and loss stiffness."""
    x = (w * tau) ** 2
    return k_inf + k1 * x / (1 + x), k1 * w * tau / (1 + x)


def test_maxwell_arm_follows_the_standard_linear_solid():
    k_inf, k1, tau = 1.5e6, 3.0e5, 2e-3                 # per length, as in the property file
    s = single_node(("sidewall", Sidewall(belt_width=0.15), {"radial_stiffness": k_inf}),
                    ("maxwell", SidewallMaxwell(), {"radial_stiffness": k1, "time_constant": tau}))
    flat = s.flatten()
    inst = compile_model(flat).instance()
    lin = linearize(inst)
    w_idx = flat.var_index("belt", "w", 0)
    s_idx = flat.var_index("maxwell", "radial_damper", 0) - flat.nq
    Jq, Jz = lin.J["q"], lin.J["z"]
    for f in (1.0, 10.0, 50.0, 1 / (2 * math.pi * tau), 300.0, 2000.0):
        w = 2 * math.pi * f
        # condense the damper state: K(w) = K_ww - K_ws (i w D + J_ss)^-1 J_sw
        zrow = flat.nq + s_idx
        k_dyn = Jq[w_idx, w_idx] - Jz[w_idx, s_idx] * Jq[zrow, w_idx] / (1j * w * lin.D[s_idx, s_idx] + Jz[zrow, s_idx])
        storage, loss = sls(k_inf * ARC, k1 * ARC, tau, w)
        assert k_dyn.real == pytest.approx(storage, rel=1e-9)
        assert k_dyn.imag == pytest.approx(loss, rel=1e-9)
    # the peak loss factor and where it sits
    w_peak = 1 / (tau * math.sqrt(1 + k1 / k_inf))
    st, lo = sls(k_inf, k1, tau, w_peak)
    assert lo / st == pytest.approx(k1 / (2 * math.sqrt(k_inf * (k_inf + k1))), rel=1e-12)


def _drive(system_elements, amplitude, freq, cycles=3, steps_per_cycle=2000):
    flat, res, t, _ = _drive_run(system_elements, amplitude, freq, cycles, steps_per_cycle)
    return flat, res, t


def _drive_run(system_elements, amplitude, freq, cycles, steps_per_cycle, drive=None, **flatten_options):
    """_drive's run, with the drive's parameters and flatten's options, and the instance after it."""
    s = single_node(*system_elements, ("drive", RadialDrive(), drive or {}))
    flat = s.flatten(**flatten_options)
    inst = compile_model(flat).instance()
    inst.initialize()
    h = 1 / (freq * steps_per_cycle)
    n = cycles * steps_per_cycle
    t = h * np.arange(1, n + 1)
    u = np.tile(inst.inputs, (n, 1))
    u[:, flat.input_names.index("drive_w")] = amplitude * np.sin(2 * math.pi * freq * t)
    res = inst.simulate(n, h, u=u)
    return flat, res, t, inst


def test_maxwell_arm_in_the_time_domain():
    """Harmonic radial deflection at the relaxation frequency: force amplitude and phase of k*."""
    k_inf, k1, tau = 1.5e6, 3.0e5, 2e-3
    f = 1 / (2 * math.pi * tau)
    flat, res, t = _drive([("sidewall", Sidewall(belt_width=0.15), {"radial_stiffness": k_inf}),
                           ("maxwell", SidewallMaxwell(), {"radial_stiffness": k1, "time_constant": tau})],
                          1e-3, f, cycles=6)
    force = res.y[:, flat.output_index("sidewall", "deflection")[0]] * k_inf * ARC \
        + res.y[:, flat.output_index("maxwell", "radial_force")[0]]
    last = t > t[-1] - 2 / f                         # two cycles, after the transient
    basis = np.column_stack([np.sin(2 * math.pi * f * t[last]), np.cos(2 * math.pi * f * t[last])])
    coef = np.linalg.lstsq(basis, force[last], rcond=None)[0]
    storage, loss = sls(k_inf * ARC, k1 * ARC, tau, 2 * math.pi * f)
    assert coef[0] / 1e-3 == pytest.approx(storage, rel=2e-3)
    assert coef[1] / 1e-3 == pytest.approx(loss, rel=2e-3)


def test_friction_element_energy_per_cycle():
    """Spring k in series with a slider of limit F under deflection A sin: 4 F (A - F/k) per cycle."""
    k, limit = 5.0e5, 30.0                         # per length
    amplitude = 3 * limit / k
    flat, res, t = _drive([("hysteresis", SidewallFriction(), {"radial_stiffness": k, "radial_force": limit,
                                                               "relaxation_time": 1e-5})], amplitude, 2.0)
    force = res.y[:, flat.output_index("hysteresis", "radial_force")[0]]
    w = res.x[:, flat.var_index("belt", "w", 0)]
    last = t > t[-1] - 0.5
    work = np.sum(0.5 * (force[last][1:] + force[last][:-1]) * np.diff(w[last]))
    F, K = limit * ARC, k * ARC
    assert work == pytest.approx(4 * F * (amplitude - F / K), rel=0.01)
    # the slider caps the force; it switches at step ends, so the crossing step overshoots a little
    assert np.max(np.abs(force)) == pytest.approx(F, rel=0.03)


def test_friction_element_below_its_limit_is_the_spring_alone():
    """Deflection A sin with k A below the limit: the slider sticks where it started (held there while it
    sticks), the force is k w at every step and a cycle dissipates nothing."""
    k, limit = 5.0e5, 30.0
    amplitude = 0.5 * limit / k
    flat, res, t = _drive([("hysteresis", SidewallFriction(), {"radial_stiffness": k, "radial_force": limit,
                                                               "relaxation_time": 1e-5})], amplitude, 2.0)
    force = res.y[:, flat.output_index("hysteresis", "radial_force")[0]]
    w = res.x[:, flat.var_index("belt", "w", 0)]
    slider = res.x[:, flat.var_index("hysteresis", "radial_slider", 0)]
    assert np.max(np.abs(slider)) < 1e-12 * amplitude
    assert np.allclose(force, k * ARC * w, rtol=0, atol=1e-9 * limit * ARC)
    assert np.max(np.abs(force)) == pytest.approx(k * ARC * amplitude, rel=1e-4)


def test_switched_sliders_converge_on_kept_factors():
    """A friction element whose slider switches between stick and slide every half cycle (deflection 3 F / k
    at 50 Hz, 100 steps a cycle): its slider's state row depends on the modes (Kernel.mode_rows), and while
    a step iterates on LU factors made before a switch, that row takes its correction from its present
    mode (NewtonOptions.fix_switched_rows): the same motion as without (within the tolerance), in fewer
    iterations and factorisations."""
    from ftcas.discretize.scheme import NewtonOptions

    k, limit = 5.0e5, 30.0
    runs = {}
    for fix in (True, False):
        flat, res, t, inst = _drive_run([("hysteresis", SidewallFriction(), {"radial_stiffness": k, "radial_force": limit,
                                                                             "relaxation_time": 1e-5})],
                                        3 * limit / k, 50.0, 10, 100, drive={"k": 1e7},
                                        newton=NewtonOptions(fix_switched_rows=fix))
        runs[fix] = (flat, res, inst.stats())
    flat, res, stats = runs[True]
    kernel = flat.layout("hysteresis").kernel
    assert [kernel.local[i].label for i in kernel.mode_rows] == ["radial_slider", "tangential_slider"]
    assert [kernel.mode_names[j] for j in kernel.jac_modes] == ["radial_sliding", "radial_held_valid",
                                                                 "tangential_sliding", "tangential_held_valid"]
    assert sum(len(flat.fix_rows(lay)[0]) for lay in flat.c_arrays) == 2  # in the compiled step, once each
    slider = flat.var_index("hysteresis", "radial_slider", 0)
    # the same motion: the runs differ by what the Newton tolerance (1e-10 of the 1 mm nominal) leaves over
    # 1000 steps, a millionth of the slider's travel
    travel = np.ptp(res.x[:, slider])
    assert np.max(np.abs(res.x[:, slider] - runs[False][1].x[:, slider])) < 1e-6 * travel
    assert stats["row_fixes"] > 0 and runs[False][2]["row_fixes"] == 0
    # (2253 iterations and 201 factorisations against 2656 and 375 at the default reuse_steps)
    assert stats["newton_iterations"] < runs[False][2]["newton_iterations"]
    assert stats["factorizations"] < runs[False][2]["factorizations"]


def test_reuse_steps_bounds_the_age_of_kept_factors():
    """NewtonOptions.reuse_steps: LU factors serve at most that many steps after the one they were made in
    (0: every step factors afresh), on a friction element whose slider switches between stick and slide every
    half cycle (deflection 3 F / k at 50 Hz, 100 steps a cycle): the same motion within the Newton tolerance
    whatever the age, and the energy per cycle of the closed form 4 F (A - F / k)."""
    from ftcas.discretize.scheme import NewtonOptions

    k, limit, freq, per_cycle, cycles = 5.0e5, 30.0, 50.0, 100, 10
    amplitude = 3 * limit / k
    runs = {}
    for reuse in (0, 2, 10 ** 6):
        flat, res, t, inst = _drive_run([("hysteresis", SidewallFriction(), {"radial_stiffness": k, "radial_force": limit,
                                                                             "relaxation_time": 1e-5})],
                                        amplitude, freq, cycles, per_cycle, drive={"k": 1e7},
                                        newton=NewtonOptions(reuse_steps=reuse))
        runs[reuse] = (res, inst.stats())
    steps = cycles * per_cycle
    assert runs[0][1]["factorizations"] >= steps
    assert steps / 3 <= runs[2][1]["factorizations"] < steps
    assert runs[10 ** 6][1]["factorizations"] < runs[2][1]["factorizations"]
    slider = flat.var_index("hysteresis", "radial_slider", 0)
    travel = np.ptp(runs[0][0].x[:, slider])
    for reuse in (0, 2):     # the runs differ by what the Newton tolerance leaves, a millionth of the travel
        assert np.max(np.abs(runs[reuse][0].x[:, slider] - runs[10 ** 6][0].x[:, slider])) < 1e-6 * travel
    with pytest.raises(ModelError, match="reuse_steps"):
        NewtonOptions(reuse_steps=-1)
    res = runs[2][0]
    force = res.y[:, flat.output_index("hysteresis", "radial_force")[0]]
    w = res.x[:, flat.var_index("belt", "w", 0)]
    last = t > t[-1] - 4 / freq
    work = np.sum(0.5 * (force[last][1:] + force[last][:-1]) * np.diff(w[last])) / 4
    F, K = limit * ARC, k * ARC
    # (the modes switch at step ends, so the loop's corners are resolved to a step, a fiftieth of a half
    # cycle: 3.5 % low here, 1 % at 2000 steps a cycle in test_friction_element_energy_per_cycle)
    assert work == pytest.approx(4 * F * (amplitude - F / K), rel=0.05)


def _edited(tmp_path, key, value):
    text = (ROOT / "models" / "validation" / "ring_foundation.tir").read_text()
    lines = [f"{key} = {value}" if line.split("=")[0].strip() == key else line for line in text.splitlines()]
    path = tmp_path / "edited.tir"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_belt_radius_inside_the_rim_names_the_key(tmp_path):
    with pytest.raises(ModelError, match=r"edited.tir:\d+: \[FTCAS_STRUCTURE\] rim_radius .*inside the belt"):
        Tire.from_file(_edited(tmp_path, "belt_radius", "0.19"))


def test_negative_stiffness_names_the_key(tmp_path):
    with pytest.raises(ModelError, match=r"sidewall_radial_stiffness = -5: must be >= 0"):
        Tire.from_file(_edited(tmp_path, "sidewall_radial_stiffness", "-5"))


def test_segment_count_out_of_range_names_the_key(tmp_path):
    with pytest.raises(ModelError, match=r"belt_segments = 400: must be <= 360"):
        Tire.from_file(_edited(tmp_path, "belt_segments", "400"))
    with pytest.raises(ModelError, match=r"belt_segments = 12: must be >= 16"):
        Tire.from_file(ROOT / "models" / "validation" / "ring_foundation.tir", segments=12)


def test_unreadable_values_name_file_and_line(tmp_path):
    with pytest.raises(PropertyFileError, match=r"edited.tir:\d+: \[FTCAS_STRUCTURE\] belt_width: 'wide' is not a number"):
        Tire.from_file(_edited(tmp_path, "belt_width", "wide"))
    missing = tmp_path / "missing.tir"
    shutil.copy(ROOT / "models" / "validation" / "ring_foundation.tir", missing)
    missing.write_text("\n".join(l for l in missing.read_text().splitlines() if not l.startswith("belt_radius")))
    with pytest.raises(PropertyFileError, match=r"missing.tir: \[FTCAS_STRUCTURE\] is missing the required key 'belt_radius'"):
        Tire.from_file(missing)
