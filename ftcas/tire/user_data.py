"""FTire-style user-level data (``[FTIRE_DATA]``) and a closed-form first guess of the internal parameters.

Engineers know what a test lab measures (two static deflections, tangential stiffnesses, slip and
cornering stiffness, a few modal frequencies), not belt bending stiffness per segment. This module
reads and writes that "easy-to-measure" block and turns it into a first guess of the internal
``[FTCAS_STRUCTURE]`` / ``[FTCAS_TREAD]`` / ``[FTCAS_NUMERICS]`` parameters by engineering rules;
the identification (``ftcas fit``) refines the guess with the virtual rigs.

Units. Every key is declared once in :data:`USER_KEYS` with the dimension of its file value, so
``[UNITS]`` applies as in the internal sections (a file in mm and kN gives deflections in mm and
stiffnesses in kN/mm). A few keys carry a unit of their own that ``[UNITS]`` does not change, as in
FTire data files; each is converted by a fixed factor and stated in its doc line:

    slip_stiffn                     [FORCE] per % slip           (x 100: per unit slip)
    cornering_stiffn, camber_stiffn [FORCE] per deg              (x 180/pi: per rad)
    tire_aspect_ratio, free_mass_percentage, rad/tang_dynamic_stiffening, D1 D2 D4
                                    percent                      (x 0.01: a fraction)
    f1 f2 f4 f5 f6                  Hz                           (kept in Hz)
    stiffness_tread_rubber          Shore A hardness             (kept)
    load_index, number_*            whole numbers; speed_symbol a quoted letter

:class:`UserData` holds SI values (fractions for percentages, N per unit slip, N/rad), the
``weight_<key>`` weights of the identification, the unknown keys (kept and written back) and the
file and line of every key. :func:`user_data_to_block` writes the block back so that reading it
again gives the same numbers, bit for bit.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..io import tir
from .parameters import F, L, M, P, T, Key, StructureParameters, UnknownKeyWarning, load

A = "angle"
SECTION = "FTIRE_DATA"
REFERENCE = Path(__file__).resolve().parents[2] / "models" / "passenger_205_55R16.tir"

PERCENT = 0.01
PER_DEG = 180.0 / math.pi          # a value per degree is this many times larger per radian
PER_PERCENT_SLIP = 100.0           # a force per % slip is 100 times larger per unit slip


@dataclass(frozen=True)
class UserKey(Key):
    """A user-level key: :class:`~ftcas.tire.parameters.Key` plus a fixed factor for units [UNITS] does not cover."""
    factor: float = 1.0         # SI value = [UNITS]-converted file value * factor
    unit: str = ""              # the file unit in words, for docs and tables
    whole: bool = False         # a whole number (load index, numerics)
    text: bool = False          # a quoted text (speed symbol)
    datum: bool = True          # a measured datum that may carry a weight_<key>


def _k(name, dimension, unit, doc, **kw) -> UserKey:
    return UserKey(name, dimension, unit=unit, doc=doc, **kw)


def _stiffness(name, dimension, unit, doc, **kw) -> UserKey:
    return _k(name, dimension, unit, doc, positive=True, **kw)


GEOMETRY_KEYS = [
    _k("tire_section_width", {L: 1}, "[LENGTH]", "nominal section width", positive=True),
    _k("tire_aspect_ratio", {}, "%", "section height over section width", factor=PERCENT, min=0.05, max=1.5),
    _k("rim_diameter", {L: 1}, "[LENGTH]", "nominal rim (bead seat) diameter, e.g. 16 in = 406.4 mm", positive=True),
    _k("rim_width", {L: 1}, "[LENGTH]", "rim width between the flanges", positive=True),
    _k("load_index", {}, "-", "load index of the service description (ETRTO / ISO 4000)", min=0, max=279,
       whole=True),
    _k("speed_symbol", {}, "text", "speed symbol of the service description, e.g. 'V'", text=True, datum=False),
    _k("tire_mass", {M: 1}, "[MASS]", "mass of the tire without rim", positive=True),
    _k("free_mass_percentage", {}, "%", "share of the tire mass not moving with the belt (beads, lower sidewalls)",
       factor=PERCENT, min=0.0, max=0.9),
    _k("belt_width", {L: 1}, "[LENGTH]", "width of the belt package", positive=True),
    _k("tread_width", {L: 1}, "[LENGTH]", "width of the tread in contact", positive=True),
    _k("rolling_circumference", {L: 1}, "[LENGTH]",
       "dynamic rolling circumference (free rolling at the load of the second deflection)", positive=True),
]

STATIC_KEYS = [
    _k("first_deflection", {L: 1}, "[LENGTH]", "static deflection on a flat plate at the first load", positive=True),
    _k("second_deflection", {L: 1}, "[LENGTH]", "static deflection at the second (larger) load", positive=True),
    _k("stat_wheel_load_at_first_defl", {F: 1}, "[FORCE]", "vertical load of the first deflection", positive=True),
    _k("stat_wheel_load_at_second_defl", {F: 1}, "[FORCE]", "vertical load of the second deflection", positive=True),
    _stiffness("tire_long_stiffn", {F: 1, L: -1}, "[FORCE]/[LENGTH]", "static longitudinal stiffness, standing"),
    _k("wheel_load_long_stiffn", {F: 1}, "[FORCE]", "vertical load of tire_long_stiffn", positive=True),
    _stiffness("tire_lat_stiffn", {F: 1, L: -1}, "[FORCE]/[LENGTH]", "static lateral stiffness, standing"),
    _k("wheel_load_lat_stiffn", {F: 1}, "[FORCE]", "vertical load of tire_lat_stiffn", positive=True),
    _stiffness("tire_tors_stiffn", {F: 1, L: 1, A: -1}, "[FORCE][LENGTH]/[ANGLE]",
               "static torsional (yaw) stiffness, standing"),
    _k("wheel_load_tors_stiffn", {F: 1}, "[FORCE]", "vertical load of tire_tors_stiffn", positive=True),
]

STEADY_STATE_KEYS = [
    _stiffness("slip_stiffn", {F: 1}, "[FORCE]/%", "longitudinal slip stiffness dFx/dkappa at kappa = 0, per % slip",
               factor=PER_PERCENT_SLIP),
    _stiffness("cornering_stiffn", {F: 1}, "[FORCE]/deg", "cornering stiffness -dFy/dalpha at alpha = 0, per degree",
               factor=PER_DEG),
    _k("pneumatic_trail", {L: 1}, "[LENGTH]", "pneumatic trail at alpha = 0 (Mz over -Fy)", positive=True),
    _k("camber_stiffn", {F: 1}, "[FORCE]/deg", "camber stiffness dFy/dgamma at gamma = 0, per degree",
       factor=PER_DEG, min=0.0),
    _k("fourth_deflection", {L: 1}, "[LENGTH]", "deflection at which slip_stiffn was measured", positive=True),
    _k("fifth_deflection", {L: 1}, "[LENGTH]",
       "deflection at which cornering_stiffn, pneumatic_trail and camber_stiffn were measured", positive=True),
]

BELT_KEYS = [
    _stiffness("belt_in_plane_bend_stiffn", {F: 1, L: 2}, "[FORCE][LENGTH]^2",
               "belt bending stiffness in the wheel plane"),
    _stiffness("belt_out_of_plane_bend_stiffn", {F: 1, L: 2}, "[FORCE][LENGTH]^2",
               "belt bending stiffness about the radial axis"),
    _stiffness("belt_lat_bend_stiffn", {F: 1, L: 1}, "[FORCE][LENGTH]",
               "belt cross-section bending stiffness across the width, per circumferential length"),
]

MODAL_KEYS = [
    _k("f1", {}, "Hz", "mounted, unloaded, rim fixed: first in-plane rotation mode", positive=True),
    _k("f2", {}, "Hz", "first in-plane translation mode", positive=True),
    _k("f4", {}, "Hz", "first out-of-plane rotation mode", positive=True),
    _k("f5", {}, "Hz", "first in-plane bending mode (n = 2)", positive=True),
    _k("f6", {}, "Hz", "first out-of-plane bending mode (n = 2)", positive=True),
    _k("d1", {}, "%", "damping ratio of f1, percent of critical", factor=PERCENT, min=0.0, max=1.0),
    _k("d2", {}, "%", "damping ratio of f2, percent of critical", factor=PERCENT, min=0.0, max=1.0),
    _k("d4", {}, "%", "damping ratio of f4, percent of critical", factor=PERCENT, min=0.0, max=1.0),
    _k("rad_dynamic_stiffening", {}, "%", "radial stiffness increase at high frequency over the static one",
       factor=PERCENT, min=0.0, max=5.0),
    _k("tang_dynamic_stiffening", {}, "%", "tangential stiffness increase at high frequency", factor=PERCENT,
       min=0.0, max=5.0),
    _k("time_const_dynamic_stiffening", {T: 1}, "[TIME]", "time constant of the dynamic stiffening", positive=True),
]

TREAD_KEYS = [
    _k("tread_depth", {L: 1}, "[LENGTH]", "groove depth of the new tread", min=0.0),
    _k("tread_base_height", {L: 1}, "[LENGTH]", "rubber between the belt and the groove bottom", positive=True),
    _k("stiffness_tread_rubber", {}, "Shore A", "tread rubber hardness", min=20.0, max=95.0),
]

FRICTION_KEYS = [
    *[_k(f"mu_{kind}_at_{lvl}_p", {}, "-", f"friction coefficient, {kind}, at {lvl} ground pressure", min=0.0,
         max=5.0) for kind in ("adhesion", "max", "sliding", "blocking") for lvl in ("low", "med", "high")],
    *[_k(f"{lvl}_ground_pressure", {P: 1}, "[PRESSURE]", f"{lvl} ground pressure of the friction set", positive=True)
      for lvl in ("low", "med", "high")],
    _k("max_friction_velocity", {L: 1, T: -1}, "[LENGTH]/[TIME]", "sliding speed of the friction maximum",
       positive=True),
    _k("sliding_velocity", {L: 1, T: -1}, "[LENGTH]/[TIME]", "sliding speed of mu_sliding", positive=True),
    _k("blocking_velocity", {L: 1, T: -1}, "[LENGTH]/[TIME]", "sliding speed of mu_blocking", positive=True),
]

OPERATING_KEYS = [
    _k("inflation_pressure", {P: 1}, "[PRESSURE]", "inflation pressure (gauge) of the data", positive=True),
]


def _numerics(suffix: str, what: str) -> list[UserKey]:
    return [
        _k("number_belt_segments" + suffix, {}, "-", f"belt segments ({what})", min=60, max=360, whole=True,
           datum=False),
        _k("number_belt_bend_shape_funct" + suffix, {}, "-", f"lateral bending shapes per segment ({what})", min=0,
           max=7, whole=True, datum=False),
        _k("number_blocks_per_belt_segm" + suffix, {}, "-", f"tread blocks per segment ({what})", min=10, max=100,
           whole=True, datum=False),
        _k("number_tread_strips" + suffix, {}, "-", f"strips of blocks across the tread ({what})", min=1, max=20,
           whole=True, datum=False),
        _k("maximum_time_step" + suffix, {T: 1}, "[TIME]", f"largest integration step ({what})", positive=True,
           max=0.01, datum=False),
    ]


NUMERICS_KEYS = _numerics("", "standard set") + _numerics("_rt", "real-time set")

USER_KEYS = (GEOMETRY_KEYS + STATIC_KEYS + STEADY_STATE_KEYS + BELT_KEYS + MODAL_KEYS + TREAD_KEYS + FRICTION_KEYS
             + OPERATING_KEYS + NUMERICS_KEYS)
KEYS = {k.name: k for k in USER_KEYS}
WEIGHT_PREFIX = "weight_"
WEIGHTED = [k.name for k in USER_KEYS if k.datum and not k.text]

# pairs (smaller, larger) that must rise: the second deflection is the one at the larger load
RISING = [("first_deflection", "second_deflection"),
          ("stat_wheel_load_at_first_defl", "stat_wheel_load_at_second_defl")]


@dataclass(frozen=True)
class UserData:
    """User-level data of one tire: SI values, texts, weights, unknown keys, and where each came from."""
    values: dict = field(default_factory=dict)       # SI numbers (fractions for %, per rad, per unit slip)
    texts: dict = field(default_factory=dict)        # speed_symbol
    weights: dict = field(default_factory=dict)      # datum key -> weight of the identification
    unknown: dict = field(default_factory=dict)      # lower-case key -> tir.Entry, kept and written back
    lines: dict = field(default_factory=dict)        # key -> line in the source file
    source: str = "<user data>"

    @property
    def given(self) -> set:
        """Names of the keys the data holds (numbers and texts)."""
        return set(self.values) | set(self.texts)

    def __contains__(self, key: str) -> bool:
        return key in self.values or key in self.texts

    def get(self, key: str, default=None):
        return self.values.get(key, self.texts.get(key, default))

    def weight(self, key: str) -> float:
        """Weight of a datum in the identification: 1 unless a weight_<key> says otherwise."""
        return self.weights.get(key, 1.0)

    def where(self, key: str) -> str:
        line = self.lines.get(key)
        return f"{self.source}:{line}: [{SECTION}] {key}" if line else f"{self.source}: [{SECTION}] {key}"


# -- reading ----------------------------------------------------------------------------------------
def _si(raw: float, key: UserKey, scales: dict) -> float:
    """File value to SI: [UNITS] first, then the key's own factor (the writer inverts exactly this)."""
    return tir.convert(raw, key.dimension, scales) * key.factor


