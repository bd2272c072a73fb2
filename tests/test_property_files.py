"""Property files: units at the boundary, exact round trips, and every bad file an error naming file, line, key."""
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ftcas.errors import FtcasError
from ftcas.io import tir
from ftcas.tire.model import Tire
from ftcas.tire.parameters import UnknownKeyWarning, load, read_structure, save
from helpers import ROOT

PASSENGER = ROOT / "models" / "passenger_205_55R16.tir"
RING = ROOT / "models" / "validation" / "ring_foundation.tir"


def engineering_unit_lines(si) -> list[str]:
    """The ftcas sections of ``si`` as property-file lines in mm, kN, g, ms, deg and bar."""
    scales = {"length": 1e-3, "force": 1e3, "mass": 1e-3, "time": 1e-3, "angle": math.pi / 180, "pressure": 1e5}
    names = {"length": "mm", "force": "kN", "mass": "g", "time": "ms", "angle": "deg", "pressure": "bar"}
    lines = ["[MDI_HEADER]", "FILE_TYPE = 'tir'", "[UNITS]"] + [f"{k.upper()} = '{v}'" for k, v in names.items()]
    for section, keys in si.sections():
        lines.append(f"[{section}]")
        for k in keys:
            factor = math.prod(scales[d] ** e for d, e in k.dimension.items())
            lines.append(f"{k.name} = {si.values[k.name] / factor!r}")
    return lines


def test_units_are_converted_at_the_boundary(tmp_path):
    """The same tire written in mm, kN, g, ms, deg and bar reads back as the SI file."""
    si, pf = load(PASSENGER)
    lines = engineering_unit_lines(si)
    path = tmp_path / "engineering_units.tir"
    path.write_text("\n".join(lines) + "\n")
    again, _ = load(path)
    for key, value in si.values.items():
        assert again.values[key] == pytest.approx(value, rel=1e-12), key


def test_engineering_units_survive_a_write(tmp_path):
    """A file in mm, kN, g, ms, deg and bar with a round tread contour and a belt contour (lengths in mm)
    written back by ftcas keeps its units: every section, the ftcas ones and those kept as read, still means
    the same numbers (before, [UNITS] became SI over the kept sections' mm values)."""
    moto = ROOT / "models" / "library" / "motorcycle_rear_180_55ZR17.tir"
    si, _ = load(moto)
    lines = engineering_unit_lines(si)
    y = np.linspace(0.0, 0.5 * si.values["belt_width"], 6)
    belt = "\n".join(f"  {float(1e3 * a)!r} {float(1e3 * (0.6 * a * a / 0.083))!r}" for a in y)
    lines += ["[FTCAS_CROSS_SECTION]", "tread_contour_radius_1 = 120", "tread_contour_width_1 = 60",
              "tread_contour_radius_2 = 90", "tread_contour_width_2 = 120", "tread_contour_radius_3 = 70",
              f"belt_contour = {{y drop\n{belt}\n}}"]
    path = tmp_path / "engineering_units.tir"
    path.write_text("\n".join(lines) + "\n")
    params, pf = load(path)
    assert params.cross_section.half_arc_length == pytest.approx(si.cross_section.half_arc_length, rel=1e-12)
    written = tmp_path / "written.tir"
    save(params, written, base=pf)
    again, pf2 = load(written)
    assert str(pf2.section("UNITS")["length"].value).lower() == "mm"
    for key, value in params.values.items():
        assert again.values[key] == pytest.approx(value, rel=1e-14, abs=1e-300), key
    for field in ("s", "y", "drop", "phi"):
        assert np.array_equal(getattr(again.cross_section, field), getattr(params.cross_section, field))
        assert np.array_equal(getattr(again.cross_section.belt, field), getattr(params.cross_section.belt, field))


def test_written_and_read_back_gives_bit_identical_simulation(tmp_path):
    params, pf = load(PASSENGER)
    params = params.with_values(belt_segments=60, shape_functions=2, blocks_per_segment=20, tread_strips=4)
    path = tmp_path / "written.tir"
    save(params, path, base=pf)
    again, _ = load(path)
    assert again.values == params.values                  # every number, bit for bit
    runs = []
    for p, name in ((params, "orig"), (again, "copy")):
        tire = Tire(p, name="roundtrip")
        inst = tire.instance(rim_pos_z=tire.unloaded_radius - 0.01)
        inst.update_modes()
        inst.static_equilibrium()
        inst.update_modes()
        inst.initialize()
        runs.append(inst.simulate(50, 2e-4, record_x=True, record_outputs="global"))
    assert np.array_equal(runs[0].x, runs[1].x) and np.array_equal(runs[0].g, runs[1].g)


