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
 * plan layout (ints):
 *   fac_ptr[nnz_lu + 1]   runs of the update by L entry q: fac_runs[3 fac_ptr[q] .. 3 fac_ptr[q + 1])
 *   low_ptr[n + 1]        runs of row i's L part in the solve: sol_runs[3 low_ptr[i] ..)
 *   up_ptr[n + 1]         runs of row i's strict U part
 *   fac_runs[3 nfac]      (src, dst, len): lu[dst + j] -= l * lu[src + j], j < len
 *   sol_runs[3 nsol]      (q, col, len): s -= lu[q + j] * work[col + j], j < len
 */

/* runs of the update of row i by U row k: consecutive source positions whose targets are consecutive.
   iwork holds row i's column -> position map. emit == NULL: count only. */
static int update_runs(const ftcas_lu_pattern* p, int k, const int* iwork, int* emit) {
  const int kend = p->rowptr[k + 1];
  int runs = 0, r = p->diag[k] + 1;
  while (r < kend) {
    const int src = r, dst = iwork[p->colind[r]];
    int len = 1;
    while (r + len < kend && iwork[p->colind[r + len]] == dst + len) ++len;
    if (emit) {
      emit[3 * runs] = src;
      emit[3 * runs + 1] = dst;
      emit[3 * runs + 2] = len;
    }
    ++runs;
    r += len;
  }
  return runs;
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

/* one pass over the pattern: counts the runs (plan NULL; *nfac_out the update runs), or writes them
   (plan of the counted size, nfac the update runs counted before: the solve runs follow them) */
static long plan_pass(const ftcas_lu_pattern* p, int* plan, long nfac, int* iwork, long* nfac_out) {
  const int n = p->n, nnz = p->nnz_lu;
  long kfac = 0, ksol = 0;
  int* fac_ptr = plan;
  int* low_ptr = plan ? plan + nnz + 1 : NULL;
  int* up_ptr = plan ? low_ptr + n + 1 : NULL;
  int* fac_runs = plan ? up_ptr + n + 1 : NULL;
  int* sol_runs = plan ? fac_runs + 3 * nfac : NULL;
  for (int i = 0; i < n; ++i) {
    for (int q = p->rowptr[i]; q < p->rowptr[i + 1]; ++q) iwork[p->colind[q]] = q;
    for (int q = p->rowptr[i]; q < p->rowptr[i + 1]; ++q) {
      if (plan) fac_ptr[q] = (int)kfac;
      if (q < p->diag[i]) kfac += update_runs(p, p->colind[q], iwork, plan ? fac_runs + 3 * kfac : NULL);
    }
    if (plan) low_ptr[i] = (int)ksol;
    ksol += column_runs(p, p->rowptr[i], p->diag[i], plan ? sol_runs + 3 * ksol : NULL);
    if (plan) up_ptr[i] = (int)ksol;
    ksol += column_runs(p, p->diag[i] + 1, p->rowptr[i + 1], plan ? sol_runs + 3 * ksol : NULL);
  }
  if (plan) {
    fac_ptr[nnz] = (int)kfac;         /* the solve finds its runs behind the update runs by this */
    low_ptr[n] = up_ptr[n] = (int)ksol;
  }
  if (nfac_out) *nfac_out = kfac;
  return (long)(nnz + 1) + 2L * (n + 1) + 3L * (kfac + ksol);
}

long ftcas_lu_plan_size(const ftcas_lu_pattern* p, int* iwork) { return plan_pass(p, NULL, 0, iwork, NULL); }

void ftcas_lu_plan_build(const ftcas_lu_pattern* p, int* plan, int* iwork) {
  long nfac = 0;
  plan_pass(p, NULL, 0, iwork, &nfac);
  plan_pass(p, plan, nfac, iwork, NULL);
}

/* four independent partial results break the add / max latency chains of the row loops */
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
  const int* fac_ptr = plan;
  const int* fac_runs = plan + nnz + 1 + 2 * (n + 1);
  for (int q = 0; q < nnz; ++q) lu[q] = 0.0;
  for (int q = 0; q < p->nnz_a; ++q) lu[p->a2lu[q]] += a[q];
  for (int i = 0; i < n; ++i) {
    const int beg = rowptr[i], end = rowptr[i + 1], d = diag[i];
    const double rowmax = row_abs_max(lu + beg, end - beg);
    double nonfinite = 0.0;
    for (int q = beg; q < d; ++q) {
      const double lik = lu[q] * inv_pivot[colind[q]];
      lu[q] = lik;
      for (int u = fac_ptr[q]; u < fac_ptr[q + 1]; ++u) {
        const int* run = fac_runs + 3 * u;
        const double* restrict src = lu + run[0];
        double* restrict dst = lu + run[1];
        const int len = run[2];
        for (int j = 0; j < len; ++j) dst[j] -= lik * src[j];
      }
    }
    for (int q = beg; q < end; ++q) nonfinite += lu[q] * 0.0;
    if (nonfinite != nonfinite || !(fabs(lu[d]) > pivot_tol * rowmax)) {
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
  const int n = p->n, nnz = p->nnz_lu;
  const int* low_ptr = plan + nnz + 1;
  const int* up_ptr = low_ptr + n + 1;
  const int* sol_runs = up_ptr + n + 1 + 3 * plan[nnz];
  const int* perm = p->perm;
  for (int i = 0; i < n; ++i) work[i] = b[perm[i]];
  for (int i = 0; i < n; ++i) work[i] = row_dot(sol_runs, low_ptr[i], up_ptr[i], lu, work, work[i]);
  for (int i = n - 1; i >= 0; --i)
    work[i] = row_dot(sol_runs, up_ptr[i], low_ptr[i + 1], lu, work, work[i]) * inv_pivot[i];
  for (int i = 0; i < n; ++i) b[perm[i]] = work[i];
}
