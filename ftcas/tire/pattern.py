"""Tread pattern: a bitmap laid over circumference x tread width, and circumferential grooves.

Read from the optional ``[FTCAS_TREAD_PATTERN]`` block (lengths in the file's [UNITS])::

    [FTCAS_TREAD_PATTERN]
    tread_pattern_bitmap   = 'pattern.png'    ! PNG, path relative to the property file
    tread_pattern_length   = 0.12             ! circumference the bitmap covers, repeated around
    tread_pattern_depth    = 0.008            ! height a block loses at the darkest grey
    circumferential_grooves = {y_center  width
      -0.03  0.008
       0.03  0.008
    }

The bitmap's columns run along the circumference (increasing belt angle theta from left to
right, column 0 at theta = 0), its rows across the tread width (top row at y = +tread_width/2).
Black is a groove, any other grey level g in (0, 1] is land whose top lies (1 - g) *
tread_pattern_depth below the full tread height (white: the full height). A contact element
(one cell of the block grid) carries its land fraction of the cell area and the mean height of
its land; a cell without land gets no contact element at all. Circumferential grooves cut a
lane of the given width at y_center out of every cell they cross. Fractions are exact integrals
of the pixels a cell covers (a summed-area table).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io import tir

SECTION = "FTCAS_TREAD_PATTERN"
BITMAP_KEY, LENGTH_KEY, DEPTH_KEY, GROOVES_KEY = ("tread_pattern_bitmap", "tread_pattern_length",
                                                  "tread_pattern_depth", "circumferential_grooves")
BLACK = 0.5 / 255          # grey levels at or below this are groove
MIN_LAND = 1e-3            # cells with less land than this get no contact element


@dataclass(frozen=True)
class TreadPattern:
    image: np.ndarray | None          # grey levels in [0, 1]: rows across the width, columns along the circumference
    length: float                     # m of circumference the bitmap covers
    depth: float                      # m: height lost at the darkest grey
    grooves: tuple = ()               # ((y_center, width), ...) in m
    source: str = "<pattern>"
    entries: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def land_ratio(self) -> float:
        """Share of the bitmap's pixels that are land (1 without a bitmap)."""
        return 1.0 if self.image is None else float(np.mean(self.image > BLACK))

    def cells(self, s, length, y, width, tread_width):
        """Land fraction and height loss (m) of cells centred at arc position s (m along the belt line) and
        lateral position y, of the given circumferential length and width."""
        land, loss = np.ones(len(s)), np.zeros(len(s))
        if self.image is not None:
            rows, cols = self.image.shape
            c0 = (np.asarray(s) - 0.5 * length) / self.length * cols
            c1 = (np.asarray(s) + 0.5 * length) / self.length * cols
            r0 = np.clip((0.5 * tread_width - (np.asarray(y) + 0.5 * width)) / tread_width * rows, 0, rows)
            r1 = np.clip((0.5 * tread_width - (np.asarray(y) - 0.5 * width)) / tread_width * rows, 0, rows)
            is_land = (self.image > BLACK).astype(float)
            cell = (c1 - c0) * (r1 - r0)
            land = _box_integral(is_land, c0, c1, r0, r1) / cell
            grey = _box_integral(is_land * self.image, c0, c1, r0, r1) / np.maximum(land * cell, 1e-300)
            loss = np.where(land > 0, (1 - grey) * self.depth, 0.0)
        cut = np.zeros(len(y))
        for center, groove_width in self.grooves:
            low = np.maximum(np.asarray(y) - 0.5 * width, center - 0.5 * groove_width)
            high = np.minimum(np.asarray(y) + 0.5 * width, center + 0.5 * groove_width)
            cut += np.clip(high - low, 0, None) / width
        return land * np.clip(1 - cut, 0, 1), loss


def _box_integral(image: np.ndarray, c0, c1, r0, r1) -> np.ndarray:
    """Integral of a piecewise-constant image over [c0, c1] x [r0, r1] (pixel units, columns periodic)."""
    rows, cols = image.shape
    sat = np.zeros((rows + 1, cols + 1))
    sat[1:, 1:] = image.cumsum(0).cumsum(1)

    def at(c, r):
        turns = np.floor(c / cols)
        c = c - turns * cols
        i = np.clip(np.floor(r).astype(int), 0, rows - 1)
        j = np.clip(np.floor(c).astype(int), 0, cols - 1)
        fr, fc = r - i, c - j
        # the summed-area table is bilinear within a pixel, so bilinear interpolation is exact
        inner = (sat[i, j] * (1 - fr) * (1 - fc) + sat[i + 1, j] * fr * (1 - fc) + sat[i, j + 1] * (1 - fr) * fc
                 + sat[i + 1, j + 1] * fr * fc)
        full = sat[i, cols] * (1 - fr) + sat[i + 1, cols] * fr
        return turns * full + inner

    return at(c1, r1) - at(c0, r1) - at(c1, r0) + at(c0, r0)


