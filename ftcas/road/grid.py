"""A road from heights on a regular x-y grid, interpolated inside the generated C.

The heights are baked into the model: a ``casadi.interpolant`` is called on SX symbols, which CasADi
keeps as a call node of the SX expression; it differentiates and code-generates (``casadi_interpn`` /
de Boor evaluation, the table as a static array in the kernel C). ``bspline``: the bicubic B-spline
through the nodes, evaluated by the interpolant. ``linear``: bilinear, with the weights written in SX
and the interpolant only looking up the four corner nodes by integer index, because CasADi's linear
interpolant has a zero second derivative (the slope's cross term d2h/dxdy would be lost from the
Newton Jacobian). A lookup costs O(log n) per block, so the grid may be large; it is capped at
``MAX_NODES`` to keep the generated C (about 25 bytes a node) and its compile time reasonable.

Bilinear slopes jump at grid lines (C0 surface); use ``method="bspline"`` for C2 heights where
Newton has trouble. Outside the grid the edge value is held (the position is clamped).
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import ModelError
from .surfaces import Road

MAX_NODES = 1_000_000
METHODS = ("linear", "bspline")


@dataclass(eq=False)
class GridRoad(Road):
    """Heights ``heights[i, j]`` at (x0 + i dx, y0 + j dy): rows along x, columns across y.

    A single column (ny = 1) is a road constant across y, a single row one constant along x.
    ``source`` names where the grid came from (for messages)."""
    heights: np.ndarray = None
    x0: float = 0.0
    y0: float = 0.0
    dx: float = 0.1
    dy: float = 0.1
    method: str = "linear"
    source: str = "grid"
    name: str = "grid"
    _fn: object = field(default=None, init=False, repr=False)

    def __post_init__(self):
        where = self.source
        if self.heights is None:
            raise ModelError(f"{where}: no heights given")
        try:
            h = np.array(self.heights, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ModelError(f"{where}: heights are not numbers ({exc})") from None
        if h.ndim == 1:
            h = h[:, None]
        if h.ndim != 2 or h.size == 0:
            raise ModelError(f"{where}: heights must be a non-empty 2D array (rows along x), got shape {h.shape}")
        bad = np.argwhere(~np.isfinite(h))
        if len(bad):
            r, c = bad[0]
            raise ModelError(f"{where}: grid has NaN at row {r}, column {c}: fill the holes "
                             f"({len(bad)} non-finite value{'s' if len(bad) > 1 else ''} in all)")
        if h.size > MAX_NODES:
            raise ModelError(f"{where}: grid of {h.shape[0]} x {h.shape[1]} = {h.size} nodes is above the limit of "
                             f"{MAX_NODES} (the table is compiled into every block kernel): resample it coarser "
                             "or cut it to the part of the road the tire runs on")
        if h.size < 2:
            raise ModelError(f"{where}: a grid needs at least 2 nodes, got 1")
        for key in ("dx", "dy"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0):
                raise ModelError(f"{where}: spacing {key} = {value!r} must be > 0 m")
        for key in ("x0", "y0"):
            if not math.isfinite(getattr(self, key)):
                raise ModelError(f"{where}: origin {key} = {getattr(self, key)!r} must be finite")
        if self.method not in METHODS:
            raise ModelError(f"{where}: method = {self.method!r} must be one of {METHODS}")
        self.x0, self.y0, self.dx, self.dy = float(self.x0), float(self.y0), float(self.dx), float(self.dy)
        self.heights = h
        self.heights.setflags(write=False)

    # --- identity -------------------------------------------------------------------------------
    @property
    def digest(self) -> str:
        return hashlib.sha1(np.ascontiguousarray(self.heights).tobytes()
                            + repr(self.heights.shape).encode()).hexdigest()

    def describe(self):
        nx, ny = self.heights.shape
        return {"type": self.name, "nx": nx, "ny": ny, "x0": self.x0, "y0": self.y0, "dx": self.dx, "dy": self.dy,
                "method": self.method, "digest": self.digest}

    @property
    def x_nodes(self) -> np.ndarray:
        return self.x0 + self.dx * np.arange(self.heights.shape[0])

    @property
    def y_nodes(self) -> np.ndarray:
        return self.y0 + self.dy * np.arange(self.heights.shape[1])

    def max_height(self):
        """The highest node for bilinear interpolation, which weights the four corner nodes of a cell by
        weights >= 0 summing to 1 and holds the edge outside the grid (so nothing is higher; a hair above it
        for rounding), None for the B-spline, which may overshoot its nodes."""
        if self._method() != "linear":
            return None
        top = float(self.heights.max())
        return top + 1e-9 * (1.0 + abs(top))

    def _method(self) -> str:
        nx, ny = self.heights.shape
        if self.method == "bspline" and min(n for n in (nx, ny) if n > 1) < 4:
            return "linear"           # a cubic B-spline needs 4 nodes per direction
        return self.method

    # --- the expression -------------------------------------------------------------------------
    def _interpolant(self):
        if self._fn is None:
            nx, ny = self.heights.shape
            method = self._method()
            if method == "linear":
                # node lookup by (integer) index; the bilinear weights are written in SX below, because
                # CasADi's linear interpolant has a zero second derivative (its cross term d2h/dxdy would
                # be missing from the Newton Jacobian's slope rows)
                grids = [np.arange(n, dtype=float) for n in (nx, ny) if n > 1]
            else:
                grids = [g for g, n in ((self.x_nodes, nx), (self.y_nodes, ny)) if n > 1]
            data = self.heights.ravel(order="F")        # CasADi: first grid dimension fastest
            # the integer grids of the bilinear lookup are uniform: a node's index by floored division instead of
            # a binary search of the grid line ("exact": the rt benchmark over a 3400-node grid 278 -> 191 us a step)
            opts = {"lookup_mode": ["exact"] * len(grids)} if method == "linear" else {}
            self._fn = (method, ca.interpolant(f"road_grid_{self.digest[:12]}_{method}", method, grids, data, opts))
        return self._fn

    def shape(self, x, y, t, e):
        nx, ny = self.heights.shape
        method, fn = self._interpolant()
        axes = [(x, self.x0, self.dx, nx), (y, self.y0, self.dy, ny)]
        axes = [ax for ax in axes if ax[3] > 1]
        if method != "linear":
            args = [ca.fmin(ca.fmax(v, o), o + (n - 1) * d) for v, o, d, n in axes]
            return fn(ca.vertcat(*args)) + 0 * x, ca.SX.zeros(3)
        cells, weights = [], []
        for v, o, d, n in axes:
            s = ca.fmin(ca.fmax((v - o) / d, 0.0), n - 1.0)     # clamped: the edge value is held outside
            i = ca.fmin(ca.floor(s), n - 2.0)                   # cell index (derivative 0)
            cells.append(i)
            weights.append(s - i)                                # 0..1 across the cell
        h = ca.SX(0.0)
        for corner in np.ndindex(*([2] * len(axes))):
            w = ca.SX(1.0)
            for k, c in enumerate(corner):
                w = w * (weights[k] if c else 1 - weights[k])
            h = h + w * fn(ca.vertcat(*[cells[k] + c for k, c in enumerate(corner)]))
        return h + 0 * x, ca.SX.zeros(3)

    def heights_at(self, x, y) -> np.ndarray:
        """Numeric heights at arrays x, y (the same interpolation as the generated code)."""
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        X, Y = ca.SX.sym("x"), ca.SX.sym("y")
        h, _ = self.shape(X, Y, 0.0, None)
        f = ca.Function("h", [X, Y], [h]).map(x.size)
        return np.asarray(f(x.ravel()[None, :], y.ravel()[None, :])).reshape(x.shape)

    # --- reading --------------------------------------------------------------------------------
    @classmethod
    def from_file(cls, path, method: str = "linear") -> "GridRoad":
        """A .csv or .npz grid, by extension."""
        suffix = Path(path).suffix.lower()
        if suffix == ".npz":
            return cls.from_npz(path, method=method)
        if suffix == ".crg":
            from .crg import CrgRoad
            return CrgRoad.from_file(path, method=method)
        return cls.from_csv(path, method=method)

    @classmethod
    def from_csv(cls, path, method: str = "linear") -> "GridRoad":
        """First line ``x0,y0,dx,dy`` (names, with the values on the next line, or the values themselves),
        then one line of heights per x (columns across y). Empty fields or ``nan`` are holes (an error)."""
        path = Path(path)
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ModelError(f"{path}: cannot read the road grid ({exc.__class__.__name__}: {exc})") from None
        lines = [(i + 1, ln.strip()) for i, ln in enumerate(text.splitlines())
                 if ln.strip() and not ln.lstrip().startswith("#")]
        if not lines:
            raise ModelError(f"{path}: empty road grid file (expected a header x0,y0,dx,dy, then rows of heights)")

        def numbers(lineno, line, holes):
            out = []
            for k, field_ in enumerate(line.split(",")):
                field_ = field_.strip()
                if field_ == "" and holes:
                    out.append(math.nan)
                    continue
                try:
                    out.append(float(field_))
                except ValueError:
                    raise ModelError(f"{path}, line {lineno}: field {k + 1} = {field_!r} is not a number") from None
            return out

        lineno, first = lines[0]
        names = [f.strip().lower() for f in first.split(",")]
        if names == ["x0", "y0", "dx", "dy"]:
            if len(lines) < 2:
                raise ModelError(f"{path}: the header x0,y0,dx,dy has no values line")
            lineno, first = lines[1]
            lines = lines[1:]
        head = numbers(lineno, first, holes=False)
        if len(head) != 4:
            raise ModelError(f"{path}, line {lineno}: the header needs 4 values x0,y0,dx,dy, got {len(head)}")
        rows = [numbers(n, ln, holes=True) for n, ln in lines[1:]]
        if not rows:
            raise ModelError(f"{path}: no rows of heights after the header")
        width = len(rows[0])
        for r, row in enumerate(rows):
            if len(row) != width:
                raise ModelError(f"{path}, line {lines[1 + r][0]}: ragged rows: row {r} has {len(row)} heights, "
                                 f"row 0 has {width}")
        x0, y0, dx, dy = head
        return cls(heights=np.array(rows), x0=x0, y0=y0, dx=dx, dy=dy, method=method, source=str(path))

    @classmethod
    def from_npz(cls, path, method: str = "linear") -> "GridRoad":
        """A numpy .npz with arrays ``heights`` (nx, ny) and scalars ``x0``, ``y0``, ``dx``, ``dy``."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [k for k in ("heights", "x0", "y0", "dx", "dy") if k not in data.files]
                if missing:
                    raise ModelError(f"{path}: missing {', '.join(missing)} (a grid .npz holds heights, x0, y0, "
                                     f"dx, dy; found {', '.join(data.files) or 'nothing'})")
                arrays = {k: data[k] for k in ("heights", "x0", "y0", "dx", "dy")}
        except ModelError:
            raise
        except Exception as exc:       # OSError, BadZipFile, ValueError (pickled objects)...
            raise ModelError(f"{path}: cannot read the road grid ({exc.__class__.__name__}: {exc})") from None
        scal = {}
        for k in ("x0", "y0", "dx", "dy"):
            a = np.asarray(arrays[k])
            if a.size != 1:
                raise ModelError(f"{path}: {k} must be a single number, got shape {a.shape}")
            try:
                scal[k] = float(a.ravel()[0])
            except (TypeError, ValueError):
                raise ModelError(f"{path}: {k} = {a!r} is not a number") from None
        return cls(heights=arrays["heights"], method=method, source=str(path), **scal)
