/* Fixed-pattern sparse LU, row-oriented (IKJ / Doolittle) elimination. See ftcas_lu.h. */
#include "ftcas_lu.h"

#include <math.h>
#include <stddef.h>

int ftcas_lu_factor(const ftcas_lu_pattern* p, const double* a, double* lu, int* iwork,
                    double pivot_tol, int* bad_index)
{
  const int n = p->n;
  const int* rowptr = p->rowptr;
  const int* colind = p->colind;
  const int* diag = p->diag;
  const int* a2lu = p->a2lu;
  int i, q;

  /* Fill-in positions must start at zero; accumulating (rather than assigning) makes a
     pattern with duplicate entries mean the same as it does in scipy. */
  for (q = 0; q < p->nnz_lu; ++q) lu[q] = 0.0;
  for (q = 0; q < p->nnz_a; ++q) lu[a2lu[q]] += a[q];

  for (i = 0; i < n; ++i) {
    const int beg = rowptr[i], end = rowptr[i + 1], d = diag[i];
    double rowmax = 0.0, nonfinite = 0.0;

    /* Row i is still untouched here (IKJ only ever writes the current row), so this is the
       scale of the original row perm[i]: the pivot test is relative to it.  The position
       map needs no clearing between rows: the pattern is closed under elimination, so
       every column looked up below belongs to row i and was just written. */
    for (q = beg; q < end; ++q) {
      const double v = fabs(lu[q]);
      if (v > rowmax) rowmax = v;
      iwork[colind[q]] = q;
    }

    /* L entries are visited in ascending column order, so each U row k used here is final. */
    for (q = beg; q < d; ++q) {
      const int k = colind[q];
      const int kend = rowptr[k + 1];
      const double lik = lu[q] / lu[diag[k]];
      int r;
      lu[q] = lik;
      for (r = diag[k] + 1; r < kend; ++r) lu[iwork[colind[r]]] -= lik * lu[r];
    }

    /* x*0 is NaN exactly for Inf/NaN: one branch-free pass catches a NaN/Inf anywhere in the
       row (input or overflow), which the pivot test alone would miss off the diagonal. */
    for (q = beg; q < end; ++q) nonfinite += lu[q] * 0.0;
    if (nonfinite != nonfinite || !(fabs(lu[d]) > pivot_tol * rowmax)) {
      if (bad_index) *bad_index = p->perm[i];
      return FTCAS_LU_SINGULAR;
    }
  }
  return FTCAS_LU_OK;
}

void ftcas_lu_solve(const ftcas_lu_pattern* p, const double* lu, double* b, double* work)
{
  const int n = p->n;
  const int* rowptr = p->rowptr;
  const int* colind = p->colind;
  const int* diag = p->diag;
  const int* perm = p->perm;
  int i, q;

  for (i = 0; i < n; ++i) work[i] = b[perm[i]];

  /* L has a unit diagonal that is not stored. */
  for (i = 0; i < n; ++i) {
    double s = work[i];
    for (q = rowptr[i]; q < diag[i]; ++q) s -= lu[q] * work[colind[q]];
    work[i] = s;
  }
  for (i = n - 1; i >= 0; --i) {
    double s = work[i];
    const int d = diag[i];
    for (q = d + 1; q < rowptr[i + 1]; ++q) s -= lu[q] * work[colind[q]];
    work[i] = s / lu[d];
  }

  for (i = 0; i < n; ++i) b[perm[i]] = work[i];
}

