"""Road surfaces: heights and slopes at known points, compiled C equal to the SX, readers and errors."""
import math
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

from ftcas.errors import ModelError
from ftcas.road import (Cleat, CrgRoad, GridRoad, HydropulserFunction, Plank, Pothole, Ramp, Sine, SineSweep, StochasticRoad,
                        road_from_spec)


class _Builder:
    """Minimal element builder: inputs are symbols, registered once."""

    def __init__(self):
        self.inputs = {}

    def input(self, name, default=0.0, unit=""):
        assert name not in self.inputs, f"input {name} declared twice"
        sym = ca.SX.sym(name)
        self.inputs[name] = (sym, default)
        return sym


def surface_function(road, name="road"):
    """f(x, y, t, u) -> [H, Hx, Hy, v_road(3), d[H, Hx, Hy]/d(x, y)] as the tread kernel would use them."""
    X, Y, T = ca.SX.sym("X"), ca.SX.sym("Y"), ca.SX.sym("t")
    e = _Builder()
    s = road.surface(X, Y, T, e)
    u = ca.vertcat(*[v[0] for v in e.inputs.values()])
    q = ca.SX.sym("q", 2)
    H, Hx, Hy, vel = ca.substitute([s.height, s.slope_x, s.slope_y, s.velocity], [X, Y], [q[0], q[1]])
    J = ca.jacobian(ca.vertcat(H, Hx, Hy), q)
    return ca.Function(name, [q, T, u], [H, Hx, Hy, vel, J]), [v[1] for v in e.inputs.values()]


def slope(road, x, y=0.0, t=0.0):
    f, defaults = surface_function(road)
    out = f([x, y], t, defaults)
    return float(out[1]), float(out[2])


