"""Quarter car and half car: statics and modes against closed forms."""
import math

import numpy as np
import pytest

from ftcas.analysis.linearize import linearize, undamped_frequencies
from ftcas.errors import ModelError
from ftcas.tire.parameters import load
from ftcas.vehicle.setups import HalfCarData, QuarterCarData, half_car, quarter_car, study_tire

from helpers import ROOT


def _static(car):
    """A compiled instance of ``car`` in static equilibrium and its global outputs."""
    inst = car.compiled.instance()
    inst.reset(u=car.input_rows(np.zeros(1))[0])
    inst.static_equilibrium()
    return inst, dict(zip(car.flat.global_output_names, inst.outputs()[1]))


def test_linear_quarter_car_frequencies_are_the_two_mass_closed_form():
    data = QuarterCarData()
    car = quarter_car(None, data)
    inst, _ = _static(car)
    got = np.sort(undamped_frequencies(linearize(inst)))
    got = got[got > 0.1]
    ms, mu, ks, kt = data.body_mass, data.unsprung_mass, data.suspension_stiffness, data.point_tire_stiffness
    M = np.diag([ms, mu])
    K = np.array([[ks, -ks], [-ks, ks + kt]])
    expected = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * math.pi)
    assert got == pytest.approx(expected, rel=1e-9)
    assert 1.0 < expected[0] < 1.5 and 10 < expected[1] < 14        # body bounce and wheel hop


def test_linear_quarter_car_static_tire_load_is_the_weight():
    data = QuarterCarData()
    car = quarter_car(None, data)
    inst, g = _static(car)
    assert g["tire_load"] == pytest.approx((data.body_mass + data.unsprung_mass) * data.gravity, rel=1e-10)
    assert g["suspension_travel"] == pytest.approx(0.0, abs=1e-12)      # the preload carries the body


def test_half_car_axle_loads_follow_the_lever_rule():
    data = HalfCarData()
    car = half_car(None, data)
    inst, g = _static(car)
    wheelbase = data.front_lever + data.rear_lever
    weight = data.body_mass * data.front.gravity
    front = weight * data.rear_lever / wheelbase + data.front.unsprung_mass * data.front.gravity
    rear = weight * data.front_lever / wheelbase + data.rear.unsprung_mass * data.rear.gravity
    assert g["front_tire_load"] == pytest.approx(front, rel=1e-9)
    assert g["rear_tire_load"] == pytest.approx(rear, rel=1e-9)
    # both springs at their design length (the preloads carry the body), so the body pitches by the
    # difference of the wheel heights: sin(pitch) = (z_rear - z_front) / wheelbase, z = r0 - F / k_t
    z_front = data.front.point_tire_radius - front / data.front.point_tire_stiffness
    z_rear = data.rear.point_tire_radius - rear / data.rear.point_tire_stiffness
    assert math.sin(g["body_pitch"]) == pytest.approx((z_rear - z_front) / wheelbase, rel=1e-9)
    assert g["front_suspension_travel"] == pytest.approx(0.0, abs=1e-12)
    assert g["rear_suspension_travel"] == pytest.approx(0.0, abs=1e-12)


def test_quarter_car_on_the_ftcas_tire_carries_the_corner_weight():
    params = study_tire(ROOT / "models" / "passenger_205_55R16.tir", segments=60)
    data = QuarterCarData()
    car = quarter_car(params, data)
    inst, g = _static(car)
    # the road carries body, rim and belt (the unsprung mass). Not to round-off: a block interpolates the
    # polar displacements of its segment's nodes in its own polar basis, so a rigid vertical shift of the
    # belt moves a bottom block by (1 - xi (1 - xi) dtheta^2 / 2) of it, dtheta^2/12 less on average: the
    # blocks must push that much harder. Measured +0.57 % of the load at 24 segments (dtheta^2/12 =
    # 0.57 %), +0.094 % at 60 (0.091 %), independent of the pressure
    assert g["tire_load"] == pytest.approx((data.body_mass + data.unsprung_mass) * data.gravity, rel=1.5e-3)
    assert g["suspension_force"] == pytest.approx(data.body_mass * data.gravity, rel=1e-9)


def test_bad_vehicle_data_names_the_field():
    with pytest.raises(ModelError, match="body_mass = -1"):
        QuarterCarData(body_mass=-1.0)
    params, _ = load(ROOT / "models" / "passenger_205_55R16.tir")
    with pytest.raises(ModelError, match="unsprung_mass = 2 kg: less than the tire's belt"):
        quarter_car(params, QuarterCarData(unsprung_mass=2.0))


# ISO 2631-1:1997 Table A.2, Wk (x 1000): the weighting's published values at one-third octave centres
WK_TABLE = {0.5: 418, 1.0: 482, 2.0: 531, 5.0: 1039, 6.3: 1054, 8.0: 1036, 16.0: 768, 20.0: 636}


@pytest.mark.parametrize("freq", sorted(WK_TABLE))
def test_comfort_filter_weights_a_sine_as_iso_2631_wk(freq):
    from ftcas.modeling.elements import InputForce
    from ftcas.modeling.system import System
    from ftcas.runtime.native import compile_model
    from ftcas.vehicle.components import ComfortFilter, VehicleBody
    sys_ = System("wk_check")
    body = sys_.add("body", VehicleBody(), mass=1.0, gravity=0.0)
    drive = sys_.add("drive", InputForce())
    sys_.connect(drive.port("a"), body.port("body"))
    wk = sys_.add("wk", ComfortFilter())
    sys_.connect(wk.port("body"), body.port("body"))
    sys_.output("weighted", wk, "weighted_acceleration")
    model = sys_.flatten()
    inst = compile_model(model).instance()
    inst.reset()
    h = 1.0 / (freq * 200)
    periods = max(12, int(np.ceil(6.0 * freq)))         # let the 0.4 Hz high pass settle
    n = 200 * periods
    t = h * np.arange(1, n + 1)
    u = np.zeros((n, model.nu))
    u[:, model.input_names.index("force")] = np.sin(2 * math.pi * freq * t)   # 1 m/s^2 on 1 kg
    res = inst.simulate(n, h, u=u, record_x=False, record_outputs="global")
    tail = res.output("weighted")[-400:]                # the last two periods
    assert 0.5 * np.ptp(tail) == pytest.approx(WK_TABLE[freq] / 1000.0, rel=0.01)


def test_half_car_on_two_ftcas_tires_shares_the_weight_by_the_lever_rule():
    params = study_tire(ROOT / "models" / "passenger_205_55R16.tir", segments=60)
    data = HalfCarData()
    car = half_car(params, data)
    inst, g = _static(car)
    front_body, rear_body = data.axle_loads()
    for corner, body_load, wheel in (("front_", front_body, data.front), ("rear_", rear_body, data.rear)):
        # each tire carries its share of the body and its own corner (the 0.094 % of the blocks'
        # interpolation at 60 segments, see the quarter-car test)
        assert g[f"{corner}tire_load"] == pytest.approx(body_load + wheel.unsprung_mass * wheel.gravity, rel=1.5e-3)
        assert g[f"{corner}suspension_travel"] == pytest.approx(0.0, abs=1e-9)
