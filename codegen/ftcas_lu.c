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
 *   sol_ptr[2 n + 1]      the solve's chunks of row i: its L part sol_ptr[2 i] .. sol_ptr[2 i + 1], its strict
 *                         U part .. sol_ptr[2 i + 2]
 *   ops[row_op[n]]        per group: g, q (position of (i, k_0); the group's entries follow it), the
 *                         FTCAS_LU_TRI positions of U(k_s, k_t) for s < t (-1: none), the number of runs,
 *                         and per run: dst, len, FTCAS_LU_GROUP source positions (-1: not in that row)
 *   sol_col[nchunks]      first column of each chunk
 *   sol_src[FTCAS_LU_CHUNK nchunks + 2 n]  the lu position of each chunk entry, then of each row part's
 *                         nearest entry (L: column i - 1, U: column i + 1); nnz_lu: none (a zero)
 * The planned factorisation writes a zero at lu[nnz_lu] and after it the solve's copy of the factors in that
 * layout: FTCAS_LU_CHUNK values per chunk, then the 2 n nearest entries.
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
/* the solve reads the factors in chunks of this many consecutive columns (zeros where a row has none) */
#define FTCAS_LU_CHUNK 4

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

/* The solve's layout of one row part (half 0: L of row i, 1: strict U): its nearest entry (column i - 1 or
   i + 1) apart, *near its position, and the others in chunks of FTCAS_LU_CHUNK consecutive columns from col[c]
   (pos: FTCAS_LU_CHUNK positions per chunk). A column the row lacks reads position nnz_lu, where the
   factorisation keeps a zero. The nearest entry waits for the row just solved: subtracted last and alone, it
   keeps the row-to-row dependency one multiply and one subtraction long, and an L chunk ends before column
   i - 1 so that no chunk waits for it. Against
   runs of any length (a loop and a remainder per run, about 1.4 cycles per entry; the rt set's rows have 2.7
   runs of 6 entries a part), the solve took 8.4 against 13.1 us on the rt set's pattern alone, 30.9 against
   36.4 thousand cycles inside its steps, and the copy adds some 31 thousand cycles to a factorisation (one
   per 14 solves there). Needs n >= FTCAS_LU_CHUNK. Returns the chunks (col, pos NULL: count only). */
static int row_chunks(const ftcas_lu_pattern* p, int i, int half, int* col, int* pos, int* near) {
  const int n = p->n, K = FTCAS_LU_CHUNK;
  int a = half ? p->diag[i] + 1 : p->rowptr[i], a1 = half ? p->rowptr[i + 1] : p->diag[i];
  *near = p->nnz_lu;
  if (!half && a1 > a && p->colind[a1 - 1] == i - 1) *near = --a1;
  if (half && a < a1 && p->colind[a] == i + 1) *near = a++;
  int chunks = 0;
  while (a < a1) {
    int c0 = p->colind[a];
    if (!half && c0 + K > i - 1) c0 = i - 1 - K;
    if (c0 + K > n) c0 = n - K;
    if (c0 < 0) c0 = 0;
    if (pos)
      for (int j = 0; j < K; ++j) pos[K * chunks + j] = p->nnz_lu;
    for (; a < a1 && p->colind[a] < c0 + K; ++a)
      if (pos) pos[K * chunks + p->colind[a] - c0] = a;
    if (col) col[chunks] = c0;
    ++chunks;
  }
  return chunks;
}

/* where the plan's sections start (layout above) */
static long sol_ptr_at(int n) { return n + 1L; }
static long ops_at(int n) { return 3L * n + 2; }

/* one pass over the pattern: counts (plan NULL: *nops_out the ops' ints, *nchunks_out the chunks), or writes
   the plan (of the counted size, nops and nchunks as counted before) */
static long plan_pass(const ftcas_lu_pattern* p, int* plan, long nops, long nchunks, int* iwork, long* nops_out,
                      long* nchunks_out) {
  const int n = p->n, K = FTCAS_LU_CHUNK;
  long kops = 0, kch = 0;
  int* row_op = plan;
  int* sol_ptr = plan ? plan + sol_ptr_at(n) : NULL;
  int* ops = plan ? plan + ops_at(n) : NULL;
  int* sol_col = plan ? ops + nops : NULL;
  int* sol_src = plan ? sol_col + nchunks : NULL;
  for (int i = 0; i < n; ++i) {
    for (int q = p->rowptr[i]; q < p->rowptr[i + 1]; ++q) iwork[p->colind[q]] = q;
    if (plan) row_op[i] = (int)kops;
    for (int q = p->rowptr[i]; q < p->diag[i]; q += FTCAS_LU_GROUP) {
      const int g = p->diag[i] - q < FTCAS_LU_GROUP ? p->diag[i] - q : FTCAS_LU_GROUP;
      kops += group_op(p, q, g, iwork, plan ? ops + kops : NULL);
    }
    for (int half = 0; half < 2; ++half) {
      int near;
      if (plan) sol_ptr[2 * i + half] = (int)kch;
      /* a matrix smaller than a chunk is solved from the factors as they lie (ftcas_lu_solve_planned) */
      if (n >= K) kch += row_chunks(p, i, half, plan ? sol_col + kch : NULL, plan ? sol_src + K * kch : NULL, &near);
      else near = p->nnz_lu;
      if (plan) sol_src[K * nchunks + 2 * i + half] = near;
    }
  }
  if (plan) {
    row_op[n] = (int)kops;
    sol_ptr[2 * n] = (int)kch;
  }
  if (nops_out) *nops_out = kops;
  if (nchunks_out) *nchunks_out = kch;
  return ops_at(n) + kops + kch + K * kch + 2L * n;
}

long ftcas_lu_plan_size(const ftcas_lu_pattern* p, int* iwork) { return plan_pass(p, NULL, 0, 0, iwork, NULL, NULL); }

void ftcas_lu_plan_build(const ftcas_lu_pattern* p, int* plan, int* iwork) {
  long nops = 0, nchunks = 0;
  plan_pass(p, NULL, 0, 0, iwork, &nops, &nchunks);
  plan_pass(p, plan, nops, nchunks, iwork, NULL, NULL);
}

long ftcas_lu_planned_size(const ftcas_lu_pattern* p, const int* plan) {
  const long nchunks = plan[sol_ptr_at(p->n) + 2 * p->n];
  return (long)p->nnz_lu + 1 + FTCAS_LU_CHUNK * nchunks + 2L * p->n;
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
  for (int q = 0; q < nnz; ++q) lu[q] = 0.0;
  for (int q = 0; q < p->nnz_a; ++q) lu[p->a2lu[q]] += a[q];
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
  }
  /* the solve's copy of the factors, in its chunks */
  const long nchunks = plan[sol_ptr_at(n) + 2 * n];
  const int* sol_src = ops + row_op[n] + nchunks;
  double* sol = lu + nnz + 1;
  lu[nnz] = 0.0;                      /* read where a chunk has no entry */
  for (long k = 0; k < FTCAS_LU_CHUNK * nchunks + 2L * n; ++k) sol[k] = lu[sol_src[k]];
  return FTCAS_LU_OK;
}

