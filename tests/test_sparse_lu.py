"""Fixed-pattern sparse LU: symbolic analysis (Python) against the C factor/solve."""
from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np
import pytest

from ftcas.runtime.build import build_shared
from ftcas.runtime.sparse_lu import ORDERINGS, LUPattern, analyse, ring_pattern

CODEGEN = Path(__file__).resolve().parents[1] / "codegen"
FTCAS_LU_OK = 0
FTCAS_LU_SINGULAR = 1
ORDERS = ("natural", "rcm", "leaves-rcm", "amd", "auto")
RTOL = 1e-12

_IP = ctypes.POINTER(ctypes.c_int)
_DP = ctypes.POINTER(ctypes.c_double)


class _CPattern(ctypes.Structure):
    _fields_ = [("n", ctypes.c_int), ("nnz_a", ctypes.c_int), ("nnz_lu", ctypes.c_int),
                ("rowptr", _IP), ("colind", _IP), ("diag", _IP), ("perm", _IP), ("a2lu", _IP)]


def _lu_library(*flags: str):
    sources = {name: (CODEGEN / name).read_text() for name in ("ftcas_lu.c", "ftcas_lu.h")}
    res = build_shared(sources, "ftcas_lu_test", extra_flags=("-Wextra", "-Werror", *flags))
    lib = ctypes.CDLL(str(res.library))
    lib.ftcas_lu_factor.restype = ctypes.c_int
    lib.ftcas_lu_factor.argtypes = [ctypes.POINTER(_CPattern), _DP, _DP, _IP, ctypes.c_double, _IP]
    lib.ftcas_lu_solve.restype = None
    lib.ftcas_lu_solve.argtypes = [ctypes.POINTER(_CPattern), _DP, _DP, _DP]
    lib.ftcas_lu_plan_size.restype = ctypes.c_long
    lib.ftcas_lu_plan_size.argtypes = [ctypes.POINTER(_CPattern), _IP]
    lib.ftcas_lu_plan_build.restype = None
    lib.ftcas_lu_plan_build.argtypes = [ctypes.POINTER(_CPattern), _IP, _IP]
    lib.ftcas_lu_planned_size.restype = ctypes.c_long
    lib.ftcas_lu_planned_size.argtypes = [ctypes.POINTER(_CPattern), _IP]
    lib.ftcas_lu_factor_planned.restype = ctypes.c_int
    lib.ftcas_lu_factor_planned.argtypes = [ctypes.POINTER(_CPattern), _IP, _DP, _DP, _DP, ctypes.c_double, _IP]
    lib.ftcas_lu_solve_planned.restype = None
    lib.ftcas_lu_solve_planned.argtypes = [ctypes.POINTER(_CPattern), _IP, _DP, _DP, _DP, _DP]
    return lib


@pytest.fixture(scope="module")
def lu_library():
    return _lu_library()


@pytest.fixture(scope="module", params=["plain", "planned"])
def clib(request, lu_library):
    """The library and which factor/solve pair to use: every numeric test runs on both (the step
    driver uses the planned one)."""
    return lu_library, request.param


