"""Operating conditions: the inflation air follows the gas law from its cold fill."""
import numpy as np
import pytest

from ftcas.tire.model import Tire

from helpers import ROOT

TIRE = ROOT / "models" / "passenger_205_55R16.tir"
BAR = 1e5
ATM = 101325.0


@pytest.fixture(scope="module")
def tire():
    return Tire.from_file(TIRE, segments=60, shapes=0, blocks=10, strips=1)


def _pressure_load(tire, **inputs):
    """The net radial force on the belt at its reference shape: the inflation load on the belt less
    the chords' pretension, linear in the cavity pressure the compiled model sees."""
    inst = tire.compiled.instance()
    r, _ = inst.evaluate(tire.flat.x_start, np.zeros(tire.flat.nq), u=tire.inputs(**inputs), jacobian=False)
    return float(np.sum(r[tire.belt_dofs[:, 2]]))


def test_ten_kelvin_warmer_air_raises_a_cold_fill_by_the_gas_law(tire):
    # 2.2 bar cold at 20 C, the air 10 K warmer: p_abs / T constant gives +0.11 bar (rigid cavity)
    cold, t_cold = 2.2 * BAR, 293.15
    hot = (cold + ATM) * (t_cold + 10.0) / t_cold - ATM
    assert (hot - cold) / BAR == pytest.approx(0.11, rel=0.03)
    f_gas = _pressure_load(tire, cold_inflation_pressure=cold, cold_temperature=t_cold, air_temperature=t_cold + 10)
    f_cold, f_twice = _pressure_load(tire, pressure=cold), _pressure_load(tire, pressure=2 * cold)
    # the model's pressure, read back through its linear pressure load: (p - p_cold) / p_cold
    seen = cold + (f_gas - f_cold) / (f_twice - f_cold) * cold
    assert seen == pytest.approx(hot, rel=1e-9)
    assert (seen - cold) / BAR == pytest.approx(0.11, rel=0.03)


def test_at_the_fill_temperature_the_cold_pressure_acts(tire):
    cold = 2.4 * BAR
    assert _pressure_load(tire, cold_inflation_pressure=cold, air_temperature=293.15, cold_temperature=293.15) == \
        pytest.approx(_pressure_load(tire, pressure=cold), rel=1e-12)


def test_without_a_cold_fill_the_inflation_pressure_input_rules(tire):
    assert _pressure_load(tire, pressure=1.8 * BAR, air_temperature=350.0) == pytest.approx(
        _pressure_load(tire, pressure=1.8 * BAR), rel=1e-12)
