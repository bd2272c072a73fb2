"""Symbolic analysis for the fixed-pattern sparse LU in ``codegen/ftcas_lu.c``.

The implicit step Jacobian has a pattern fixed at generation time and values that change
every Newton iteration, so the ordering and the complete fill pattern are computed once,
here, and the C side only does numeric row-by-row elimination over that pattern with no
pivoting, no allocation and no global state.

``analyse(n, indptr, indices, ordering)`` returns an :class:`LUPattern` whose arrays map
one-to-one onto the ``ftcas_lu_pattern`` struct.  The orderings are chosen from the
symmetrised pattern only (values are unknown here), so a row whose diagonal is structurally
zero can still meet a zero pivot; the step matrix always has a full diagonal.

Measured fill (nnz_lu, the filled pattern of P A P^T including the diagonal) and flops
(multiply-adds of one factorisation, see :meth:`LUPattern.flops`) on the block-cyclic ring
pattern: N dense blocks of b DOFs, block i coupled densely to blocks i+-1 and i+-2 (mod N):

    N = 80,  b = 11  (n = 880,  nnz_a = 48 400)
        natural   nnz_lu =  84 700   flops = 2 084 940
        rcm       nnz_lu =  89 056   flops = 2 324 520
        amd       nnz_lu =  84 700   flops = 2 084 940   (same fill as natural)
        auto  ->  natural (ties go to the simplest ordering)
    N = 360, b = 5   (n = 1800, nnz_a = 45 000)
        natural   nnz_lu =  80 500   flops =   906 900
        rcm       nnz_lu =  84 900   flops = 1 016 900
        amd       nnz_lu =  80 500   flops =   906 900   (same fill as natural)
        auto  ->  natural

A tire's belt ring carries leaves besides: the side walls' friction sliders and Maxwell dampers of each
node, coupled only to belt unknowns that are coupled with each other. RCM puts them among the belt's rows,
where no two of them fill in with each other, and the rows around them have gaps: the solve's tiles of four
columns (ftcas_lu.c) hold 1.5 times the factors' entries. "leaves-rcm" eliminates them first (no fill) and
orders the rest by RCM: the default tire at 60 segments x 3 shapes, 660 unknowns: nnz_lu 23 462 -> 23 082,
flops 304 050 -> 292 828, tiles 1.50 -> 1.15 times the factors' entries, the planned solve 6.2 -> 4.9 us; at
240 segments 1.53 -> 1.16 and 27.0 -> 20.2 us; 80 x 7 (the benchmark's standard set) 1.32 -> 1.08 and
15.3 -> 12.8 us (seventeenth session).

Natural order suits a ring: a band of half-width 3b-1 plus a border of 2b columns/rows for
the wrap-around couplings, i.e. fill O(n b) and flops O(n b^2).  Minimum degree, after its
first pivot, walks round the ring block by block and ends up with exactly the same fill.
RCM folds the ring into a plain band with no border but about twice the half-width (65
vs 32 for b = 11, 29 vs 14 for b = 5): 5-12 % more fill and flops.  On meshes with real
separators the minimum degree ordering is what matters (5-point 60x60 grid: natural
428 518 / 12.9 M flops, rcm 295 060 / 6.8 M, amd 107 790 / 1.87 M; SuperLU's MMD on A+A^T
gives 104 830).

analyse() wall time (2-core container, CPython 3.11, numpy 2.4, best of 3; "auto" runs
all three orderings and the symbolic factorisation of each, abandoning a candidate as soon
as its flops exceed the best so far):
    ring N = 80,  b = 11 (n =  880, nnz_a =  48 400)   auto 0.07 s
    ring N = 360, b = 5  (n = 1800, nnz_a =  45 000)   auto 0.10 s
    ring N = 500, b = 8  (n = 4000, nnz_a = 160 000)   auto 0.34 s (natural 0.09, amd 0.16)
    random pattern n = 4000, nnz_a = 148 000 (worst case: nnz_lu = 12.4 M)   auto 2.3 s
"""
from __future__ import annotations

