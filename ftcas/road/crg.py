"""OpenCRG roads, read with the ``pycrg`` package (bindings of the ASAM OpenCRG C library).

The CRG's regular u-v grid (cross sections along the reference line, long sections across it)
becomes a :class:`~ftcas.road.grid.GridRoad`: x = x_start + (u - u_start), y = y_start + v, heights
the absolute elevation (z + reference line elevation + banking). The file's modifiers are applied
as OpenCRG does (a file without a modifier section is moved to start at x = y = z = 0, heading 0).
The reference line must be straight; a heading other than 0 is rotated onto +x (with a warning).
Long sections at variable spacing are not supported.
"""
from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from ..errors import ModelError
from .grid import GridRoad


class CrgRoad(GridRoad):
    """A :class:`GridRoad` read from an OpenCRG file (``from_file``)."""

    @classmethod
    def from_file(cls, path, method: str = "linear", heading_tol: float = 1e-6) -> GridRoad:
        path = Path(path)
        try:
            import pycrg
        except ImportError:
            raise ModelError(f"{path}: reading OpenCRG files needs the pycrg package (pip install pycrg)") from None
        if not path.is_file():
            raise ModelError(f"{path}: no such CRG file")
        try:
            with pycrg.DataSet.open(str(path)) as ds:
                g = ds.grid()
                du, dv = ds.increments()
        except pycrg.OpenCRGError as exc:
            reasons = "; ".join(text for _, text in getattr(exc, "messages", ()) or ()) or str(exc)
            raise ModelError(f"{path}: OpenCRG cannot load it ({reasons.strip()[:300]})") from None
        except OSError as exc:
            raise ModelError(f"{path}: cannot read the CRG file ({exc})") from None
        if not dv or dv <= 0:
            raise ModelError(f"{path}: long sections at variable lateral spacing are not supported (need a "
                             "regular v increment)")
        phi = np.asarray(g.phi, float)
        if phi.size and np.ptp(np.unwrap(phi)) > heading_tol:
            raise ModelError(f"{path}: the reference line is curved (heading varies by "
                             f"{math.degrees(np.ptp(np.unwrap(phi))):.3g} deg): only straight roads are supported")
        if phi.size and abs(phi[0]) > heading_tol:
            warnings.warn(f"{path}: reference line heading {math.degrees(phi[0]):.3g} deg: the road is placed "
                          "along +x from its start point", stacklevel=2)
        v = np.asarray(g.v, float)
        road = cls(heights=np.asarray(g.elevation, float), x0=float(g.x[0]), y0=float(g.y[0]) + float(v[0]),
                   dx=float(du), dy=float(dv), method=method, source=str(path), name="crg")
        return road
