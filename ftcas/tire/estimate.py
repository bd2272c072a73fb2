"""User-level data of a tire from its size designation, by public rules and rules of thumb.

    "205/55 R16 91V"  ->  TireSize  ->  UserData ([FTIRE_DATA])  ->  first-guess internal parameters

Size designations (ETRTO Standards Manual / ISO 4000-1, 4209-1, 5751-1, TRA Year Book):

* metric: ``[P|LT] W/AR [Z]R|D|B|- RIM [C|LT] [XL] [M/C] [LI[/LI2]SS]``, section width W in mm, aspect
  ratio AR in %, rim in inches: "205/55 R16 91V", "225/40 ZR18 92Y XL", "215/65 R16C 109/107R",
  "LT265/75R16 123/120Q", "315/80 R22.5 156/150L" (single / dual load index), "120/70 ZR17 58W",
  "180/55 ZR17 M/C (73W)", "120/70-17"; without AR ("185 R14", "11 R22.5") the older series
  convention applies: 80 % for metric widths, 90 % for widths in inches;
* two- and three-part inch codes (aircraft, flotation): ``[PREFIX]D x W[-|R|B RIM]``, outer diameter
  D and section width W in inches (or mm where D > 100): "H44.5x16.5-21", "46x16" (the rim from
  a section height of 80 % of the width, rounded to the inch), "1400x530R23", "31x10.50R15 LT".

Geometry: section height H = W AR, outer diameter D = rim + 2 H (ETRTO design rule; 205/55 R16:
112.75 and 631.9 mm); the measuring rim from the ETRTO rim-to-section ratio of the series, rounded
to half an inch. Kind of tire: a C suffix is a commercial (van) tire, LT a light truck, a rim of
17.5 / 19.5 / 22.5 / 24.5 in or a dual load index a truck, M/C or a metric width ending in 0 a
motorcycle, an inch code an aircraft tire (flotation where it ends in LT).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

from ..errors import FtcasError
from ..io import tir
from . import parameters
from .user_data import (PER_DEG, RT_NUMERICS, STANDARD_NUMERICS, UserData, initial_parameters,
                        make_user_data, reference, ring_figures, shore_a_modulus, user_data_to_block)

INCH = 0.0254
G = 9.80665
BAR = 1e5


class SizeError(FtcasError, ValueError):
    """A tire size designation that cannot be read: names the text and what is wrong with it."""


# -- public tables ------------------------------------------------------------------------------------
# Load index -> load capacity in kg (ETRTO Standards Manual, ISO 4000-1 annex, TRA): indices 80..159
# as published. The table is a geometric series with a factor of 10 every 80 indices, published rounded
# to whole kg (LI 81 = 462.5 -> 462, LI 83 = 487.5 -> 487): index n >= 160 is 10 LI(n - 80) of the
# unrounded series (LI 161 -> 4625, LI 170 -> 6000, LI 200 -> 14000); index n < 80 is LI(n + 80) / 10,
# truncated to whole kg from 100 kg up and to 0.1 kg below (LI 37 -> 128, LI 61 -> 257, LI 1 -> 46.2).
_LOAD_80_159 = (
    450, 462, 475, 487, 500, 515, 530, 545, 560, 580, 600, 615, 630, 650, 670, 690, 710, 730, 750, 775,
    800, 825, 850, 875, 900, 925, 950, 975, 1000, 1030, 1060, 1090, 1120, 1150, 1180, 1215, 1250, 1285, 1320, 1360,
    1400, 1450, 1500, 1550, 1600, 1650, 1700, 1750, 1800, 1850, 1900, 1950, 2000, 2060, 2120, 2180, 2240, 2300,
    2360, 2430, 2500, 2575, 2650, 2725, 2800, 2900, 3000, 3075, 3150, 3250, 3350, 3450, 3550, 3650, 3750, 3875,
    4000, 4125, 4250, 4375)
_UNROUNDED = {81: 462.5, 83: 487.5}
MAX_LOAD_INDEX = 279


def _series(index: int) -> float:
    """The unrounded series at index 80..159."""
    return _UNROUNDED.get(index, float(_LOAD_80_159[index - 80]))


def load_capacity_kg(index: int) -> float:
    """Load capacity (kg) of a load index 0..279 at the reference pressure of the tire's class."""
    if not (isinstance(index, int) and 0 <= index <= MAX_LOAD_INDEX):
        raise SizeError(f"load index {index!r}: must be a whole number in 0..{MAX_LOAD_INDEX}")
    if index < 80:
        tenth = _series(index + 80) / 10
        return float(math.floor(tenth)) if tenth >= 100 else math.floor(10 * tenth) / 10
    if index < 160:
        return float(_LOAD_80_159[index - 80])
    decades, base = divmod(index - 80, 80)
    return _series(base + 80) * 10 ** decades