class LU:
    """ctypes wrapper owning the pattern arrays and the caller-supplied workspace."""

    def __init__(self, clib, pat: LUPattern):
        (self.lib, self.mode), self.pat = clib, pat
        self._keep = [np.ascontiguousarray(a, dtype=np.int32)
                      for a in (pat.rowptr, pat.colind, pat.diag, pat.perm, pat.a2lu)]
        ptrs = [a.ctypes.data_as(_IP) for a in self._keep]
        self.c = _CPattern(pat.n, pat.nnz_a, pat.nnz_lu, *ptrs)
        self.lu = np.full(pat.nnz_lu, np.nan)                 # garbage on purpose
        self.iwork = np.full(pat.n, -123456, dtype=np.int32)  # garbage on purpose
        self.work = np.full(pat.n, np.nan)
        self.inv_pivot = np.full(pat.n, np.nan)
        if self.mode == "planned":
            size = self.lib.ftcas_lu_plan_size(ctypes.byref(self.c), self.iwork.ctypes.data_as(_IP))
            self.plan = np.full(size, -99, dtype=np.int32)
            self.lib.ftcas_lu_plan_build(ctypes.byref(self.c), self.plan.ctypes.data_as(_IP),
                                         self.iwork.ctypes.data_as(_IP))
            # the factors and the solve's chunked copy of them
            self.lu = np.full(self.lib.ftcas_lu_planned_size(ctypes.byref(self.c), self.plan.ctypes.data_as(_IP)),
                              np.nan)

    def factor(self, a, tol=1e-14, want_index=True):
        a = np.ascontiguousarray(a, dtype=np.float64)
        assert a.size == self.pat.nnz_a
        bad = ctypes.c_int(-7)
        bad_arg = ctypes.byref(bad) if want_index else None
        if self.mode == "planned":
            rc = self.lib.ftcas_lu_factor_planned(ctypes.byref(self.c), self.plan.ctypes.data_as(_IP),
                                                  a.ctypes.data_as(_DP), self.lu.ctypes.data_as(_DP),
                                                  self.inv_pivot.ctypes.data_as(_DP), tol, bad_arg)
        else:
            rc = self.lib.ftcas_lu_factor(ctypes.byref(self.c), a.ctypes.data_as(_DP), self.lu.ctypes.data_as(_DP),
                                          self.iwork.ctypes.data_as(_IP), tol, bad_arg)
        return rc, bad.value

    def solve(self, b):
        x = np.array(b, dtype=np.float64, copy=True)
        if self.mode == "planned":
            self.lib.ftcas_lu_solve_planned(ctypes.byref(self.c), self.plan.ctypes.data_as(_IP),
                                            self.lu.ctypes.data_as(_DP), self.inv_pivot.ctypes.data_as(_DP),
                                            x.ctypes.data_as(_DP), self.work.ctypes.data_as(_DP))
        else:
            self.lib.ftcas_lu_solve(ctypes.byref(self.c), self.lu.ctypes.data_as(_DP), x.ctypes.data_as(_DP),
                                    self.work.ctypes.data_as(_DP))
        return x


# ----------------------------------------------------------------------------------------- helpers


def csr_of(dense_mask, rng=None, shuffle=False):
    """CSR pattern of a boolean mask; with shuffle, columns within each row in random order."""
    n = dense_mask.shape[0]
    indptr = np.zeros(n + 1, dtype=np.int64)
    indptr[1:] = np.cumsum(dense_mask.sum(axis=1))
    rows = []
    for i in range(n):
        c = np.flatnonzero(dense_mask[i])
        rows.append(rng.permutation(c) if shuffle else c)
    indices = np.concatenate(rows).astype(np.int64) if rows else np.zeros(0, dtype=np.int64)
    return indptr, indices


def values_from(dense, indptr, indices):
    rows = np.repeat(np.arange(indptr.size - 1), np.diff(indptr))
    return dense[rows, indices].copy()


def dense_from(n, indptr, indices, a):
    D = np.zeros((n, n))
    rows = np.repeat(np.arange(n), np.diff(indptr))
    np.add.at(D, (rows, indices), a)
    return D


def random_dominant(rng, n, density, symmetric_pattern=False):
    mask = rng.random((n, n)) < density
    if symmetric_pattern:
        mask |= mask.T
    np.fill_diagonal(mask, True)
    A = np.where(mask, rng.uniform(-1.0, 1.0, (n, n)), 0.0)
    np.fill_diagonal(A, 0.0)
    A[np.arange(n), np.arange(n)] = (np.abs(A).sum(axis=1) + 0.5) * rng.choice([-1.0, 1.0], n)
    return A, mask


def assert_solves(lu, A, rng, nrhs=3):
    for _ in range(nrhs):
        b = rng.standard_normal(A.shape[0])
        x = lu.solve(b)
        ref = np.linalg.solve(A, b)
        err = np.linalg.norm(x - ref, np.inf) / np.linalg.norm(ref, np.inf)
        assert err <= RTOL, err


