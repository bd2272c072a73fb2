"""Imperfections (ftcas.tire.imperfections) and the uniformity rig, against closed forms."""
import math

import numpy as np
import pytest

from ftcas.io.tir import PropertyFileError
from ftcas.rigs.loading import global_output, load_deflection, press
from ftcas.rigs.rolling import RollingCase, trajectory
from ftcas.rigs.uniformity import uniformity
from ftcas.tire.imperfections import unbalance
from ftcas.tire.model import Tire
from helpers import PNG_MAGIC, ROOT, assert_user_error, ftcas

PASSENGER = ROOT / "models" / "passenger_205_55R16.tir"
COARSE = dict(segments=60, shapes=0, blocks=12, strips=4)
LOAD = 4000.0


def spline(key: str, order: int, percent: float, step: int = 10) -> str:
    """A table key: percent * cos(order theta), sampled every ``step`` degrees."""
    rows = "\n".join(f"  {a} {percent * math.cos(order * math.radians(a)):.9f}" for a in range(0, 360, step))
    return f"{key} = {{angle_deg percent\n{rows}\n}}\n"


def imperfect_file(tmp_path, body: str, name: str = "imperfect") -> str:
    path = tmp_path / f"{name}.tir"
    path.write_text(PASSENGER.read_text() + "[FTCAS_IMPERFECTIONS]\n" + body)
    return str(path)


@pytest.fixture(scope="module")
def radial_stiffness():
    """Static radial stiffness of the perfect tire at the load: secant of load-deflection over +-10 %."""
    points = load_deflection(Tire.from_file(PASSENGER, **COARSE), [0.9 * LOAD, 1.1 * LOAD])
    return (points[1].load_n - points[0].load_n) / (points[1].deflection_m - points[0].deflection_m)


@pytest.mark.parametrize("order", [1, 3])
def test_radius_variation_gives_the_radial_force_variation_of_the_static_stiffness(tmp_path, radial_stiffness,
                                                                                    order):
    body = "imperfection_interpolation = 'smooth'\n" + spline("radius_var_vs_angle_spline", order, 1.0)
    tire = Tire.from_file(imperfect_file(tmp_path, body), **COARSE)
    rho = 0.01 * tire.params.belt_radius
    result = uniformity(tire, LOAD, speed=5.0, revolutions=1, h=1e-3)
    radial = result.harmonics_n["radial"]
    assert radial[order - 1] == pytest.approx(radial_stiffness * rho, rel=0.05)
    others = np.delete(radial, order - 1)
    assert others.max() < 0.03 * radial[order - 1]          # one harmonic in, (nearly) one harmonic out


def test_out_of_round_reference_is_an_equilibrium_of_the_free_tire(tmp_path):
    """At nominal pressure, no spin, no gravity the out-of-round belt is at rest: zero residual there."""
    body = ("imperfection_interpolation = 'smooth'\n" + spline("radius_var_vs_angle_spline", 2, 1.5)
            + spline("radial_stiffness_var_vs_angle_spline", 1, 20.0))
    tire = Tire.from_file(imperfect_file(tmp_path, body), **{**COARSE, "shapes": 3})
    tire.params = tire.params.with_values(gravity=0.0)
    f = tire.flat
    u = tire.inputs(pressure=tire.params.nominal_pressure, rim_pos_z=2.0)
    residual = f.evaluate(f.x_start, np.zeros(f.nq), u=u)
    assert np.abs(residual[tire.belt_dofs]).max() < 1e-6          # N, against sidewall forces of ~1e3 N
    radius = np.hypot(tire.radius + f.x_start[tire.belt_dofs[:, 2]], f.x_start[tire.belt_dofs[:, 0]])
    second = 2 * abs(np.fft.rfft(radius)[2]) / len(radius)
    assert second == pytest.approx(0.015 * tire.radius, rel=1e-3)


def _short_run(tire):
    inst = press(tire, 0.01, increments=4)
    inst.initialize()
    U = trajectory(tire, RollingCase(5.0), tire.unloaded_radius - 0.01, tire.unloaded_radius - 0.003, 40, 1e-3)
    return inst.simulate(40, 1e-3, u=U, record_x=True, record_outputs="global")


def test_perfect_tire_is_bit_identical_with_zero_or_no_imperfections(tmp_path):
    zero = "".join(spline(key, 1, 0.0) for key in ("radius_var_vs_angle_spline", "mass_var_vs_angle_spline",
                                                    "radial_stiffness_var_vs_angle_spline",
                                                    "conicity_vs_angle_spline", "tread_gauge_var_vs_angle_spline"))
    plain, zeroed = Tire.from_file(PASSENGER, **COARSE), Tire.from_file(imperfect_file(tmp_path, zero), **COARSE)
    assert zeroed.params.imperfections is not None and zeroed.params.imperfections.is_perfect
    assert sorted(zeroed.system.arrays) == sorted(plain.system.arrays)
    a, b = _short_run(plain), _short_run(zeroed)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.g, b.g)