LOAD_INDEX = {index: load_capacity_kg(index) for index in range(MAX_LOAD_INDEX + 1)}

# speed symbol -> reference speed, km/h (ETRTO, ISO 4000-1 / UN ECE R30); Z: "over 240 km/h" (in ZR sizes)
SPEED_SYMBOLS = {"A1": 5, "A2": 10, "A3": 15, "A4": 20, "A5": 25, "A6": 30, "A7": 35, "A8": 40, "B": 50,
                 "C": 60, "D": 65, "E": 70, "F": 80, "G": 90, "J": 100, "K": 110, "L": 120, "M": 130, "N": 140,
                 "P": 150, "Q": 160, "R": 170, "S": 180, "T": 190, "U": 200, "H": 210, "V": 240, "Z": 240,
                 "W": 270, "Y": 300}

# ETRTO measuring rim: rim width over nominal section width by series (aspect ratio down to it)
MEASURING_RIM = ((95, 0.70), (75, 0.70), (60, 0.75), (50, 0.80), (40, 0.85), (30, 0.90), (0, 0.92))

TRUCK_RIMS = (17.5, 19.5, 22.5, 24.5)          # 15-degree drop-centre rims of truck tires


@dataclass(frozen=True)
class Kind:
    """Rules of thumb of one class of tires."""
    name: str
    pressure_bar: float     # reference pressure of the load index (ETRTO)
    areal_mass: float       # tire mass per surface area (kg/m^2), from typical catalogue masses
    tread_depth: float      # new tire, m
    tread_base: float
    cornering: float        # cornering stiffness over load, per degree
    slip: float             # slip stiffness over load, per unit slip
    camber: float           # camber stiffness over load, per degree


# reference pressures: ETRTO standard load passenger 250 kPa (XL 290), C tires 450 kPa, truck 900 kPa,
# motorcycle 290 kPa; aircraft tires carry no load index: the rated pressure must be given (default 12 bar).
# areal masses: 205/55 R16 ~9 kg, 215/65 R16C ~13 kg, 315/80 R22.5 ~62 kg, 120/70 ZR17 ~4.3 kg,
# H44.5x16.5-21 ~90 kg over pi D W + pi (D^2 - d^2) / 2 (tread band and both sidewalls).
# cornering and slip: Pacejka, Tire and Vehicle Dynamics, table A3.1 (205/60 R15 at 4 kN: 803 N/deg,
# 86 kN per unit slip: 0.20 Fz per deg, 21.5 Fz); trucks about half per load; camber about a tenth of
# cornering for cars, Fz per rad (0.9 camber thrust) for motorcycles (Cossalter, Motorcycle Dynamics).
KINDS = {
    "passenger": Kind("passenger", 2.5, 11.6, 0.008, 0.003, 0.20, 21.5, 0.020),
    "commercial": Kind("commercial", 4.5, 14.0, 0.010, 0.0035, 0.17, 20.0, 0.017),
    "light truck": Kind("light truck", 4.5, 14.0, 0.011, 0.0035, 0.17, 20.0, 0.017),
    "truck": Kind("truck", 9.0, 26.0, 0.016, 0.004, 0.10, 15.0, 0.010),
    "motorcycle": Kind("motorcycle", 2.9, 8.6, 0.005, 0.0025, 0.20, 21.5, 0.9 / PER_DEG),
    "aircraft": Kind("aircraft", 12.0, 24.0, 0.010, 0.003, 0.10, 15.0, 0.010),
}
XL_PRESSURE_BAR = 2.9          # reinforced / extra load passenger tires
NOMINAL_LOAD_SHARE = 0.65      # steady-state and stiffness data at 65 % of capacity (4 kN for LI 91)
FREE_MASS = 0.22               # beads and lower sidewalls move with the rim (the reference: 7.1 of ~9 kg)
AIRCRAFT_DEFLECTION = 0.32     # aircraft tires are rated at about 32 % deflection of the section height (TRA)
RATED_DEFLECTION = 0.20        # other tires without a load index: about 20 % of H at capacity (205/55 R16 91)
SHORE = {"motorcycle": 60.0}   # tread rubber hardness (Shore A): 65 typical, softer on motorcycles
DEFAULT_SHORE = 65.0


