"""The generated C of a whole tire (belt, sidewalls, Maxwell arms, sliders, rim contact, tread in contact)
against its symbolic model and finite differences."""
import numpy as np
import pytest

from ftcas.rigs.loading import load_deflection, press
from ftcas.tire.model import Tire
from helpers import ROOT

PASSENGER = ROOT / "models" / "passenger_205_55R16.tir"


def _dense(flat, values):
    out = np.zeros((flat.nx, flat.nx))
    out[np.repeat(np.arange(flat.nx), np.diff(flat.jac_rowptr)), flat.jac_colind] = values
    return out


@pytest.fixture(scope="module")
def loaded():
    tire = Tire.from_file(PASSENGER, segments=60, shapes=2, blocks=24, strips=8)
    d = load_deflection(tire, [4500.0])[0].deflection_m
    inst = press(tire, d, increments=8)
    rng = np.random.default_rng(5)
    v = rng.normal(scale=0.05, size=tire.flat.nq)
    u = tire.inputs(rim_pos_z=tire.unloaded_radius - d, rim_vel_x=3.0, rim_omega_y=10.0)
    return tire, inst, inst.x.copy(), v, u


def test_tire_residual_matches_the_symbolic_model(loaded):
    tire, inst, x, v, u = loaded
    f = tire.flat
    modes = inst.modes
    assert (modes[[i for i, n in enumerate(f.mode_names) if n.endswith(".contact")]] > 0).sum() > 20
    r_c, _ = inst.evaluate(x, v, u=u, modes=modes, t=0.1)
    r_sym = f.evaluate(x, v, u=u, m=modes, t=0.1)
    scale = np.abs(r_sym).max()
    np.testing.assert_allclose(r_c, r_sym, rtol=1e-10, atol=1e-11 * scale)


@pytest.mark.parametrize("h", [0.0, 2e-4])
def test_tire_jacobian_matches_finite_differences(loaded, h):
    tire, inst, x, v, u = loaded
    f = tire.flat
    modes = inst.modes
    rng = np.random.default_rng(int(h * 1e5))
    # columns of the belt nodes under the contact patch and a few others, every block of the Jacobian
    tread = f.layout("tread")
    touching = np.nonzero(modes[[i for i, n in enumerate(f.mode_names) if n.endswith(".contact")]] > 0)[0]
    nodes = np.unique(tread.xmap[touching, :4 + tire.params.shapes].ravel())
    cols = np.unique(np.concatenate([rng.choice(nodes, 12, replace=False), rng.choice(f.nx, 12, replace=False)]))
    for block, c in (("q", (1, 0, 0, 0, 0)), ("v", (0, 1, 0, 0, 0)), ("z", (0, 0, 0, 1, 0))):
        _, jac = inst.evaluate(x, v, u=u, modes=modes, t=0.1, c=c, h=h)
        J = _dense(f, jac)
        for k in cols:
            if block in ("q", "v") and k >= f.nq or block == "z" and not f.nq <= k < f.nq + f.nz:
                continue
            step = 1e-7
            xp, xm, vp, vm = x.copy(), x.copy(), v.copy(), v.copy()
            if block == "v":
                vp[k] += step
                vm[k] -= step
            else:
                xp[k] += step
                xm[k] -= step
            rp = inst.evaluate(xp, vp, u=u, modes=modes, t=0.1, h=h, jacobian=False)[0]
            rm = inst.evaluate(xm, vm, u=u, modes=modes, t=0.1, h=h, jacobian=False)[0]
            fd = (rp - rm) / (2 * step)
            scale = max(np.abs(J[:, k]).max(), 1.0)
            np.testing.assert_allclose(J[:, k], fd, rtol=1e-4, atol=1e-5 * scale,
                                       err_msg=f"column {k} ({f.var_names[k]}), d/d{block}, h={h}")


def test_fused_arrays_assemble_what_their_members_do(loaded):
    """The compiled step assembles the belt node's structure arrays (node, side wall, Maxwell arms, friction
    elements, links, joints) through one fused kernel: the same residual and step Jacobian as the arrays one
    by one (flatten with fuse=False), with the friction elements' modes read where they lie."""
    from ftcas.modeling.flat import flatten
    from ftcas.runtime.native import compile_model
    tire, inst, x, v, u = loaded
    f = tire.flat
    assert [lay.name for lay in f.fused] == ["belt+sidewall+maxwell+hysteresis+link+joint"]
    fused = f.fused[0]
    assert {f.arrays[i].name for i in fused.members} == {"belt", "sidewall", "maxwell", "hysteresis", "link", "joint"}
    assert all(f.arrays[i].role == 1 for i in fused.members) and fused.role == 2
    assert fused.kernel.nx == 3 * (4 + tire.params.shapes) + 4      # a node and its two neighbours, four states
    plain = flatten(tire.system, scheme=f.scheme, newton=f.newton, fuse=False)
    assert not plain.fused
    separate = compile_model(plain).instance()
    modes = inst.modes.copy()
    sliding = [i for i, n in enumerate(f.mode_names) if n.endswith("radial_sliding")]
    modes[sliding[::2]] = 1.0                        # some friction elements sliding: their modes matter
    for c in ((1.0, 0.7, 0.3, 1.0, 1.0), (0.5, 40.0, 1600.0, 0.2, 1.0)):
        r1, j1 = inst.evaluate(x, v, u=u, modes=modes, t=0.1, c=c, h=2e-4)
        r2, j2 = separate.evaluate(x, v, u=u, modes=modes, t=0.1, c=c, h=2e-4)
        np.testing.assert_allclose(r1, r2, rtol=1e-12, atol=1e-13 * np.abs(r2).max())
        np.testing.assert_allclose(j1, j2, rtol=1e-12, atol=1e-13 * np.abs(j2).max())