def test_ramp_heights_and_slopes():
    r = Ramp(x0=1.0, height_m=0.05, length=0.5)
    assert r.height(0.9, 0) == 0.0
    assert r.height(1.25, 0) == pytest.approx(0.025)
    assert r.height(2.0, 0) == pytest.approx(0.05)
    assert slope(r, 1.25)[0] == pytest.approx(1.5 * 0.05 / 0.5)    # smoothstep: 3/2 h / L at the middle
    assert slope(r, 1.0)[0] == pytest.approx(0.0, abs=1e-12)        # C1 at both ends
    assert slope(r, 1.5)[0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("cleat", [Cleat(x0=0.4, height_m=0.01, width=0.02),
                                   Cleat(x0=-0.2, height_m=0.03, width=0.05, ramp=0.02, direction_deg=30.0)])
def test_cleat_top_near_bounds_its_heights_where_they_are(cleat):
    """Road.top_near: no point of the road within a box about a centre is higher than the cleat's local top,
    its full height near it and the ground plane (0) once the box cannot reach its foot: 20 000 random points
    in 400 random boxes (the road's own heights, not the bound's formula); the bound is 0 for most boxes away
    from the cleat, and exact at the foot."""
    X, Y, RX, RY = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("rx"), ca.SX.sym("ry")
    top = ca.Function("top", [X, Y, RX, RY], [cleat.top_near(X, Y, RX, RY)])
    height = ca.Function("height", [X, Y], [cleat.shape(X, Y, 0.0, _Builder())[0]]).map(50)
    rng = np.random.default_rng(7)
    zero = 0
    for _ in range(400):
        cx, cy, rx, ry = rng.uniform(-1.5, 1.5), rng.uniform(-0.5, 0.5), rng.uniform(0.0, 0.5), rng.uniform(0.0, 0.5)
        bound = float(top(cx, cy, rx, ry))
        assert bound in (0.0, cleat.height_m)
        # corners and edges of the box most often, where it reaches furthest
        dx, dy = rx * rng.choice([-1.0, 1.0, 0.0], 50) * rng.uniform(0.9, 1.0, 50), ry * rng.uniform(-1, 1, 50)
        heights = np.asarray(height(cx + dx, cy + dy)).ravel()
        assert heights.max() <= bound + 1e-15, (cx, cy, rx, ry, bound, heights.max())
        zero += bound == 0.0
    assert zero > 200                                  # most boxes are clear of the cleat: the bound says so
    assert cleat.max_height() == cleat.height_m        # the global bound it refines
    # at the foot: a box whose corner just reaches the cleat's foot (|s| = top + edge, where its height is 0),
    # and one reaching a millimetre further in (height above 0 there)
    a = math.radians(cleat.direction_deg)
    foot = 0.5 * cleat.width + (cleat.ramp if cleat.ramp > 0 else 1e-3)
    rx, ry = 0.2, 0.1
    reach = abs(math.cos(a)) * rx + abs(math.sin(a)) * ry
    for gap, expected in ((1e-9, 0.0), (-1e-3, cleat.height_m)):
        s_c = foot + reach + gap
        cx, cy = cleat.x0 + s_c * math.cos(a), s_c * math.sin(a)
        assert float(top(cx, cy, rx, ry)) == expected
        corner = float(np.asarray(height(cx - math.copysign(rx, math.cos(a)), cy - math.copysign(ry, math.sin(a)))).ravel()[0])
        assert corner <= expected and (expected == 0.0 or corner > 0.0)


@pytest.mark.parametrize("road", [Cleat(x0=0.4, height_m=0.01, width=0.02),
                                  Cleat(x0=-0.2, height_m=0.03, width=0.05, ramp=0.02, direction_deg=30.0),
                                  Pothole(x0=0.3, depth=0.04, length=0.3), Sine(amplitude=0.01, wavelength=0.05)])
def test_local_plane_gap_has_the_penetrations_sign(road):
    """LocalPlane.gap, the contact elements' activity (tread blocks, misuse contacts: active_when), is the
    penetration without the road normal's scale: penetration = gap n_z (to the rounding) with 0 < n_z <= 1, and
    the two are > 0, = 0 and < 0 at the very same points: a point whose gap is <= 0 applies no force, which
    active_when's contract needs. 3000 points from 1e-9 to 1 cm above and below the road and exactly on it,
    points on the ramps and slopes (steeper than 1) among them."""
    P = ca.SX.sym("p", 3)
    plane = road.local_plane(P, 0.0, _Builder())
    f = ca.Function("plane", [P], [plane.gap, plane.penetration, plane.n_z, plane.height]).map(3000)
    rng = np.random.default_rng(11)
    x, y = rng.uniform(-0.6, 0.8, 3000), rng.uniform(-0.3, 0.3, 3000)
    H = np.asarray(ca.Function("h", [P], [plane.height]).map(3000)(np.vstack([x, y, np.zeros(3000)]))).ravel()
    z = H + rng.choice([-1.0, 0.0, 1.0], 3000) * 10.0 ** rng.uniform(-9, -2, 3000)
    gap, pen, n_z, height = (np.asarray(v).ravel() for v in f(np.vstack([x, y, z])))
    assert np.all((n_z > 0) & (n_z <= 1))
    np.testing.assert_allclose(pen, gap * n_z, rtol=4e-16, atol=0)
    assert np.array_equal(np.sign(gap), np.sign(pen))
    assert np.array_equal(gap, height - z)
    assert (gap == 0).sum() > 500 and (gap > 0).sum() > 500 and (gap < 0).sum() > 500
    assert n_z.min() < 0.75                            # slopes steeper than 1 met


def test_plank_edges():
    p = Plank(x0=2.0, height_m=0.03, length=0.4, edge=0.01)
    assert p.height(2.0, 0) == pytest.approx(0.03)
    assert p.height(2.2, 0) == pytest.approx(0.03)          # top is exactly length long
    assert p.height(1.8, 0) == pytest.approx(0.03)
    assert p.height(2.21, 0) == pytest.approx(0.0, abs=1e-15)
    assert p.height(2.205, 5.0) == pytest.approx(0.015)     # half way down the rounded edge, any y
    assert slope(p, 2.205)[0] == pytest.approx(-1.5 * 0.03 / 0.01)
    assert slope(p, 1.795)[0] == pytest.approx(1.5 * 0.03 / 0.01)


def test_pothole_depth_and_width():
    full = Pothole(x0=1.0, depth=0.04, length=0.3)
    assert full.height(1.0, 3.0) == pytest.approx(-0.04)
    assert full.height(0.5, 0.0) == 0.0
    box = Pothole(x0=1.0, depth=0.04, length=0.3, width=0.2, y0=0.1, edge=0.005)
    assert box.height(1.0, 0.1) == pytest.approx(-0.04)
    assert box.height(1.0, 0.2) == pytest.approx(-0.04)
    assert box.height(1.0, 0.3) == 0.0
    assert box.height(1.0, -0.1) == 0.0
    assert box.height(1.0, 0.2025) == pytest.approx(-0.02)
    assert slope(box, 1.0, 0.2025)[1] == pytest.approx(1.5 * 0.04 / 0.005)


def _crossings(road, a, b, n=200001):
    x = np.linspace(a, b, n)
    h = np.array([math.sin(road.phase(xi)) for xi in x])
    idx = np.nonzero(np.sign(h[1:]) != np.sign(h[:-1]))[0]
    return x[idx]


def test_sine_sweep_wavelength_at_start_and_end():
    s = SineSweep(amplitude=0.01, lambda_start=2.0, lambda_end=0.5, x0=0.0, x1=30.0)
    h = s.height(7.3, 0)
    assert h == pytest.approx(0.01 * math.sin(s.phase(7.3)))
    # local wavelength = 2 pi / (d phase / dx): numeric slope of the height at a crest... use the phase
    for x, lam in ((0.0, 2.0), (30.0, 0.5), (15.0, 1.25), (-3.0, 2.0), (40.0, 0.5)):
        d = 1e-5
        rate = (s.phase(x + d) - s.phase(x - d)) / (2 * d)
        assert 2 * math.pi / rate == pytest.approx(lam, rel=1e-6)
    # and from the profile itself: zero crossings half a wavelength apart at the start and the end
    zs = np.diff(_crossings(s, -4.0, 0.0, 20001))
    assert 2 * zs.mean() == pytest.approx(2.0, rel=1e-3)
    ze = np.diff(_crossings(s, 30.0, 33.0, 30001))
    assert 2 * ze.mean() == pytest.approx(0.5, rel=1e-3)
    # closed-form phase = 2 pi int dx / lambda
    xs = np.linspace(0, 30, 30001)
    lam = 2.0 + (0.5 - 2.0) * xs / 30
    integral = np.trapezoid(1 / lam, xs) if hasattr(np, "trapezoid") else np.trapz(1 / lam, xs)
    assert s.phase(30.0) == pytest.approx(2 * math.pi * integral, rel=1e-6)


def _sample_variance(road, n=40000, length=2e6, seed=1):
    x = np.random.default_rng(seed).uniform(0, length, n)
    X, Y = ca.SX.sym("x"), ca.SX.sym("y")
    h, _ = road.shape(X, Y, 0.0, None)
    f = ca.Function("h", [X], [h]).map(n)
    z = np.asarray(f(x[None, :])).ravel()
    assert np.allclose(z[:50], road.profile(x[:50]), atol=1e-12)
    return z.var()


def test_iso8608_variance_matches_psd_integral():
    r = StochasticRoad(road_class="C", seed=7)
    target = r.band_variance()
    # integral of G_d(n0) (n/n0)^-2 over the band, independently
    n = np.geomspace(r.n_min, r.n_max, 200001)
    g = 256e-6 * (n / 0.1) ** -2
    assert target == pytest.approx(np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(n)), rel=1e-4)
    assert _sample_variance(r) == pytest.approx(target, rel=0.04)