@dataclass(frozen=True)
class TireSize:
    """A parsed size designation, SI."""
    text: str
    kind: str
    section_width: float
    aspect_ratio: float          # fraction
    rim_diameter: float
    construction: str            # R radial, D diagonal (bias), B belted bias
    load_index: int | None = None
    dual_load_index: int | None = None
    speed_symbol: str | None = None
    reinforced: bool = False
    outer_diameter_given: float | None = None

    @property
    def section_height(self) -> float:
        return self.section_width * self.aspect_ratio

    @property
    def outer_diameter(self) -> float:
        return self.outer_diameter_given or self.rim_diameter + 2 * self.section_height

    @property
    def rim_width(self) -> float:
        """ETRTO measuring rim: the series' ratio of the section width, to the nearest half inch; truck
        rims 0.02 wider in quarter inches (315/80 R22.5: 9.00, 385/65 R22.5: 11.75)."""
        ratio = next(r for series, r in MEASURING_RIM if 100 * self.aspect_ratio >= series)
        step = 0.5 * INCH
        if self.kind == "truck":
            ratio, step = ratio + 0.02, 0.25 * INCH
        return round(ratio * self.section_width / step) * step

    @property
    def reference_pressure(self) -> float:
        if self.kind == "passenger" and self.reinforced:
            return XL_PRESSURE_BAR * BAR
        return KINDS[self.kind].pressure_bar * BAR

    @property
    def speed_kmh(self) -> float | None:
        return SPEED_SYMBOLS[self.speed_symbol] if self.speed_symbol else None

    def as_dict(self) -> dict:
        return dict(text=self.text, kind=self.kind, section_width_m=self.section_width,
                    aspect_ratio=self.aspect_ratio, rim_diameter_m=self.rim_diameter, construction=self.construction,
                    section_height_m=self.section_height, outer_diameter_m=self.outer_diameter,
                    rim_width_m=self.rim_width, load_index=self.load_index, dual_load_index=self.dual_load_index,
                    load_capacity_kg=LOAD_INDEX.get(self.load_index), speed_symbol=self.speed_symbol,
                    speed_kmh=self.speed_kmh, reinforced=self.reinforced,
                    reference_pressure_pa=self.reference_pressure)


# -- parsing ------------------------------------------------------------------------------------------
# rim diameters have at most two digits and a decimal (16, 22.5), so "205/55R1691V" still reads
_NUMBER, _RIM = r"\d{1,4}(?:\.\d{1,2})?", r"\d{1,2}(?:\.\d)?"
_METRIC = re.compile(rf"^(?P<prefix>P|LT|ST|T)?\s*(?P<width>{_NUMBER})\s*(?:/\s*(?P<aspect>{_NUMBER}))?\s*"
                     rf"(?P<cons>ZR|RF|R|D|B|-)\s*(?P<rim>{_RIM})(?P<rest>.*)$", re.ASCII)