def brute_fill(n, indptr, indices, perm):
    """Structural no-pivot elimination of P A P^T on a dense boolean matrix."""
    M = np.zeros((n, n), dtype=bool)
    rows = np.repeat(np.arange(n), np.diff(indptr))
    M[rows, indices] = True
    M[np.arange(n), np.arange(n)] = True
    B = M[np.ix_(perm, perm)]
    for k in range(n):
        r = np.flatnonzero(B[k + 1:, k]) + k + 1
        c = np.flatnonzero(B[k, k + 1:]) + k + 1
        B[np.ix_(r, c)] = True
    return B


def filled_mask(pat):
    F = np.zeros((pat.n, pat.n), dtype=bool)
    rows = np.repeat(np.arange(pat.n), np.diff(pat.rowptr))
    F[rows, pat.colind] = True
    return F


def check_invariants(pat, indptr, indices):
    n = pat.n
    for arr in (pat.rowptr, pat.colind, pat.diag, pat.perm, pat.a2lu):
        assert arr.dtype == np.int32
    assert pat.rowptr[0] == 0 and pat.rowptr[-1] == pat.nnz_lu
    assert np.array_equal(np.sort(pat.perm), np.arange(n))
    assert pat.nnz_a == indices.size
    rows = np.repeat(np.arange(n), np.diff(pat.rowptr))
    for i in range(n):
        seg = pat.colind[pat.rowptr[i]:pat.rowptr[i + 1]]
        assert np.all(np.diff(seg) > 0)
    assert np.array_equal(pat.colind[pat.diag], np.arange(n))
    assert np.array_equal(rows[pat.diag], np.arange(n))
    pinv = np.argsort(pat.perm)
    orows = np.repeat(np.arange(n), np.diff(indptr))
    assert np.array_equal(rows[pat.a2lu], pinv[orows])
    assert np.array_equal(pat.colind[pat.a2lu], pinv[indices])


# ----------------------------------------------------------------------------------------- symbolic


def test_fill_is_exact_against_dense_structural_elimination():
    rng = np.random.default_rng(1)
    for trial in range(60):
        n = int(rng.integers(1, 30))
        mask = rng.random((n, n)) < rng.uniform(0.03, 0.3)
        indptr, indices = csr_of(mask, rng, shuffle=True)
        for order in ORDERS:
            pat = analyse(n, indptr, indices, order)
            check_invariants(pat, indptr, indices)
            assert np.array_equal(filled_mask(pat), brute_fill(n, indptr, indices, pat.perm)), (trial, order)


def test_flops_of_dense_matrix():
    n = 9
    indptr, indices = csr_of(np.ones((n, n), dtype=bool))
    pat = analyse(n, indptr, indices, "natural")
    assert pat.nnz_lu == n * n
    assert pat.flops() == sum(m * m + m for m in range(n))


def test_ring_auto_picks_cheapest_ordering():
    n, indptr, indices = ring_pattern(80, 11)
    assert n == 880 and indices.size == 880 * 55
    pats = {o: analyse(n, indptr, indices, o) for o in ("natural", "rcm", "amd")}
    auto = analyse(n, indptr, indices, "auto")
    assert auto.flops() == min(p.flops() for p in pats.values())
    assert auto.ordering in pats
    assert np.array_equal(auto.colind, pats[auto.ordering].colind)
    # the minimum degree ordering must clearly beat natural order where that is poor
    n2, ip2, ix2 = grid_pattern(30)
    assert analyse(n2, ip2, ix2, "amd").flops() < 0.5 * analyse(n2, ip2, ix2, "natural").flops()
    assert analyse(n2, ip2, ix2, "mindegree").ordering == "amd"


def ring_with_leaves(nblocks, b, leaves):
    """The block-cyclic ring (reach 1) with `leaves` extra unknowns per block, each coupled to two of its block's
    unknowns only (a tire node's side-wall sliders and dampers to its u and w), numbered after its block."""
    n = nblocks * (b + leaves)
    mask = np.eye(n, dtype=bool)
    node = lambda i: np.arange(i * (b + leaves), i * (b + leaves) + b)  # noqa: E731
    for i in range(nblocks):
        for j in (i - 1, i, i + 1):
            mask[np.ix_(node(i), node(j % nblocks))] = True
        for k in range(leaves):
            leaf = i * (b + leaves) + b + k
            mask[leaf, node(i)[:2]] = mask[node(i)[:2], leaf] = True
    return n, *csr_of(mask)