@pytest.mark.parametrize("road", [SineSweep(amplitude=0.004, lambda_start=1.0, lambda_end=0.05, x0=0.0, x1=10.0),
                                  StochasticRoad(road_class="D", seed=2, n_waves=60)])
def test_wave_roads_declare_a_highest_point_they_never_exceed(road):
    """A sine sweep's highest point is its amplitude, an ISO 8608 road's the sum of its cosines' amplitudes:
    100 000 sampled heights (before, along and after the sweep) stay below it, and the sweep reaches it."""
    top = road.max_height()
    x = np.random.default_rng(5).uniform(-5.0, 200.0, 100_000)
    if isinstance(road, SineSweep):
        z = road.profile(x)[0]
        assert top == road.amplitude and z.max() > 0.999 * top
    else:
        z = road.profile(x)
        assert top == pytest.approx(road.waves()[1].sum(), rel=1e-8)
    assert z.max() <= top


def test_iso8608_class_ordering():
    v = [_sample_variance(StochasticRoad(road_class=c, seed=3, n_waves=100), n=20000) for c in "ABCDEFGH"]
    assert all(b > a for a, b in zip(v, v[1:]))
    for a, b in zip(v, v[1:]):
        assert b / a == pytest.approx(4.0, rel=1e-9)      # same seed: the profile scales by 2 per class
    assert StochasticRoad(road_class="b").describe()["class"] == "B"


