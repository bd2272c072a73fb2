"""FTire-style user-level data: units at the boundary, exact round trips, errors naming file, line and key,
and the closed-form first guess of the internal parameters against the reference tire's rig figures."""
import math
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ftcas.errors import FtcasError
from ftcas.io import tir
from ftcas.tire import user_data as ud
from ftcas.tire.parameters import UnknownKeyWarning
from ftcas.tire.user_data import (KEYS, initial_parameters, make_user_data, read_user_data, reference, ring_figures,
                                  user_data_to_block)

# every key issue 5 asks for, in its groups
ISSUE_KEYS = """
tire_section_width tire_aspect_ratio rim_diameter rim_width load_index speed_symbol tire_mass free_mass_percentage
belt_width tread_width rolling_circumference
first_deflection second_deflection stat_wheel_load_at_first_defl stat_wheel_load_at_second_defl tire_long_stiffn
wheel_load_long_stiffn tire_lat_stiffn wheel_load_lat_stiffn tire_tors_stiffn wheel_load_tors_stiffn
slip_stiffn cornering_stiffn pneumatic_trail camber_stiffn fourth_deflection fifth_deflection
belt_in_plane_bend_stiffn belt_out_of_plane_bend_stiffn belt_lat_bend_stiffn
f1 f2 f4 f5 f6 d1 d2 d4 rad_dynamic_stiffening tang_dynamic_stiffening time_const_dynamic_stiffening
tread_depth tread_base_height stiffness_tread_rubber
mu_adhesion_at_low_p mu_adhesion_at_med_p mu_adhesion_at_high_p mu_max_at_low_p mu_max_at_med_p mu_max_at_high_p
mu_sliding_at_low_p mu_sliding_at_med_p mu_sliding_at_high_p mu_blocking_at_low_p mu_blocking_at_med_p
mu_blocking_at_high_p low_ground_pressure med_ground_pressure high_ground_pressure max_friction_velocity
sliding_velocity blocking_velocity inflation_pressure
number_belt_segments number_belt_bend_shape_funct number_blocks_per_belt_segm number_tread_strips maximum_time_step
""".split()

# a passenger tire's data in engineering units: mm, kN, deg, bar, ms (frequencies stay Hz, hardness Shore A)
ENGINEERING = """\
[MDI_HEADER]
FILE_TYPE = 'tir'
[UNITS]
LENGTH = 'mm'
FORCE = 'kN'
ANGLE = 'deg'
MASS = 'kg'
TIME = 'ms'
PRESSURE = 'bar'
[FTIRE_DATA]
tire_section_width = 205
tire_aspect_ratio = 55              $ percent
rim_diameter = 406.4
load_index = 91
speed_symbol = 'v'
tire_mass = 9.0
free_mass_percentage = 22
first_deflection = 7.67
second_deflection = 14.01
stat_wheel_load_at_first_defl = 2.0
stat_wheel_load_at_second_defl = 4.0
tire_long_stiffn = 0.4071           ! kN/mm
wheel_load_long_stiffn = 4.0
tire_tors_stiffn = 98.8             $ kN mm / deg
slip_stiffn = 0.86                  $ kN per % slip
cornering_stiffn = 0.803            $ kN per degree
f1 = 81.3
d1 = 5.9
time_const_dynamic_stiffening = 2.0
stiffness_tread_rubber = 65
inflation_pressure = 2.5
number_belt_segments_rt = 60
weight_f1 = 0.5
my_lab_note = 3.0
"""