def solve_tiles(lib, pat):
    """Tiles of the planned solve's copy of the factors (ftcas_lu.c: four rows by four columns each)."""
    lu = LU((lib, "planned"), pat)
    nb = pat.n // 4
    return int(lu.plan[pat.n + 1 + 2 * nb])


def test_leaves_first_are_eliminated_without_fill(lu_library):
    from ftcas.runtime.sparse_lu import _simplicial_set, _symmetrised
    n, indptr, indices = ring_with_leaves(30, 7, 4)
    rows = np.repeat(np.arange(n), np.diff(indptr))
    S = _symmetrised(n, rows, np.asarray(indices))
    leaves = _simplicial_set(S)
    dense = S.toarray().astype(bool)
    # each chosen leaf's neighbours are coupled with each other, and no two leaves are neighbours
    for v in leaves:
        nb = np.flatnonzero(dense[v])
        assert np.all(dense[np.ix_(nb, nb)] | np.eye(nb.size, dtype=bool))
    assert not dense[np.ix_(leaves, leaves)].any()
    assert leaves.size == 30 * 4          # exactly the sliders: a ring unknown's neighbours are not a clique
    pats = {o: analyse(n, indptr, indices, o) for o in ("rcm", "leaves-rcm")}
    leaf_rows = np.arange(leaves.size)    # ordered first
    lr = pats["leaves-rcm"]
    check_invariants(lr, indptr, indices)
    # no fill: the filled pattern of the leaves' rows and columns is the matrix's own
    pinv = np.argsort(lr.perm)
    original = np.zeros((n, n), dtype=bool)
    original[pinv[rows], pinv[np.asarray(indices)]] = True
    filled = filled_mask(lr)
    assert np.array_equal(filled[leaf_rows], original[leaf_rows])
    assert np.array_equal(filled[:, leaf_rows], original[:, leaf_rows])
    assert lr.flops() <= pats["rcm"].flops() and lr.nnz_lu <= pats["rcm"].nnz_lu
    # RCM numbers the leaves among the ring's rows, with gaps in their neighbours' rows: more tiles
    tiles = {o: solve_tiles(lu_library, p) for o, p in pats.items()}
    assert tiles["leaves-rcm"] < 0.9 * tiles["rcm"], tiles
    auto = analyse(n, indptr, indices, "auto")
    assert auto.ordering == "leaves-rcm" and np.array_equal(auto.perm, lr.perm)


def grid_pattern(m):
    """5-point Laplacian pattern on an m x m grid."""
    n = m * m
    mask = np.eye(n, dtype=bool)
    for i in range(m):
        for j in range(m):
            k = i * m + j
            if j + 1 < m:
                mask[k, k + 1] = mask[k + 1, k] = True
            if i + 1 < m:
                mask[k, k + m] = mask[k + m, k] = True
    indptr, indices = csr_of(mask)
    return n, indptr, indices


@pytest.mark.parametrize("indptr, indices, match", [
    ([0, 1, 2, 3], [0, 1, 3], "out of range"),
    ([0, 1, 2, 3], [0, -1, 2], "out of range"),
    ([0, 1, 2], [0, 1], "n\\+1"),
    ([0, 1, 2, 3, 3], [0, 1, 2], "n\\+1"),
    ([1, 1, 2, 3], [0, 1, 2], "indptr\\[0\\]"),
    ([0, 2, 1, 3], [0, 1, 2], "non-decreasing"),
    ([0, 1, 2, 4], [0, 1, 2], "len\\(indices\\)"),
    ([0, 1, 2, 3], [0.0, 1.0, 2.0], "integers"),
])
def test_analyse_rejects_bad_patterns(indptr, indices, match):
    with pytest.raises(ValueError, match=match):
        analyse(3, np.asarray(indptr), np.asarray(indices))


def test_analyse_rejects_bad_arguments():
    with pytest.raises(ValueError, match="ordering"):
        analyse(2, [0, 1, 2], [0, 1], ordering="metis")
    with pytest.raises(ValueError, match="n must be"):
        analyse(0, [0], [])
    assert set(ORDERS) <= set(ORDERINGS)


# ----------------------------------------------------------------------------------------- numeric