def _check(key: UserKey, value: float, where: str) -> None:
    if key.positive and value <= 0:
        raise tir.PropertyFileError(f"{where} = {value:g}: must be > 0 ({key.doc})")
    if key.min is not None and value < key.min:
        raise tir.PropertyFileError(f"{where} = {value:g}: must be >= {key.min:g} (SI value; {key.doc})")
    if key.max is not None and value > key.max:
        raise tir.PropertyFileError(f"{where} = {value:g}: must be <= {key.max:g} (SI value; {key.doc})")
    if key.whole and value != int(value):
        raise tir.PropertyFileError(f"{where} = {value:g}: must be a whole number")


def _check_text(name: str, text: str, where: str) -> str:
    text = text.strip().upper()
    if name == "speed_symbol":
        from .estimate import SPEED_SYMBOLS        # the public table lives with the other size rules
        if text not in SPEED_SYMBOLS:
            raise tir.PropertyFileError(f"{where}: unknown speed symbol {text!r}; use one of "
                                        f"{', '.join(SPEED_SYMBOLS)}")
    return text


def _read_text(pf: tir.PropertyFile, key: UserKey) -> str:
    entry = pf.section(SECTION)[key.name]
    if not isinstance(entry.value, str):
        raise tir.PropertyFileError(f"{pf.where(SECTION, key.name)}: expected a quoted text (e.g. 'V'), "
                                    f"got {entry.value!r}")
    return _check_text(key.name, entry.value, pf.where(SECTION, key.name))