import heapq
import operator
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

ORDERINGS = ("natural", "rcm", "leaves-rcm", "amd", "mindegree", "auto")
_INT32_MAX = np.iinfo(np.int32).max


@dataclass(frozen=True, eq=False)
class LUPattern:
    """Static data of one fixed-pattern LU, laid out as the C struct ``ftcas_lu_pattern``."""

    n: int
    rowptr: np.ndarray   # n+1, CSR of the filled pattern of P A P^T
    colind: np.ndarray   # nnz_lu, sorted within each row
    diag: np.ndarray     # n, position of (k, k) within colind
    perm: np.ndarray     # n, perm[k] = original index of permuted row/column k
    a2lu: np.ndarray     # nnz_a, position in lu[] of each given CSR entry
    ordering: str        # the ordering actually used ("natural", "rcm" or "amd")
    # (ordering, nnz_lu, flops) of each candidate tried by "auto"; nnz_lu and flops are None
    # where the candidate was abandoned part-way because it already cost more than the best
    candidates: tuple = field(default=())

    @property
    def nnz_lu(self) -> int:
        return int(self.colind.size)

    @property
    def nnz_a(self) -> int:
        return int(self.a2lu.size)

    def flops(self) -> int:
        """Multiply-adds of one ``ftcas_lu_factor`` call.

        Row i meets each L entry (i, k) with one division and |U_k| - 1 multiply-adds (the
        strict upper part of row k), so the count is sum_k nnzL(:, k) * nnzU(k, >k) plus
        nnz(L) for the divisions.  Scatter, zeroing and pivot checks (O(nnz_lu)) are not
        counted.
        """
        return _flops(self.n, self.rowptr, self.colind, self.diag)


def _flops(n, rowptr, colind, diag) -> int:
    rowptr = np.asarray(rowptr, dtype=np.int64)
    diag = np.asarray(diag, dtype=np.int64)
    ucount = rowptr[1:] - diag - 1
    lower = np.ones(colind.size, dtype=bool)
    lower[diag] = False
    lower &= np.repeat(np.arange(n), np.diff(rowptr)) > colind
    lcount = np.bincount(colind[lower], minlength=n).astype(np.int64)
    return int(np.dot(lcount, ucount) + lcount.sum())


# --------------------------------------------------------------------------------------
# input checking


def _check_pattern(n, indptr, indices):
    try:
        n = operator.index(n)
    except TypeError:
        raise ValueError(f"n must be an integer, got {n!r}") from None
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    if n > _INT32_MAX - 1:
        raise ValueError(f"n = {n} is too large for the C side's int indices")
    indptr = np.asarray(indptr)
    indices = np.asarray(indices)
    for name, arr in (("indptr", indptr), ("indices", indices)):
        if arr.ndim != 1:
            raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
        if arr.size and not np.issubdtype(arr.dtype, np.integer):
            raise ValueError(f"{name} must hold integers, got dtype {arr.dtype}")
    if indptr.size != n + 1:
        raise ValueError(f"indptr must have n+1 = {n + 1} entries, got {indptr.size}")
    indptr = indptr.astype(np.int64)
    indices = indices.astype(np.int64)
    if indptr[0] != 0:
        raise ValueError(f"indptr[0] must be 0, got {indptr[0]}")
    if np.any(np.diff(indptr) < 0):
        row = int(np.flatnonzero(np.diff(indptr) < 0)[0])
        raise ValueError(f"indptr must be non-decreasing (indptr[{row + 1}] < indptr[{row}])")
    if indptr[-1] != indices.size:
        raise ValueError(f"indptr[-1] = {indptr[-1]} does not match len(indices) = {indices.size}")
    if indices.size > _INT32_MAX:
        raise ValueError("too many entries for int32 indices")
    bad = (indices < 0) | (indices >= n)
    if np.any(bad):
        q = int(np.flatnonzero(bad)[0])
        row = int(np.searchsorted(indptr, q, side="right") - 1)
        raise ValueError(f"column index {indices[q]} out of range [0, {n}) in row {row} (entry {q})")
    return n, indptr, indices