/* --- planned factorisation ------------------------------------------------------------------------
 * The updates of a row come in groups of up to FTCAS_LU_GROUP consecutive L entries (i, k_0 < ... < k_g-1):
 * their multipliers first (each k_t's entry less the earlier ones' shares, U(k_s, k_t)), then the rows
 * U(k_t, > k_g-1) subtracted together: lu[dst + j] -= l_0 lu[src_0 + j] + ... + l_g-1 lu[src_g-1 + j] over
 * runs of columns where every source is consecutive (a source row without the run's columns reads a zero
 * row, no_row). One load and store of the destination serves g multiply-adds: the factorisation is bound
 * by those (one U row at a time ran at 0.75 multiply-adds a cycle on a tire's ring; four at a time take
 * 103 against 130 us on the rt set's pattern, 439 against 567 on the standard one).
 *
 * plan layout (ints):
 *   row_op[n + 1]         row i's groups: ops[row_op[i] .. row_op[i + 1])
 *   blk_ptr[2 nb + 1]     the solve's tiles of block b (nb = n / 4 blocks): its L part blk_ptr[2 b] ..
 *                         blk_ptr[2 b + 1], its U part .. blk_ptr[2 b + 2]
 *   ops[row_op[n]]        per group: g, q (position of (i, k_0); the group's entries follow it), the
 *                         FTCAS_LU_TRI positions of U(k_s, k_t) for s < t (-1: none), the number of runs,
 *                         and per run: dst, len, FTCAS_LU_GROUP source positions (-1: not in that row)
 *   tile_col[ntiles]      first column of each tile
 *   tile_src[16 ntiles + 32 nb]  the lu position of each tile entry (column by column, the block's four rows
 *                         in each), then per block the positions of its own 4 x 4 entries, row by row, for its
 *                         L triangle and again for its U triangle; nnz_lu: none (a zero)
 * The planned factorisation writes a zero at lu[nnz_lu] and after it the solve's copy of the factors in that
 * layout: 16 values a tile, then per block the inverses of its L and U triangles, column by column.
 *
 * The solve: rows [0, m), m = n % 4, one at a time from the factors as they lie; then blocks of four rows
 * [m + 4 b, m + 4 b + 4), the block's four rows the four lanes of a vector. Its L part left of it and its U
 * part right of it come in tiles of four consecutive columns (zeros where a row lacks one): a tile is four
 * vector multiply-adds into four partial sums, one per column, with no sum across lanes; its own rows take
 * the inverse of the block's triangle (four products and a sum in a tree), so that a block waits on the one
 * before it for one tile and one such product, not for four rows one after the other. Against rows one at a
 * time in chunks of four columns (a dot product, its lanes summed, and a chain of one row after the other):
 * 6.0 against 8.3 us on the rt set's pattern alone, 15.1 against 21.3 on the standard one, with half again
 * as many values (the zeros of the tiles; sixteenth session). The inverses round otherwise than a
 * substitution, within the factors' own rounding (tests/test_sparse_lu.py: solves to 1e-12 of numpy's).
 */
#define FTCAS_LU_GROUP 4
#define FTCAS_LU_TRI (FTCAS_LU_GROUP * (FTCAS_LU_GROUP - 1) / 2)
#define FTCAS_LU_RUN (2 + FTCAS_LU_GROUP)
#if FTCAS_LU_GROUP != 4
#error "ftcas_lu_factor_planned's run loop is written out for groups of four"
#endif
/* runs are at most this long: a source row a run lacks reads zeros from no_row */
#define FTCAS_LU_MAX_RUN 512
static const double no_row[FTCAS_LU_MAX_RUN];
/* the solve's blocks of rows and its tiles of columns */
#define FTCAS_LU_BLOCK 4
/* the solve asks for the tiles of the block this many blocks ahead while it works on one: they come from the L2 cache
 * (from further away at 240 segments, where the step's other data push them out between solves), and the hardware
 * prefetchers do not follow a part's tiles, which lie between the other part's (rt set: the solve 13.0k -> 12.1k
 * cycles, its first of a step at 240 segments 87k -> 82k; twentieth session) */
#ifndef FTCAS_LU_AHEAD
#define FTCAS_LU_AHEAD 4
#endif

/* one group's entry of the plan at emit (NULL: count only): the group of the g L entries of row i from
   position q; iwork holds row i's column -> position map. Returns the ints written. */