def test_static_unbalance_gives_the_rotating_force_m_e_omega_squared(tmp_path):
    tire = Tire.from_file(imperfect_file(tmp_path, spline("mass_var_vs_angle_spline", 1, 20.0)), **COARSE)
    U = np.linalg.norm(unbalance(tire.params.values, tire.params.imperfections, tire.params.segments))
    speed, h, n = 15.0, 5e-4, 500
    omega = speed / tire.unloaded_radius
    inst = tire.instance(rim_pos_z=1.0)                           # spinning in the air
    inst.static_equilibrium(max_iter=60)
    inst.initialize()
    inputs = trajectory(tire, RollingCase(speed), 1.0, tire.unloaded_radius, n, h)
    res = inst.simulate(n, h, u=inputs, record_x=False, record_outputs="global")
    col = tire.flat.input_names
    spin = np.arctan2(inputs[:, col.index("rim_rot_13")], inputs[:, col.index("rim_rot_11")])
    tail = res.t > 0.05 + 2 * math.pi / omega                      # a turn after the ramp
    fx = res.g[tail, tire.flat.global_output_names.index("hub_force_x")]
    basis = np.column_stack([np.cos(spin[tail]), np.sin(spin[tail]), np.ones(tail.sum())])
    a, b, _ = np.linalg.lstsq(basis, fx, rcond=None)[0]
    assert math.hypot(a, b) == pytest.approx(U * omega ** 2, rel=0.03)


def test_conicity_pushes_sideways_with_the_sign_of_the_cone(tmp_path):
    forces = []
    for sign in (1, -1):
        body = f"conicity_vs_angle_spline = {{deg deg\n 0 {3.0 * sign}\n}}\n"
        tire = Tire.from_file(imperfect_file(tmp_path, body, f"cone{sign}"), **COARSE)
        forces.append(global_output(tire, press(tire, 0.015, increments=6), "road_force_y"))
    assert abs(forces[0]) > 10.0
    assert forces[0] == pytest.approx(-forces[1], rel=0.05)


BAD = {
    "unsorted angles": ("radius_var_vs_angle_spline = {deg percent\n 0 0\n 90 1\n 45 0\n}\n", "unsorted angle 45"),
    "duplicate angles": ("mass_var_vs_angle_spline = {deg percent\n 0 0\n 90 1\n 90 0\n}\n", "duplicate angle 90"),
    "value out of range": ("radius_var_vs_angle_spline = {deg percent\n 0 0\n 90 12\n}\n", "value 12 % outside"),
    "angle out of range": ("conicity_vs_angle_spline = {deg deg\n 0 0\n 360 1\n}\n", "angle 360 deg outside"),
    "not a table": ("tread_gauge_var_vs_angle_spline = 3.0\n", "expected a table"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_splines_name_file_line_and_key(tmp_path, case):
    body, message = BAD[case]
    path = imperfect_file(tmp_path, body, case.replace(" ", "_"))
    line = len(PASSENGER.read_text().splitlines()) + 2
    key = body.split(" =")[0]
    with pytest.raises(PropertyFileError, match=rf"{case.replace(' ', '_')}\.tir:{line}: \[FTCAS_IMPERFECTIONS\] "
                                                rf"{key}: .*{message}"):
        Tire.from_file(path)


def test_cli_uniformity_on_a_bad_file_is_a_user_error(tmp_path):
    path = imperfect_file(tmp_path, BAD["unsorted angles"][0], "bad")
    proc = ftcas("rig", "uniformity", path, "--json")
    assert_user_error(proc)
    assert "radius_var_vs_angle_spline" in proc.stderr and "bad.tir" in proc.stderr


def test_cli_uniformity_json(tmp_path):
    import json
    path = imperfect_file(tmp_path, spline("radius_var_vs_angle_spline", 2, 0.5), "oval")
    proc = ftcas("rig", "uniformity", path, "--segments", "60", "--shapes", "0", "--blocks", "16", "--speed", "5",
                 "--json", "--plot", tmp_path / "u.png")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    radial = out["radial"]["harmonics_n"]
    assert len(radial) == 10 and radial[1] == max(radial)          # an oval tire: the second order
    assert (tmp_path / "u.png").read_bytes()[:8] == PNG_MAGIC