# --------------------------------------------------------------------------------------
# orderings


def _symmetrised(n, rows, cols) -> sp.csr_matrix:
    """Pattern of A + A^T without the diagonal, as a CSR with sorted, unique indices."""
    off = rows != cols
    r = np.concatenate([rows[off], cols[off]])
    c = np.concatenate([cols[off], rows[off]])
    key = np.unique(r * n + c)
    r, c = np.divmod(key, n)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(r, minlength=n), out=indptr[1:])
    return sp.csr_matrix((np.ones(key.size, dtype=np.int8), c.astype(np.int32), indptr.astype(np.int32)),
                         shape=(n, n))


def _rcm(S: sp.csr_matrix) -> np.ndarray:
    return np.asarray(reverse_cuthill_mckee(S, symmetric_mode=True), dtype=np.int64)


def _simplicial_set(S: sp.csr_matrix) -> np.ndarray:
    """Unknowns whose neighbours are all coupled with each other (simplicial vertices), none two of them
    neighbours: each can be eliminated first without any fill. Degree-ascending greedy choice."""
    n = S.shape[0]
    indptr, indices = S.indptr, S.indices
    deg = np.diff(indptr)
    # a simplicial v has every neighbour a with N(a) >= N(v) - {a} + {v}: deg(a) >= deg(v)
    nbr_min = np.full(n, np.iinfo(np.int64).max)
    rows = np.repeat(np.arange(n), deg)
    np.minimum.at(nbr_min, rows, deg[indices])
    neighbours = [None] * n
    chosen, blocked = [], np.zeros(n, dtype=bool)
    for v in np.flatnonzero(deg <= nbr_min)[np.argsort(deg[deg <= nbr_min], kind="stable")]:
        if blocked[v]:
            continue
        nv = indices[indptr[v]:indptr[v + 1]].tolist()
        for a in nv:
            if neighbours[a] is None:
                neighbours[a] = set(indices[indptr[a]:indptr[a + 1]].tolist())
        if all(neighbours[a].issuperset(b for b in nv if b != a) for a in nv):
            chosen.append(v)
            blocked[v] = True
            blocked[nv] = True
    return np.asarray(chosen, dtype=np.int64)


def _leaves_rcm(S: sp.csr_matrix, leaves: np.ndarray) -> np.ndarray:
    """The leaves (a simplicial set) first, then RCM of the rest; each leaf placed by its first neighbour in the
    rest's order, so that a row's L entries on leaf columns lie together (the solve's tiles stay full)."""
    n = S.shape[0]
    is_leaf = np.zeros(n, dtype=bool)
    is_leaf[leaves] = True
    rest = np.flatnonzero(~is_leaf)
    rest_order = rest[_rcm(S[rest][:, rest])] if rest.size else rest
    pos = np.full(n, -1, dtype=np.int64)
    pos[rest_order] = np.arange(rest_order.size)
    first = np.array([pos[S.indices[S.indptr[v]:S.indptr[v + 1]]].min(initial=n) for v in leaves], dtype=np.int64)
    return np.concatenate([leaves[np.lexsort((leaves, first))], rest_order])