def test_grid_exact_at_nodes_and_bilinear_between():
    rng = np.random.default_rng(0)
    H = rng.normal(0, 0.01, (6, 5))
    g = GridRoad(heights=H, x0=-1.0, y0=0.5, dx=0.2, dy=0.1)
    xs, ys = g.x_nodes, g.y_nodes
    for i in range(6):
        for j in range(5):
            assert g.height(xs[i], ys[j]) == pytest.approx(H[i, j], abs=1e-15)
    # bilinear inside a cell
    a, b = 0.3, 0.7
    x, y = xs[2] + a * 0.2, ys[1] + b * 0.1
    expect = ((1 - a) * (1 - b) * H[2, 1] + a * (1 - b) * H[3, 1] + (1 - a) * b * H[2, 2] + a * b * H[3, 2])
    assert g.height(x, y) == pytest.approx(expect, abs=1e-15)
    hx, hy = slope(g, x, y)
    assert hx == pytest.approx(((1 - b) * (H[3, 1] - H[2, 1]) + b * (H[3, 2] - H[2, 2])) / 0.2, rel=1e-9)
    assert hy == pytest.approx(((1 - a) * (H[2, 2] - H[2, 1]) + a * (H[3, 2] - H[3, 1])) / 0.1, rel=1e-9)
    # outside: edge value held, flat
    assert g.height(-5.0, ys[3]) == pytest.approx(H[0, 3])
    assert g.height(xs[-1] + 3, ys[-1] + 3) == pytest.approx(H[-1, -1])
    assert slope(g, -5.0, ys[3])[0] == 0.0
    np.testing.assert_allclose(g.heights_at(xs[:, None], ys[None, :]), H, atol=1e-15)
    # a long grid line (its nodes found by floored division, not a search) against numpy's linear interpolation
    # at its nodes and at random points
    long = GridRoad(heights=rng.normal(0, 0.01, (5000, 1)), x0=3.0, dx=0.005)
    x = np.concatenate([long.x_nodes, rng.uniform(2.0, 29.0, 5000)])
    np.testing.assert_allclose(long.heights_at(x, 0.0), np.interp(x, long.x_nodes, long.heights[:, 0]),
                               rtol=0, atol=1e-12)


def test_grid_max_height_bounds_the_bilinear_road():
    """A bilinear grid road declares its highest node as its highest point (the tread then screens belt
    segments by it): 200 000 random points in and around a rough grid (outside, the edge is held) are never
    higher, and the road comes within a millimetre of it; a B-spline grid, which may overshoot its nodes,
    declares none."""
    rng = np.random.default_rng(4)
    heights = rng.normal(scale=0.01, size=(60, 9))
    heights[17, 4] = 0.05                                  # one sharp peak
    road = GridRoad(heights=heights, x0=-1.0, y0=-0.2, dx=0.05, dy=0.05)
    top = road.max_height()
    assert 0.05 <= top < 0.05 + 2e-9                    # the highest node, a hair above for rounding
    x = rng.uniform(-1.5, 2.5, 200_000)
    y = rng.uniform(-0.5, 0.5, 200_000)
    x[:1000] = -1.0 + 17 * 0.05 + rng.uniform(-0.01, 0.01, 1000)     # about the peak
    y[:1000] = -0.2 + 4 * 0.05 + rng.uniform(-0.01, 0.01, 1000)
    z = road.heights_at(x, y)
    assert z.max() <= top and z.max() > top - 1e-3
    assert GridRoad(heights=heights, x0=-1.0, y0=-0.2, dx=0.05, dy=0.05, method="bspline").max_height() is None