def _read_weight(pf: tir.PropertyFile, name: str) -> float:
    datum = name[len(WEIGHT_PREFIX):]
    value = pf.number(SECTION, name)
    if value < 0:
        raise tir.PropertyFileError(f"{pf.where(SECTION, name)} = {value:g}: a weight must be >= 0")
    if datum not in WEIGHTED:
        raise tir.PropertyFileError(f"{pf.where(SECTION, name)}: weight of {datum!r}, which is no datum of "
                                    f"[{SECTION}]")
    return value


def read_user_data(pf: tir.PropertyFile) -> UserData:
    """The [FTIRE_DATA] block of a property file; bad values raise PropertyFileError naming file, line, key."""
    if SECTION not in pf.sections:
        raise tir.PropertyFileError(f"{pf.path}: no [{SECTION}] section (user-level data)")
    scales = tir.unit_scales(pf)
    values, texts, weights, unknown, lines = {}, {}, {}, {}, {}
    for name, entry in pf.section(SECTION).items():
        lines[name] = entry.line
        key = KEYS.get(name)
        if key is not None and key.text:
            texts[name] = _read_text(pf, key)
        elif key is not None:
            values[name] = _si(pf.number(SECTION, name), key, scales)
            _check(key, values[name], pf.where(SECTION, name))
        elif name.startswith(WEIGHT_PREFIX):
            weights[name[len(WEIGHT_PREFIX):]] = _read_weight(pf, name)
        else:
            unknown[name] = entry
            warnings.warn(f"{pf.path}:{entry.line}: [{SECTION}] {entry.key}: unknown key, kept but not used",
                          UnknownKeyWarning, stacklevel=2)
    for small, large in RISING:
        if small in values and large in values and not values[small] < values[large]:
            raise tir.PropertyFileError(f"{pf.where(SECTION, large)}: must be larger than {small} "
                                        f"(the second point is the one at the larger load)")
    return UserData(values, texts, weights, unknown, lines, pf.path)


def read(path: str | Path) -> UserData:
    return read_user_data(tir.read(path))


# -- writing ----------------------------------------------------------------------------------------
def _file_value(si: float, key: UserKey, scales: dict) -> float:
    """The file value that reads back as ``si`` exactly where one exists (a few ulps around si / factor)."""
    guess = si / (tir.convert(1.0, key.dimension, scales) * key.factor)
    for direction in (math.inf, -math.inf):
        candidate = guess
        for _ in range(8):
            if _si(candidate, key, scales) == si:
                return candidate
            candidate = math.nextafter(candidate, direction)
    return guess


SI = {dim: 1.0 for dim in ("length", "force", "mass", "time", "angle", "pressure")}


def user_data_to_block(user: UserData, scales: dict | None = None) -> dict[str, tir.Entry]:
    """[FTIRE_DATA] entries in the units of ``scales`` (SI when None), in table order, then weights and
    unknown keys. Reading the block back gives the same SI values, bit for bit, in SI units and in the
    units the data were read in; in other units where a value has no exact image (psi, lbf) within
    an ulp, and exact from the second round trip on."""
    scales = scales or SI
    block = {}
    for key in USER_KEYS:
        line = user.lines.get(key.name, 0)
        if key.name in user.texts:
            block[key.name] = tir.Entry(key.name, user.texts[key.name], line, SECTION)
        elif key.name in user.values:
            block[key.name] = tir.Entry(key.name, _file_value(user.values[key.name], key, scales), line, SECTION)
    for datum, weight in user.weights.items():
        name = WEIGHT_PREFIX + datum
        block[name] = tir.Entry(name, float(weight), user.lines.get(name, 0), SECTION)
    block.update(user.unknown)
    return block