static long group_op(const ftcas_lu_pattern* p, int q, int g, const int* iwork, int* emit) {
  int k[FTCAS_LU_GROUP], a[FTCAS_LU_GROUP], ae[FTCAS_LU_GROUP];
  for (int t = 0; t < g; ++t) {
    k[t] = p->colind[q + t];
    a[t] = p->diag[k[t]] + 1;
    ae[t] = p->rowptr[k[t] + 1];
  }
  if (emit) {
    emit[0] = g;
    emit[1] = q;
  }
  /* U(k_s, k_t): row k_s's columns up to k_g-1 are group members only (row i has every column of U(k_s, :)
     and no L column between its group's) */
  int ti = 0;
  for (int s = 0; s < FTCAS_LU_GROUP; ++s)
    for (int t = s + 1; t < FTCAS_LU_GROUP; ++t, ++ti) {
      int pos = -1;
      if (t < g) {
        while (a[s] < ae[s] && p->colind[a[s]] < k[t]) ++a[s];
        if (a[s] < ae[s] && p->colind[a[s]] == k[t]) pos = a[s];
      }
      if (emit) emit[2 + ti] = pos;
    }
  for (int s = 0; s < g; ++s)
    while (a[s] < ae[s] && p->colind[a[s]] <= k[g - 1]) ++a[s];
  /* the rest: merge the source rows by column, extending a run while every position continues it */
  long o = 3 + FTCAS_LU_TRI;
  int runs = 0, len = 0, dst0 = 0, src0[FTCAS_LU_GROUP];
  for (;;) {
    int c = -1;
    for (int s = 0; s < g; ++s)
      if (a[s] < ae[s] && (c < 0 || p->colind[a[s]] < c)) c = p->colind[a[s]];
    int src[FTCAS_LU_GROUP];
    for (int s = 0; s < FTCAS_LU_GROUP; ++s) src[s] = s < g && c >= 0 && a[s] < ae[s] && p->colind[a[s]] == c ? a[s]++ : -1;
    int extends = len > 0 && len < FTCAS_LU_MAX_RUN && c >= 0 && iwork[c] == dst0 + len;
    for (int s = 0; s < FTCAS_LU_GROUP && extends; ++s)
      extends = (src[s] < 0) == (src0[s] < 0) && (src[s] < 0 || src[s] == src0[s] + len);
    if (extends) {
      ++len;
      continue;
    }
    if (len > 0) {                    /* close the run so far */
      if (emit) {
        emit[o] = dst0;
        emit[o + 1] = len;
        for (int s = 0; s < FTCAS_LU_GROUP; ++s) emit[o + 2 + s] = src0[s];
      }
      o += FTCAS_LU_RUN;
      ++runs;
    }
    if (c < 0) break;
    dst0 = iwork[c];
    len = 1;
    for (int s = 0; s < FTCAS_LU_GROUP; ++s) src0[s] = src[s];
  }
  if (emit) emit[2 + FTCAS_LU_TRI] = runs;
  return o;
}

/* row i's L part (half 0: its entries left of the diagonal) or strict U part (1): positions [begin, end) */
static int part_begin(const ftcas_lu_pattern* p, int i, int half) { return half ? p->diag[i] + 1 : p->rowptr[i]; }
static int part_end(const ftcas_lu_pattern* p, int i, int half) { return half ? p->rowptr[i + 1] : p->diag[i]; }

/* The tiles of one part of block b (half 0: L, left of it; 1: U, right of it) at col, pos (NULL: count only):
   greedily from the lowest column the part has, four consecutive columns a tile, moved left (L) or right (U) to
   stay off the block's own columns where the matrix's edge allows (its entries there are the triangle's: zeros
   in the tile, as columns a row lacks). iwork: -1 everywhere (left so). Returns the tiles. */
static int block_tiles(const ftcas_lu_pattern* p, int b, int half, int* col, int* pos, int* iwork) {
  const int n = p->n, K = FTCAS_LU_BLOCK, r0 = n % K + K * b;
  /* the part's columns, marked in iwork (-2), then visited in order */
  int lo = n, hi = -1;
  for (int l = 0; l < K; ++l) {
    const int i = r0 + l;
    const int q0 = part_begin(p, i, half), q1 = part_end(p, i, half);
    for (int q = q0; q < q1; ++q) {
      const int c = p->colind[q];
      if (half ? c < r0 + K : c >= r0) continue;     /* the block's own: its triangle */
      iwork[c] = -2;
      if (c < lo) lo = c;
      if (c > hi) hi = c;
    }
  }
  int tiles = 0;
  for (int c = lo; c <= hi; ++c) {
    if (iwork[c] != -2) continue;
    int c0 = c;
    if (!half && c0 + K > r0) c0 = r0 - K;
    if (half && c0 + K > n) c0 = n - K;
    if (c0 < 0) c0 = 0;
    if (col) col[tiles] = c0;
    /* the tile's columns: those of [c0, c0 + 4) no tile before took (a tile moved left may reach into one) */
    if (pos) {
      for (int l = 0; l < K; ++l) {
        const int i = r0 + l;
        for (int j = 0; j < K; ++j) pos[K * K * tiles + K * j + l] = p->nnz_lu;
        const int q0 = part_begin(p, i, half), q1 = part_end(p, i, half);
        for (int q = q0; q < q1; ++q) {
          const int cq = p->colind[q];
          if (cq >= c0 && cq < c0 + K && iwork[cq] == -2) pos[K * K * tiles + K * (cq - c0) + l] = q;
        }
      }
    }
    for (int j = c0; j < c0 + K && j <= hi; ++j) iwork[j] = -1;
    ++tiles;
    if (c < c0 + K - 1) c = c0 + K - 1;
  }
  for (int c = lo; c <= hi; ++c) iwork[c] = -1;
  return tiles;
}

