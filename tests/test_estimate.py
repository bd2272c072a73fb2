"""Estimation from a size designation: ETRTO geometry, the load-index and speed-symbol tables, the rules
of thumb, the written file on the virtual rig, and bad sizes as errors naming the size."""
import dataclasses
import json
import math
import warnings

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftcas.errors import FtcasError
from ftcas.io import tir
from ftcas.rigs.loading import load_deflection
from ftcas.tire.estimate import (LOAD_INDEX, SPEED_SYMBOLS, SizeError, estimate_user_data, load_capacity,
                                 parse_size, rhyne_stiffness, write_estimate)
from ftcas.tire.model import Tire
from ftcas.tire.parameters import UnknownKeyWarning
from ftcas.tire.user_data import read_user_data
from helpers import COARSE as COARSE_CLI, assert_user_error, ftcas

INCH = 25.4
COARSE = dict(segments=60, shapes=3, blocks=24, strips=8)     # test numerics: same physics, fewer elements

# the published load-index table, 60..170 (kg; ETRTO / ISO 4000-1)
PUBLISHED_60_170 = [
    250, 257, 265, 272, 280, 290, 300, 307, 315, 325, 335, 345, 355, 365, 375, 387, 400, 412, 425, 437,
    450, 462, 475, 487, 500, 515, 530, 545, 560, 580, 600, 615, 630, 650, 670, 690, 710, 730, 750, 775,
    800, 825, 850, 875, 900, 925, 950, 975, 1000, 1030, 1060, 1090, 1120, 1150, 1180, 1215, 1250, 1285, 1320, 1360,
    1400, 1450, 1500, 1550, 1600, 1650, 1700, 1750, 1800, 1850, 1900, 1950, 2000, 2060, 2120, 2180, 2240, 2300,
    2360, 2430, 2500, 2575, 2650, 2725, 2800, 2900, 3000, 3075, 3150, 3250, 3350, 3450, 3550, 3650, 3750, 3875,
    4000, 4125, 4250, 4375, 4500, 4625, 4750, 4875, 5000, 5150, 5300, 5450, 5600, 5800, 6000]


def test_etrto_geometry_of_a_passenger_size():
    s = parse_size("205/55 R16 91V")
    assert (s.kind, s.construction, s.load_index, s.speed_symbol) == ("passenger", "R", 91, "V")
    assert 1e3 * s.section_height == pytest.approx(112.75, abs=1e-9)
    assert 1e3 * s.outer_diameter == pytest.approx(631.9, abs=1e-9)        # 16 x 25.4 + 2 x 112.75
    assert 1e3 * s.rim_width / INCH == pytest.approx(6.5)                  # measuring rim 6.5J
    for spelling in ("205/55R16 91V", "205/55 r 16 91 v", "205/55R1691V"):
        assert dataclasses.replace(parse_size(spelling), text=s.text) == s


@pytest.mark.parametrize("text, kind, width_mm, outer_mm, rim_in, rim_width_in, li, dual, symbol", [
    ("315/80 R22.5 156/150L", "truck", 315, 1075.5, 22.5, 9.0, 156, 150, "L"),
    ("120/70 ZR17 58W", "motorcycle", 120, 599.8, 17, 3.5, 58, None, "W"),
    ("180/55 ZR17 M/C (73W)", "motorcycle", 180, 629.8, 17, 5.5, 73, None, "W"),
    ("215/65 R16C 109/107R", "commercial", 215, 685.9, 16, 6.5, 109, 107, "R"),
    ("LT265/75R16 123/120Q", "light truck", 265, 803.9, 16, 7.5, 123, 120, "Q"),
    ("225/40 ZR18 92Y XL", "passenger", 225, 637.2, 18, 7.5, 92, None, "Y"),
    ("H44.5x16.5-21", "aircraft", 16.5 * INCH, 44.5 * INCH, 21, None, None, None, None),
    ("46x16", "aircraft", 16 * INCH, 46 * INCH, 20, None, None, None, None),        # rim from H = 0.8 W
    ("1400x530R23", "aircraft", 530, 1400, 23, None, None, None, None),
])
def test_other_sizes(text, kind, width_mm, outer_mm, rim_in, rim_width_in, li, dual, symbol):
    s = parse_size(text)
    assert s.kind == kind
    assert 1e3 * s.section_width == pytest.approx(width_mm)
    assert 1e3 * s.outer_diameter == pytest.approx(outer_mm)
    assert 1e3 * s.rim_diameter / INCH == pytest.approx(rim_in)
    if rim_width_in is not None:
        assert 1e3 * s.rim_width / INCH == pytest.approx(rim_width_in)     # ETRTO measuring rims
    assert (s.load_index, s.dual_load_index, s.speed_symbol) == (li, dual, symbol)


def test_load_index_and_speed_symbol_tables():
    assert LOAD_INDEX[91] == 615 and LOAD_INDEX[156] == 4000
    assert [LOAD_INDEX[i] for i in range(60, 171)] == PUBLISHED_60_170
    # the published ends of the table
    ends = (LOAD_INDEX[0], LOAD_INDEX[1], LOAD_INDEX[19], LOAD_INDEX[37], LOAD_INDEX[200])
    assert ends == (45, 46.2, 77.5, 128, 14000)
    assert all(LOAD_INDEX[i] < LOAD_INDEX[i + 1] for i in range(279))
    assert (SPEED_SYMBOLS["V"], SPEED_SYMBOLS["L"], SPEED_SYMBOLS["H"], SPEED_SYMBOLS["Y"]) == (240, 120, 210, 300)
    assert parse_size("205/55 ZR16").speed_symbol == "Z"                   # ZR: over 240 km/h