def add_user_data(pf: tir.PropertyFile, user: UserData) -> tir.PropertyFile:
    """Put ``user`` into ``pf`` as its [FTIRE_DATA] block, in the file's [UNITS]."""
    pf.sections[SECTION] = user_data_to_block(user, tir.unit_scales(pf))
    if SECTION not in pf.order:
        pf.order.append(SECTION)
    return pf


def make_user_data(values: dict, texts: dict | None = None, weights: dict | None = None,
                   source: str = "<user data>") -> UserData:
    """User data from SI numbers (e.g. an estimate), checked against the key table like a file."""
    for name, value in values.items():
        if name not in KEYS or KEYS[name].text:
            raise tir.PropertyFileError(f"{source}: [{SECTION}] {name}: not a numeric user-level key")
        _check(KEYS[name], float(value), f"{source}: [{SECTION}] {name}")
    texts = {name: _check_text(name, text, f"{source}: [{SECTION}] {name}") for name, text in (texts or {}).items()}
    # each value as it reads back from an SI file, so that writing and reading it is exact
    values = {k: _si(_file_value(float(v), KEYS[k], SI), KEYS[k], SI) for k, v in values.items()}
    return UserData(values, texts, dict(weights or {}), {}, {}, source)


# -- the model in closed form: ring on an elastic foundation -----------------------------------------
# The static rigs of ftcas.rigs.loading on the belt ring, written as sums over the ring's in-plane
# and out-of-plane modes n (validation.md section 1: inextensible ring, follower pressure,
# foundation c_v, c_w) loaded over the contact length 2a (a sinc factor per mode), with the tread
# springs in series. Calibrated once against the virtual rig on models/passenger_205_55R16.tir with
# its standard numerics (80 segments, 7 shapes, 40 blocks, 8 strips, 2.5 bar): deflections at 2 / 4 / 6 kN
# 7.67 / 14.01 / 19.56 mm (closed form 7.62 / 14.06 / 19.88), kx 407, ky 162 kN/m, k_psi 5.66 kNm/rad at
# 4 kN; over 1.5 - 3.5 bar and 0.6 - 3 MN/m^2 of sidewall radial stiffness the vertical form's ratio to
# shapes-free rig runs stays within +-2 %, the longitudinal one within +-4 % over c_w = 0.25 - 1.1 MN/m^2.
MODES = np.arange(1, 400)
RING_DISCRETE = 0.86       # rig / continuous ring, vertical: discrete segments and blocks (fitted)
CROSS_SECTION = 3.85       # belt cross-section bending under the patch: k = 3.85 * 120 D / B^3 (fitted)
LONGITUDINAL = 0.837       # rig / closed form, longitudinal stiffness
LATERAL = 1.02             # rig / closed form, lateral stiffness (+-8 % with out-of-plane bending)
TORSIONAL = 0.49           # rig / rigid-belt patch twist: the belt and sidewalls twist too