/* block b's own 4 x 4 entries, row by row, at pos (nnz_lu where the pattern has none): half 0 the strictly lower
   ones (its L triangle), 1 those on and above the diagonal (U) */
static void block_triangle(const ftcas_lu_pattern* p, int b, int half, int* pos) {
  const int K = FTCAS_LU_BLOCK, r0 = p->n % K + K * b;
  for (int l = 0; l < K; ++l) {
    for (int k = 0; k < K; ++k) pos[K * l + k] = p->nnz_lu;
    for (int q = p->rowptr[r0 + l]; q < p->rowptr[r0 + l + 1]; ++q) {
      const int k = p->colind[q] - r0;
      if (k >= 0 && k < K && (half ? k >= l : k < l)) pos[K * l + k] = q;
    }
  }
}

/* where the plan's sections start (layout above) */
static long blk_ptr_at(int n) { return n + 1L; }
static long ops_at(int n) { return n + 1L + 2L * (n / FTCAS_LU_BLOCK) + 1; }

/* one pass over the pattern: counts (plan NULL: *nops_out the ops' ints, *ntiles_out the tiles), or writes
   the plan (of the counted size, nops and ntiles as counted before) */
static long plan_pass(const ftcas_lu_pattern* p, int* plan, long nops, long ntiles, int* iwork, long* nops_out,
                      long* ntiles_out) {
  const int n = p->n, K = FTCAS_LU_BLOCK, nb = n / K;
  long kops = 0, kt = 0;
  int* row_op = plan;
  int* blk_ptr = plan ? plan + blk_ptr_at(n) : NULL;
  int* ops = plan ? plan + ops_at(n) : NULL;
  int* tile_col = plan ? ops + nops : NULL;
  int* tile_src = plan ? tile_col + ntiles : NULL;
  for (int i = 0; i < n; ++i) {
    for (int q = p->rowptr[i]; q < p->rowptr[i + 1]; ++q) iwork[p->colind[q]] = q;
    if (plan) row_op[i] = (int)kops;
    for (int q = p->rowptr[i]; q < p->diag[i]; q += FTCAS_LU_GROUP) {
      const int g = p->diag[i] - q < FTCAS_LU_GROUP ? p->diag[i] - q : FTCAS_LU_GROUP;
      kops += group_op(p, q, g, iwork, plan ? ops + kops : NULL);
    }
  }
  for (int i = 0; i < n; ++i) iwork[i] = -1;
  for (int b = 0; b < nb; ++b)
    for (int half = 0; half < 2; ++half) {
      if (plan) blk_ptr[2 * b + half] = (int)kt;
      kt += block_tiles(p, b, half, plan ? tile_col + kt : NULL, plan ? tile_src + K * K * kt : NULL, iwork);
      if (plan) block_triangle(p, b, half, tile_src + K * K * ntiles + 2L * K * K * b + K * K * half);
    }
  if (plan) {
    row_op[n] = (int)kops;
    blk_ptr[2 * nb] = (int)kt;
  }
  if (nops_out) *nops_out = kops;
  if (ntiles_out) *ntiles_out = kt;
  return ops_at(n) + kops + kt + (long)K * K * kt + 2L * K * K * nb;
}

long ftcas_lu_plan_size(const ftcas_lu_pattern* p, int* iwork) { return plan_pass(p, NULL, 0, 0, iwork, NULL, NULL); }

void ftcas_lu_plan_build(const ftcas_lu_pattern* p, int* plan, int* iwork) {
  long nops = 0, ntiles = 0;
  plan_pass(p, NULL, 0, 0, iwork, &nops, &ntiles);
  plan_pass(p, plan, nops, ntiles, iwork, NULL, NULL);
}