@pytest.mark.parametrize("order", ORDERS)
def test_random_unsymmetric_dominant(clib, order):
    rng = np.random.default_rng(2)
    # (3, 4, 5: about one solve chunk, FTCAS_LU_CHUNK = 4)
    for n, density in ((2, 0.5), (3, 0.7), (4, 0.7), (5, 0.6), (7, 0.4), (40, 0.1), (200, 0.02)):
        A, mask = random_dominant(rng, n, density)
        indptr, indices = csr_of(mask, rng, shuffle=True)
        pat = analyse(n, indptr, indices, order)
        lu = LU(clib, pat)
        assert lu.factor(values_from(A, indptr, indices)) == (FTCAS_LU_OK, -7)
        assert_solves(lu, A, rng)
        # new values on the same pattern (one Newton iteration later), workspace reused
        A2, _ = random_dominant(rng, n, 1.0)
        A2 = np.where(mask, A2, 0.0)
        A2[np.arange(n), np.arange(n)] = np.abs(A2).sum(axis=1) + 1.0
        assert lu.factor(values_from(A2, indptr, indices))[0] == FTCAS_LU_OK
        assert_solves(lu, A2, rng, nrhs=1)


@pytest.mark.parametrize("nblocks, b", [(12, 3), (80, 11), (360, 5)])
def test_ring_pattern_random_values(clib, nblocks, b):
    rng = np.random.default_rng(3)
    n, indptr, indices = ring_pattern(nblocks, b)
    A = dense_from(n, indptr, indices, rng.uniform(-1.0, 1.0, indices.size))
    A[np.arange(n), np.arange(n)] += np.abs(A).sum(axis=1) * 0.75 + 0.1   # not fully dominant
    a = values_from(A, indptr, indices)
    for order in ("auto", "rcm") if n < 1000 else ("auto",):
        lu = LU(clib, analyse(n, indptr, indices, order))
        assert lu.factor(a)[0] == FTCAS_LU_OK
        assert_solves(lu, A, rng, nrhs=2)


def test_unsorted_columns_and_duplicates(clib):
    rng = np.random.default_rng(4)
    n = 30
    A, mask = random_dominant(rng, n, 0.15)
    ip_sorted, ix_sorted = csr_of(mask)
    ip_shuf, ix_shuf = csr_of(mask, rng, shuffle=True)
    p1 = analyse(n, ip_sorted, ix_sorted, "amd")
    p2 = analyse(n, ip_shuf, ix_shuf, "amd")
    assert np.array_equal(p1.colind, p2.colind) and np.array_equal(p1.perm, p2.perm)
    lu = LU(clib, p2)
    assert lu.factor(values_from(A, ip_shuf, ix_shuf))[0] == FTCAS_LU_OK
    assert_solves(lu, A, rng)

    # a repeated (i, j) entry adds up, as in scipy.sparse
    rows = np.repeat(np.arange(n), np.diff(ip_shuf))
    halves = values_from(A, ip_shuf, ix_shuf) / 2.0
    order = np.argsort(np.concatenate([rows, rows]), kind="stable")
    ix_dup = np.concatenate([ix_shuf, ix_shuf])[order]
    a_dup = np.concatenate([halves, halves])[order]
    ip_dup = 2 * ip_shuf
    pat = analyse(n, ip_dup, ix_dup, "rcm")
    assert pat.nnz_a == 2 * ix_shuf.size
    lu = LU(clib, pat)
    assert lu.factor(a_dup)[0] == FTCAS_LU_OK
    assert_solves(lu, A, rng, nrhs=1)