BAD_FILES = {
    "duplicate key": ("belt_width               = 0.15", "belt_width = 0.15\nbelt_width = 0.16",
                      r"\[FTCAS_STRUCTURE\] belt_width: duplicate key"),
    "text in a number": ("belt_width               = 0.15", "belt_width = wide", r"belt_width: 'wide' is not a number"),
    "wrong unit": ("LENGTH                   = 'meter'", "LENGTH = 'furlong'", r"unknown length unit 'furlong'"),
    "negative stiffness": ("sidewall_radial_stiffness = 2.0e6", "sidewall_radial_stiffness = -1",
                           r"sidewall_radial_stiffness = -1: must be >= 0"),
    "missing key": ("belt_width               = 0.15", "", r"missing the required key 'belt_width'"),
    "no section": ("[FTCAS_STRUCTURE]", "", r"before any \[SECTION\]|missing section"),
    "garbage line": ("belt_width               = 0.15", "belt_width 0.15", r"cannot read 'belt_width 0.15'"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_files_name_file_line_and_key(tmp_path, case):
    old, new, pattern = BAD_FILES[case]
    text = RING.read_text()
    assert old in text
    path = tmp_path / f"{case.replace(' ', '_')}.tir"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(FtcasError, match=pattern) as err:
        load(path)
    assert path.name in str(err.value)


def test_truncated_file_and_table(tmp_path):
    text = RING.read_text()
    path = tmp_path / "cut.tir"
    path.write_text(text[: text.index("[FTCAS_NUMERICS]")])
    with pytest.raises(FtcasError, match="cut.tir: missing section \\[FTCAS_NUMERICS\\]"):
        load(path)
    pf_text = "[DATA]\nspline = {angle percent\n 0 1\n 90 2\n"
    with pytest.raises(tir.PropertyFileError, match=r"<string>:2: \[DATA\] spline: table is not closed"):
        tir.parse(pf_text)


def test_tables_are_read_and_written_exactly(tmp_path):
    pf = tir.parse("[DATA]\nradius_var_vs_angle_spline = {deg percent\n 120 0\n 160 5\n 200 0\n}\nx = 0.1\n",
                   "t.tir")
    entry = pf.section("DATA")["radius_var_vs_angle_spline"].value
    assert entry["header"] == ["deg", "percent"] and entry["rows"][1] == [160.0, 5.0]
    tir.write(pf, tmp_path / "t2.tir")
    back = tir.read(tmp_path / "t2.tir")
    assert back.section("DATA")["radius_var_vs_angle_spline"].value == entry
    assert back.number("DATA", "x") == 0.1


_VALID = RING.read_text()


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_random_and_mutated_files_never_crash(data):
    """Any text: either a parameter set or an FtcasError naming the file; never another exception. A garbled key
    is reported as unknown (a warning naming the file and line), as a user's typo would be."""
    kind = data.draw(st.sampled_from(["mutate", "random"]))
    if kind == "random":
        text = data.draw(st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=400))
    else:
        lines = _VALID.splitlines()
        for _ in range(data.draw(st.integers(1, 4))):
            i = data.draw(st.integers(0, len(lines) - 1))
            op = data.draw(st.sampled_from(["delete", "duplicate", "garble", "number", "truncate"]))
            if op == "delete":
                del lines[i]
            elif op == "duplicate":
                lines.insert(i, lines[i])
            elif op == "garble":
                pos = data.draw(st.integers(0, max(len(lines[i]) - 1, 0)))
                ch = data.draw(st.sampled_from(list("{}[]=$!'\"x9.-e ")))
                lines[i] = lines[i][:pos] + ch + lines[i][pos + 1:]
            elif op == "number" and "=" in lines[i]:
                value = data.draw(st.sampled_from(["nan", "inf", "-1e300", "1e-300", "0", "-0", "1e999", "''"]))
                lines[i] = lines[i].split("=")[0] + "= " + value
            elif op == "truncate":
                lines = lines[:i]
            if not lines:
                break
        text = "\n".join(lines)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            params = read_structure(tir.parse(text, "fuzz.tir"))
        except FtcasError as exc:
            assert "fuzz.tir" in str(exc)
            params = None
    for w in caught:
        if issubclass(w.category, UnknownKeyWarning):
            assert "fuzz.tir:" in str(w.message), w.message
        else:                          # anything else stays visible
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if params is not None:
        assert all(math.isfinite(v) for v in params.values.values())


def test_unknown_keys_are_kept_and_reported(tmp_path):
    from ftcas.tire.parameters import UnknownKeyWarning
    text = RING.read_text().replace("[FTCAS_NUMERICS]", "belt_colour = 3.0\n[FTCAS_NUMERICS]")
    path = tmp_path / "extra.tir"
    path.write_text(text)
    with pytest.warns(UnknownKeyWarning, match=r"extra.tir:\d+: \[FTCAS_STRUCTURE\] belt_colour: unknown key"):
        params, pf = load(path)
    assert pf.number("FTCAS_STRUCTURE", "belt_colour") == 3.0
    save(params, tmp_path / "written.tir", base=pf)                 # and written back
    with pytest.warns(UnknownKeyWarning):
        _, again = load(tmp_path / "written.tir")
    assert again.number("FTCAS_STRUCTURE", "belt_colour") == 3.0