# -- reading ---------------------------------------------------------------------------------
def read_pattern(pf: tir.PropertyFile, params) -> TreadPattern | None:
    """The ``[FTCAS_TREAD_PATTERN]`` block, or None where the file has none."""
    if SECTION not in pf.sections:
        return None
    if not params.has_tread:
        raise tir.PropertyFileError(f"{pf.where(SECTION)}: a tread pattern needs a [FTCAS_TREAD] section")
    for key, entry in pf.section(SECTION).items():
        if key not in (BITMAP_KEY, LENGTH_KEY, DEPTH_KEY, GROOVES_KEY):
            import warnings
            from .parameters import UnknownKeyWarning      # parameters imports this module
            warnings.warn(f"{pf.path}:{entry.line}: [{SECTION}] {entry.key}: unknown key, kept but not used",
                          UnknownKeyWarning, stacklevel=3)
    v = params.values
    scales = tir.unit_scales(pf)
    length_of = lambda key, default: (tir.convert(pf.number(SECTION, key), {"length": 1}, scales)  # noqa: E731
                                      if pf.has(SECTION, key) else default)
    length = length_of(LENGTH_KEY, 2 * math.pi * v["belt_radius"])
    depth = length_of(DEPTH_KEY, v["tread_height"])
    if not length > 0:
        raise tir.PropertyFileError(f"{pf.where(SECTION, LENGTH_KEY)} = {length:g} m: must be > 0")
    if not 0 < depth <= v["tread_height"]:
        raise tir.PropertyFileError(f"{pf.where(SECTION, DEPTH_KEY)} = {depth:g} m: must be in (0, tread_height = "
                                    f"{v['tread_height']:g} m]")
    image = _read_bitmap(pf) if pf.has(SECTION, BITMAP_KEY) else None
    grooves = _read_grooves(pf, scales, v["tread_width"])
    return TreadPattern(image, length, depth, grooves, pf.path, dict(pf.section(SECTION)))


def _read_bitmap(pf: tir.PropertyFile) -> np.ndarray:
    where = pf.where(SECTION, BITMAP_KEY)
    entry = pf.section(SECTION)[BITMAP_KEY]
    if not isinstance(entry.value, str):
        raise tir.PropertyFileError(f"{where}: expected a file name in quotes, got {entry.value!r}")
    path = Path(entry.value)
    if not path.is_absolute():
        path = Path(pf.path).parent / path
    if not path.is_file():
        raise tir.PropertyFileError(f"{where}: {path}: no such bitmap file")
    try:
        from matplotlib.image import imread
        image = np.asarray(imread(path), dtype=float)
    except Exception as exc:          # any reader failure (not a PNG, truncated...) is the user's file
        raise tir.PropertyFileError(f"{where}: {path}: cannot read the bitmap ({type(exc).__name__}: {exc})") from None
    if image.dtype.kind in "iu" or image.max(initial=0) > 1:
        image = image / 255.0
    if image.ndim == 3:
        image = image[..., :3].mean(axis=2)          # RGB(A) to grey; alpha is ignored
    if image.ndim != 2 or min(image.shape) < 1:
        raise tir.PropertyFileError(f"{where}: {path}: not a 2-D image (shape {image.shape})")
    return image


def _read_grooves(pf: tir.PropertyFile, scales: dict, tread_width: float) -> tuple:
    if not pf.has(SECTION, GROOVES_KEY):
        return ()
    where = pf.where(SECTION, GROOVES_KEY)
    value = pf.section(SECTION)[GROOVES_KEY].value
    if not isinstance(value, dict) or (value["rows"] and len(value["rows"][0]) != 2):
        raise tir.PropertyFileError(f"{where}: expected a table {{y_center width / one groove a line / }}")
    grooves = []
    for k, (center, width) in enumerate(value["rows"], 1):
        center, width = (tir.convert(x, {"length": 1}, scales) for x in (center, width))
        if not width > 0:
            raise tir.PropertyFileError(f"{where}: row {k}: groove width {width:g} m must be > 0")
        if abs(center) > 0.5 * tread_width:
            raise tir.PropertyFileError(f"{where}: row {k}: groove centre {center:g} m outside the tread "
                                        f"(+-{0.5 * tread_width:g} m)")
        grooves.append((center, width))
    return tuple(grooves)