def test_missing_diagonal_entries(clib):
    """Saddle-point matrix [[D, B^T], [B, 0]]: the pattern lacks the lower diagonal; the
    added diagonal positions get their values from fill, so natural order factors it."""
    rng = np.random.default_rng(5)
    m, k = 12, 4
    D = np.diag(rng.uniform(2.0, 3.0, m))
    Bc = np.zeros((k, m))
    for r in range(k):
        Bc[r, rng.choice(m, 3, replace=False)] = rng.uniform(0.5, 1.5, 3)
        Bc[r, r] = 1.0    # full row rank
    A = np.block([[D, Bc.T], [Bc, np.zeros((k, k))]])
    n = m + k
    mask = A != 0.0
    assert not mask[np.arange(m, n), np.arange(m, n)].any()
    indptr, indices = csr_of(mask, rng, shuffle=True)
    a = values_from(A, indptr, indices)
    pat = analyse(n, indptr, indices, "natural")
    assert pat.nnz_a == indices.size            # only the given entries are mapped
    check_invariants(pat, indptr, indices)
    lu = LU(clib, pat)
    assert lu.factor(a) == (FTCAS_LU_OK, -7)
    assert_solves(lu, A, rng)

    # orderings are value-blind: any of them either works or reports a constraint row
    for order in ("rcm", "amd", "auto"):
        lu = LU(clib, analyse(n, indptr, indices, order))
        rc, bad = lu.factor(a)
        if rc == FTCAS_LU_OK:
            assert_solves(lu, A, rng, nrhs=1)
        else:
            assert rc == FTCAS_LU_SINGULAR and m <= bad < n

    # a 2x2 whose only pivot comes from fill: [[1, 2], [3, .]] -> u11 = -6
    A2 = np.array([[1.0, 2.0], [3.0, 0.0]])
    lu = LU(clib, analyse(2, [0, 2, 3], [1, 0, 0], "natural"))
    assert lu.factor([2.0, 1.0, 3.0])[0] == FTCAS_LU_OK
    assert_solves(lu, A2, rng, nrhs=1)


def test_n_equals_one(clib):
    rng = np.random.default_rng(6)
    for order in ORDERS:
        lu = LU(clib, analyse(1, [0, 1], [0], order))
        assert lu.factor([4.0]) == (FTCAS_LU_OK, -7)
        np.testing.assert_allclose(lu.solve([2.0]), [0.5], rtol=RTOL)
        assert_solves(lu, np.array([[4.0]]), rng, nrhs=1)
        assert lu.factor([0.0]) == (FTCAS_LU_SINGULAR, 0)
    empty = LU(clib, analyse(1, [0, 0], [], "auto"))    # diagonal added, value 0
    assert empty.pat.nnz_lu == 1 and empty.pat.nnz_a == 0
    assert empty.factor([]) == (FTCAS_LU_SINGULAR, 0)


@pytest.mark.parametrize("order", ORDERS)
def test_singular_zero_row(clib, order):
    rng = np.random.default_rng(7)
    n = 25
    A, mask = random_dominant(rng, n, 0.2, symmetric_pattern=True)
    z = 11
    # zero values on a present pattern row
    indptr, indices = csr_of(mask, rng, shuffle=True)
    a = values_from(A, indptr, indices)
    a[indptr[z]:indptr[z + 1]] = 0.0
    lu = LU(clib, analyse(n, indptr, indices, order))
    assert lu.factor(a) == (FTCAS_LU_SINGULAR, z)
    assert lu.factor(a, tol=0.0) == (FTCAS_LU_SINGULAR, z)
    assert lu.factor(a, want_index=False)[0] == FTCAS_LU_SINGULAR     # bad_index may be NULL
    # a row absent from the pattern altogether (its diagonal is added, value 0)
    mask2 = mask.copy()
    mask2[z, :] = False
    indptr, indices = csr_of(mask2, rng, shuffle=True)
    lu = LU(clib, analyse(n, indptr, indices, order))
    assert lu.factor(values_from(A, indptr, indices)) == (FTCAS_LU_SINGULAR, z)


@pytest.mark.parametrize("order", ORDERS)
def test_singular_duplicated_row(clib, order):
    rng = np.random.default_rng(8)
    n = 20
    A, mask = random_dominant(rng, n, 0.25)
    i, j = 3, 14
    A[j] = A[i]
    mask[j] = mask[i]
    indptr, indices = csr_of(mask, rng, shuffle=True)
    pat = analyse(n, indptr, indices, order)
    pinv = np.argsort(pat.perm)
    later = i if pinv[i] > pinv[j] else j    # the first one is a fine pivot row
    lu = LU(clib, pat)
    assert lu.factor(values_from(A, indptr, indices), tol=1e-10) == (FTCAS_LU_SINGULAR, later)