long ftcas_lu_planned_size(const ftcas_lu_pattern* p, const int* plan) {
  const int K = FTCAS_LU_BLOCK, nb = p->n / K;
  const long ntiles = plan[blk_ptr_at(p->n) + 2 * nb];
  return (long)p->nnz_lu + 1 + (long)K * K * ntiles + 2L * K * K * nb;
}

/* four independent partial results break the add / max latency chains of the row loops */
/* 1 if some entry is Inf or NaN (x * 0 is NaN exactly for those) */
static int row_nonfinite(const double* v, int n) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    s0 += v[j] * 0.0;
    s1 += v[j + 1] * 0.0;
    s2 += v[j + 2] * 0.0;
    s3 += v[j + 3] * 0.0;
  }
  for (; j < n; ++j) s0 += v[j] * 0.0;
  const double s = (s0 + s1) + (s2 + s3);
  return s != s;
}

static double row_abs_max(const double* v, int n) {
  double m0 = 0.0, m1 = 0.0, m2 = 0.0, m3 = 0.0;
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const double a0 = fabs(v[j]), a1 = fabs(v[j + 1]), a2 = fabs(v[j + 2]), a3 = fabs(v[j + 3]);
    if (a0 > m0) m0 = a0;
    if (a1 > m1) m1 = a1;
    if (a2 > m2) m2 = a2;
    if (a3 > m3) m3 = a3;
  }
  for (; j < n; ++j) {
    const double a0 = fabs(v[j]);
    if (a0 > m0) m0 = a0;
  }
  if (m1 > m0) m0 = m1;
  if (m3 > m2) m2 = m3;
  return m2 > m0 ? m2 : m0;
}

/* The solve's copy of block b's factors, once its four rows are factored (they are in cache then: a pass over
 * all blocks after the last row took a sixth of the factorisation at 240 segments; seventeenth session): its
 * tiles (16 values each, tile_src's positions; lu[nnz_lu] is the zero of an empty entry), then the inverses of
 * its L and U triangles: column k of L^-1 (unit lower) by L y = e_k from the top, of U^-1 by U y = e_k from
 * the bottom with the pivots' reciprocals, column by column, rows as lanes */
static void block_copy(const ftcas_lu_pattern* p, const int* plan, double* lu, const double* inv_pivot,
                       int b) {
  const int n = p->n, K = FTCAS_LU_BLOCK, nb = n / K, r0 = n % K + K * b;
  const int* blk_ptr = plan + blk_ptr_at(n);
  const long ntiles = blk_ptr[2 * nb];
  const int* tile_src = plan + ops_at(n) + plan[n] + ntiles;
  double* sol = lu + p->nnz_lu + 1;
  for (long k = (long)K * K * blk_ptr[2 * b]; k < (long)K * K * blk_ptr[2 * b + 2]; ++k) sol[k] = lu[tile_src[k]];
  double* inv = sol + (long)K * K * ntiles + 2L * K * K * b;
  const int* tri = tile_src + (long)K * K * ntiles + 2L * K * K * b;
  for (int k = 0; k < K; ++k) {
    double* y = inv + K * k;
    for (int l = 0; l < K; ++l) {
      double v = l == k ? 1.0 : 0.0;
      for (int j = 0; j < l; ++j) v -= lu[tri[K * l + j]] * y[j];
      y[l] = v;
    }
    double* z = inv + K * K + K * k;
    for (int l = K - 1; l >= 0; --l) {
      double v = l == k ? 1.0 : 0.0;
      for (int j = l + 1; j < K; ++j) v -= lu[tri[K * K + K * l + j]] * z[j];
      z[l] = v * inv_pivot[r0 + l];
    }
  }
}