def _amd(S: sp.csr_matrix) -> np.ndarray:
    """Approximate minimum degree ordering on a symmetric pattern (no diagonal).

    A compact quotient-graph implementation after Amestoy, Davis & Duff (1996): elements
    replace eliminated cliques, the AMD approximate external degree bound is used, and it
    does element absorption (incl. aggressive absorption) and supervariable detection with
    mass elimination.  It only has to produce *a* good permutation: the fill reported for
    it is computed exactly by the symbolic factorisation afterwards.
    """
    n = S.shape[0]
    ip = S.indptr.tolist()
    ix = S.indices.tolist()
    adjv = [set(ix[ip[i]:ip[i + 1]]) for i in range(n)]   # variable neighbours
    adje = [set() for _ in range(n)]                      # element neighbours
    elem = [None] * n      # element e -> set of its (principal) variables
    elw = [0] * n          # element e -> weighted size (invariant while e lives)
    nv = [1] * n           # supervariable weight; 0 once merged away
    members = [[i] for i in range(n)]
    alive = [True] * n     # still an uneliminated principal variable
    deg = [len(s) for s in adjv]
    heap = [(d, i) for i, d in enumerate(deg)]
    heapq.heapify(heap)
    order = []
    remaining = n

    while heap:
        d, p = heapq.heappop(heap)
        if not alive[p] or deg[p] != d:
            continue   # stale heap entry
        alive[p] = False
        order.extend(members[p])
        remaining -= nv[p]

        # p becomes element p: its variable neighbours plus those of every element it
        # touches (which are absorbed into p).
        absorbed = adje[p]
        lp = adjv[p]
        for e in absorbed:
            lp |= elem[e]
            elem[e] = None
        lp.discard(p)
        elem[p] = lp
        adjv[p] = adje[p] = members[p] = None
        lpw = 0
        for i in lp:
            lpw += nv[i]
        elw[p] = lpw

        lpl = list(lp)
        for i in lpl:
            a = adjv[i]
            a.discard(p)
            if a:
                adjv[i] = a - lp    # edges inside the new element are implied by it
            ei = adje[i]
            if absorbed:
                ei -= absorbed
            ei.add(p)

        # |L_e \ L_p| for every other element next to L_p (AMD's w(e))
        w = {}
        for i in lpl:
            wi = nv[i]
            for e in adje[i]:
                if e != p:
                    if e in w:
                        w[e] -= wi
                    else:
                        w[e] = elw[e] - wi
        for e, we in w.items():
            if we == 0:      # L_e inside L_p: aggressive absorption
                for i in elem[e]:
                    adje[i].discard(e)
                elem[e] = None

        # supervariables: identical variable and element neighbourhoods
        buckets = {}
        for i in lpl:
            ai, ei = adjv[i], adje[i]
            key = (len(ai), len(ei), sum(ai), sum(ei))
            bucket = buckets.get(key)
            if bucket is None:
                buckets[key] = [i]
                continue
            for j in bucket:
                if adjv[j] == ai and adje[j] == ei:
                    nv[j] += nv[i]
                    nv[i] = 0
                    members[j].extend(members[i])
                    alive[i] = False
                    for e in ei:
                        elem[e].discard(i)
                    for k in ai:
                        adjv[k].discard(i)
                    adjv[i] = adje[i] = members[i] = None
                    break
            else:
                bucket.append(i)

        # approximate external degrees
        for i in lpl:
            if not nv[i]:
                continue
            ext = lpw - nv[i]
            da = 0
            for j in adjv[i]:
                da += nv[j]
            de = 0
            for e in adje[i]:
                if e != p:
                    de += w[e]
            dn = min(deg[i] + ext, da + ext + de, remaining - nv[i])
            if dn != deg[i]:
                deg[i] = dn
                heapq.heappush(heap, (dn, i))
            # an unchanged degree keeps its (valid) heap entry

    perm = np.asarray(order, dtype=np.int64)
    assert perm.size == n
    return perm


# --------------------------------------------------------------------------------------
# symbolic factorisation


class _Abandoned(Exception):
    pass