def test_grid_bspline_through_nodes_and_single_column():
    H = np.sin(np.linspace(0, 3, 8))[:, None] * np.cos(np.linspace(0, 2, 6))[None, :] * 0.01
    g = GridRoad(heights=H, dx=0.1, dy=0.1, method="bspline")
    assert g.height(0.3, 0.2) == pytest.approx(H[3, 2], abs=1e-12)
    line = GridRoad(heights=[0.0, 0.01, 0.0], dx=0.5, dy=1.0)      # one column: constant across y
    assert line.height(0.25, 7.0) == pytest.approx(0.005)
    assert line.describe() != g.describe()
    hash(tuple(sorted(g.describe().items())))                     # usable in the tread structure key


def test_grid_csv_and_npz(tmp_path):
    H = np.arange(12.0).reshape(4, 3) * 1e-3
    p = tmp_path / "road.csv"
    p.write_text("x0,y0,dx,dy\n1.0,-0.1,0.5,0.1\n" + "\n".join(",".join(map(str, r)) for r in H) + "\n")
    g = GridRoad.from_csv(p)
    assert (g.x0, g.y0, g.dx, g.dy) == (1.0, -0.1, 0.5, 0.1)
    assert g.height(1.5, 0.0) == pytest.approx(H[1, 1])
    p2 = tmp_path / "values_only.csv"
    p2.write_text("1.0,-0.1,0.5,0.1\n" + "\n".join(",".join(map(str, r)) for r in H))
    assert GridRoad.from_csv(p2).describe() == g.describe()
    z = tmp_path / "road.npz"
    np.savez(z, heights=H, x0=1.0, y0=-0.1, dx=0.5, dy=0.1)
    assert GridRoad.from_npz(z).describe() == g.describe()
    assert road_from_spec(f"grid:file={p}").describe() == g.describe()
    assert road_from_spec(f"grid:file={z},method=bspline").describe()["method"] == "bspline"


def test_grid_errors(tmp_path):
    with pytest.raises(ModelError, match="missing.csv.*cannot read"):
        GridRoad.from_csv(tmp_path / "missing.csv")
    with pytest.raises(ModelError, match="missing.npz.*cannot read"):
        GridRoad.from_npz(tmp_path / "missing.npz")
    holes = tmp_path / "holes.csv"
    holes.write_text("0,0,0.1,0.1\n0,0,0\n0,nan,0\n0,0,\n")
    with pytest.raises(ModelError, match=r"holes.csv: grid has NaN at row 1, column 1: fill the holes"):
        GridRoad.from_csv(holes)
    ragged = tmp_path / "ragged.csv"
    ragged.write_text("0,0,0.1,0.1\n0,0,0\n0,0\n")
    with pytest.raises(ModelError, match=r"ragged.csv, line 3: ragged rows: row 1 has 2 heights, row 0 has 3"):
        GridRoad.from_csv(ragged)
    spacing = tmp_path / "spacing.csv"
    spacing.write_text("0,0,0,0.1\n0,0\n0,0\n")
    with pytest.raises(ModelError, match=r"spacing.csv: spacing dx = 0.0 must be > 0"):
        GridRoad.from_csv(spacing)
    text = tmp_path / "text.csv"
    text.write_text("0,0,0.1,0.1\n0,abc\n")
    with pytest.raises(ModelError, match=r"text.csv, line 2: field 2 = 'abc' is not a number"):
        GridRoad.from_csv(text)
    bad = tmp_path / "bad.npz"
    np.savez(bad, heights=np.zeros((2, 2)), x0=0.0)
    with pytest.raises(ModelError, match="bad.npz: missing y0, dx, dy"):
        GridRoad.from_npz(bad)
    with pytest.raises(ModelError, match="above the limit"):
        GridRoad(heights=np.zeros((2000, 1000)))
    with pytest.raises(ModelError, match="method"):
        GridRoad(heights=np.zeros((2, 2)), method="cubic")