@pytest.mark.parametrize("bad_value", [np.nan, np.inf, -np.inf])
def test_non_finite_entry(clib, bad_value):
    rng = np.random.default_rng(9)
    n = 30
    A, mask = random_dominant(rng, n, 0.15)
    indptr, indices = csr_of(mask, rng, shuffle=True)
    rows = np.repeat(np.arange(n), np.diff(indptr))
    for order in ORDERS:
        pat = analyse(n, indptr, indices, order)
        for q in (int(np.flatnonzero(rows != indices)[5]),          # off-diagonal entry
                  int(np.flatnonzero((rows == indices) & (rows == 17))[0])):   # a pivot
            a = values_from(A, indptr, indices)
            a[q] = bad_value
            lu = LU(clib, pat)
            assert lu.factor(a) == (FTCAS_LU_SINGULAR, rows[q]), (order, q)


def _dominant_on(rng, n, indptr, indices):
    """A diagonally dominant matrix on the pattern: dense, its LU pattern ("auto") and its CSR values."""
    A = dense_from(n, indptr, indices, rng.uniform(-1.0, 1.0, len(indices)))
    A[np.arange(n), np.arange(n)] += np.abs(A).sum(axis=1) + 0.1
    return A, analyse(n, indptr, indices, "auto"), values_from(A, indptr, indices)


def test_planned_factors_equal_plain_ones(lu_library):
    """The plan regroups the same updates into dense runs: the factors agree to rounding, on the ring
    pattern of a tire (long runs) and a scattered random one (runs of one)."""
    rng = np.random.default_rng(8)
    cases = [ring_pattern(80, 11), ring_pattern(7, 2)]
    A, mask = random_dominant(rng, 60, 0.08)
    cases.append((60, *csr_of(mask, rng, shuffle=True)))
    for n, indptr, indices in cases:
        A, pat, a = _dominant_on(rng, n, indptr, indices)
        plain, planned = LU((lu_library, "plain"), pat), LU((lu_library, "planned"), pat)
        assert plain.factor(a)[0] == planned.factor(a)[0] == FTCAS_LU_OK
        # (the planned lu continues with the solve's chunked copy of the factors)
        np.testing.assert_allclose(planned.lu[:pat.nnz_lu], plain.lu, rtol=1e-12, atol=1e-14 * np.abs(plain.lu).max())
        b = rng.normal(size=n)
        np.testing.assert_allclose(planned.solve(b), plain.solve(b), rtol=1e-11, atol=1e-13)


def test_vector_solves_give_the_scalar_loops_bits(lu_library):
    """The planned solve's blocks of four rows run as four-lane vectors where the compiler has vector types
    (GCC, Clang: two SSE2 pairs on x86-64), in one AVX2 quadruple in the build an x86-64 processor with AVX2
    runs, and as four doubles one after the other elsewhere: the same products and partial sums in the same
    order, so the same bits, on tire ring patterns (880 and 427 unknowns: three rows before the first block)
    and scattered ones (60, 62)."""
    scalar_library = _lu_library("-DFTCAS_NO_VECTOR")
    two_lane_library = _lu_library("-DFTCAS_NO_AVX2")
    rng = np.random.default_rng(11)
    A, mask = random_dominant(rng, 60, 0.08)
    A2, mask2 = random_dominant(rng, 62, 0.08)
    for n, indptr, indices in (ring_pattern(80, 11), ring_pattern(61, 7), (60, *csr_of(mask, rng, shuffle=True)),
                               (62, *csr_of(mask2, rng, shuffle=True))):
        A, pat, a = _dominant_on(rng, n, indptr, indices)
        vector, two_lane, scalar = (LU((lib, "planned"), pat) for lib in (lu_library, two_lane_library, scalar_library))
        assert vector.factor(a)[0] == two_lane.factor(a)[0] == scalar.factor(a)[0] == FTCAS_LU_OK
        for _ in range(3):
            b = rng.normal(size=n)
            x = vector.solve(b)
            assert np.array_equal(x, scalar.solve(b))
            assert np.array_equal(x, two_lane.solve(b))
            np.testing.assert_allclose(A @ x, b, rtol=1e-10, atol=1e-12)