def test_rules_of_thumb():
    s = parse_size("205/55 R16 91V")
    # Rhyne: K = 0.00028 p[kPa] sqrt(W D) + 3.45 kgf/mm = 28.65 kgf/mm at 2.5 bar
    expected = (0.00028 * 250 * math.sqrt(205 * 631.9) + 3.45) * 9.80665e3
    assert rhyne_stiffness(s, 2.5e5) == pytest.approx(expected, rel=1e-12)
    assert 250e3 < expected < 300e3
    assert load_capacity(s, 2.5e5) == pytest.approx(615 * 9.80665)
    assert load_capacity(s, 2.0e5) == pytest.approx(615 * 9.80665 * 0.8 ** 0.585)
    assert parse_size("225/40 ZR18 92Y XL").reference_pressure == 2.9e5
    user = estimate_user_data(s, 2.4e5)
    v = user.values
    assert 7.5 < v["tire_mass"] < 10.5                                    # catalogue masses 8.5 - 9.5 kg
    assert v["stat_wheel_load_at_second_defl"] / v["second_deflection"] == pytest.approx(rhyne_stiffness(s, 2.4e5))
    assert v["rolling_circumference"] < math.pi * s.outer_diameter
    assert 60 < v["f1"] < 100 and 60 < v["f2"] < 100 and 40 < v["f4"] < 70    # validation.md section 3
    assert v["cornering_stiffn"] * math.pi / 180 == pytest.approx(0.2 * 0.65 * v["stat_wheel_load_at_second_defl"])


def test_estimated_file_round_trips_and_stands_on_the_rig(tmp_path):
    """The written file loads, its [FTIRE_DATA] reads back bit for bit, and the virtual rig's deflections at
    the two static loads lie within 15 % of Rhyne's line the data came from."""
    path = tmp_path / "est.tir"
    size, user, params = write_estimate("205/55 R16 91V", path, pressure=2.4e5)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnknownKeyWarning)
        again = read_user_data(tir.read(path))
    assert again.values == user.values and again.texts == {"speed_symbol": "V"}
    tire = Tire.from_file(path, **COARSE)
    assert tire.params.values["belt_radius"] == params.values["belt_radius"]
    v = user.values
    loads = [v["stat_wheel_load_at_first_defl"], v["stat_wheel_load_at_second_defl"]]
    rule = rhyne_stiffness(size, 2.4e5)
    for point, load in zip(load_deflection(tire, loads), loads):
        assert point.load_n / point.deflection_m == pytest.approx(rule, rel=0.15)


def test_cli_estimate_then_rig(tmp_path):
    out = tmp_path / "cli.tir"
    proc = ftcas("estimate", "315/80 R22.5 156/150L", "-o", out, "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["size"]["kind"] == "truck" and data["size"]["load_capacity_kg"] == 4000
    assert data["user_data"]["inflation_pressure"] == 9e5
    table = ftcas("estimate", "205/55 R16 91V", "--pressure", "2.4", "-o", tmp_path / "p.tir")
    assert table.returncode == 0 and "first_deflection" in table.stdout
    rig = ftcas("rig", "static", tmp_path / "p.tir", *COARSE_CLI, "--load", "3000", "--json")
    assert rig.returncode == 0, rig.stderr
    assert json.loads(rig.stdout)["points"][0]["load_n"] == 3000


@pytest.mark.parametrize("size, message", [
    ("205/55 R16 91X", r"'205/55 R16 91X': unknown speed symbol 'X'"),
    ("205/55 R16 300V", r"load index 300 is beyond the table"),
    ("205/55", r"'205/55': not a size designation"),
    ("205/55 R16 91V turbo", r"cannot read 'TURBO' after the rim diameter"),
    ("205/5 R16", r"aspect ratio \(%\) 5 is outside 10..150"),
    ("", r"empty size"),
])
def test_bad_sizes_name_the_size(size, message):
    with pytest.raises(SizeError, match=message):
        parse_size(size)


def test_cli_bad_input_is_a_usage_error(tmp_path):
    assert_user_error(ftcas("estimate", "205/55 R16 91X", "-o", tmp_path / "x.tir"))
    assert_user_error(ftcas("estimate", "205/55 R16 91V", "-o", tmp_path / "x.txt"))
    proc = ftcas("estimate", "nonsense", "-o", tmp_path / "x.tir", "--json")
    assert_user_error(proc)
    assert "nonsense" in json.loads(proc.stdout)["error"]


SIZE_ALPHABET = "0123456789/ .-xXRZCLTPMHVWY()"


@settings(max_examples=150, deadline=None)
@given(st.one_of(st.text(max_size=30), st.text(alphabet=SIZE_ALPHABET, max_size=25),
                 st.sampled_from(["205/55 R16 91V", "315/80 R22.5 156/150L", "120/70 ZR17 58W", "46x16"])
                 .flatmap(lambda s: st.tuples(st.just(s), st.integers(0, len(s)), st.text(SIZE_ALPHABET, max_size=4))
                          .map(lambda t: t[0][:t[1]] + t[2] + t[0][t[1]:]))))
def test_random_sizes_raise_only_ftcas_errors(text):
    try:
        size = parse_size(text)
    except FtcasError:
        return
    try:
        estimate_user_data(size)
    except FtcasError:
        pass