_INCH_CODE = re.compile(rf"^(?P<prefix>[A-Z]{{1,2}})?\s*(?P<outer>{_NUMBER})\s*X\s*(?P<width>{_NUMBER})\s*"
                        rf"(?:(?P<cons>R|B|-)\s*(?P<rim>{_RIM})(?![\d.]))?(?P<rest>.*)$", re.ASCII)
_SERVICE = re.compile(r"^\(?(?P<li>\d{1,3})(?:/(?P<dual>\d{1,3}))?\s*(?P<ss>\(?[A-Z]\d?\)?)\)?(?![A-Z0-9])",
                      re.ASCII)
_FLAG = re.compile(r"^(?P<flag>M/C|MC|XL|REINFORCED|REINF|RF|TL|TT|LT|C)(?![A-Z/])", re.ASCII)


def _size_error(text: str, why: str) -> SizeError:
    return SizeError(f"tire size {text!r}: {why} (e.g. '205/55 R16 91V', '315/80 R22.5 156/150L', "
                     f"'120/70 ZR17 58W', 'H44.5x16.5-21')")


def _service(text: str, rest: str) -> tuple[set, int | None, int | None, str | None]:
    """Flags (C, LT, XL, M/C), load index, dual load index and speed symbol from what follows the rim."""
    flags, li, dual, symbol = set(), None, None, None
    rest = rest.strip()
    while rest:
        flag = _FLAG.match(rest)
        if flag:
            flags.add({"MC": "M/C", "REINF": "XL", "REINFORCED": "XL"}.get(flag.group("flag"), flag.group("flag")))
            rest = rest[flag.end():].lstrip()
            continue
        m = _SERVICE.match(rest)
        if not m or li is not None:
            raise _size_error(text, f"cannot read {rest!r} after the rim diameter (expected a service "
                                    f"description like 91V, or C, LT, XL, M/C)")
        li, dual = int(m.group("li")), int(m.group("dual")) if m.group("dual") else None
        symbol = m.group("ss").strip("()")
        if symbol not in SPEED_SYMBOLS:
            raise _size_error(text, f"unknown speed symbol {symbol!r}; known: {', '.join(SPEED_SYMBOLS)}")
        for index in (li, dual):
            if index is not None and index > MAX_LOAD_INDEX:
                raise _size_error(text, f"load index {index} is beyond the table (0..{MAX_LOAD_INDEX})")
        rest = rest[m.end():].lstrip()
    return flags, li, dual, symbol


def _kind_of_metric(width_mm: float, rim_in: float, flags: set, prefix: str, dual: int | None) -> str:
    if "C" in flags:
        return "commercial"
    if "LT" in flags or prefix == "LT":
        return "light truck"
    if rim_in in TRUCK_RIMS or dual is not None:
        return "truck"
    if "M/C" in flags or (width_mm == int(width_mm) and int(width_mm) % 10 == 0 and width_mm <= 300):
        return "motorcycle"
    return "passenger"


def _check_range(text: str, what: str, value: float, lo: float, hi: float) -> None:
    if not lo <= value <= hi:
        raise _size_error(text, f"{what} {value:g} is outside {lo:g}..{hi:g}")


def _metric(text: str, m: re.Match) -> TireSize:
    width, rim = float(m.group("width")), float(m.group("rim"))
    inches = width < 30                           # 11 R22.5, 7.50 R16: the width in inches
    width_mm = width * 25.4 if inches else width
    aspect = float(m.group("aspect")) if m.group("aspect") else (90.0 if inches else 80.0)
    _check_range(text, "section width (mm)", width_mm, 50, 2000)
    _check_range(text, "aspect ratio (%)", aspect, 10, 150)
    _check_range(text, "rim diameter (in)", rim, 5, 63)
    flags, li, dual, symbol = _service(text, m.group("rest"))
    cons = m.group("cons")
    if cons == "ZR" and symbol is None:
        symbol = "Z"                              # ZR without a service description: over 240 km/h
    kind = _kind_of_metric(width_mm, rim, flags, m.group("prefix") or "", dual)
    return TireSize(text, kind, width_mm / 1e3, aspect / 100, rim * INCH,
                    {"ZR": "R", "RF": "R", "-": "D"}.get(cons, cons), li, dual, symbol, "XL" in flags)


