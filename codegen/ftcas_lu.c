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
 *   low_ptr[n + 1]        runs of row i's L part in the solve: sol_runs[3 low_ptr[i] ..)
 *   up_ptr[n + 1]         runs of row i's strict U part
 *   ops[row_op[n]]        per group: g, q (position of (i, k_0); the group's entries follow it), the
 *                         FTCAS_LU_TRI positions of U(k_s, k_t) for s < t (-1: none), the number of runs,
 *                         and per run: dst, len, FTCAS_LU_GROUP source positions (-1: not in that row)
 *   sol_runs[3 nsol]      (q, col, len): s -= lu[q + j] * work[col + j], j < len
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

/* runs of consecutive columns among positions [q0, q1) of one row */
static int column_runs(const ftcas_lu_pattern* p, int q0, int q1, int* emit) {
  int runs = 0, q = q0;
  while (q < q1) {
    int len = 1;
    while (q + len < q1 && p->colind[q + len] == p->colind[q] + len) ++len;
    if (emit) {
      emit[3 * runs] = q;
      emit[3 * runs + 1] = p->colind[q];
      emit[3 * runs + 2] = len;
    }
    ++runs;
    q += len;
  }
  return runs;
}

/* one pass over the pattern: counts (plan NULL; *nops_out the ops' ints), or writes the plan (of the counted
   size, nops the ops' ints counted before: the solve runs follow them) */
static long plan_pass(const ftcas_lu_pattern* p, int* plan, long nops, int* iwork, long* nops_out) {
  const int n = p->n;
  long kops = 0, ksol = 0;
  int* row_op = plan;
  int* low_ptr = plan ? plan + n + 1 : NULL;
  int* up_ptr = plan ? low_ptr + n + 1 : NULL;
  int* ops = plan ? up_ptr + n + 1 : NULL;
  int* sol_runs = plan ? ops + nops : NULL;
  for (int i = 0; i < n; ++i) {
    for (int q = p->rowptr[i]; q < p->rowptr[i + 1]; ++q) iwork[p->colind[q]] = q;
    if (plan) row_op[i] = (int)kops;
    for (int q = p->rowptr[i]; q < p->diag[i]; q += FTCAS_LU_GROUP) {
      const int g = p->diag[i] - q < FTCAS_LU_GROUP ? p->diag[i] - q : FTCAS_LU_GROUP;
      kops += group_op(p, q, g, iwork, plan ? ops + kops : NULL);
    }
    if (plan) low_ptr[i] = (int)ksol;
    ksol += column_runs(p, p->rowptr[i], p->diag[i], plan ? sol_runs + 3 * ksol : NULL);
    if (plan) up_ptr[i] = (int)ksol;
    ksol += column_runs(p, p->diag[i] + 1, p->rowptr[i + 1], plan ? sol_runs + 3 * ksol : NULL);
  }
  if (plan) {
    row_op[n] = (int)kops;            /* the solve finds its runs behind the ops by this */
    low_ptr[n] = up_ptr[n] = (int)ksol;
  }
  if (nops_out) *nops_out = kops;
  return 3L * (n + 1) + kops + 3L * ksol;
}

long ftcas_lu_plan_size(const ftcas_lu_pattern* p, int* iwork) { return plan_pass(p, NULL, 0, iwork, NULL); }

void ftcas_lu_plan_build(const ftcas_lu_pattern* p, int* plan, int* iwork) {
  long nops = 0;
  plan_pass(p, NULL, 0, iwork, &nops);
  plan_pass(p, plan, nops, iwork, NULL);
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
  const int* ops = plan + 3 * (n + 1);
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
  return FTCAS_LU_OK;
}

/* s - sum of lu[q] work[col] over a row's runs, in four partial sums */
static double row_dot(const int* runs, int u0, int u1, const double* lu, const double* work, double s) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  for (int u = u0; u < u1; ++u) {
    const int* run = runs + 3 * u;
    const double* l = lu + run[0];
    const double* w = work + run[1];
    const int len = run[2];
    int j = 0;
    for (; j + 4 <= len; j += 4) {
      s0 += l[j] * w[j];
      s1 += l[j + 1] * w[j + 1];
      s2 += l[j + 2] * w[j + 2];
      s3 += l[j + 3] * w[j + 3];
    }
    for (; j < len; ++j) s0 += l[j] * w[j];
  }
  return s - ((s0 + s1) + (s2 + s3));
}

void ftcas_lu_solve_planned(const ftcas_lu_pattern* p, const int* plan, const double* lu, const double* inv_pivot,
                            double* b, double* work) {
  const int n = p->n;
  const int* low_ptr = plan + n + 1;
  const int* up_ptr = low_ptr + n + 1;
  const int* sol_runs = up_ptr + n + 1 + plan[n];
  const int* perm = p->perm;
  for (int i = 0; i < n; ++i) work[i] = b[perm[i]];
  for (int i = 0; i < n; ++i) work[i] = row_dot(sol_runs, low_ptr[i], up_ptr[i], lu, work, work[i]);
  for (int i = n - 1; i >= 0; --i)
    work[i] = row_dot(sol_runs, up_ptr[i], low_ptr[i + 1], lu, work, work[i]) * inv_pivot[i];
  for (int i = 0; i < n; ++i) b[perm[i]] = work[i];
}