@dataclass
class _Ring:
    """The quantities of the closed forms, SI, at one inflation pressure."""
    radius: float            # belt radius R
    outer: float             # unloaded outer radius R0
    width: float             # belt width B
    tread_width: float
    tension: float           # sigma0 = p b R
    ei_in: float
    ei_out: float
    gj: float
    kr: float                # sidewall radial stiffness per length at the pressure
    cw: float                # tangential
    ky: float                # lateral
    ktheta: float            # sidewall torsion
    lateral_bending: float   # D, cross-section
    tread_normal: float      # per area
    tread_shear: float       # per area
    mass: float              # rhoA
    inertia: float           # rotary inertia per length
    friction_radial: float = 0.0      # friction elements: stuck in small vibrations, springs beside kr, cw
    friction_tangential: float = 0.0
    maxwell_radial: float = 0.0       # Maxwell arms: stiffen with (omega tau)^2 / (1 + (omega tau)^2)
    maxwell_tangential: float = 0.0
    tau: float = 1e-3

    @classmethod
    def of(cls, v: dict, p: float) -> "_Ring":
        def at(key):
            return v[key] + p * v[key + "_per_pressure"]
        return cls(v["belt_radius"], v["belt_radius"] + v["tread_height"], v["belt_width"], v["tread_width"],
                   p * v["pressurized_width"] * v["belt_radius"], v["belt_in_plane_bending_stiffness"],
                   v["belt_out_of_plane_bending_stiffness"], v["belt_torsion_stiffness"],
                   at("sidewall_radial_stiffness"), at("sidewall_tangential_stiffness"),
                   at("sidewall_lateral_stiffness"), at("sidewall_torsion_stiffness"),
                   v["belt_lateral_bending_stiffness"], v["tread_normal_stiffness"], v["tread_tangential_stiffness"],
                   v["belt_mass_per_length"], v["belt_rotary_inertia_per_length"], v["radial_friction_stiffness"],
                   v["tangential_friction_stiffness"], v["radial_dynamic_stiffness"], v["tangential_dynamic_stiffness"],
                   v["dynamic_stiffening_time_constant"])

    def effective_radial(self, kr: float | None = None) -> float:
        """Sidewall radial stiffness seen by the belt centre: the edge springs in series with cross-section bending."""
        kr = self.kr if kr is None else kr
        bending = CROSS_SECTION * 120.0 * self.lateral_bending / self.width ** 3
        return kr / (1.0 + kr / bending) if bending > 0 else 0.0

    def in_plane(self, kr: float) -> np.ndarray:
        """Static stiffness per length of in-plane mode n, per radial amplitude (validation.md section 1)."""
        n2 = MODES ** 2
        return (n2 - 1) ** 2 * self.ei_in / self.radius ** 4 + (n2 - 1) * self.tension / self.radius ** 2 \
            + kr + self.cw / n2

    def out_of_plane(self) -> np.ndarray:
        n2 = MODES ** 2
        bend = self.ei_out * n2 * (n2 - 1) ** 2 / (self.radius ** 4 * (n2 + self.ei_out / self.gj)) \
            if self.gj > 0 else self.ei_out * (n2 - 1) ** 2 / self.radius ** 4
        k = bend + self.tension * (n2 - 1) / self.radius ** 2 + self.ky
        k[0] = self.ky + (self.ktheta + self.kr * self.width ** 2 / 4) / self.radius ** 2   # n = 1: tilt
        return k

    def patch(self, half_length: float) -> np.ndarray:
        """Share of each mode in a load spread uniformly over the contact length 2a."""
        return np.sinc(MODES * half_length / self.radius / np.pi)

    def deflection(self, load: float) -> tuple[float, float]:
        """(deflection, half contact length) on a flat plate; contact length 2 sqrt(R0 d) as in the rig tests."""
        modes = self.in_plane(self.effective_radial())
        d = load / 3e5
        for _ in range(60):
            a = math.sqrt(self.outer * d)
            ring = float(np.sum(self.patch(a) / modes)) / (math.pi * self.radius) / RING_DISCRETE
            new = load * (ring + 1.0 / (self.tread_normal * self.tread_width * 2 * a))
            if abs(new - d) < 1e-9 * d:
                break
            d = 0.5 * (d + new)
        return d, math.sqrt(self.outer * d)

    def tread_patch(self, half_length: float) -> float:
        return self.tread_shear * self.tread_width * 2 * half_length

    def longitudinal(self, load: float) -> float:
        a = self.deflection(load)[1]
        modes = self.in_plane(self.effective_radial())
        ring = 1 / (2 * math.pi * self.radius * self.cw) + \
            float(np.sum(self.patch(a) / (MODES ** 2 * modes))) / (math.pi * self.radius)
        return LONGITUDINAL / (ring + 1 / self.tread_patch(a))

    def lateral(self, load: float) -> float:
        a = self.deflection(load)[1]
        ring = 1 / (2 * math.pi * self.radius * self.ky) + \
            float(np.sum(self.patch(a) / self.out_of_plane())) / (math.pi * self.radius)
        return LATERAL / (ring + 1 / self.tread_patch(a))

    def torsional(self, load: float) -> float:
        """Patch twist on the tread springs: c_t int (x^2 + y^2) dA over L x Bt."""
        length = 2 * self.deflection(load)[1]
        return TORSIONAL * self.tread_patch(0.5 * length) * (length ** 2 + self.tread_width ** 2) / 12

    # modal frequencies (rim fixed, unloaded, not rotating), Hz. f1 f2 f4 f5 f6 of the reference's
    # linearised model (ftcas modes): 81.3 / 77.1 / 55.1 / 86.3 / 85.5 Hz; these forms: 81.3 / 78.3 /
    # 55.2 / 89.0 / 82.6 Hz.
    def dynamic(self, omega: float) -> tuple[float, float]:
        """(radial at the belt centre, tangential) stiffness per length in a small vibration at omega."""
        g = (omega * self.tau) ** 2 / (1 + (omega * self.tau) ** 2)
        radial = self.effective_radial(self.kr + self.friction_radial + g * self.maxwell_radial)
        return radial, self.cw + self.friction_tangential + g * self.maxwell_tangential

    def _frequency(self, omega_squared) -> float:
        """Fixed point omega^2 = fn(stiffnesses at omega): the Maxwell arms depend on the frequency."""
        omega = 500.0
        for _ in range(30):
            omega = math.sqrt(max(omega_squared(*self.dynamic(omega)), 0.0))
        return omega / (2 * math.pi)

    def f1(self) -> float:
        """n = 0: the belt rotating against the rim, omega^2 = c_w / rhoA."""
        return self._frequency(lambda kr, cw: cw / self.mass)

    def f2(self) -> float:
        """n = 1: the rigid belt translating, omega^2 = (c_v + c_w) / (2 rhoA)."""
        return self._frequency(lambda kr, cw: (kr + cw) / (2 * self.mass))

    def f5(self) -> float:
        """n = 2 in plane: omega^2 rhoA (n^2+1) = n^2 (n^2-1)^2 EI/R^4 + n^2 (n^2-1) sigma0/R^2 + n^2 c_v + c_w."""
        r = self.radius
        return self._frequency(lambda kr, cw: (36 * self.ei_in / r ** 4 + 12 * self.tension / r ** 2 + 4 * kr + cw)
                               / (5 * self.mass))

    def f4(self) -> float:
        """Out-of-plane rotation (tilt about a diameter): lateral and torsional springs over the belt's inertia."""
        r2 = self.radius ** 2
        k = self.ky * r2 + self.ktheta + self.kr * self.width ** 2 / 4
        return math.sqrt(k / (self.mass * r2 + self.inertia)) / (2 * math.pi)

    def f6(self) -> float:
        """n = 2 out of plane: bending EI, twist GJ and the cross-section's rotation beta held by the
        sidewalls (torsion and the radial edge springs), beta condensed out; kappa_theta = 0 gives the
        free ring of validation.md section 1."""
        n2, r = 4, self.radius
        ktheta = (self.ktheta + self.kr * self.width ** 2 / 4) * r ** 2
        x = n2 * (self.ei_out + self.gj) / (self.ei_out + self.gj * n2 + ktheta)       # beta R over v
        energy = self.ei_out * (n2 - x) ** 2 + self.gj * n2 * (x - 1) ** 2 + ktheta * x ** 2
        k = energy / r ** 4 + self.tension * (n2 - 1) / r ** 2 + self.ky
        return math.sqrt(k / self.mass) / (2 * math.pi)


# -- the first guess ------------------------------------------------------------------------------
@lru_cache(maxsize=1)
def reference() -> StructureParameters:
    """The default passenger tire: every value the user data does not fix is scaled from it."""
    return load(REFERENCE)[0]