def _inch_code(text: str, m: re.Match) -> TireSize:
    outer, width = float(m.group("outer")), float(m.group("width"))
    to_m = (lambda x: x / 1e3) if outer > 100 else (lambda x: x * INCH)      # 1400x530R23: millimetres
    flags, li, dual, symbol = _service(text, m.group("rest"))
    if m.group("rim"):
        rim = float(m.group("rim"))
    else:     # two-part code: rim from a section height of 80 % of the width, to the inch
        rim = round(to_m(outer - 2 * 0.8 * width) / INCH)
    outer_m, width_m, rim_m = to_m(outer), to_m(width), rim * INCH
    _check_range(text, "section width (mm)", width_m * 1e3, 50, 2000)
    _check_range(text, "rim diameter (in)", rim_m / INCH, 5, 63)
    height = (outer_m - rim_m) / 2
    if not 0.1 * width_m <= height <= 1.5 * width_m:
        raise _size_error(text, f"outer diameter {outer:g} and rim {rim:g} leave a section height of "
                                f"{1e3 * height:.0f} mm for a width of {1e3 * width_m:.0f} mm")
    kind = "light truck" if "LT" in flags else "aircraft"
    cons = {"-": "D", None: "D"}.get(m.group("cons"), m.group("cons"))
    return TireSize(text, kind, width_m, height / width_m, rim_m, cons, li, dual, symbol, "XL" in flags,
                    outer_diameter_given=outer_m)


def parse_size(text: str) -> TireSize:
    """A size designation (see the module doc); anything else raises :class:`SizeError`."""
    if not isinstance(text, str) or not text.strip():
        raise _size_error(str(text), "empty size")
    compact = re.sub(r"\s+", " ", text.upper().replace("×", "X")).strip()
    m = _METRIC.match(compact)
    if m:
        return _metric(text, m)
    m = _INCH_CODE.match(compact)
    if m:
        return _inch_code(text, m)
    raise _size_error(text, "not a size designation")


# -- rules of thumb -----------------------------------------------------------------------------------
def rhyne_stiffness(size: TireSize, pressure: float) -> float:
    """Vertical stiffness (N/m) of a belted radial tire: Rhyne (2005), Tire Sci. Technol. 33(3) 136-155,
    K [kgf/mm] = 0.00028 p [kPa] sqrt(W [mm] D [mm]) + 3.45."""
    w, d = 1e3 * size.section_width, 1e3 * size.outer_diameter
    return (0.00028 * pressure / 1e3 * math.sqrt(w * d) + 3.45) * G * 1e3


def load_capacity(size: TireSize, pressure: float) -> float:
    """Load capacity (N) at a pressure: the load index at the reference pressure, less below it by the
    pressure exponent 0.585 of the TRA load formula (no more capacity above it); without a load index
    the load that deflects the tire by the rated share of its section height."""
    if size.load_index is None:
        share = AIRCRAFT_DEFLECTION if size.kind == "aircraft" else RATED_DEFLECTION
        return rhyne_stiffness(size, pressure) * share * size.section_height
    ratio = min(1.0, pressure / size.reference_pressure)
    return LOAD_INDEX[size.load_index] * G * ratio ** 0.585


def tire_mass(size: TireSize) -> float:
    """Mass (kg): the class's areal mass over the tread band and both sidewalls."""
    d, w, rim = size.outer_diameter, size.section_width, size.rim_diameter
    area = math.pi * d * w + math.pi * (d ** 2 - rim ** 2) / 2
    return KINDS[size.kind].areal_mass * area


