/* Fixed-pattern sparse LU for the implicit step Jacobian.
 *
 * The symbolic work (ordering, complete fill pattern, entry map) is done once at model
 * generation time by ftcas.runtime.sparse_lu.analyse(); at run time only values change, so
 * factor/solve never pivot, never allocate and keep no state between calls: every array
 * they touch is supplied by the caller, which makes them safe to run concurrently on
 * independent workspaces.
 */
#ifndef FTCAS_LU_H
#define FTCAS_LU_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  int n;
  int nnz_a;        /* entries of the original matrix pattern (CSR) */
  int nnz_lu;       /* entries of the filled pattern of P A P^T (L strictly below diag, U on/above) */
  const int* rowptr;   /* n+1, CSR of the filled permuted pattern, column indices sorted ascending */
  const int* colind;   /* nnz_lu */
  const int* diag;     /* n: position of the diagonal entry of each permuted row within colind */
  const int* perm;     /* n: perm[k] = original index of permuted row/column k */
  const int* a2lu;     /* nnz_a: position in lu[] of each original CSR entry (in original CSR order) */
} ftcas_lu_pattern;

#define FTCAS_LU_OK 0
#define FTCAS_LU_SINGULAR 1     /* |pivot| <= pivot_tol * (max abs entry of that original row), or pivot not finite */

/* lu[nnz_lu] := L\U factors of the matrix whose original CSR values are a[nnz_a]
   (duplicate pattern entries are summed). iwork: n ints scratch. pivot_tol >= 0.
   On a bad pivot, or a non-finite value in a factor row, returns FTCAS_LU_SINGULAR and
   sets *bad_index (if not NULL) to the ORIGINAL row index; lu[] is then garbage. */
int ftcas_lu_factor(const ftcas_lu_pattern* p, const double* a, double* lu, int* iwork,
                    double pivot_tol, int* bad_index);

/* b[n] (original ordering) := A^{-1} b, in place. work: n doubles scratch.
   lu must come from a successful ftcas_lu_factor with the same pattern. */
void ftcas_lu_solve(const ftcas_lu_pattern* p, const double* lu, double* b, double* work);

/* The same factorisation and solve with a plan: the pattern's updates grouped into runs of
   consecutive positions, so that the inner loops are dense (no index lookups), four U rows subtracted
   from a row in one pass, and the pivots' reciprocals kept (inv_pivot: n doubles, written by the
   factorisation, read by the solve). Equal to ftcas_lu_factor / ftcas_lu_solve up to rounding
   (multiplications by reciprocals, partial sums, the inverses of the solve's 4 x 4 diagonal blocks).
   The plan is one int array of ftcas_lu_plan_size(p, iwork) ints (iwork: n ints scratch), filled
   once by ftcas_lu_plan_build and then read only: instances may share it. The planned factorisation's
   lu holds ftcas_lu_planned_size(p, plan) doubles: the factors, then the solve's copy of them in tiles
   of four rows by four consecutive columns and the inverses of its blocks' triangles. */
long ftcas_lu_plan_size(const ftcas_lu_pattern* p, int* iwork);
void ftcas_lu_plan_build(const ftcas_lu_pattern* p, int* plan, int* iwork);
long ftcas_lu_planned_size(const ftcas_lu_pattern* p, const int* plan);
int ftcas_lu_factor_planned(const ftcas_lu_pattern* p, const int* plan, const double* a, double* lu,
                            double* inv_pivot, double pivot_tol, int* bad_index);
void ftcas_lu_solve_planned(const ftcas_lu_pattern* p, const int* plan, const double* lu, const double* inv_pivot,
                            double* b, double* work);
/* The planned solve with the permutation perm (n) in place of p->perm: b[perm[k]] is row k of the factored
   P A P^T. A matrix whose entries are A's in another numbering, B[i][j] = A[pi(i)][pi(j)], is solved by A's
   factors with perm = pi^-1 o p->perm (a symmetry's shifted factors, ftcas_step.c) */
void ftcas_lu_solve_planned_in(const ftcas_lu_pattern* p, const int* perm, const int* plan, const double* lu,
                               const double* inv_pivot, double* b, double* work);

#ifdef __cplusplus
}
#endif

#endif /* FTCAS_LU_H */