/* s - the sum of a row part's chunks (values FTCAS_LU_CHUNK at a time from val, columns from col) times work:
   four partial sums, one per chunk position, which a compiler keeps in two vector registers */
#if defined(__GNUC__) && !defined(FTCAS_NO_VECTOR)
/* two lanes at a time (SSE2 on x86-64, NEON on AArch64, scalar pairs elsewhere): the same products and
 * partial sums in the same order as the scalar loop below, so the same bits */
typedef double ftcas_v2 __attribute__((vector_size(16), aligned(8)));
static inline double chunk_dot2(const double* val, const int* col, int c0, int c1, const double* work, double s) {
  ftcas_v2 s01 = {0.0, 0.0}, s23 = {0.0, 0.0};
  for (int c = c0; c < c1; ++c) {
    const double* v = val + FTCAS_LU_CHUNK * c;
    const double* w = work + col[c];
    s01 += *(const ftcas_v2*)v * *(const ftcas_v2*)w;
    s23 += *(const ftcas_v2*)(v + 2) * *(const ftcas_v2*)(w + 2);
  }
  return s - ((s01[0] + s01[1]) + (s23[0] + s23[1]));
}
#if defined(__x86_64__) && !defined(__clang__) && !defined(FTCAS_NO_AVX2)
/* On x86-64, the solve also in an AVX2 build, taken where the processor has it (ftcas_lu_solve_planned_in): a
 * chunk loaded and multiplied at once, in the same order of operations, so the same bits (ISO C mode, -std=c99,
 * contracts no a * b + c into fused multiply-adds, and AVX2 has none). Rolling tire, one instance: 1.5-3 %
 * faster a step (the solves are some 17 % of it, three a step; the solve alone: 8.3 against 9.2 us on the rt
 * set's pattern, 21.3 against 24.3 on the standard one. A four-lane vector in the default build, two SSE2
 * operations, took 15 us; the solve
 * was no faster with two partial sums a lane, nor with the entries of up to 16 rows just solved taken one by
 * one instead of the nearest alone: fifteenth session) */