REF_SECTION_WIDTH = 0.205           # the reference is a 205/55 R16 on 6.5J x 16
REF_SECTION_HEIGHT = 0.11275
REF_RIM_DIAMETER = 0.4064
REF_TREAD_DEPTH, REF_TREAD_BASE = 0.008, 0.003    # the reference's 11 mm tread height
# the reference's modal damping ratios of f1, f2, f4 (ftcas modes, linearised: dashpots, Maxwell arms, friction)
REF_DAMPING = {"d1": 0.0591, "d2": 0.0711, "d4": 0.0313}
FLANGE_HEIGHT = 0.0175              # ETRTO J flange tip over the bead seat
STANDARD_NUMERICS = dict(belt_segments=80, shape_functions=7, blocks_per_segment=40, tread_strips=8)
RT_NUMERICS = dict(belt_segments=60, shape_functions=3, blocks_per_segment=15, tread_strips=5)


def shore_a_modulus(shore: float) -> float:
    """Young's modulus (Pa) of rubber from Shore A hardness: Gent (1958), as in ASTM D2240 reviews."""
    return 1e6 * 0.0981 * (56 + 7.62336 * shore) / (0.137505 * (254 - 2.54 * shore))


REF_SHORE = 65.0    # Gent at 65 Shore A over the 11 mm tread: 4.02e8 N/m^3, the reference's 4.0e8


def _solve(fn, target: float, lo: float, hi: float, rising: bool = True) -> float:
    """x in [lo, hi] with fn(x) = target, fn monotone (bisection in log x; clamped at the ends)."""
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        if (fn(mid) < target) == rising:
            lo = mid
        else:
            hi = mid
        if hi / lo < 1 + 1e-7:
            break
    return math.sqrt(lo * hi)


def _set_split(v: dict, name: str, total: float, share: float, p: float) -> None:
    """A sidewall stiffness at pressure p split into a structural part and a part per pressure."""
    v[name] = share * total
    v[name + "_per_pressure"] = (1 - share) * total / p