def test_crg_road(tmp_path):
    pycrg = pytest.importorskip("pycrg")
    v = np.linspace(-1.0, 1.0, 5)
    z = np.zeros((21, 5))
    z[10, :] = 0.02          # a ridge across the road at u = 1 m
    z[:, 4] += 0.005
    path = tmp_path / "road.crg"
    pycrg.write(path, z, 0.1, v, 0.0, x0=2.0, y0=0.5, mods={})     # empty modifiers: keep it where it is
    r = CrgRoad.from_file(path)
    assert r.describe()["type"] == "crg" and r.heights.shape == (21, 5)
    assert r.height(3.0, 0.5) == pytest.approx(0.02, abs=1e-7)
    assert r.height(2.95, 0.5) == pytest.approx(0.01, abs=1e-7)
    assert r.height(2.5, 1.5) == pytest.approx(0.005, abs=1e-7)   # v = +1 is y = 1.5 (v to the left = +y)
    with pycrg.DataSet.open(str(path)) as ds:
        cp = ds.create_contact_point()
        for x, y in ((2.37, 0.83), (3.01, -0.2)):
            assert r.height(x, y) == pytest.approx(cp.xy_to_z(x, y), abs=1e-6)
    assert road_from_spec(f"crg:file={path}").describe() == r.describe()
    with pytest.raises(ModelError, match="no such CRG file"):
        CrgRoad.from_file(tmp_path / "none.crg")
    junk = tmp_path / "junk.crg"
    junk.write_text("not a crg file\n")
    with pytest.raises(ModelError, match="junk.crg"):
        CrgRoad.from_file(junk)


def test_hydropulser_function_height_and_velocity():
    r = HydropulserFunction(amplitude=0.004, frequency=5.0, offset=0.001)
    f, defaults = surface_function(r)
    for t in (0.0, 0.013, 0.05):
        out = f([0.3, 0.1], t, defaults)
        assert float(out[0]) == pytest.approx(0.001 + 0.004 * math.sin(2 * math.pi * 5 * t))
        assert float(out[3][2]) == pytest.approx(0.004 * 2 * math.pi * 5 * math.cos(2 * math.pi * 5 * t))
    d = 1e-7
    rate = (r.height(0, 0, 0.02 + d) - r.height(0, 0, 0.02 - d)) / (2 * d)
    assert float(f([0, 0], 0.02, defaults)[3][2]) == pytest.approx(rate, rel=1e-6)


@pytest.mark.parametrize("spec, cls, check", [
    ("plank:height=0.02,length=0.3,x0=1", Plank, lambda r: r.height_m == 0.02 and r.length == 0.3),
    ("pothole:depth=0.03,length=0.3,x0=1,width=0.2", Pothole, lambda r: r.width == 0.2),
    ("ramp:height=0.05,length=1,x0=1", Ramp, lambda r: r.height_m == 0.05),
    ("sine_sweep:amplitude=0.01,lambda_start=2,lambda_end=0.5,x0=0,x1=10", SineSweep, lambda r: r.x1 == 10),
    ("stochastic:class=D,seed=4,n=50", StochasticRoad, lambda r: r.road_class == "D" and r.n_waves == 50),
    ("iso8608:class=a", StochasticRoad, lambda r: r.road_class == "A" and r.seed == 0),
    ("hydropulser_function:amplitude=0.002,frequency=8", HydropulserFunction, lambda r: r.frequency == 8),
])
def test_road_from_spec(spec, cls, check):
    r = road_from_spec(spec)
    assert isinstance(r, cls) and check(r)
    hash(tuple(sorted(r.describe().items())))


