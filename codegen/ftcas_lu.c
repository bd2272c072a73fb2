/* Fixed-pattern sparse LU, row-oriented (IKJ / Doolittle) elimination. See ftcas_lu.h. */
#include "ftcas_lu.h"

#include <math.h>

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