def _symbolic(n, pr, pc, flop_limit=None):
    """Exact structural L\\U pattern of the (permuted) pattern (pr, pc), no pivoting.

    Left-looking on both factors at once: at step j,
        L(:, j) = A(>j, j) u U{ L(>j, k) : U(k, j) != 0 }
        U(j, :) = A(j, >j) u U{ U(k, >j) : L(j, k) != 0 }
    with Eisenstat-Liu symmetric pruning: once some p > k has L(p, k) and U(k, p) both
    nonzero, L(>p, k) is contained in L(:, p) and U(k, >p) in U(p, :), so k only has to be
    offered to columns/rows up to p.  For a structurally symmetric pattern that reduces the
    unions to the children in the elimination tree.  Returns keys row*n+col, sorted, of the
    complete pattern including the diagonal, and the flop count.
    """
    key = np.unique(np.concatenate([pr * n + pc, np.arange(n, dtype=np.int64) * (n + 1)]))
    r, c = np.divmod(key, n)
    up = c > r
    ur, uc = r[up], c[up]
    up_rows = np.split(uc, np.searchsorted(ur, np.arange(1, n)))
    lo = r > c
    lr, lc = r[lo], c[lo]
    o = np.lexsort((lr, lc))
    lr, lc = lr[o], lc[o]
    low_cols = np.split(lr, np.searchsorted(lc, np.arange(1, n)))

    Lcol = [None] * n
    Urow = [None] * n
    colU = [[] for _ in range(n)]    # colU[j]: pruned k with U(k, j) != 0
    rowL = [[] for _ in range(n)]    # rowL[j]: pruned k with L(j, k) != 0
    # unions via a marker array: O(n) numpy work per step beats sort/hash-based unique
    mark = np.zeros(n, dtype=bool)

    def union(own, others, j):
        cat = np.concatenate([own] + others)
        mark[cat] = True
        out = np.flatnonzero(mark[j + 1:])
        mark[cat] = False
        out += j + 1
        return out

    flops = 0
    for j in range(n):
        ks = colU[j]
        lcj = union(low_cols[j], [Lcol[k] for k in ks], j) if ks else low_cols[j]
        ks = rowL[j]
        ucj = union(up_rows[j], [Urow[k] for k in ks], j) if ks else up_rows[j]
        Lcol[j] = lcj
        Urow[j] = ucj
        nl, nu = lcj.size, ucj.size
        flops += nl * (nu + 1)
        if flop_limit is not None and flops > flop_limit:
            raise _Abandoned
        prune = n
        if nl and nu:
            mark[lcj] = True
            common = ucj[mark[ucj]]
            mark[lcj] = False
            if common.size:
                prune = int(common[0])
        for cc in ucj[:np.searchsorted(ucj, prune, side="right")].tolist():
            colU[cc].append(j)
        for rr in lcj[:np.searchsorted(lcj, prune, side="right")].tolist():
            rowL[rr].append(j)

    jj = np.arange(n, dtype=np.int64)
    parts = [jj * (n + 1)]
    lens = np.fromiter((a.size for a in Lcol), dtype=np.int64, count=n)
    if lens.sum():
        parts.append(np.concatenate(Lcol) * n + np.repeat(jj, lens))
    lens = np.fromiter((a.size for a in Urow), dtype=np.int64, count=n)
    if lens.sum():
        parts.append(np.repeat(jj, lens) * n + np.concatenate(Urow))
    keys = np.sort(np.concatenate(parts))
    return keys, flops


def _pattern(n, rows, cols, perm, name, flop_limit=None, candidates=()):
    pinv = np.empty(n, dtype=np.int64)
    pinv[perm] = np.arange(n, dtype=np.int64)
    pr, pc = pinv[rows], pinv[cols]
    keys, _ = _symbolic(n, pr, pc, flop_limit)
    if keys.size > _INT32_MAX:
        raise ValueError(f"filled pattern has {keys.size} entries, too many for int32 indices")
    r, c = np.divmod(keys, n)
    rowptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(r, minlength=n), out=rowptr[1:])
    jj = np.arange(n, dtype=np.int64)
    diag = np.searchsorted(keys, jj * (n + 1))
    a2lu = np.searchsorted(keys, pr * n + pc)
    i32 = lambda a: np.ascontiguousarray(a, dtype=np.int32)  # noqa: E731
    return LUPattern(n=n, rowptr=i32(rowptr), colind=i32(c), diag=i32(diag), perm=i32(perm),
                     a2lu=i32(a2lu), ordering=name, candidates=tuple(candidates))