class _Guess:
    """The first guess under construction: internal values v (SI) from user data u."""

    def __init__(self, user: UserData):
        self.u = user.values
        self.ref = reference().values
        self.v = dict(self.ref)
        self.p = self.u.get("inflation_pressure", self.ref["inflation_pressure"])

    def has(self, *keys) -> bool:
        return all(k in self.u for k in keys)

    # geometry ---------------------------------------------------------------------------------
    def geometry(self) -> None:
        u, v, ref = self.u, self.v, self.ref
        width = u.get("tire_section_width", REF_SECTION_WIDTH)
        height = width * u.get("tire_aspect_ratio", REF_SECTION_HEIGHT / REF_SECTION_WIDTH)
        # belt line to the block tip: groove depth plus base (the reference's 8 + 3 mm where not given)
        v["tread_height"] = u.get("tread_depth", REF_TREAD_DEPTH) + u.get("tread_base_height", REF_TREAD_BASE)
        outer = self.outer_radius(height)
        self.rim_diameter = u.get("rim_diameter", 2 * (outer - height))
        self.section_height = outer - self.rim_diameter / 2          # consistent with the radius used
        v["belt_radius"] = outer - v["tread_height"]                  # belt line under the tread
        # belt, tread and pressurised widths: the reference's shares of the section width where not given
        share = width / REF_SECTION_WIDTH
        v["belt_width"] = u.get("belt_width", ref["belt_width"] * share)
        v["tread_width"] = min(u.get("tread_width", ref["tread_width"] * share), v["belt_width"])
        v["pressurized_width"] = ref["pressurized_width"] * share
        # flange tip over the bead seat: ETRTO J flange, lower on low sections (15.5 % of the height)
        v["rim_radius"] = self.rim_diameter / 2 + min(FLANGE_HEIGHT, 0.155 * self.section_height)
        v["rim_width"] = min(u.get("rim_width", ref["rim_width"] * share), v["belt_width"])
        # liner gap to the rim grows with the section height
        v["belt_inner_offset"] = ref["belt_inner_offset"] * self.section_height / REF_SECTION_HEIGHT
        self.width_ratio = v["belt_width"] / ref["belt_width"]

    def outer_radius(self, height: float) -> float:
        """Unloaded outer radius: rim plus section height where the rim is known, else the rolling
        circumference plus a third of the deflection (r_e ~ R0 - d/3 for radial tires, Pacejka ch. 7),
        else the reference's."""
        u = self.u
        if "rim_diameter" in u:
            return u["rim_diameter"] / 2 + height
        if "rolling_circumference" in u:
            radius = u["rolling_circumference"] / (2 * math.pi)
            return radius + u.get("second_deflection", 0.03 * radius) / 3
        return self.ref["belt_radius"] + self.ref["tread_height"]

    # mass ---------------------------------------------------------------------------------------
    def mass(self) -> None:
        v, ref = self.v, self.ref
        length = 2 * math.pi * v["belt_radius"]
        if "tire_mass" in self.u:
            # the belt ring carries what does not move with the rim
            belt = self.u["tire_mass"] * (1 - self.u.get("free_mass_percentage", 0.22))
            v["belt_mass_per_length"] = belt / length
        else:      # same construction: belt mass per length with the belt width
            v["belt_mass_per_length"] = ref["belt_mass_per_length"] * self.width_ratio
        # cross-section inertia of a uniform strip, rhoA b^2 / 12 (as in the reference)
        v["belt_rotary_inertia_per_length"] = v["belt_mass_per_length"] * v["belt_width"] ** 2 / 12
        # rim: mass with its diameter squared and width, inertia with mass times radius squared
        rim = (self.rim_diameter / REF_RIM_DIAMETER) ** 2 * v["rim_width"] / ref["rim_width"]
        v["rim_mass"] = ref["rim_mass"] * rim
        v["rim_spin_inertia"] = ref["rim_spin_inertia"] * rim * (self.rim_diameter / REF_RIM_DIAMETER) ** 2

    # belt ---------------------------------------------------------------------------------------
    def belt(self) -> None:
        u, v, ref, b = self.u, self.v, self.ref, self.width_ratio
        v["belt_extension_stiffness"] = ref["belt_extension_stiffness"] * b     # cord layers across the width
        v["belt_in_plane_bending_stiffness"] = u.get("belt_in_plane_bend_stiffn",
                                                     ref["belt_in_plane_bending_stiffness"] * b)
        # bending about the radial axis and twist of a strip grow with its width cubed
        v["belt_out_of_plane_bending_stiffness"] = u.get("belt_out_of_plane_bend_stiffn",
                                                         ref["belt_out_of_plane_bending_stiffness"] * b ** 3)
        v["belt_torsion_stiffness"] = ref["belt_torsion_stiffness"] * b ** 3

    # tread --------------------------------------------------------------------------------------
    def tread(self) -> None:
        u, v, ref = self.u, self.v, self.ref
        shore = u.get("stiffness_tread_rubber", REF_SHORE)
        # compression of a block per area: E (Gent, from Shore A) over the rubber height
        v["tread_normal_stiffness"] = shore_a_modulus(shore) / v["tread_height"]
        ratio = v["tread_normal_stiffness"] / ref["tread_normal_stiffness"]
        # shear, damping (tip relaxation times) and progressivity keep the reference's ratios to it
        for key in ("tread_tangential_stiffness", "tread_normal_damping", "tread_tangential_damping"):
            v[key] = ref[key] * ratio
        v["tread_normal_progressivity"] = ref["tread_normal_progressivity"] * ratio * \
            (ref["tread_height"] / v["tread_height"]) ** 2
        for key in [k.name for k in FRICTION_KEYS]:
            v[key] = u.get(key, ref[key])           # the friction set is the same law: copied

    # sidewalls ----------------------------------------------------------------------------------
    def ring(self) -> _Ring:
        return _Ring.of(self.v, self.p)

    def scale_lateral_bending(self, kr: float) -> None:
        """Cross-section bending keeps the reference's share of the vertical compliance (kr D / B^3 alike)."""
        if "belt_lat_bend_stiffn" in self.u:
            self.v["belt_lateral_bending_stiffness"] = self.u["belt_lat_bend_stiffn"]
            return
        kr_ref = self.ref_total("sidewall_radial_stiffness")
        self.v["belt_lateral_bending_stiffness"] = self.ref["belt_lateral_bending_stiffness"] * kr / kr_ref * \
            (self.v["belt_width"] / self.ref["belt_width"]) ** 3

    def with_total(self, name: str, total: float) -> _Ring:
        """Set a sidewall stiffness at the data's pressure, split by the reference's share not from pressure."""
        _set_split(self.v, name, total, self.ref[name] / self.ref_total(name), self.p)
        if name == "sidewall_radial_stiffness":
            self.scale_lateral_bending(total)
        return self.ring()

    def radial(self) -> None:
        """Sidewall radial stiffness from the two static deflections: the closed form's deflections
        sum to the measured ones; split into pressure and structure by the reference's shares (one
        static test at one pressure cannot separate them)."""
        points = [(self.u[f"stat_wheel_load_at_{which}_defl"], self.u[f"{which}_deflection"])
                  for which in ("first", "second")
                  if self.has(f"stat_wheel_load_at_{which}_defl", f"{which}_deflection")]
        if not points:      # no static data: the reference's stiffness, wider belts stiffer
            self.with_total("sidewall_radial_stiffness", self.ref_total("sidewall_radial_stiffness") * self.width_ratio)
            return
        target = sum(d for _, d in points)

        def deflections(total):
            ring = self.with_total("sidewall_radial_stiffness", total)
            return sum(ring.deflection(load)[0] for load, _ in points)
        total = _solve(deflections, target, 1e3, 1e9, rising=False)
        self.with_total("sidewall_radial_stiffness", total)

    def tangential(self) -> None:
        """Tangential sidewall stiffness from tire_long_stiffn (closed form), else from f1 (n = 0 mode)."""
        u = self.u
        name = "sidewall_tangential_stiffness"
        if "tire_long_stiffn" in u:
            load = u.get("wheel_load_long_stiffn", self.default_load())
            total = _solve(lambda c: self.with_total(name, c).longitudinal(load), u["tire_long_stiffn"], 1e3, 1e9)
        elif "f1" in u:
            total = _solve(lambda c: self.with_hysteresis(name, c).f1(), u["f1"], 1e3, 1e9)
        else:       # scaled with the radial stiffness found
            total = self.ref_total(name) * self.radial_ratio()
        self.with_total(name, total)

    def with_hysteresis(self, name: str, total: float) -> _Ring:
        self.with_total(name, total)
        self.hysteresis()
        return self.ring()

    def lateral(self) -> None:
        """Lateral sidewall stiffness from tire_lat_stiffn (closed form), else scaled with the radial one."""
        u = self.u
        if "tire_lat_stiffn" in u:
            load = u.get("wheel_load_lat_stiffn", self.default_load())
            total = _solve(lambda c: self.with_total("sidewall_lateral_stiffness", c).lateral(load),
                           u["tire_lat_stiffn"], 1e2, 1e9)
        else:
            total = self.ref_total("sidewall_lateral_stiffness") * self.radial_ratio()
        self.with_total("sidewall_lateral_stiffness", total)
        # torsion of the cross-section: with the radial springs and the width squared
        torsion = self.ref_total("sidewall_torsion_stiffness") * self.radial_ratio() * self.width_ratio ** 2
        self.with_total("sidewall_torsion_stiffness", torsion)

    def ref_total(self, name: str) -> float:
        return self.ref[name] + self.ref["inflation_pressure"] * self.ref[name + "_per_pressure"]

    def radial_ratio(self) -> float:
        v = self.v
        return (v["sidewall_radial_stiffness"] + self.p * v["sidewall_radial_stiffness_per_pressure"]) / \
            self.ref_total("sidewall_radial_stiffness")

    def default_load(self) -> float:
        """Load of a stiffness datum without its own: the second static load, else the reference's 4 kN."""
        return self.u.get("stat_wheel_load_at_second_defl", 4000.0)

    def bending_from_modes(self) -> None:
        """Belt bending stiffnesses from f5 / f6 where the belt_* keys are missing (the n = 2 ring modes)."""
        u, v = self.u, self.v
        for key, user_key, mode in (("belt_in_plane_bending_stiffness", "belt_in_plane_bend_stiffn", "f5"),
                                    ("belt_out_of_plane_bending_stiffness", "belt_out_of_plane_bend_stiffn", "f6")):
            if mode not in u or user_key in u:
                continue

            def frequency(ei):
                v[key] = ei
                return getattr(self.ring(), mode)()
            ref = self.ref[key]
            v[key] = _solve(frequency, u[mode], 1e-3 * ref, 1e3 * ref)     # clamped where no EI reaches f

    # damping and dynamic stiffening ---------------------------------------------------------------
    def dashpots(self) -> None:
        """Dashpots scaled from the reference by zeta omega rhoA of their mode (dashpot = 2 zeta omega m)."""
        u, v, ref = self.u, self.v, self.ref
        ring, ring_ref = self.ring(), _Ring.of(ref, ref["inflation_pressure"])

        def scale(zeta_key, mode):
            zeta = REF_DAMPING[zeta_key]
            return u.get(zeta_key, zeta) * getattr(ring, mode)() * ring.mass / \
                (zeta * getattr(ring_ref, mode)() * ring_ref.mass)
        scale = {"tangential": scale("d1", "f1"), "radial": scale("d2", "f2"), "lateral": scale("d4", "f4")}
        v["sidewall_tangential_damping"] = ref["sidewall_tangential_damping"] * scale["tangential"]
        v["sidewall_radial_damping"] = ref["sidewall_radial_damping"] * scale["radial"]
        v["sidewall_lateral_damping"] = ref["sidewall_lateral_damping"] * scale["lateral"]
        v["sidewall_torsion_damping"] = ref["sidewall_torsion_damping"] * scale["lateral"] * self.width_ratio ** 2

    def hysteresis(self) -> None:
        """Maxwell arms, friction elements and progressive terms scaled with the springs they sit beside."""
        u, v, ref = self.u, self.v, self.ref
        ring, ring_ref = self.ring(), _Ring.of(ref, ref["inflation_pressure"])
        kr, cw = ring.kr / ring_ref.kr, ring.cw / ring_ref.cw          # over the reference's
        # Maxwell arms: the stated stiffening, else the reference's share of the static stiffness
        v["radial_dynamic_stiffness"] = ring.kr * u.get("rad_dynamic_stiffening",
                                                        ref["radial_dynamic_stiffness"] / ring_ref.kr)
        v["tangential_dynamic_stiffness"] = ring.cw * u.get("tang_dynamic_stiffening",
                                                            ref["tangential_dynamic_stiffness"] / ring_ref.cw)
        v["dynamic_stiffening_time_constant"] = u.get("time_const_dynamic_stiffening",
                                                      ref["dynamic_stiffening_time_constant"])
        # friction elements as stiff (relative) as the reference's, slipping at a force that grows with
        # stiffness times the section height (the deflection scale)
        h = self.section_height / REF_SECTION_HEIGHT
        v["radial_friction_stiffness"] = ref["radial_friction_stiffness"] * kr
        v["radial_friction_force"] = ref["radial_friction_force"] * kr * h
        v["tangential_friction_stiffness"] = ref["tangential_friction_stiffness"] * cw
        v["tangential_friction_force"] = ref["tangential_friction_force"] * cw * h
        # progressive radial spring: the same relative stiffening at the same relative deflection d / H
        v["sidewall_radial_progressivity"] = ref["sidewall_radial_progressivity"] * kr / h ** 2
        v["rim_contact_stiffness"] = ref["rim_contact_stiffness"] * self.width_ratio          # per flange width
        v["rim_contact_progressivity"] = ref["rim_contact_progressivity"] * self.width_ratio

    # numerics -----------------------------------------------------------------------------------
    def numerics(self, which: str) -> None:
        suffix, defaults = ("", STANDARD_NUMERICS) if which == "standard" else ("_rt", RT_NUMERICS)
        names = dict(belt_segments="number_belt_segments", shape_functions="number_belt_bend_shape_funct",
                     blocks_per_segment="number_blocks_per_belt_segm", tread_strips="number_tread_strips")
        for internal, user_key in names.items():
            self.v[internal] = float(int(self.u.get(user_key + suffix, defaults[internal])))

    def build(self, numerics: str) -> dict:
        v = self.v
        self.geometry()
        self.mass()
        self.belt()
        self.tread()
        v["nominal_pressure"] = v["inflation_pressure"] = self.p      # belt_radius is the radius at this pressure
        self.numerics(numerics)
        for _ in range(3):          # radial, tangential and lateral closed forms depend on each other a little
            self.radial()
            self.tangential()
            self.lateral()
            self.hysteresis()
        self.bending_from_modes()
        self.radial()               # bending changed: the deflections once more
        self.hysteresis()
        self.dashpots()
        return v