def test_fused_outputs_are_their_members_outputs(loaded):
    """The members that feed global outputs (the side wall, Maxwell arms and friction elements: the hub wrench)
    take their outputs from the fused kernel, one call a node: every per-element and global output equals the
    unfused model's, with all outputs recorded and with the hub wrench alone (the benchmark's and a vehicle
    host's case), and with friction elements sliding."""
    from ftcas.modeling.flat import flatten
    from ftcas.runtime.native import compile_model
    tire, inst, x, v, u = loaded
    f = tire.flat
    fused = f.fused[0]
    by_fused = {f.arrays[i].name for i in fused.members if f.arrays[i].y_from == len(f.arrays)}
    assert by_fused == {"sidewall", "maxwell", "hysteresis"}           # the members that the hub wrench sums
    assert len(fused.kernel.output_names) == sum(len(f.layout(n).kernel.output_names) for n in by_fused)
    plain = flatten(tire.system, scheme=f.scheme, newton=f.newton, fuse=False)
    separate = compile_model(plain).instance()
    modes = inst.modes.copy()
    sliding = [i for i, n in enumerate(f.mode_names) if n.endswith("radial_sliding")]
    modes[sliding[::2]] = 1.0
    hub = [n for n in f.global_output_names if n.startswith("hub_")]
    for one in (inst, separate):
        one.reset(t=0.1, x=x, v=v, modes=modes, u=u)
        one.initialize()
    y1, g1 = inst.outputs()
    y2, g2 = separate.outputs()
    np.testing.assert_allclose(y1, y2, rtol=1e-12, atol=1e-12 * np.abs(y2).max())
    np.testing.assert_allclose(g1, g2, rtol=1e-12, atol=1e-12 * np.abs(g2).max())
    assert np.abs(g1[[f.global_output_names.index(n) for n in hub]]).max() > 1000.0     # the tire is loaded
    # one step with the hub wrench alone recorded: the same wrench
    r1 = inst.simulate(1, 2e-4, u=u, record_x=False, record_outputs=hub)
    r2 = separate.simulate(1, 2e-4, u=u, record_x=False, record_outputs=hub)
    for n in hub:
        np.testing.assert_allclose(r1.output(n), r2.output(n), rtol=1e-9, atol=1e-6)


def test_rows_jacobian_is_the_jacobian_in_the_mode_rows(loaded):
    """The fix rows' own kernel (Kernel.rows_jac: the step Jacobian's entries in the rows that depend on
    modes, the friction sliders') gives exactly eval's J entries there, at a loaded tire's node with its
    friction elements sticking and sliding, and covers every entry of those rows; the kernels without such
    rows have none."""
    tire, inst, x, v, u = loaded
    f = tire.flat
    for k in f.c_kernels:
        assert (k.rows_jac is None) == (not k.mode_rows)
    arrays = [lay for lay in f.c_arrays if lay.kernel.mode_rows]
    assert {lay.name for lay in arrays} >= {"belt+sidewall+maxwell+hysteresis+link+joint"}
    c = np.array([1.0, 5e3, 1e7, 1.0, 1.0, 2e-4])        # an integrator's coefficients and h
    for lay in arrays:
        k = lay.kernel
        rows = np.asarray(k.eval.sparsity_out(1).row())
        entries = np.asarray(k.rows_jac_entries)
        assert set(rows[entries]) == set(k.mode_rows)
        assert np.count_nonzero(np.isin(rows, k.mode_rows)) == len(entries)
        e = 7
        xl = x[lay.xmap[e]]
        for sliding in (0.0, 1.0):
            # sliding, or sticking at a held position
            modes = np.array([sliding if n.endswith("_sliding") else 1.0 if n.endswith("_valid") else 1e-3
                              for n in k.mode_names])
            args = [xl[:k.nq], v[lay.xmap[e, :k.nq]], np.zeros(k.nq), xl[k.nq:k.nq + k.nz], xl[k.nq + k.nz:],
                    modes, u[lay.umap], lay.params[e], 0.1, c]
            full = np.asarray(k.eval(*args)[1].nonzeros()).ravel()
            assert np.isfinite(full[entries]).all() and np.abs(full[entries]).max() > 0
            np.testing.assert_array_equal(np.asarray(k.rows_jac(*args)).ravel(), full[entries])