/* the update runs are the factorisation's work: have them vectorised at any -O level (GCC's -O2
   leaves loops of unknown length scalar) */
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((optimize("O3")))
#endif
int ftcas_lu_factor_planned(const ftcas_lu_pattern* p, const int* plan, const double* a, double* lu,
                            double* inv_pivot, double pivot_tol, int* bad_index) {
  const int n = p->n, nnz = p->nnz_lu;
  const int* rowptr = p->rowptr;
  const int* colind = p->colind;
  const int* diag = p->diag;
  const int* row_op = plan;
  const int* ops = plan + ops_at(n);
  const int m = n % FTCAS_LU_BLOCK;   /* the rows before the solve's first block */
  for (int q = 0; q < nnz; ++q) lu[q] = 0.0;
  for (int q = 0; q < p->nnz_a; ++q) lu[p->a2lu[q]] += a[q];
  lu[nnz] = 0.0;                      /* read where a tile has no entry */
  for (int i = 0; i < n; ++i) {
    const int beg = rowptr[i], end = rowptr[i + 1], d = diag[i];
    const double rowmax = row_abs_max(lu + beg, end - beg);
    const int* op = ops + row_op[i];
    const int* op_end = ops + row_op[i + 1];
    while (op < op_end) {
      const int g = op[0], q = op[1];
      const int* tri = op + 2;
      double l[FTCAS_LU_GROUP];
      for (int s = 0, ti = 0; s < FTCAS_LU_GROUP; ++s) {
        l[s] = 0.0;
        if (s < g) {
          l[s] = lu[q + s] * inv_pivot[colind[q + s]];
          lu[q + s] = l[s];
        }
        for (int t = s + 1; t < FTCAS_LU_GROUP; ++t, ++ti)
          if (tri[ti] >= 0) lu[q + t] -= l[s] * lu[tri[ti]];
      }
      const int runs = op[2 + FTCAS_LU_TRI];
      const int* run = op + 3 + FTCAS_LU_TRI;
      for (int r = 0; r < runs; ++r, run += FTCAS_LU_RUN) {
        double* restrict dst = lu + run[0];
        const int len = run[1];
        /* a row without these columns: a zero row in its place */
        const double* restrict u0 = run[2] >= 0 ? lu + run[2] : no_row;
        const double* restrict u1 = run[3] >= 0 ? lu + run[3] : no_row;
        const double* restrict u2 = run[4] >= 0 ? lu + run[4] : no_row;
        const double* restrict u3 = run[5] >= 0 ? lu + run[5] : no_row;
        for (int j = 0; j < len; ++j) dst[j] -= (l[0] * u0[j] + l[1] * u1[j]) + (l[2] * u2[j] + l[3] * u3[j]);
      }
      op = run;
    }
    if (row_nonfinite(lu + beg, end - beg) || !(fabs(lu[d]) > pivot_tol * rowmax)) {
      if (bad_index) *bad_index = p->perm[i];
      return FTCAS_LU_SINGULAR;
    }
    inv_pivot[i] = 1.0 / lu[d];
    if (i >= m && (i - m) % FTCAS_LU_BLOCK == FTCAS_LU_BLOCK - 1) block_copy(p, plan, lu, inv_pivot, (i - m) / FTCAS_LU_BLOCK);
  }
  return FTCAS_LU_OK;
}

/* Four lanes: GCC's vector type (two SSE2 operations a lane pair on x86-64 without AVX2, NEON on AArch64), or
 * four doubles one after the other elsewhere; the same operations lane by lane in the same order either way,
 * so the same bits */
#if defined(__GNUC__) && !defined(FTCAS_NO_VECTOR)
#if !defined(__clang__)
/* the helpers taking and returning four-lane vectors are inlined: no call passes one, whatever the ABI */
#pragma GCC diagnostic ignored "-Wpsabi"
#endif
typedef double ftcas_v4 __attribute__((vector_size(32), aligned(8)));
#define V4_LOAD(p) (*(const ftcas_v4*)(p))
#define V4_STORE(p, v) (*(ftcas_v4*)(p) = (v))
#define V4_SPLAT(x) ((ftcas_v4){(x), (x), (x), (x)})
#define V4_LANE(v, l) ((v)[l])
#define V4_MUL(a, b) ((a) * (b))
#define V4_ADD(a, b) ((a) + (b))
#define V4_SUB(a, b) ((a) - (b))
#define V4_ZERO ((ftcas_v4){0.0, 0.0, 0.0, 0.0})
#else
typedef struct {
  double v[4];
} ftcas_v4;
static inline ftcas_v4 v4_load(const double* p) { ftcas_v4 r = {{p[0], p[1], p[2], p[3]}}; return r; }
static inline void v4_store(double* p, ftcas_v4 a) { p[0] = a.v[0]; p[1] = a.v[1]; p[2] = a.v[2]; p[3] = a.v[3]; }
static inline ftcas_v4 v4_splat(double x) { ftcas_v4 r = {{x, x, x, x}}; return r; }
static inline ftcas_v4 v4_mul(ftcas_v4 a, ftcas_v4 b) {
  ftcas_v4 r = {{a.v[0] * b.v[0], a.v[1] * b.v[1], a.v[2] * b.v[2], a.v[3] * b.v[3]}};
  return r;
}
static inline ftcas_v4 v4_add(ftcas_v4 a, ftcas_v4 b) {
  ftcas_v4 r = {{a.v[0] + b.v[0], a.v[1] + b.v[1], a.v[2] + b.v[2], a.v[3] + b.v[3]}};
  return r;
}
static inline ftcas_v4 v4_sub(ftcas_v4 a, ftcas_v4 b) {
  ftcas_v4 r = {{a.v[0] - b.v[0], a.v[1] - b.v[1], a.v[2] - b.v[2], a.v[3] - b.v[3]}};
  return r;
}
#define V4_LOAD(p) v4_load(p)
#define V4_STORE(p, a) v4_store((p), (a))
#define V4_SPLAT(x) v4_splat(x)
#define V4_LANE(a, l) ((a).v[l])
#define V4_MUL(a, b) v4_mul((a), (b))
#define V4_ADD(a, b) v4_add((a), (b))
#define V4_SUB(a, b) v4_sub((a), (b))
#define V4_ZERO v4_splat(0.0)
#endif