def analyse(n: int, indptr, indices, ordering: str = "auto") -> LUPattern:
    """Ordering and complete fill pattern for the fixed-pattern LU of an n x n matrix.

    indptr/indices: CSR pattern of A in original ordering (columns may be unsorted; the
    diagonal may be missing: add it, since the step matrix always has one, and then a2lu
    must still have exactly nnz_a entries mapping the GIVEN entries).

    ordering: "natural", "rcm" (reverse Cuthill-McKee), "leaves-rcm" (the leaves first:
    unknowns whose neighbours are all coupled with each other, such as a tire's side-wall
    sliders and dampers, each eliminated without fill; then RCM of the rest),
    "amd"/"mindegree" (approximate minimum degree) or "auto" (all of them; keeps the one
    with the fewest factorisation flops, then the smallest fill, then the simplest).  Orderings see the symmetrised
    pattern; the fill is exact for the unsymmetric pattern under the chosen ordering.
    Duplicate entries are allowed and map to the same position (the C side sums them).
    """
    if ordering not in ORDERINGS:
        raise ValueError(f"unknown ordering {ordering!r}; choose one of {', '.join(ORDERINGS)}")
    n, indptr, indices = _check_pattern(n, indptr, indices)
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    cols = indices

    if ordering == "natural":
        return _pattern(n, rows, cols, np.arange(n, dtype=np.int64), "natural")
    S = _symmetrised(n, rows, cols)
    if ordering == "rcm":
        return _pattern(n, rows, cols, _rcm(S), "rcm")
    if ordering == "leaves-rcm":
        return _pattern(n, rows, cols, _leaves_rcm(S, _simplicial_set(S)), "leaves-rcm")
    if ordering in ("amd", "mindegree"):
        return _pattern(n, rows, cols, _amd(S), "amd")

    # auto: the likely winner first so the others can be abandoned as soon as they cost more
    # (leaves-rcm before rcm: on a tie its rows lie closer together, the solve's tiles fuller)
    preference = {"natural": 0, "leaves-rcm": 1, "rcm": 2, "amd": 3}
    best = None
    tried = []
    leaves = _simplicial_set(S)
    candidates = [("amd", lambda: _amd(S)), ("rcm", lambda: _rcm(S)),
                  ("natural", lambda: np.arange(n, dtype=np.int64))]
    if leaves.size:             # without any, leaves-rcm is rcm
        candidates.insert(0, ("leaves-rcm", lambda: _leaves_rcm(S, leaves)))
    for name, make in candidates:
        limit = None if best is None else best[0]
        try:
            pat = _pattern(n, rows, cols, make(), name, flop_limit=limit)
        except _Abandoned:
            tried.append((name, None, None))
            continue
        f = pat.flops()
        tried.append((name, pat.nnz_lu, f))
        rank = (f, pat.nnz_lu, preference[name])
        if best is None or rank < best[:3]:
            best = (*rank, pat)
    chosen = best[3]
    return LUPattern(n=chosen.n, rowptr=chosen.rowptr, colind=chosen.colind, diag=chosen.diag,
                     perm=chosen.perm, a2lu=chosen.a2lu, ordering=chosen.ordering,
                     candidates=tuple(tried))


def ring_pattern(nblocks: int, b: int, reach: int = 2):
    """CSR pattern (indptr, indices) of the block-cyclic ring: dense b x b blocks, block i
    coupled to blocks i-reach .. i+reach (mod nblocks).  Used for tests and measurements."""
    if nblocks < 1 or b < 1:
        raise ValueError("nblocks and b must be >= 1")
    n = nblocks * b
    nb = sorted({(d % nblocks) for d in range(-reach, reach + 1)})
    bi = np.arange(nblocks)
    ib = np.arange(b)
    rows, cols = [], []
    for d in nb:
        r = (bi * b)[:, None, None] + ib[None, :, None]
        c = (((bi + d) % nblocks) * b)[:, None, None] + ib[None, None, :]
        r, c = np.broadcast_arrays(r, c)
        rows.append(r.ravel())
        cols.append(c.ravel())
    rows = np.concatenate(rows)
    cols = np.concatenate(cols)
    key = np.unique(rows * n + cols)
    r, c = np.divmod(key, n)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(r, minlength=n), out=indptr[1:])
    return n, indptr, c