def _file(tmp_path, text, name="user.tir"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _read(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnknownKeyWarning)
        return read_user_data(tir.read(path))


def test_every_issue_key_is_declared_with_dimension_and_doc():
    names = set(KEYS)
    missing = [k for k in ISSUE_KEYS if k not in names]
    assert not missing
    assert all(k + "_rt" in names for k in ISSUE_KEYS[-5:])        # the real-time numerics set
    assert all(KEYS[k].doc and isinstance(KEYS[k].dimension, dict) for k in names)


def test_units_and_the_special_units_are_converted(tmp_path):
    user = _read(_file(tmp_path, ENGINEERING))
    v = user.values
    assert v["tire_section_width"] == pytest.approx(0.205, rel=1e-15)
    assert v["tire_aspect_ratio"] == pytest.approx(0.55)
    assert v["first_deflection"] == pytest.approx(7.67e-3)
    assert v["stat_wheel_load_at_second_defl"] == pytest.approx(4000.0)
    assert v["tire_long_stiffn"] == pytest.approx(407.1e3)                        # kN/mm -> N/m
    assert v["tire_tors_stiffn"] == pytest.approx(98.8 * 180 / math.pi)           # kN mm/deg -> N m/rad
    assert v["slip_stiffn"] == pytest.approx(86e3)                                # kN/% -> N per unit slip
    assert v["cornering_stiffn"] == pytest.approx(803 * 180 / math.pi)            # N/deg -> N/rad
    assert v["f1"] == 81.3                                  # Hz whatever TIME says
    assert v["d1"] == pytest.approx(0.059)
    assert v["time_const_dynamic_stiffening"] == pytest.approx(2e-3)
    assert v["inflation_pressure"] == pytest.approx(2.5e5)
    assert v["stiffness_tread_rubber"] == 65.0
    assert user.texts == {"speed_symbol": "V"}
    assert user.weight("f1") == 0.5 and user.weight("f2") == 1.0
    assert user.given >= {"f1", "speed_symbol"} and "f2" not in user


def test_unknown_keys_are_kept_reported_and_written_back(tmp_path):
    path = _file(tmp_path, ENGINEERING)
    with pytest.warns(UnknownKeyWarning, match=r"user.tir:34: \[FTIRE_DATA\] my_lab_note: unknown key"):
        user = read_user_data(tir.read(path))
    assert user.unknown["my_lab_note"].value == 3.0
    assert user_data_to_block(user)["my_lab_note"].value == 3.0


def _write(user, pf_units, path):
    pf = tir.parse(pf_units, str(path))
    ud.add_user_data(pf, user)
    tir.write(pf, path)
    return _read(path)


def test_round_trip_is_exact(tmp_path):
    user = _read(_file(tmp_path, ENGINEERING))
    units = ENGINEERING.split("[FTIRE_DATA]")[0]
    for name, header in (("same.tir", units), ("si.tir", "[UNITS]\nLENGTH = 'meter'\n")):
        again = _write(user, header, tmp_path / name)
        assert again.values == user.values, name                       # bit for bit
        assert again.texts == user.texts and again.weights == user.weights
        assert set(again.unknown) == set(user.unknown)
    odd = "[UNITS]\nLENGTH = 'inch'\nFORCE = 'lbf'\nPRESSURE = 'psi'\nANGLE = 'rad'\n"
    once = _write(user, odd, tmp_path / "odd.tir")
    assert once.values == pytest.approx(user.values, rel=1e-15)
    assert _write(once, odd, tmp_path / "odd2.tir").values == once.values
    # data made in code (an estimate) round-trip exactly through an SI file
    made = make_user_data({"slip_stiffn": 86000.1, "cornering_stiffn": 46000.3, "tire_aspect_ratio": 0.55})
    assert _write(made, "[UNITS]\n", tmp_path / "made.tir").values == made.values


@pytest.mark.parametrize("line, message", [
    ("tire_lat_stiffn = -0.4", r"user.tir:35: \[FTIRE_DATA\] tire_lat_stiffn = -400000: must be > 0"),
    ("camber_stiffn = stiff", r"user.tir:35: \[FTIRE_DATA\] camber_stiffn: 'stiff' is not a number"),
    ("tire_mass = 9.5", r"user.tir:35: \[FTIRE_DATA\] tire_mass: duplicate key \(first given on line 16\)"),
    ("tire_aspect_ratio_x = 1\ntread_depth = -2", r"\[FTIRE_DATA\] tread_depth = -0.002: must be >= 0"),
    ("number_belt_segments = 61.5", r"number_belt_segments = 61.5: must be a whole number"),
    ("number_tread_strips = 40", r"number_tread_strips = 40: must be <= 20"),
    ("rad_dynamic_stiffening = 600", r"rad_dynamic_stiffening = 6: must be <= 5"),
    ("f2 = 0", r"\[FTIRE_DATA\] f2 = 0: must be > 0"),
    ("weight_f2 = -1", r"weight_f2 = -1: a weight must be >= 0"),
    ("weight_colour = 1", r"weight_colour: weight of 'colour', which is no datum"),
])
def test_bad_values_name_file_line_and_key(tmp_path, line, message):
    path = _file(tmp_path, ENGINEERING + line + "\n")
    with pytest.raises(tir.PropertyFileError, match=message):
        _read(path)


def test_bad_texts_and_inconsistent_points(tmp_path):
    cases = {"speed_symbol = 'v'": ("speed_symbol = 'X9'", r"user.tir:15: \[FTIRE_DATA\] speed_symbol: unknown speed"),
             "speed_symbol = 'v'\n": ("speed_symbol = 240\n", r"speed_symbol: expected a quoted text"),
             "second_deflection = 14.01": ("second_deflection = 5.0",
                                           r"user.tir:19: \[FTIRE_DATA\] second_deflection: must be larger than "
                                           r"first_deflection")}
    for old, (new, message) in cases.items():
        with pytest.raises(tir.PropertyFileError, match=message):
            _read(_file(tmp_path, ENGINEERING.replace(old, new)))
    with pytest.raises(tir.PropertyFileError, match=r"no \[FTIRE_DATA\] section"):
        _read(_file(tmp_path, ENGINEERING.split("[FTIRE_DATA]")[0]))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(line=st.integers(min_value=10, max_value=33), junk=st.text(max_size=12))
def test_mutated_files_give_property_file_errors_only(tmp_path, line, junk):
    lines = ENGINEERING.splitlines()
    key = lines[line].split("=")[0]
    lines[line] = f"{key}= {junk}"
    try:
        _read(_file(tmp_path, "\n".join(lines) + "\n", "mutated.tir"))
    except FtcasError:
        pass


# -- the first guess ------------------------------------------------------------------------------
def test_no_data_gives_the_reference_tire():
    guess, ref = initial_parameters(make_user_data({})), reference()
    for key, value in ref.values.items():
        assert guess.values[key] == pytest.approx(value, rel=0.01, abs=1e-12), key


def test_reference_rig_figures_give_back_the_reference_stiffnesses():
    """User data = what the virtual rig measures on the reference (standard numerics, 2.5 bar): the first
    guess recovers its sidewall stiffnesses."""
    ref = reference()
    user = make_user_data(dict(
        tire_section_width=0.205, tire_aspect_ratio=0.55, rim_diameter=0.4064, rim_width=0.165,
        stat_wheel_load_at_first_defl=2000.0, first_deflection=7.67e-3,
        stat_wheel_load_at_second_defl=4000.0, second_deflection=14.01e-3,
        tire_long_stiffn=407.1e3, wheel_load_long_stiffn=4000.0, tire_lat_stiffn=162.1e3,
        wheel_load_lat_stiffn=4000.0, inflation_pressure=2.5e5))
    guess = initial_parameters(user)

    def total(params, name):
        return params.values[name] + 2.5e5 * params.values[name + "_per_pressure"]
    for name in ("sidewall_radial_stiffness", "sidewall_tangential_stiffness", "sidewall_lateral_stiffness"):
        assert total(guess, name) == pytest.approx(total(ref, name), rel=0.02), name
    assert guess.belt_radius == pytest.approx(ref.belt_radius, abs=1e-3)     # 631.9 / 2 mm less the tread
    # the closed forms reproduce the data they were inverted from
    figures = ring_figures(guess, dict(deflection=4000.0, long=4000.0, lat=4000.0))
    assert figures["long"] == pytest.approx(407.1e3, rel=1e-3)
    assert figures["lat"] == pytest.approx(162.1e3, rel=1e-3)


def test_rules_for_mass_tread_modes_and_numerics():
    base = dict(tire_section_width=0.205, tire_aspect_ratio=0.55, rim_diameter=0.4064, inflation_pressure=2.4e5)
    user = make_user_data(dict(base, tire_mass=10.0, free_mass_percentage=0.3, stiffness_tread_rubber=70.0,
                               tread_depth=0.006, tread_base_height=0.002, f5=95.0, f6=75.0,
                               number_belt_segments_rt=90, number_tread_strips_rt=3,
                               number_blocks_per_belt_segm_rt=12, mu_max_at_med_p=1.3))
    guess = initial_parameters(user)
    v = guess.values
    assert v["belt_mass_per_length"] * 2 * math.pi * v["belt_radius"] == pytest.approx(7.0)    # 10 kg x (1 - 0.3)
    assert v["tread_height"] == pytest.approx(0.008)
    assert v["tread_normal_stiffness"] == pytest.approx(ud.shore_a_modulus(70.0) / 0.008)
    assert ud.shore_a_modulus(65.0) == pytest.approx(4.4e6, rel=0.01)      # Gent: ~4.4 MPa at 65 Shore A
    assert v["mu_max_at_med_p"] == 1.3 and v["nominal_pressure"] == 2.4e5
    figures = ring_figures(guess)
    assert figures["f5"] == pytest.approx(95.0, rel=1e-4) and figures["f6"] == pytest.approx(75.0, rel=1e-4)
    rt = initial_parameters(user, numerics="rt")
    assert (rt.segments, rt.values["tread_strips"], rt.values["blocks_per_segment"]) == (90, 3, 12)
    assert guess.segments == 80 and guess.shapes == 7
    with pytest.raises(FtcasError, match="numerics must be"):
        initial_parameters(user, numerics="fast")


def test_closed_form_modes_against_the_linearised_model():
    """f1 f2 f4 f5 f6 of the ring forms against ftcas modes of the reference (friction elements stuck,
    Maxwell arms at the mode's frequency, cross-section bending in series with the edge springs)."""
    from ftcas.rigs.modes import find, tire_modes
    from ftcas.tire.model import Tire

    tire = Tire.from_file(ud.REFERENCE, segments=60, shapes=3, blocks=12, strips=4)
    modes = tire_modes(tire, fmax_hz=100)
    model = {"f1": find(modes, "in", 0, "rotation"), "f2": find(modes, "in", 1, "translation"),
             "f4": find(modes, "out", 1, "tilt"), "f5": find(modes, "in", 2), "f6": find(modes, "out", 2)}
    figures = ring_figures(reference())
    for key, mode in model.items():
        assert figures[key] == pytest.approx(mode.frequency_hz, rel=0.05), key