def initial_parameters(user: UserData, numerics: str = "standard") -> StructureParameters:
    """A closed-form first guess of the internal parameters from user-level data.

    Starts from models/passenger_205_55R16.tir; every value the data does not fix is scaled from it
    (widths with the section width, masses with the belt, stiffnesses with the radial one found).
    Static data come first: the sidewall radial stiffness from the two deflections, the tangential
    one from tire_long_stiffn (else f1), the lateral one from tire_lat_stiffn, the bending stiffnesses
    from the belt_* keys (else f5, f6); f2, f4, the slip data and the trail are left to the fit.
    ``numerics`` picks the number_* keys ("standard") or their _RT variants ("rt");
    maximum_time_step has no internal key (rigs and exports take the step as an argument).
    """
    if numerics not in ("standard", "rt"):
        raise tir.PropertyFileError(f"{user.source}: numerics must be 'standard' or 'rt', got {numerics!r}")
    values = _Guess(user).build(numerics)
    params = StructureParameters(values, f"{user.source} (first guess)")
    params.validate()
    return params


def ring_figures(params: StructureParameters, loads: dict | None = None) -> dict:
    """The closed forms for a parameter set: modal frequencies (Hz) and static stiffnesses at loads (N)."""
    ring = _Ring.of(params.values, params.inflation_pressure)
    loads = loads or {}
    out = {name: getattr(ring, name)() for name in ("f1", "f2", "f4", "f5", "f6")}
    for name, fn in (("deflection", lambda f: ring.deflection(f)[0]), ("long", ring.longitudinal),
                     ("lat", ring.lateral), ("tors", ring.torsional)):
        if name in loads:
            out[name] = fn(loads[name])
    return out