#ifdef __GNUC__
#define FTCAS_ALWAYS_INLINE __attribute__((always_inline))
#else
#define FTCAS_ALWAYS_INLINE
#endif

/* c - (its tiles t0 .. t1 times work): a partial sum per column of a tile, summed at the end */
static inline FTCAS_ALWAYS_INLINE ftcas_v4 block_part(const double* val, const int* col, int t0, int t1,
                                                      const double* work, ftcas_v4 c) {
  ftcas_v4 s0 = V4_ZERO, s1 = V4_ZERO, s2 = V4_ZERO, s3 = V4_ZERO;
#define FTCAS_TILE(t)                                                   \
  do {                                                                  \
    const double* v = val + 16L * (t);                                  \
    const double* w = work + col[t];                                    \
    s0 = V4_ADD(s0, V4_MUL(V4_LOAD(v), V4_SPLAT(w[0])));                \
    s1 = V4_ADD(s1, V4_MUL(V4_LOAD(v + 4), V4_SPLAT(w[1])));            \
    s2 = V4_ADD(s2, V4_MUL(V4_LOAD(v + 8), V4_SPLAT(w[2])));            \
    s3 = V4_ADD(s3, V4_MUL(V4_LOAD(v + 12), V4_SPLAT(w[3])));           \
  } while (0)
  /* the tiles in order, the count's remainder of four first and then four at a time: a block's count (0 to 10
     on a tire ring, in a pattern of the ring's rows) ended a loop of one tile an iteration at a mispredicted
     branch too often (fixed counts: 4.0 against 6.0 us a solve on the rt set's pattern) */
  int t = t0;
  switch ((t1 - t0) & 3) {
    case 3: FTCAS_TILE(t); ++t; /* fall through */
    case 2: FTCAS_TILE(t); ++t; /* fall through */
    case 1: FTCAS_TILE(t); ++t; /* fall through */
    default: break;
  }
  for (; t < t1; t += 4) {
    FTCAS_TILE(t);
    FTCAS_TILE(t + 1);
    FTCAS_TILE(t + 2);
    FTCAS_TILE(t + 3);
  }
#undef FTCAS_TILE
  return V4_SUB(c, V4_ADD(V4_ADD(s0, s1), V4_ADD(s2, s3)));
}

/* tiles t0 .. t1 into the cache, a line (eight values) at a time */
static inline FTCAS_ALWAYS_INLINE void tiles_ahead(const double* val, int t0, int t1) {
#ifdef __GNUC__
  for (const double* f = val + 16L * t0; f < val + 16L * t1; f += 8) __builtin_prefetch(f, 0, 3);
#else
  (void)val; (void)t0; (void)t1;
#endif
}

/* the triangle's inverse (four columns) times c */
static inline FTCAS_ALWAYS_INLINE ftcas_v4 block_inverse(const double* inv, ftcas_v4 c) {
  return V4_ADD(V4_ADD(V4_MUL(V4_LOAD(inv), V4_SPLAT(V4_LANE(c, 0))), V4_MUL(V4_LOAD(inv + 4), V4_SPLAT(V4_LANE(c, 1)))),
                V4_ADD(V4_MUL(V4_LOAD(inv + 8), V4_SPLAT(V4_LANE(c, 2))), V4_MUL(V4_LOAD(inv + 12), V4_SPLAT(V4_LANE(c, 3)))));
}