@pytest.mark.parametrize("spec, message", [
    ("plank:height=-0.01", "plank: height = -0.01 must be > 0"),
    ("pothole:depth=0", "pothole: depth = 0.0 must be > 0"),
    ("pothole:width=-1", "pothole: width = -1.0 must be >= 0"),
    ("ramp:length=0", "ramp: length = 0.0 must be > 0"),
    ("sine_sweep:lambda_end=0", "sine_sweep: lambda_end = 0.0 must be > 0"),
    ("sine_sweep:x0=5,x1=1", "sine_sweep: x1 = 1.0 must be > x0"),
    ("stochastic:class=Z", "stochastic: road_class = 'Z' must be an ISO 8608 class"),
    ("stochastic:seed=1.5", "seed = 1.5 must be an integer"),
    ("stochastic:n_min=0.5,n_max=0.1", "n_max = 0.1 must be > n_min"),
    ("hydropulser_function:frequency=-1", "frequency = -1.0 must be >= 0"),
    ("grid:x0=1", "grid needs file=PATH"),
    ("plank:height=abc", "height = 'abc' is not a number"),
    ("plank:file=x", "file = 'x' is not a number"),
])
def test_spec_errors(spec, message):
    with pytest.raises(ModelError, match=message.replace("(", r"\(").replace(".", r"\.")):
        road_from_spec(spec)


def _roads(tmp_path):
    H = np.random.default_rng(2).normal(0, 0.01, (7, 6))
    return [Ramp(x0=0.1, height_m=0.05, length=0.5), Plank(x0=0.3, length=0.2, edge=0.05),
            Pothole(x0=0.3, length=0.2, width=0.3, edge=0.05), SineSweep(x0=0.0, x1=2.0),
            StochasticRoad(road_class="E", n_waves=40), HydropulserFunction(amplitude=0.01, frequency=3.0),
            GridRoad(heights=H, dx=0.1, dy=0.1), GridRoad(heights=H, dx=0.1, dy=0.1, method="bspline")]


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_generated_c_matches_sx(tmp_path):
    """Each road's height, slopes, velocity and slope Jacobian, code-generated and compiled, as the SX."""
    cg = ca.CodeGenerator("roads.c")
    funcs = []
    for k, road in enumerate(_roads(tmp_path)):
        f, defaults = surface_function(road, f"road{k}")
        funcs.append((f, defaults))
        cg.add(f)
    cg.generate(str(tmp_path) + "/")
    so = tmp_path / "roads.so"
    res = subprocess.run(["gcc", "-shared", "-fPIC", "-O1", str(tmp_path / "roads.c"), "-o", str(so), "-lm"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[:2000]
    points = [(0.35, 0.12, 0.01), (0.33, 0.27, 0.2), (0.01, -0.4, 0.0), (0.62, 0.55, 0.3)]
    for f, defaults in funcs:
        ext = ca.external(f.name(), str(so))
        for x, y, t in points:
            a, b = f([x, y], t, defaults), ext([x, y], t, defaults)
            for ai, bi in zip(a, b):
                np.testing.assert_allclose(np.array(bi), np.array(ai), rtol=1e-12, atol=1e-14, err_msg=f.name())


@pytest.mark.parametrize("method", ["linear", "bspline"])
def test_grid_slope_jacobian_matches_finite_differences(method):
    """The Newton Jacobian needs d(slope)/d(position): bilinear has a cross term d2h/dxdy != 0."""
    H = np.random.default_rng(5).normal(0, 0.01, (5, 6))
    f, _ = surface_function(GridRoad(heights=H, dx=0.2, dy=0.1, method=method))
    q, d = np.array([0.25, 0.13]), 1e-6
    J = np.array(f(q, 0, [])[4])
    fd = np.column_stack([(np.array(ca.vertcat(*f(q + d * e, 0, [])[:3])) -
                           np.array(ca.vertcat(*f(q - d * e, 0, [])[:3]))).ravel() / (2 * d) for e in np.eye(2)])
    np.testing.assert_allclose(J, fd, atol=1e-6)
    if method == "linear":
        assert J[1, 1] == pytest.approx((H[2, 2] - H[1, 2] - H[2, 1] + H[1, 1]) / 0.02, rel=1e-9)