def estimate_user_data(size: TireSize | str, pressure: float | None = None) -> UserData:
    """User-level data of a size at an inflation pressure (Pa; default the class's reference pressure)."""
    size = parse_size(size) if isinstance(size, str) else size
    kind = KINDS[size.kind]
    p = pressure if pressure is not None else size.reference_pressure
    if not (math.isfinite(p) and 0.2 * BAR <= p <= 40 * BAR):
        raise SizeError(f"inflation pressure {p / BAR:g} bar: must lie in 0.2..40 bar")
    stiffness = rhyne_stiffness(size, p)
    capacity = load_capacity(size, p)
    nominal = NOMINAL_LOAD_SHARE * capacity
    outer = size.outer_diameter / 2
    shore = SHORE.get(size.kind, DEFAULT_SHORE)
    tread_height = kind.tread_depth + kind.tread_base
    # contact length L = 2 sqrt(R0 d) at the nominal load (validation.md section 3)
    contact = 2 * math.sqrt(outer * nominal / stiffness)
    tread_w = reference().tread_width / 0.205 * size.section_width
    # tread shear G = E / 3 over the tread height; patch twist c_t int (x^2 + y^2) dA, halved for the belt
    shear = shore_a_modulus(shore) / 3 / tread_height
    torsion = 0.5 * shear * tread_w * contact * (contact ** 2 + tread_w ** 2) / 12
    cornering = kind.cornering * nominal * PER_DEG          # per rad
    values = dict(
        tire_section_width=size.section_width, tire_aspect_ratio=size.aspect_ratio,
        rim_diameter=size.rim_diameter, rim_width=size.rim_width, tire_mass=tire_mass(size),
        free_mass_percentage=FREE_MASS, belt_width=reference().belt_width / 0.205 * size.section_width,
        tread_width=tread_w,
        # the free-rolling radius r_e ~ R0 - d/3 (Pacejka ch. 7) at the second load
        rolling_circumference=2 * math.pi * (outer - capacity / stiffness / 3),
        # two points of the linear load-deflection line K (Rhyne) at half and full capacity
        stat_wheel_load_at_first_defl=0.5 * capacity, first_deflection=0.5 * capacity / stiffness,
        stat_wheel_load_at_second_defl=capacity, second_deflection=capacity / stiffness,
        # standing stiffnesses in the MF-Swift template's ratios to the vertical one (300 / 100 to 200 kN/m)
        tire_long_stiffn=1.5 * stiffness, wheel_load_long_stiffn=nominal,
        tire_lat_stiffn=0.5 * stiffness, wheel_load_lat_stiffn=nominal,
        tire_tors_stiffn=torsion, wheel_load_tors_stiffn=nominal,
        slip_stiffn=kind.slip * nominal, cornering_stiffn=cornering,
        # trail: Pacejka's 31.3 mm at 4 kN for a ~140 mm contact, about 0.23 L
        pneumatic_trail=0.23 * contact, camber_stiffn=kind.camber * nominal * PER_DEG,
        fourth_deflection=nominal / stiffness, fifth_deflection=nominal / stiffness,
        tread_depth=kind.tread_depth, tread_base_height=kind.tread_base, stiffness_tread_rubber=shore,
        inflation_pressure=p,
        d1=0.05, d2=0.05, d4=0.05,          # modal damping of passenger tires 0.04 - 0.09 (validation.md 7)
        **_numerics_keys())
    texts = {"speed_symbol": size.speed_symbol} if size.speed_symbol else {}
    if size.load_index is not None:
        values["load_index"] = float(size.load_index)
    user = make_user_data(values, texts, source=f"estimate {size.text!r}")
    return _with_modes(user)


def _numerics_keys() -> dict:
    out = {}
    for suffix, numerics, step in (("", STANDARD_NUMERICS, 2e-4), ("_rt", RT_NUMERICS, 2.5e-4)):
        out.update({"number_belt_segments" + suffix: numerics["belt_segments"],
                    "number_belt_bend_shape_funct" + suffix: numerics["shape_functions"],
                    "number_blocks_per_belt_segm" + suffix: numerics["blocks_per_segment"],
                    "number_tread_strips" + suffix: numerics["tread_strips"], "maximum_time_step" + suffix: step})
    return out