void ftcas_lu_solve_planned(const ftcas_lu_pattern* p, const int* plan, const double* lu, const double* inv_pivot,
                            double* b, double* work) {
  ftcas_lu_solve_planned_in(p, p->perm, plan, lu, inv_pivot, b, work);
}

/* the solve (layout above; inlined into a build of each kind) */
static inline FTCAS_ALWAYS_INLINE void solve_in(const ftcas_lu_pattern* p, const int* perm, const int* plan,
                                                const double* lu, const double* inv_pivot, double* b, double* work) {
  const int n = p->n, K = FTCAS_LU_BLOCK, nb = n / K, m = n % K;
  const int* blk_ptr = plan + blk_ptr_at(n);
  const int* tile_col = plan + ops_at(n) + plan[n];
  const double* val = lu + p->nnz_lu + 1;
  const double* inv = val + 16L * blk_ptr[2 * nb];
  for (int i = 0; i < n; ++i) work[i] = b[perm[i]];
  for (int i = 0; i < m; ++i)         /* the rows before the first block: from the factors as they lie */
    for (int q = p->rowptr[i]; q < p->diag[i]; ++q) work[i] -= lu[q] * work[p->colind[q]];
  for (int k = 0; k < nb; ++k) {
    double* x = work + m + K * k;
    if (k + FTCAS_LU_AHEAD < nb) tiles_ahead(val, blk_ptr[2 * (k + FTCAS_LU_AHEAD)], blk_ptr[2 * (k + FTCAS_LU_AHEAD) + 1]);
    const ftcas_v4 c = block_part(val, tile_col, blk_ptr[2 * k], blk_ptr[2 * k + 1], work, V4_LOAD(x));
    V4_STORE(x, block_inverse(inv + 32L * k, c));
  }
  for (int k = nb - 1; k >= 0; --k) {
    double* x = work + m + K * k;
    if (k - FTCAS_LU_AHEAD >= 0) tiles_ahead(val, blk_ptr[2 * (k - FTCAS_LU_AHEAD) + 1], blk_ptr[2 * (k - FTCAS_LU_AHEAD) + 2]);
    const ftcas_v4 c = block_part(val, tile_col, blk_ptr[2 * k + 1], blk_ptr[2 * k + 2], work, V4_LOAD(x));
    V4_STORE(x, block_inverse(inv + 32L * k + 16, c));
  }
  for (int i = m - 1; i >= 0; --i) {
    for (int q = p->diag[i] + 1; q < p->rowptr[i + 1]; ++q) work[i] -= lu[q] * work[p->colind[q]];
    work[i] *= inv_pivot[i];
  }
  for (int i = 0; i < n; ++i) b[perm[i]] = work[i];
}

/* On x86-64, the solve also in an AVX2 build, taken where the processor has it: a lane quadruple at once
 * instead of two pairs, the same operations (ISO C mode, -std=c99, contracts no a * b + c into fused
 * multiply-adds, and AVX2 has none), so the same bits */
#if defined(__GNUC__) && !defined(FTCAS_NO_VECTOR) && defined(__x86_64__) && !defined(__clang__) && \
    !defined(FTCAS_NO_AVX2)
#define FTCAS_SOLVE_AVX2 1
__attribute__((target("avx2"))) static void solve_in_avx2(const ftcas_lu_pattern* p, const int* perm,
                                                          const int* plan, const double* lu,
                                                          const double* inv_pivot, double* b, double* work) {
  solve_in(p, perm, plan, lu, inv_pivot, b, work);
}
#endif

void ftcas_lu_solve_planned_in(const ftcas_lu_pattern* p, const int* perm, const int* plan, const double* lu,
                               const double* inv_pivot, double* b, double* work) {
#ifdef FTCAS_SOLVE_AVX2
  if (__builtin_cpu_supports("avx2")) {
    solve_in_avx2(p, perm, plan, lu, inv_pivot, b, work);
    return;
  }
#endif
  solve_in(p, perm, plan, lu, inv_pivot, b, work);
}
