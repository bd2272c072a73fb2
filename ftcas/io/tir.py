"""Read and write TeimOrbit-style property files (``.tir``), the convention of the tire field.

    $------------------------------------------------------------------- comment line
    [MDI_HEADER]
    FILE_TYPE    = 'tir'
    [UNITS]
    LENGTH       = 'mm'
    [FTCAS_BELT]
    belt_radius  = 300.0        ! [LENGTH] trailing comment
    $ a table
    radius_var_vs_angle_spline = {angle_deg  percent
      0  0
      90 1.5
    }

Every value keeps the file name and line it came from, so errors can say where to look.
Keys are case-insensitive (stored lower-case); section names are upper-case. Units declared
in ``[UNITS]`` are converted at the boundary by :func:`convert`.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import FtcasError


class PropertyFileError(FtcasError, ValueError):
    """A property file cannot be read: names the file, the line and the key."""


@dataclass
class Entry:
    key: str
    value: object          # float, str, or list of rows (tables)
    line: int
    section: str


@dataclass
class PropertyFile:
    path: str
    sections: dict[str, dict[str, Entry]] = field(default_factory=dict)
    order: list[str] = field(default_factory=list)

    def section(self, name: str) -> dict[str, Entry]:
        return self.sections.get(name.upper(), {})

    def has(self, section: str, key: str) -> bool:
        return key.lower() in self.section(section)

    def where(self, section: str, key: str | None = None) -> str:
        entry = self.section(section).get(key.lower()) if key else None
        if entry is None:
            return f"{self.path}: [{section.upper()}]" + (f" {key}" if key else "")
        return f"{self.path}:{entry.line}: [{section.upper()}] {entry.key}"

    def number(self, section: str, key: str, default: float | None = None) -> float:
        entry = self.section(section).get(key.lower())
        if entry is None:
            if default is None:
                raise PropertyFileError(f"{self.path}: [{section.upper()}] is missing the required key {key!r}")
            return default
        if not isinstance(entry.value, float):
            raise PropertyFileError(f"{self.where(section, key)}: expected a number, got {entry.value!r}")
        return entry.value

    def text(self, section: str, key: str, default: str | None = None) -> str:
        entry = self.section(section).get(key.lower())
        if entry is None:
            if default is None:
                raise PropertyFileError(f"{self.path}: [{section.upper()}] is missing the required key {key!r}")
            return default
        return entry.value if isinstance(entry.value, str) else repr(entry.value)


_SECTION = re.compile(r"^\[\s*([A-Za-z0-9_]+)\s*\]\s*$")
_ASSIGN = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.*)$")


def _strip_comment(line: str) -> str:
    """Cut a ``$`` or ``!`` comment that is not inside a quoted string."""
    out, quote = [], None
    for ch in line:
        if quote:
            out.append(ch)
            if ch == quote:
                quote = None
            continue
        if ch in "'\"":
            quote = ch
        elif ch in "$!":
            break
        out.append(ch)
    return "".join(out).strip()


def _parse_value(text: str, where: str):
    text = text.strip()
    if not text:
        raise PropertyFileError(f"{where}: a key without a value")
    if text[0] in "'\"":
        if len(text) < 2 or text[-1] != text[0]:
            raise PropertyFileError(f"{where}: unterminated string {text!r}")
        return text[1:-1]
    try:
        value = float(text)
    except ValueError:
        raise PropertyFileError(f"{where}: {text!r} is not a number (quote text values: 'like this')") from None
    if not math.isfinite(value):
        raise PropertyFileError(f"{where}: {text!r} is not a finite number")
    return value


def parse(text: str, path: str = "<string>") -> PropertyFile:
    pf = PropertyFile(path)
    current: str | None = None
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        raw = lines[i]
        lineno = i + 1
        i += 1
        line = _strip_comment(raw)
        if not line:
            continue
        m = _SECTION.match(line)
        if m:
            current = m.group(1).upper()
            if current in pf.sections:
                raise PropertyFileError(f"{path}:{lineno}: section [{current}] appears twice")
            pf.sections[current] = {}
            pf.order.append(current)
            continue
        m = _ASSIGN.match(line)
        if not m:
            raise PropertyFileError(f"{path}:{lineno}: cannot read {raw.strip()!r} (expected NAME = value or [SECTION])")
        if current is None:
            raise PropertyFileError(f"{path}:{lineno}: {m.group(1)} appears before any [SECTION]")
        key, rhs = m.group(1), m.group(2).strip()
        where = f"{path}:{lineno}: [{current}] {key}"
        if key.lower() in pf.sections[current]:
            first = pf.sections[current][key.lower()].line
            raise PropertyFileError(f"{where}: duplicate key (first given on line {first})")
        if rhs.startswith("{"):
            rows, header = [], rhs[1:].strip()
            closed = False
            while i < len(lines):
                row = _strip_comment(lines[i])
                i += 1
                if row.startswith("}"):
                    closed = True
                    break
                if row:
                    try:
                        rows.append([float(tok) for tok in row.split()])
                    except ValueError:
                        raise PropertyFileError(f"{path}:{i}: [{current}] {key}: table row {row!r} is not numbers") from None
            if not closed:
                raise PropertyFileError(f"{where}: table is not closed with '}}' (truncated file?)")
            if any(len(r) != len(rows[0]) for r in rows):
                raise PropertyFileError(f"{where}: table rows have different lengths")
            value = {"header": header.split(), "rows": rows}
        else:
            value = _parse_value(rhs, where)
        pf.sections[current][key.lower()] = Entry(key, value, lineno, current)
    return pf


def read(path: str | Path) -> PropertyFile:
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise PropertyFileError(f"{path}: no such property file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PropertyFileError(f"{path}: cannot read the file ({exc})") from None
    return parse(text, str(path))


def _format(value) -> str:
    if isinstance(value, str):
        return f"'{value}'"
    return repr(float(value))


def write(pf: PropertyFile, path: str | Path) -> None:
    """Write back every section and key (numbers with full precision, so a round trip is exact)."""
    out = ["$ written by ftcas"]
    for name in pf.order:
        out.append(f"[{name}]")
        for entry in pf.sections[name].values():
            if isinstance(entry.value, dict):
                out.append(f"{entry.key} = {{{' '.join(entry.value['header'])}")
                out += ["  " + "  ".join(repr(float(x)) for x in row) for row in entry.value["rows"]]
                out.append("}")
            else:
                out.append(f"{entry.key:<36} = {_format(entry.value)}")
    Path(path).write_text("\n".join(out) + "\n")


# -- units ------------------------------------------------------------------------------
# dimension exponents: (length, force, mass, time, angle, pressure)
_UNIT_FACTORS = {
    "length": {"meter": 1.0, "m": 1.0, "metre": 1.0, "mm": 1e-3, "millimeter": 1e-3, "cm": 1e-2, "km": 1e3,
               "inch": 0.0254, "in": 0.0254},
    "force": {"newton": 1.0, "n": 1.0, "kn": 1e3, "kilonewton": 1e3, "lbf": 4.4482216152605},
    "mass": {"kg": 1.0, "kilogram": 1.0, "g": 1e-3, "gram": 1e-3, "tonne": 1e3, "lbm": 0.45359237},
    "time": {"second": 1.0, "s": 1.0, "sec": 1.0, "ms": 1e-3, "millisecond": 1e-3},
    "angle": {"radians": 1.0, "radian": 1.0, "rad": 1.0, "degrees": math.pi / 180, "degree": math.pi / 180,
              "deg": math.pi / 180},
    "pressure": {"pascal": 1.0, "pa": 1.0, "kpa": 1e3, "mpa": 1e6, "bar": 1e5, "psi": 6894.757293168},
}
_UNIT_KEYS = ("length", "force", "mass", "time", "angle", "pressure")


def unit_scales(pf: PropertyFile) -> dict[str, float]:
    """SI factor of each base dimension declared in [UNITS] (SI where not declared)."""
    scales = {dim: 1.0 for dim in _UNIT_KEYS}
    for key, entry in pf.section("UNITS").items():
        if key not in scales:
            continue          # unknown unit keys are kept, not fatal
        name = str(entry.value).strip().lower()
        if name not in _UNIT_FACTORS[key]:
            raise PropertyFileError(f"{pf.where('UNITS', key)}: unknown {key} unit {entry.value!r}; "
                                    f"use one of {sorted(_UNIT_FACTORS[key])}")
        scales[key] = _UNIT_FACTORS[key][name]
    return scales


def convert(value: float, dimension: dict[str, float], scales: dict[str, float]) -> float:
    """File value to SI, e.g. dimension {"force": 1, "length": -2} for N/m^2."""
    factor = 1.0
    for dim, power in dimension.items():
        factor *= scales[dim] ** power
    return value * factor