def _with_modes(user: UserData) -> UserData:
    """Add f1 f2 f4 f5 f6 and the dynamic stiffening of the first guess: ring-on-foundation estimates
    (validation.md section 1) of the structure the static data imply."""
    guess = initial_parameters(user)
    figures = ring_figures(guess)
    v = guess.values
    kr = v["sidewall_radial_stiffness"] + v["inflation_pressure"] * v["sidewall_radial_stiffness_per_pressure"]
    cw = v["sidewall_tangential_stiffness"] + v["inflation_pressure"] * v["sidewall_tangential_stiffness_per_pressure"]
    values = dict(user.values, **{k: figures[k] for k in ("f1", "f2", "f4", "f5", "f6")},
                  rad_dynamic_stiffening=v["radial_dynamic_stiffness"] / kr,
                  tang_dynamic_stiffening=v["tangential_dynamic_stiffness"] / cw,
                  time_const_dynamic_stiffening=v["dynamic_stiffening_time_constant"])
    return make_user_data(values, user.texts, source=user.source)


# -- the property file ------------------------------------------------------------------------------
def estimate_file(size: TireSize | str, pressure: float | None = None) -> tuple[tir.PropertyFile, UserData,
                                                                                 parameters.StructureParameters]:
    """The .tir of a size: header, [MODEL], [FTIRE_DATA] and the first guess of the internal sections."""
    size = parse_size(size) if isinstance(size, str) else size
    user = estimate_user_data(size, pressure)
    params = initial_parameters(user)
    base = tir.PropertyFile("<estimate>")

    def section(name, entries):
        base.sections[name] = {k.lower(): tir.Entry(k, v, 0, name) for k, v in entries.items()}
        base.order.append(name)
    section("MDI_HEADER", {"FILE_TYPE": "tir", "FILE_VERSION": 3.0, "FILE_FORMAT": "ASCII"})
    construction = {"R": "radial", "D": "diagonal", "B": "belted bias"}[size.construction]
    section("MODEL", {"PROPERTY_FILE_FORMAT": "FTCAS", "TYPE": f"{size.kind} {construction}",
                      "TIRE_SIZE": size.text.strip()})
    base.sections["FTIRE_DATA"] = user_data_to_block(user)        # SI, as the [UNITS] written
    base.order.append("FTIRE_DATA")
    return parameters.to_property_file(params, base), user, params


def header_lines(size: TireSize, user: UserData) -> list[str]:
    p = user.values["inflation_pressure"]
    return ["$" + "-" * 95,
            f"$ {size.text.strip()}: estimated by 'ftcas estimate' from the size designation at {p / BAR:g} bar,",
            "$ not measured. [FTIRE_DATA] from public rules (ETRTO geometry and measuring rim, load-index and",
            "$ speed-symbol tables, Rhyne's vertical stiffness, MF-Swift template stiffness ratios, Pacejka's",
            "$ table A3.1 slip figures, ring-on-foundation modes); [FTCAS_*] their closed-form first guess",
            "$ (ftcas.tire.user_data.initial_parameters), to be refined by 'ftcas fit'.",
            "$" + "-" * 95]


def write_estimate(size: TireSize | str, path, pressure: float | None = None):
    """Write the estimated .tir; returns (size, user data, parameters)."""
    from pathlib import Path
    size = parse_size(size) if isinstance(size, str) else size
    pf, user, params = estimate_file(size, pressure)
    pf.path = str(path)
    tir.write(pf, path)
    text = Path(path).read_text()
    Path(path).write_text("\n".join(header_lines(size, user)) + "\n" + text)
    return size, user, params


__all__ = ["LOAD_INDEX", "SPEED_SYMBOLS", "SizeError", "TireSize", "estimate_file", "estimate_user_data",
           "load_capacity", "load_capacity_kg", "parse_size", "rhyne_stiffness", "tire_mass", "write_estimate"]