#define FTCAS_SOLVE_AVX2 1
typedef double ftcas_v4 __attribute__((vector_size(32), aligned(8)));
static inline double chunk_dot4(const double* val, const int* col, int c0, int c1, const double* work, double s) {
  ftcas_v4 sum = {0.0, 0.0, 0.0, 0.0};
  for (int c = c0; c < c1; ++c) sum += *(const ftcas_v4*)(val + FTCAS_LU_CHUNK * c) * *(const ftcas_v4*)(work + col[c]);
  return s - ((sum[0] + sum[1]) + (sum[2] + sum[3]));
}
#endif
#else
static inline double chunk_dot2(const double* val, const int* col, int c0, int c1, const double* work, double s) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  for (int c = c0; c < c1; ++c) {
    const double* v = val + FTCAS_LU_CHUNK * c;
    const double* w = work + col[c];
    s0 += v[0] * w[0];
    s1 += v[1] * w[1];
    s2 += v[2] * w[2];
    s3 += v[3] * w[3];
  }
  return s - ((s0 + s1) + (s2 + s3));
}
#endif

void ftcas_lu_solve_planned(const ftcas_lu_pattern* p, const int* plan, const double* lu, const double* inv_pivot,
                            double* b, double* work) {
  ftcas_lu_solve_planned_in(p, p->perm, plan, lu, inv_pivot, b, work);
}

#ifdef FTCAS_SOLVE_AVX2
#define CHUNK_DOT(...) (wide ? chunk_dot4(__VA_ARGS__) : chunk_dot2(__VA_ARGS__))
#else
#define CHUNK_DOT(...) chunk_dot2(__VA_ARGS__)
#endif
#ifdef __GNUC__
#define FTCAS_ALWAYS_INLINE __attribute__((always_inline))
#else
#define FTCAS_ALWAYS_INLINE
#endif
/* the solve, with four-lane chunks where wide (inlined into a build of each kind) */
static inline FTCAS_ALWAYS_INLINE void solve_in(const ftcas_lu_pattern* p, const int* perm, const int* plan,
                                                const double* lu, const double* inv_pivot, double* b, double* work,
                                                int wide) {
  (void)wide;
  const int n = p->n;
  const int* sol_ptr = plan + sol_ptr_at(n);
  const int* sol_col = plan + ops_at(n) + plan[n];
  const double* val = lu + p->nnz_lu + 1;
  const double* near = val + FTCAS_LU_CHUNK * (long)sol_ptr[2 * n];
  for (int i = 0; i < n; ++i) work[i] = b[perm[i]];
  if (n >= FTCAS_LU_CHUNK) {
    for (int i = 0; i < n; ++i) {
      const double s = CHUNK_DOT(val, sol_col, sol_ptr[2 * i], sol_ptr[2 * i + 1], work, work[i]);
      work[i] = i > 0 ? s - near[2 * i] * work[i - 1] : s;
    }
    for (int i = n - 1; i >= 0; --i) {
      const double s = CHUNK_DOT(val, sol_col, sol_ptr[2 * i + 1], sol_ptr[2 * i + 2], work, work[i]);
      work[i] = (i + 1 < n ? s - near[2 * i + 1] * work[i + 1] : s) * inv_pivot[i];
    }
  } else {                            /* smaller than a chunk: the factors as they lie */
    for (int i = 0; i < n; ++i)
      for (int q = p->rowptr[i]; q < p->diag[i]; ++q) work[i] -= lu[q] * work[p->colind[q]];
    for (int i = n - 1; i >= 0; --i) {
      for (int q = p->diag[i] + 1; q < p->rowptr[i + 1]; ++q) work[i] -= lu[q] * work[p->colind[q]];
      work[i] *= inv_pivot[i];
    }
  }
  for (int i = 0; i < n; ++i) b[perm[i]] = work[i];
}
#undef CHUNK_DOT

#ifdef FTCAS_SOLVE_AVX2
__attribute__((target("avx2"))) static void solve_in_avx2(const ftcas_lu_pattern* p, const int* perm,
                                                          const int* plan, const double* lu,
                                                          const double* inv_pivot, double* b, double* work) {
  solve_in(p, perm, plan, lu, inv_pivot, b, work, 1);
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
  solve_in(p, perm, plan, lu, inv_pivot, b, work, 0);
}
