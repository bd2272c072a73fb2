/* ftcas step driver: generalized-alpha residual, Newton iterations, step halving, modes.
 * See ftcas/discretize/scheme.py for the scheme and ftcas_runtime.h for the API. */
#include "ftcas_runtime.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FTCAS_MAX_DEPTH 16
/* a near element further out of action than this share of its margin leaves a step's iterations */
#define ITERATION_DROP 0.05
/* elements a four-lane kernel function (ftcas_kernel.residual4 ...) evaluates at once */
#define FTCAS_LANES 4

struct ftcas_instance {
  const ftcas_model* m;
  double t;
  double *x, *v, *acc;                /* acc = [a (nq); z' (nz)] */
  double *x_old, *v_old, *acc_old;
  double* acc_prev;                   /* acc where the last accepted step began, if it was of size h_prev */
  double h_prev;                      /* 0: no such step (a new state, a static solve) */
  double *u, *ua, *u_depth;           /* ua: inputs at the alpha point; u_depth: (FTCAS_MAX_DEPTH+1) x nu inputs of halved steps */
  double *modes;
  double *xa, *va, *acc_m;            /* evaluation point of the alpha scheme */
  double *r, *jac, *lu, *dx, *mass;
  int* lu_iwork;
  int* lu_plan;                       /* ftcas_lu_plan_build of the model's pattern: dense inner loops */
  double* lu_work;
  double* lu_inv_pivot;
  /* element-local buffers, sized for the largest array */
  double *xloc, *vloc, *aloc, *uloc, *rloc, *jloc, *yloc, *mloc;
  double* y_all;                      /* per-element outputs when the caller records only global ones */
  /* four-lane evaluation: each lane's unknowns, rates and results (lane_stride apart), its argument and
   * result pointers (arg[4 i + l], res[4 o + l]) */
  double *lane_x, *lane_v, *lane_a, *lane_r, *lane_y;
  int lane_stride, lane_ystride;
  const double* lane_arg[10 * FTCAS_LANES + 1];   /* ... and the array's first element's parameters (the alike ones) */
  double* lane_res[2 * FTCAS_LANES];
  unsigned char* far;                 /* per element of screened arrays: out of reach for this step */
  unsigned char* far_prev;            /* ... and for the step before: such elements need no mode update */
  unsigned char* by_mode;             /* ... a mode of it says active (active_by_mode): kept with the modes */
  int* near;                          /* per screened array, from far_off: the elements not far, in order ... */
  int* near_count;                    /* ... and how many (per array): the iterations visit these alone */
  double* act_last;                   /* per element of screened arrays: its activity when last looked at */
  unsigned char* y_zeroed;            /* ... its vanishing outputs in y_all are zeros (ftcas_outputs) */
  unsigned char* group_head;          /* per element of screened arrays with a group bound: first of its group */
  int* group_len;                     /* ... at its first element: how many elements the group has */
  /* screen_array's lists, sized for the largest screened array (and FTCAS_LANES - 1 more results) */
  int *scr_pending, *scr_pending_to, *scr_pending_group, *scr_bound_at, *scr_checks;
  double *scr_bound, *scr_act;
  int* iter_checks;                   /* assemble's activity checks, sized for the largest array with them ... */
  double* iter_act;                   /* ... and their results (FTCAS_LANES - 1 more) */
  int* xrun_off;                      /* per array: offset into xrun, -1 when no element shares its predecessor's unknowns */
  int* xrun;                          /* ... per element: the first element of its run of elements with the same unknowns */
  int* direct_off;                    /* per array: offset into direct, -1 when no element reads in place */
  unsigned char* direct;              /* ... per element: bits 1, 2, 4 where its q, z, w part lies in one piece in x */
  int act_valid;                      /* act_last is of the state the last accepted step ended at */
  int mass_diagonal;                  /* the mass and capacity matrix has its diagonal alone (add_inertia) */
  int act_final;                      /* ... and exactly so for the far elements (far_prev): see step_once */
  int* far_off;                       /* per array: offset into far, -1 when not screened */
  unsigned char* sums_vanish;         /* per array: every output of it in a global sum is zero while inactive */
  unsigned char* gout_want;           /* per global output: computed by ftcas_outputs (ftcas_select_outputs) */
  unsigned char* array_needed;        /* per array: some element output of it enters a wanted global output */
  unsigned char* grounded;            /* per array: some element has a local variable fixed at zero (xmap < 0) */
  int *y_members_ptr, *y_members;     /* per fused array, from y_members_ptr: the arrays whose outputs it gives */
  unsigned char* gout_arrays;         /* ngout x narrays: global output k sums outputs of array ia */
  /* global output k's terms in runs [gout_run_from, gout_run_to) (from gout_run_ptr[k]): the terms of one screened
   * array whose outputs in the sums vanish while inactive (gout_run_array, else -1), and runs of the others */
  int *gout_run_ptr, *gout_run_from, *gout_run_to, *gout_run_array;
  unsigned char* out_zero;            /* per array: ftcas_outputs found every element out of action, its zeros written */
  double newton_tol, newton_rtol;     /* this instance's convergence test (the model's unless set) */
  double lu_h;                        /* step size the factors in lu belong to; 0: none a step may start from */
  int lu_age;                         /* steps accepted since the factors in lu were made */
  int screening;                      /* 1 while a step's Newton iterations skip far elements */
  int no_screening;                   /* 1 while a step is redone without screening */
  const double** arg;
  double** res;
  int* iw;
  double* w;
  /* fix rows (ftcas_array.fix_rows): the modes they depend on when the LU factors were made (per array from
   * fix_off, -1: none), and this step's rows of elements whose modes differ since: their global rows, and
   * their step Jacobian rows over the Jacobian's CSR positions of each row (from fix_start) */
  int* fix_off;
  double* fix_modes_at;
  int fix_valid;                      /* fix_modes_at is of the factors in hand */
  int fix_built;                      /* this step's rows to fix are known (or the factors are of its modes) */
  int nfix;
  int* fix_row;
  int* fix_start;
  double* fix_val;
  /* the cyclic symmetry (ftcas_model.sym_period): kept factors are of the model at phase sym_phase_f; the
   * step at phase sym_phase_now solves with them in the numbering sym_pi = sym_perm^sym_p (sym_cyc: sym_perm's
   * cycles one after the other, the c-th from sym_cyc_ptr[c]), by the LU's solve with its permutation composed
   * with it (sym_lu_perm; lu_perm_inv: the inverse of the LU's own) */
  int sym_on, sym_p, sym_ncyc;
  int* sym_pi;
  int* sym_cyc;
  int* sym_cyc_ptr;
  int* sym_lu_perm;
  int* lu_perm_inv;
  double sym_phase_f, sym_phase_now;
  /* a second set of factors (a symmetric model): the set a step last replaced, at its own phase. A step takes
   * whichever set's phase lies nearer its own in the shift's grid (bank_choose), and a refactorisation
   * replaces the other: factors that stop serving further than second_set_segments from their phase (a free
   * rim's tire at 60 segments: half a segment) leave a set behind them that serves the phases between */
  double second_set_segments;         /* a quarter segment or newton_cyclic_second_set_angle, the more */
  double* alt_lu;
  double* alt_inv_pivot;
  double* alt_fix_modes_at;
  int alt_fix_valid, alt_lu_age;
  double alt_lu_h, alt_phase_f;
  double* soil;                       /* ground memory: soil->nx * soil->ny cells of z_max, or NULL */
  double* soil_cells_buf;             /* the cells of the largest footprint (the median's work) */
  ftcas_stats stats;
  char msg[512];
};

static int fail(ftcas_instance* s, int code, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(s->msg, sizeof(s->msg), fmt, ap);
  va_end(ap);
  return code;
}

static const char* var_name(const ftcas_model* m, int i, char* buf, int n) {
  if (m->var_names && i >= 0 && i < m->nx) return m->var_names[i];
  snprintf(buf, n, "x[%d]", i);
  return buf;
}

static void work_max(ftcas_work_fn f, int* a, int* r, int* iw, int* w) {
  int sa = 0, sr = 0, si = 0, sw = 0;
  if (!f) return;
  f(&sa, &sr, &si, &sw);
  if (sa > *a) *a = sa;
  if (sr > *r) *r = sr;
  if (si > *iw) *iw = si;
  if (sw > *w) *w = sw;
}

void ftcas_free(ftcas_instance* s) {
  if (!s) return;
  free(s->x); free(s->v); free(s->acc); free(s->x_old); free(s->v_old); free(s->acc_old); free(s->acc_prev);
  free(s->u); free(s->ua); free(s->u_depth); free(s->modes); free(s->xa); free(s->va); free(s->acc_m);
  free(s->r); free(s->jac); free(s->lu); free(s->dx); free(s->mass); free(s->lu_iwork); free(s->lu_plan); free(s->lu_work); free(s->lu_inv_pivot);
  free(s->xloc); free(s->vloc); free(s->aloc); free(s->uloc); free(s->rloc); free(s->jloc); free(s->yloc); free(s->mloc);
  free(s->y_all); free(s->lane_x); free(s->lane_v); free(s->lane_a); free(s->lane_r); free(s->lane_y); free(s->far); free(s->far_prev); free(s->by_mode); free(s->near); free(s->near_count); free(s->act_last); free(s->y_zeroed); free(s->group_head); free(s->scr_pending); free(s->scr_pending_to); free(s->group_len); free(s->scr_pending_group); free(s->scr_bound_at); free(s->scr_checks); free(s->scr_bound); free(s->scr_act); free(s->iter_checks); free(s->iter_act); free(s->xrun_off); free(s->xrun); free(s->direct_off); free(s->direct); free(s->far_off); free(s->sums_vanish); free(s->gout_want); free(s->array_needed); free(s->grounded); free(s->y_members_ptr); free(s->y_members); free(s->gout_arrays); free(s->gout_run_ptr); free(s->gout_run_from); free(s->gout_run_to); free(s->gout_run_array); free(s->out_zero); free(s->arg); free(s->res); free(s->iw); free(s->w);
  free(s->soil); free(s->soil_cells_buf);
  free(s->sym_pi); free(s->sym_cyc); free(s->sym_cyc_ptr); free(s->sym_lu_perm); free(s->lu_perm_inv);
  free(s->alt_lu); free(s->alt_inv_pivot); free(s->alt_fix_modes_at);
  free(s->fix_off); free(s->fix_modes_at); free(s->fix_row); free(s->fix_start); free(s->fix_val);
  free(s);
}

/* the array whose element outputs hold flat output index idx, and the output's local index; -1 if none */
static int array_of_output(const ftcas_model* m, int idx, int* local) {
  for (int ia = 0; ia < m->narrays; ++ia) {
    const ftcas_array* a = &m->arrays[ia];
    const int off = idx - a->y_off;
    if (a->role != 2 && a->ny > 0 && off >= 0 && off < a->count * a->ny) {
      *local = off % a->ny;
      return ia;
    }
  }
  return -1;
}

int ftcas_set_newton_tolerance(ftcas_instance* s, double tol, double rtol) {
  if (!s) return FTCAS_ERR_ARG;
  if (!(tol > 0.0 && tol < 1.0) || !(rtol >= 0.0 && rtol < 1.0))
    return fail(s, FTCAS_ERR_ARG, "Newton tolerance must lie in (0, 1) and the relative one in [0, 1), got %g and %g",
                tol, rtol);
  s->newton_tol = tol;
  s->newton_rtol = rtol;
  return FTCAS_OK;
}

int ftcas_select_outputs(ftcas_instance* s, const unsigned char* want) {
  if (!s) return FTCAS_ERR_ARG;
  const ftcas_model* m = s->m;
  for (int k = 0; k < m->ngout; ++k) s->gout_want[k] = want ? want[k] != 0 : 1;
  /* arrays with global outputs: needed when one of theirs is wanted; arrays without any: never */
  memset(s->array_needed, 0, (size_t)m->narrays);
  for (int k = 0; k < m->ngout; ++k)
    if (s->gout_want[k])
      for (int ia = 0; ia < m->narrays; ++ia) s->array_needed[ia] |= s->gout_arrays[(size_t)k * m->narrays + ia];
  /* a member's outputs come from its fused array's kernel: that one is called */
  for (int ia = 0; ia < m->narrays; ++ia)
    if (s->array_needed[ia] && m->arrays[ia].y_from >= 0) s->array_needed[m->arrays[ia].y_from] = 1;
  return FTCAS_OK;
}

static double* dalloc(size_t n, int* ok) {
  double* p = (double*)calloc(n ? n : 1, sizeof(double));
  if (!p) *ok = 0;
  return p;
}

/* element-local evaluation: gather, call kernel function `which`, return its status */
enum { K_EVAL, K_MASS, K_OUTPUT, K_UPDATE, K_ACTIVE, K_RESIDUAL, K_BOUND, K_ROWS_JAC };

/* x[xm[j]] for j < n into out, a fixed zero where xm < 0; an array without ground (grounded[ia] = 0, the
 * usual case) reads without a test per entry */
static inline void gather_values(int grounded, const int* xm, int n, const double* x, double* out) {
  if (grounded)
    for (int j = 0; j < n; ++j) out[j] = xm[j] >= 0 ? x[xm[j]] : 0.0;
  else
    for (int j = 0; j < n; ++j) out[j] = x[xm[j]];
}

static inline void gather(ftcas_instance* s, const ftcas_array* a, int e, const double* x, const double* v,
                          const double* acc) {
  const int nx = a->nq + a->nz + a->nw;
  const int* xm = a->xmap + (size_t)e * nx;
  const int reads = s->m->kernels[a->kernel].rates_read;
  const int grounded = s->grounded[a - s->m->arrays];
  gather_values(grounded, xm, nx, x, s->xloc);
  /* the rates only where some function of the kernel reads them (most structure elements read neither) */
  if (reads & 1) gather_values(grounded, xm, a->nq, v, s->vloc);
  if (reads & 2) gather_values(grounded, xm, a->nq, acc, s->aloc);
}

/* an element whose declared mode says it is active (a tread block that touched the road in the last step)
 * needs no activity check: 1 */
static int active_by_mode(const ftcas_kernel* k, const ftcas_array* a, const double* modes, int e) {
  return k->active_mode >= 0 && modes && modes[a->mode_off + (size_t)e * a->nmode + k->active_mode] > 0.5;
}

/* 1 where the eight flags p[0 .. 8) (0 or 1 each: far, far_prev, y_zeroed) are all set: a loop over a
 * screened array's elements passes over them at once */
static inline int eight_set(const unsigned char* p) {
  uint64_t v;
  memcpy(&v, p, 8);
  return v == 0x0101010101010101ULL;
}

/* ... and where none is (by_mode) */
static inline int eight_clear(const unsigned char* p) {
  uint64_t v;
  memcpy(&v, p, 8);
  return v == 0;
}

/* by_mode of element e of array ia from its modes (where it is screened) */
static inline void by_mode_refresh(ftcas_instance* s, int ia, int e) {
  const ftcas_array* a = &s->m->arrays[ia];
  if (s->far_off[ia] >= 0)
    s->by_mode[s->far_off[ia] + e] = (unsigned char)active_by_mode(&s->m->kernels[a->kernel], a, s->modes, e);
}

/* gather of the unknowns alone, for kernels that read no rates (velocities, accelerations: left as they are) */
static void gather_x(ftcas_instance* s, const ftcas_array* a, int e, const double* x) {
  const int nx = a->nq + a->nz + a->nw;
  gather_values(s->grounded[a - s->m->arrays], a->xmap + (size_t)e * nx, nx, x, s->xloc);
}

/* 1 if element e > 0 of array a has the same local unknowns as element e - 1 (also where it has none) */
static int same_unknowns_as_previous(const ftcas_array* a, int e) {
  const int n = a->nq + a->nz + a->nw;
  return e > 0 && (n == 0 || memcmp(a->xmap + (size_t)e * n, a->xmap + (size_t)(e - 1) * n, sizeof(int) * n) == 0);
}

/* A loop's record of what the local buffers hold: the run (xrun) of the element whose unknowns xloc holds, and
 * whose rates vloc / aloc hold as well (-1: none). Elements of one run read the same unknowns (a tread's 15-40
 * blocks on one belt segment), so a loop over them gathers once a run; the loop's x, v, acc stay the same */
typedef struct {
  int x, full;
} gather_cache;

static inline int xrun_of(const ftcas_instance* s, const ftcas_array* a, int e) {
  const int off = s->xrun_off[a - s->m->arrays];
  return off >= 0 ? s->xrun[off + e] : -1;
}

/* gather (the unknowns and the rates the kernel reads) unless the buffers hold element e's run already */
static inline void gather_cached(ftcas_instance* s, const ftcas_array* a, int e, const double* x, const double* v,
                                 const double* acc, gather_cache* gc) {
  const int run = xrun_of(s, a, e);
  if (run >= 0 && run == gc->full) return;
  gather(s, a, e, x, v, acc);
  gc->x = gc->full = run;
}

/* gather_x unless xloc holds element e's run already */
static inline void gather_x_cached(ftcas_instance* s, const ftcas_array* a, int e, const double* x, gather_cache* gc) {
  const int run = xrun_of(s, a, e);
  if (run >= 0 && run == gc->x) return;
  gather_x(s, a, e, x);
  gc->x = run;
  gc->full = -1;                      /* the rates are another element's */
}

static int call(ftcas_instance* s, const ftcas_array* a, int e, int which, const double* modes, double t,
                const double* c, double* out0, double* out1) {
  const ftcas_kernel* k = &s->m->kernels[a->kernel];
  if (which == K_ACTIVE || which == K_BOUND) s->stats.activity_checks++;
  ftcas_fn f = which == K_EVAL ? k->eval : which == K_MASS ? k->mass : which == K_OUTPUT ? k->output
             : which == K_UPDATE ? k->update : which == K_RESIDUAL ? k->residual : which == K_BOUND ? k->bound
             : which == K_ROWS_JAC ? k->rows_jac : k->active;
  s->arg[0] = s->xloc;
  s->arg[1] = s->vloc;
  s->arg[2] = s->aloc;
  s->arg[3] = s->xloc + a->nq;
  s->arg[4] = s->xloc + a->nq + a->nz;
  s->arg[5] = modes ? modes + a->mode_off + (size_t)e * a->nmode : NULL;
  s->arg[6] = s->uloc;
  s->arg[7] = a->params + (size_t)e * a->np;
  s->arg[8] = &t;
  s->arg[9] = c;
  s->res[0] = out0;
  s->res[1] = out1;
  return f(s->arg, s->res, s->iw, s->w, 0);
}

static void gather_inputs(ftcas_instance* s, const ftcas_array* a, const double* u) {
  for (int j = 0; j < a->nu; ++j) s->uloc[j] = u[a->umap[j]];
}

/* a group's activity bound (ftcas_kernel.bound), evaluated once for the group when first needed */
typedef struct {
  int valid;
  double value;
} group_bound;

/* element e's activity where the screening looks at it: 1 if a mode of it says active; its group's bound B
 * where B <= 0 proves the whole group inactive (B stands in for the activity then: it only steers which
 * elements the next step's iterations leave out, and the check at that step's end looks again); else its
 * own activity check */
static int checked_activity(ftcas_instance* s, const ftcas_array* a, const ftcas_kernel* k, int e, group_bound* gb,
                            const double* x, const double* v, const double* acc, const double* modes, double t,
                            const double* c, double* act, gather_cache* gc);

/* the cheap answers inline (a mode says active, or the group's bound is known and proves it out: most elements
 * a screening loop visits), the calls out of line */
static inline int screened_activity(ftcas_instance* s, const ftcas_array* a, const ftcas_kernel* k, int e,
                                    group_bound* gb, const double* x, const double* v, const double* acc,
                                    const double* modes, double t, const double* c, double* act, gather_cache* gc) {
  *act = 1.0;
  if (active_by_mode(k, a, modes, e)) return FTCAS_OK;
  if (gb && gb->valid && gb->value <= 0.0) {
    *act = gb->value;
    return FTCAS_OK;
  }
  return checked_activity(s, a, k, e, gb, x, v, acc, modes, t, c, act, gc);
}

static int checked_activity(ftcas_instance* s, const ftcas_array* a, const ftcas_kernel* k, int e, group_bound* gb,
                            const double* x, const double* v, const double* acc, const double* modes, double t,
                            const double* c, double* act, gather_cache* gc) {
  if (gb && !gb->valid) {
    gather_x_cached(s, a, e, x, gc);
    if (call(s, a, e, K_BOUND, modes, t, c, &gb->value, NULL))
      return fail(s, FTCAS_ERR_KERNEL, "group activity bound failed on element %s[%d]", a->name, e);
    gb->valid = 1;
    if (gb->value <= 0.0) {
      *act = gb->value;
      return FTCAS_OK;
    }
  }
  if (k->active_rates) gather_cached(s, a, e, x, v, acc, gc);
  else gather_x_cached(s, a, e, x, gc);
  if (call(s, a, e, K_ACTIVE, modes, t, c, act, NULL))
    return fail(s, FTCAS_ERR_KERNEL, "activity check failed on element %s[%d]", a->name, e);
  return FTCAS_OK;
}

/* r += element e's residual (rl), jac += its Jacobian (jloc) if jac; a non-finite residual is an error. An
 * array without ground has every position (xmap, jac_pos) >= 0: no test per entry */
static int add_element(ftcas_instance* s, const ftcas_array* a, int e, double t, const double* rl, double* r,
                       double* jac) {
  const int nx = a->nq + a->nz + a->nw;
  const int* xm = a->xmap + (size_t)e * nx;
  const int ia = (int)(a - s->m->arrays);
  const int grounded = s->grounded[ia];
  /* x * 0 is NaN exactly for Inf / NaN: one test per element instead of a branch per entry */
  double nonfinite = 0.0;
  if (s->direct_off[ia] >= 0 && (s->direct[s->direct_off[ia] + e] & 1)) {
    /* the dofs' rows in one piece (the same sums: one addition to each row an element) */
    double* rq = r + (a->nq ? xm[0] : 0);
    for (int j = 0; j < a->nq; ++j) {
      nonfinite += rl[j] * 0.0;
      rq[j] += rl[j];
    }
    for (int j = a->nq; j < nx; ++j) {
      nonfinite += rl[j] * 0.0;
      r[xm[j]] += rl[j];
    }
  } else if (grounded) {
    for (int j = 0; j < nx; ++j) {
      nonfinite += rl[j] * 0.0;
      if (xm[j] >= 0) r[xm[j]] += rl[j];
    }
  } else {
    for (int j = 0; j < nx; ++j) {
      nonfinite += rl[j] * 0.0;
      r[xm[j]] += rl[j];
    }
  }
  if (nonfinite != nonfinite) {
    int j = 0;
    while (j < nx - 1 && isfinite(rl[j])) ++j;
    return fail(s, FTCAS_ERR_KERNEL, "non-finite residual in element %s[%d] (local variable %d) at t=%.9g",
                a->name, e, j, t);
  }
  if (jac) {
    const int* jp = a->jac_pos + (size_t)e * a->nnz_jac;
    if (grounded) {
      for (int k = 0; k < a->nnz_jac; ++k)
        if (jp[k] >= 0) jac[jp[k]] += s->jloc[k];
    } else {
      for (int k = 0; k < a->nnz_jac; ++k) jac[jp[k]] += s->jloc[k];
    }
  }
  return FTCAS_OK;
}

/* a fused array's element e has a non-finite residual: name the member element that gives it, as declared
 * (the members are the role-1 arrays of its element count; each evaluated alone) */
static int blame_member(ftcas_instance* s, const ftcas_array* fa, int e, const double* x, const double* v,
                        const double* acc, const double* modes, const double* u, double t, const double* c) {
  const ftcas_model* m = s->m;
  for (int ib = 0; ib < m->narrays; ++ib) {
    const ftcas_array* b = &m->arrays[ib];
    if (b->role != 1 || b->count != fa->count) continue;
    gather_inputs(s, b, u);
    gather(s, b, e, x, v, acc);
    if (call(s, b, e, K_RESIDUAL, modes, t, c, s->rloc, NULL)) continue;
    for (int j = 0; j < b->nq + b->nz + b->nw; ++j)
      if (!isfinite(s->rloc[j]))
        return fail(s, FTCAS_ERR_KERNEL, "non-finite residual in element %s[%d] (local variable %d) at t=%.9g",
                    b->name, e, j, t);
  }
  return FTCAS_ERR_KERNEL;            /* the fused array's own message stands */
}

/* the four lanes' arguments for elements e[0 .. 3] of array a (a short batch repeats its last element; such a
 * lane's results go unused): each lane's unknowns and the rates `reads` names, read where they lie for an
 * element whose parts lie in one piece each (direct), else gathered, once for lanes of one run of shared
 * unknowns (xrun_of); the inputs from uloc (gather_inputs) */
static void lanes_gather(ftcas_instance* s, const ftcas_array* a, const int* e, int reads, const double* x,
                         const double* v, const double* acc, const double* modes, const double* t, const double* c) {
  const int nx = a->nq + a->nz + a->nw, mx = s->lane_stride;
  const int ia = (int)(a - s->m->arrays);
  const int grounded = s->grounded[ia];
  const unsigned char* direct = s->direct_off[ia] >= 0 ? s->direct + s->direct_off[ia] : NULL;
  const double** arg = s->lane_arg;
  int from = -1, run_from = -1;
  for (int l = 0; l < FTCAS_LANES; ++l) {
    const int* xm = a->xmap + (size_t)e[l] * nx;
    const int in_place = direct ? direct[e[l]] : 0;
    if (in_place & 1) {               /* the dofs and their rates read where they lie: no copy (the same values) */
      const int q = a->nq ? xm[0] : 0;
      arg[l] = x + q;
      arg[FTCAS_LANES + l] = reads & 1 ? v + q : s->lane_v;
      arg[2 * FTCAS_LANES + l] = reads & 2 ? acc + q : s->lane_a;
      if (in_place == 7) {
        arg[3 * FTCAS_LANES + l] = a->nz ? x + xm[a->nq] : x;
        arg[4 * FTCAS_LANES + l] = a->nw ? x + xm[a->nq + a->nz] : x;
      } else {                        /* the states and algebraic unknowns (a few: a node's Maxwell arms) copied */
        double* xl = s->lane_x + (size_t)l * mx;
        gather_values(grounded, xm + a->nq, a->nz + a->nw, x, xl + a->nq);
        arg[3 * FTCAS_LANES + l] = xl + a->nq;
        arg[4 * FTCAS_LANES + l] = xl + a->nq + a->nz;
      }
    } else {
      const int run = xrun_of(s, a, e[l]);
      if (from < 0 || (e[l] != e[from] && (run < 0 || run != run_from))) {
        from = l;
        run_from = run;
        gather_values(grounded, xm, nx, x, s->lane_x + (size_t)l * mx);
        if (reads & 1) gather_values(grounded, xm, a->nq, v, s->lane_v + (size_t)l * mx);
        if (reads & 2) gather_values(grounded, xm, a->nq, acc, s->lane_a + (size_t)l * mx);
      }
      const double* xl = s->lane_x + (size_t)from * mx;
      arg[l] = xl;
      arg[FTCAS_LANES + l] = s->lane_v + (size_t)from * mx;
      arg[2 * FTCAS_LANES + l] = s->lane_a + (size_t)from * mx;
      arg[3 * FTCAS_LANES + l] = xl + a->nq;
      arg[4 * FTCAS_LANES + l] = xl + a->nq + a->nz;
    }
    arg[5 * FTCAS_LANES + l] = modes ? modes + a->mode_off + (size_t)e[l] * a->nmode : NULL;
    arg[6 * FTCAS_LANES + l] = s->uloc;
    arg[7 * FTCAS_LANES + l] = a->params + (size_t)e[l] * a->np;
    arg[8 * FTCAS_LANES + l] = t;
    arg[9 * FTCAS_LANES + l] = c;
  }
  arg[10 * FTCAS_LANES] = a->params;  /* the parameters every element has alike (c_lanes.ALIKE_PARAMS_SLOT) */
}

/* the four-lane function f4 on the n <= FTCAS_LANES elements e[0 .. n) of array a (a short batch is padded as in
 * lanes_gather), lane l's results at out + l stride; reads: the rates f4 reads (ftcas_kernel.rates_read's bits) */
static inline int lanes_eval(ftcas_instance* s, const ftcas_array* a, ftcas_fn f4, int* e, int n, int reads,
                             const double* x, const double* v, const double* acc, const double* modes, const double* t,
                             const double* c, double* out, int stride) {
  for (int l = n; l < FTCAS_LANES; ++l) e[l] = e[n - 1];
  lanes_gather(s, a, e, reads, x, v, acc, modes, t, c);
  for (int l = 0; l < FTCAS_LANES; ++l) {
    s->lane_res[l] = out + (size_t)l * stride;
    s->lane_res[FTCAS_LANES + l] = NULL;
  }
  return f4(s->lane_arg, s->lane_res, s->iw, s->w, 0);
}

/* the residuals of the n <= FTCAS_LANES elements e[0 .. n) of array a by its four-lane function, added to r in
 * their order (as one at a time: the same sums) */
static int assemble_lanes(ftcas_instance* s, const ftcas_array* a, const ftcas_kernel* k, int* e, int n,
                          const double* x, const double* v, const double* acc, const double* modes, const double* u,
                          const double* t, const double* c, double* r) {
  if (lanes_eval(s, a, k->residual4, e, n, k->rates_read, x, v, acc, modes, t, c, s->lane_r, s->lane_stride))
    return fail(s, FTCAS_ERR_KERNEL, "kernel %s failed on elements %s[%d..%d]", k->name, a->name, e[0], e[n - 1]);
  for (int l = 0; l < n; ++l) {
    const int st = add_element(s, a, e[l], *t, s->lane_r + (size_t)l * s->lane_stride, r, NULL);
    if (st) return a->role == 2 ? blame_member(s, a, e[l], x, v, acc, modes, u, *t, c) : st;
  }
  return FTCAS_OK;
}

/* assemble's loop over an array whose elements always contribute (no activity): the kernel's arguments
 * but the element's modes and parameters are set once for the array (with the gathers without ground,
 * some 3 % of a rolling tire's step) */
static int assemble_all(ftcas_instance* s, const ftcas_array* a, const ftcas_kernel* k, const double* x,
                        const double* v, const double* acc, const double* modes, const double* u, const double* t,
                        const double* c, double* r, double* jac) {
  if (!jac && k->residual4) {
    for (int e0 = 0; e0 < a->count; e0 += FTCAS_LANES) {
      int e[FTCAS_LANES];
      const int n = a->count - e0 < FTCAS_LANES ? a->count - e0 : FTCAS_LANES;
      for (int l = 0; l < n; ++l) e[l] = e0 + l;
      const int st = assemble_lanes(s, a, k, e, n, x, v, acc, modes, u, t, c, r);
      if (st) return st;
    }
    return FTCAS_OK;
  }
  const ftcas_fn f = jac ? k->eval : k->residual;
  const double** arg = s->arg;
  arg[0] = s->xloc; arg[1] = s->vloc; arg[2] = s->aloc; arg[3] = s->xloc + a->nq; arg[4] = s->xloc + a->nq + a->nz;
  arg[6] = s->uloc; arg[8] = t; arg[9] = c;
  s->res[0] = s->rloc;
  s->res[1] = jac ? s->jloc : NULL;
  for (int e = 0; e < a->count; ++e) {
    gather(s, a, e, x, v, acc);
    arg[5] = modes ? modes + a->mode_off + (size_t)e * a->nmode : NULL;
    arg[7] = a->params + (size_t)e * a->np;
    if (f(arg, s->res, s->iw, s->w, 0))
      return fail(s, FTCAS_ERR_KERNEL, "kernel %s failed on element %s[%d]", k->name, a->name, e);
    const int st = add_element(s, a, e, *t, s->rloc, r, jac);
    if (st) return a->role == 2 ? blame_member(s, a, e, x, v, acc, modes, u, *t, c) : st;
  }
  return FTCAS_OK;
}

static int eval_list(ftcas_instance* s, const ftcas_array* a, int which, const int* list, int n, const double* x,
                     const double* v, const double* acc, const double* modes, double t, const double* c,
                     double* out);

/* r = sum of element residuals at (x, v, acc, u, t); jac (if not NULL) += element Jacobians with c */
static int assemble(ftcas_instance* s, const double* x, const double* v, const double* acc, const double* u,
                    const double* modes, double t, const double* c, double* r, double* jac) {
  const ftcas_model* m = s->m;
  memset(r, 0, sizeof(double) * m->nx);
  if (jac) memset(jac, 0, sizeof(double) * m->jac_nnz);
  for (int ia = 0; ia < m->narrays; ++ia) {
    const ftcas_array* a = &m->arrays[ia];
    const ftcas_kernel* k = &m->kernels[a->kernel];
    if (a->role == 1) continue;       /* assembled by its fused array */
    if (!k->active) {
      gather_inputs(s, a, u);
      const int st = assemble_all(s, a, k, x, v, acc, modes, u, &t, c, r, jac);
      if (st) return st;
      continue;
    }
    /* while screening, the elements not screened out at the start of the step, from their list (a scan of
     * the far marks costs as much as the few near elements of a tread: 900 marks, five times a step) */
    int* near = s->screening && s->far_off[ia] >= 0 ? s->near + s->far_off[ia] : NULL;
    const int visits = near ? s->near_count[ia] : a->count;
    double* act_last = s->far_off[ia] >= 0 ? s->act_last + s->far_off[ia] : NULL;
    /* a near element found well out of action (ITERATION_DROP of its margin: the tread's 0.25 mm, some
     * hundred times what an iteration's correction moves a block) leaves this step's iterations: it is
     * marked far, and the check at the step's end looks at it again with the others */
    const double drop = -ITERATION_DROP * k->active_margin;
    int kept = 0;
    gather_cache gc = {-1, -1};
    /* the residuals four at a time where the kernel has the lanes for it: the active elements wait in pending */
    const int lanes = !jac && k->residual4;
    int pending[FTCAS_LANES], npending = 0;
    gather_inputs(s, a, u);
    /* the activity checks first, a list at a time (four at a time where the kernel has the lanes): the elements
     * a mode does not say active */
    int nchecks = 0;
    for (int j_visit = 0; j_visit < visits; ++j_visit) {
      const int e = near ? near[j_visit] : j_visit;
      if (!active_by_mode(k, a, modes, e)) s->iter_checks[nchecks++] = e;
    }
    if (nchecks) {
      const int st = eval_list(s, a, K_ACTIVE, s->iter_checks, nchecks, x, v, acc, modes, t, c, s->iter_act);
      if (st) return st;
    }
    for (int j_visit = 0, j_check = 0; j_visit < visits; ++j_visit) {
      const int e = near ? near[j_visit] : j_visit;
      double act = 1.0;
      if (j_check < nchecks && s->iter_checks[j_check] == e) act = s->iter_act[j_check++];
      if (act_last) act_last[e] = act;
      if (!(act > 0.0)) {             /* contributes exactly nothing */
        if (near && act < drop) s->far[s->far_off[ia] + e] = 1;
        else if (near) near[kept++] = e;
        continue;
      }
      if (near) near[kept++] = e;
      if (lanes) {
        pending[npending++] = e;
        if (npending == FTCAS_LANES) {
          const int st = assemble_lanes(s, a, k, pending, npending, x, v, acc, modes, u, &t, c, r);
          if (st) return st;
          npending = 0;
        }
        continue;                     /* gathered with its batch */
      }
      gather_cached(s, a, e, x, v, acc, &gc);
      if (call(s, a, e, jac ? K_EVAL : K_RESIDUAL, modes, t, c, s->rloc, jac ? s->jloc : NULL))
        return fail(s, FTCAS_ERR_KERNEL, "kernel %s failed on element %s[%d]", k->name, a->name, e);
      const int st = add_element(s, a, e, t, s->rloc, r, jac);
      if (st) return st;
    }
    if (npending) {
      const int st = assemble_lanes(s, a, k, pending, npending, x, v, acc, modes, u, &t, c, r);
      if (st) return st;
    }
    if (near) s->near_count[ia] = kept;
  }
  return FTCAS_OK;
}

/* function `which` (K_ACTIVE or K_BOUND) of the elements list[0 .. n) of array a into out[0 .. n) (room for
 * FTCAS_LANES - 1 more): four at a time by its four-lane form where the kernel has one (the same bits), else one at
 * a time; each counts as an activity check */
static int eval_list(ftcas_instance* s, const ftcas_array* a, int which, const int* list, int n, const double* x,
                     const double* v, const double* acc, const double* modes, double t, const double* c,
                     double* out) {
  const ftcas_kernel* k = &s->m->kernels[a->kernel];
  const ftcas_fn f4 = which == K_BOUND ? k->bound4 : k->active4;
  /* a group bound reads the unknowns alone, an activity check the rates too where it says so */
  const int rates = which == K_ACTIVE && k->active_rates;
  const char* what = which == K_BOUND ? "group activity bound" : "activity check";
  if (f4) {
    for (int j = 0; j < n; j += FTCAS_LANES) {
      int e[FTCAS_LANES];
      const int nl = n - j < FTCAS_LANES ? n - j : FTCAS_LANES;
      for (int l = 0; l < nl; ++l) e[l] = list[j + l];
      s->stats.activity_checks += nl;
      if (lanes_eval(s, a, f4, e, nl, rates ? k->rates_read : 0, x, v, acc, modes, &t, c, out + j, 1))
        return fail(s, FTCAS_ERR_KERNEL, "%s failed on elements %s[%d..%d]", what, a->name, e[0], e[nl - 1]);
    }
    return FTCAS_OK;
  }
  gather_cache gc = {-1, -1};
  for (int j = 0; j < n; ++j) {
    const int e = list[j];
    if (rates) gather_cached(s, a, e, x, v, acc, &gc);
    else gather_x_cached(s, a, e, x, &gc);
    if (call(s, a, e, which, modes, t, c, out + j, NULL))
      return fail(s, FTCAS_ERR_KERNEL, "%s failed on element %s[%d]", what, a->name, e);
  }
  return FTCAS_OK;
}

/* screen's look at the far elements of screened array ia (mark = 0: the step's end check) or at every element
 * (mark = 1 without a last look to go by): each one's activity into act_last, as screened_activity gives it (1
 * where a mode says active, its group's bound B where B <= 0 proves the group inactive, else its own check), the
 * group bounds and then the checks each a list at a time (eval_list: four at a time, a tread's segments and its
 * blocks on one segment side by side); far and the count as screen's */
static int screen_array(ftcas_instance* s, int ia, int mark, const double* x, const double* v, const double* acc,
                        const double* modes, double t, const double* c, int* counted) {
  const ftcas_array* a = &s->m->arrays[ia];
  const ftcas_kernel* k = &s->m->kernels[a->kernel];
  const double margin = k->active_margin;
  unsigned char* far = s->far + s->far_off[ia];
  double* act_last = s->act_last + s->far_off[ia];
  const unsigned char* heads = k->bound ? s->group_head + s->far_off[ia] : NULL;
  const int* group_len = heads ? s->group_len + s->far_off[ia] : NULL;
  /* where a mode says active: the bytes kept with the instance's modes, which a step screens with (a loop over far
   * groups reads them instead of a mode a cache line apart per element) */
  const unsigned char* on = s->by_mode + s->far_off[ia];
  /* the elements waiting for their group's bound, in runs [from, to) of one group (a whole group of far elements
   * at once: most of a tread's segments and a side wall's nodes at the step's end) */
  int *pending_from = s->scr_pending, *pending_to = s->scr_pending_to, *pending_group = s->scr_pending_group;
  int *bound_at = s->scr_bound_at, *checks = s->scr_checks;
  int npending = 0, nbounds = 0, nchecks = 0, count = 0;
#define FTCAS_SETTLE(e, act)                                   \
  do {                                                         \
    const double act_ = (act);                                 \
    act_last[e] = act_;                                        \
    if (mark) {                                                \
      far[e] = act_ < -margin;                                 \
      count += far[e];                                         \
    } else if (act_ > 0.0) {                                   \
      far[e] = 0;                                              \
      count++;                                                 \
    }                                                          \
  } while (0)
  if (!heads) {
    for (int e = 0; e < a->count; ++e) {
      if (!mark && !far[e]) continue;
      if (on[e]) FTCAS_SETTLE(e, 1.0);
      else checks[nchecks++] = e;
    }
  }
  for (int e0 = 0; heads && e0 < a->count; e0 += group_len[e0]) {
    const int e1 = e0 + group_len[e0];
    int visited = 0, by_mode = 0;
    for (int e = e0; e < e1; ++e) visited += mark || far[e];
    if (!visited) continue;
    if (visited == e1 - e0)
      for (int e = e0; e < e1; ++e) by_mode |= on[e];
    if (visited == e1 - e0 && !by_mode) {   /* the whole group waits for its bound */
      pending_from[npending] = e0;
      pending_to[npending] = e1;
      pending_group[npending++] = nbounds;
      bound_at[nbounds++] = e0;
      continue;
    }
    int group = -1;                   /* its bound: asked for at its first element that needs it */
    for (int e = e0; e < e1; ++e) {
      if (!mark && !far[e]) continue;
      if (on[e]) {
        FTCAS_SETTLE(e, 1.0);
        continue;
      }
      if (group < 0) {
        group = nbounds;
        bound_at[nbounds++] = e;
      }
      pending_from[npending] = e;
      pending_to[npending] = e + 1;
      pending_group[npending++] = group;
    }
  }
  int st = eval_list(s, a, K_BOUND, bound_at, nbounds, x, v, acc, modes, t, c, s->scr_bound);
  for (int j = 0; j < npending && !st; ++j) {
    const double b = s->scr_bound[pending_group[j]];
    if (b <= 0.0)
      for (int e = pending_from[j]; e < pending_to[j]; ++e) FTCAS_SETTLE(e, b);
    else
      for (int e = pending_from[j]; e < pending_to[j]; ++e) checks[nchecks++] = e;
  }
  if (!st) st = eval_list(s, a, K_ACTIVE, checks, nchecks, x, v, acc, modes, t, c, s->scr_act);
  for (int j = 0; j < nchecks && !st; ++j) FTCAS_SETTLE(checks[j], s->scr_act[j]);
#undef FTCAS_SETTLE
  *counted += count;
  return st;
}

/* mark (mark = 1) the elements of screened arrays further than their margin from activity, or
 * (mark = 0) count the marked ones that came into action; at (x, v, acc, u, t). Marking after an
 * accepted step takes each element's activity where it was last looked at in that step (at its end:
 * the far ones by the check below, the others in the last iteration), a step behind the point asked
 * for: the mark only spares work, and the check at the end of the step, which looks again at every
 * marked element, keeps the step exact */
static int screen(ftcas_instance* s, int mark, const double* x, const double* v, const double* acc, const double* u,
                  const double* modes, double t, const double* c, int* count) {
  const ftcas_model* m = s->m;
  /* counts and sizes in locals: the far marks are chars, which may alias anything, so a count kept through
   * the pointer was stored and reloaded at every element */
  int counted = 0;
  for (int ia = 0; ia < m->narrays; ++ia) {
    if (s->far_off[ia] < 0) continue;
    const ftcas_array* a = &m->arrays[ia];
    const ftcas_kernel* k = &m->kernels[a->kernel];
    const double margin = k->active_margin;
    const int n = a->count;
    unsigned char* far = s->far + s->far_off[ia];
    double* act_last = s->act_last + s->far_off[ia];
    int* near = s->near + s->far_off[ia];   /* the iterations' list of the elements left in */
    int n_near = 0;
    if (mark && s->act_valid) {
      for (int e = 0; e < n; ++e) {
        const int f = act_last[e] < -margin;
        far[e] = (unsigned char)f;
        counted += f;
        near[n_near] = e;
        n_near += !f;
      }
      s->near_count[ia] = n_near;
      continue;
    }
    gather_inputs(s, a, u);
    const int st = screen_array(s, ia, mark, x, v, acc, modes, t, c, &counted);
    if (st) return st;
    if (mark) {
      for (int e = 0; e < n; ++e) {
        near[n_near] = e;
        n_near += !far[e];
      }
      s->near_count[ia] = n_near;
    }
  }
  *count = counted;
  return FTCAS_OK;
}

/* r[q,z rows] += M * rate;  jac[mass entries] += (c_mass for q rows, c_cap for z rows) * M */
static void add_inertia(ftcas_instance* s, const double* restrict rate, double c_mass, double c_cap,
                        double* restrict r, double* restrict jac) {
  const ftcas_model* m = s->m;
  const int nq = m->nq, nqz = m->nq + m->nz;
  const int* restrict ptr = m->mass_rowptr;
  const int* restrict col = m->mass_colind;
  const double* restrict mass = s->mass;
  if (s->mass_diagonal) {             /* one entry a row, its own (lumped masses: a tire), four rows at a time */
    for (int i = 0; i < nqz; ++i) r[i] += mass[i] * rate[i];
  } else {
    /* each row's sum in a local, in the same order (the same bits): through r the compiler reloaded it */
    for (int i = 0; i < nqz; ++i) {
      double ri = r[i];
      for (int k = ptr[i]; k < ptr[i + 1]; ++k) ri += mass[k] * rate[col[k]];
      r[i] = ri;
    }
  }
  if (!jac) return;
  const int* restrict to_jac = m->mass_to_jac;
  for (int i = 0; i < nqz; ++i) {
    const double ci = i < nq ? c_mass : c_cap;
    for (int k = ptr[i]; k < ptr[i + 1]; ++k) jac[to_jac[k]] += ci * mass[k];
  }
}

/* the factors in hand are of the fix rows' present modes: keep those modes; nothing to fix this step */
static void fix_rows_snapshot(ftcas_instance* s) {
  const ftcas_model* m = s->m;
  for (int ia = 0; ia < m->narrays; ++ia) {
    const ftcas_array* a = &m->arrays[ia];
    if (s->fix_off[ia] < 0) continue;
    double* at = s->fix_modes_at + s->fix_off[ia];
    for (int e = 0; e < a->count; ++e)
      for (int j = 0; j < a->nfix_modes; ++j)
        at[(size_t)e * a->nfix_modes + j] = s->modes[a->mode_off + (size_t)e * a->nmode + a->fix_modes[j]];
  }
  s->fix_valid = 1;
  s->fix_built = 1;
  s->nfix = 0;
}

/* The LU factors a step keeps are of the modes of the step they were made in. A friction element's slider
 * that has switched between stick and slide since has another Jacobian row (sliding, its rate follows the
 * belt's deflection; sticking, it does not), and the kept factors' correction of it is off by that coupling
 * times the belt's correction: the slider converges slowest of all unknowns (rt: the largest correction
 * in 95 % of first and second iterations). Such rows (ftcas_array.fix_rows: first-order states of one
 * element whose Jacobian row depends on its modes) get their correction anew from their own row, given
 * the others' corrections (one Gauss-Seidel pass over them after each solve; the rest of the system barely
 * feels one slider). Here: the rows of elements whose modes differ from the factors', with their step
 * Jacobian rows at this iteration's point (x, v, acc, u: the alpha point) and the capacity c_cap M. */
static int fix_rows_build(ftcas_instance* s, const double* x, const double* v, const double* acc, const double* u,
                          double t, const double* c, double c_cap) {
  const ftcas_model* m = s->m;
  s->fix_built = 1;
  s->nfix = 0;
  if (!s->fix_valid) return FTCAS_OK;
  int nval = 0;
  for (int ia = 0; ia < m->narrays; ++ia) {
    const ftcas_array* a = &m->arrays[ia];
    if (s->fix_off[ia] < 0) continue;
    const double* at = s->fix_modes_at + s->fix_off[ia];
    const int n = a->nq + a->nz + a->nw;
    int inputs = 0;
    for (int e = 0; e < a->count; ++e) {
      const double* md = s->modes + a->mode_off + (size_t)e * a->nmode;
      int same = 1;
      /* shifted factors: element e's rows are those the factors had for its image e + p shift */
      const int ef = s->sym_p ? (int)((e + (long)s->sym_p * a->sym_shift) % a->count) : e;
      for (int j = 0; j < a->nfix_modes && same; ++j) same = md[a->fix_modes[j]] == at[(size_t)ef * a->nfix_modes + j];
      if (same) continue;
      if (!inputs) {
        gather_inputs(s, a, u);
        inputs = 1;
      }
      gather(s, a, e, x, v, acc);
      /* the Jacobian's entries in the mode rows alone (a node's 2 slider rows of 25): entry k is the element
       * Jacobian's nonzero rows_jac_entries[k] */
      const ftcas_kernel* kk = &m->kernels[a->kernel];
      if (call(s, a, e, K_ROWS_JAC, s->modes, t, c, s->jloc, NULL))
        return fail(s, FTCAS_ERR_KERNEL, "kernel %s failed on element %s[%d]", kk->name, a->name, e);
      const int* xm = a->xmap + (size_t)e * n;
      const int* jp = a->jac_pos + (size_t)e * a->nnz_jac;
      for (int j = 0; j < a->nfix_rows; ++j) {
        const int g = xm[a->fix_rows[j]], lo = m->jac_rowptr[g], len = m->jac_rowptr[g + 1] - lo;
        double* val = s->fix_val + nval;
        for (int p = 0; p < len; ++p) val[p] = 0.0;
        for (int k = 0; k < kk->nrows_jac; ++k) {
          const int pos = jp[kk->rows_jac_entries[k]];
          if (pos >= lo && pos < lo + len) val[pos - lo] += s->jloc[k];
        }
        for (int k = m->mass_rowptr[g]; k < m->mass_rowptr[g + 1]; ++k) val[m->mass_to_jac[k] - lo] += c_cap * s->mass[k];
        s->fix_row[s->nfix] = g;
        s->fix_start[s->nfix] = nval;
        s->nfix++;
        nval += len;
      }
    }
  }
  return FTCAS_OK;
}

/* dx[g] = -(r[g] + sum over its row's other columns J[g][j] dx[j]) / J[g][g] for each row to fix */
static void fix_rows_apply(ftcas_instance* s) {
  const ftcas_model* m = s->m;
  for (int f = 0; f < s->nfix; ++f) {
    const int g = s->fix_row[f], lo = m->jac_rowptr[g], len = m->jac_rowptr[g + 1] - lo;
    const double* val = s->fix_val + s->fix_start[f];
    double sum = s->r[g], diag = 0.0;
    for (int p = 0; p < len; ++p) {
      const int j = m->jac_colind[lo + p];
      if (j == g) diag = val[p];
      else sum += val[p] * s->dx[j];
    }
    const double dxg = -sum / diag;
    if (isfinite(dxg)) {
      s->dx[g] = dxg;
      s->stats.row_fixes++;
    }
  }
}

static int factor(ftcas_instance* s, double t) {
  const ftcas_model* m = s->m;
  int bad = -1;
  s->stats.factorizations++;
  /* the LU works on the Jacobian's CSR values directly: a2lu maps them into lu[] */
  if (ftcas_lu_factor_planned(&m->lu, s->lu_plan, s->jac, s->lu, s->lu_inv_pivot, m->pivot_tol, &bad) != FTCAS_LU_OK) {
    char buf[32];
    return fail(s, FTCAS_ERR_SINGULAR,
                "singular Jacobian at t=%.9g: no pivot for the equation of %s (a dof without mass or stiffness, "
                "or an algebraic variable its equation does not determine)",
                t, var_name(m, bad, buf, sizeof buf));
  }
  fix_rows_snapshot(s);
  s->lu_age = 0;
  if (s->sym_on) {
    s->sym_phase_f = s->sym_phase_now;
    if (s->sym_p)
      for (int i = 0; i < m->nx; ++i) s->sym_pi[i] = i;
    s->sym_p = 0;
  }
  return FTCAS_OK;
}

/* the phase of the cyclic symmetry at inputs u and unknowns x: atan2 of its two linear forms of u, plus its
 * unknowns' terms */
static double sym_phase(const ftcas_model* m, const double* u, const double* x) {
  const int nu = m->nu;
  const double* c = m->sym_phase;
  double fy = c[nu], fx = c[2 * nu + 1];
  for (int j = 0; j < nu; ++j) {
    fy += c[j] * u[j];
    fx += c[nu + 1 + j] * u[j];
  }
  double extra = 0.0;
  for (int k = 0; k < m->sym_nphase_unknowns; ++k) extra += m->sym_phase_coef[k] * x[m->sym_phase_unknown[k]];
  return (fy != 0.0 || fx != 0.0 ? atan2(fy, fx) : 0.0) + extra;
}

/* the phase steps (2 pi / period each, within half a turn) from phase f to this step's */
static double phase_steps(const ftcas_instance* s, double f) {
  const double two_pi = 6.283185307179586;
  double d = s->sym_phase_now - f;
  d -= two_pi * floor(d / two_pi + 0.5);        /* into [-pi, pi) */
  return d * s->m->sym_period / two_pi;
}

/* Kept factors for a step at another phase: the model there is the factors' one with every unknown i in the
 * place of perm^p(i), p = -(phase steps since the factorisation), so J_now[i][j] ~ J_f[pi(i)][pi(j)] and the
 * step solves J_f y = b' with b'[pi(i)] = b[i], dx[j] = y[pi(j)]: the LU's solve with its own permutation
 * composed with pi (ftcas_lu_solve_planned_in). pi is moved one power at a time, the shorter way round. A
 * tire: its patch moves on by a segment every 8 steps (rt), and the factors serve as if made where it is now
 * (to half a segment) */
static void sym_follow(ftcas_instance* s) {
  const ftcas_model* m = s->m;
  const int n = m->sym_period, nx = m->nx;
  const double k = phase_steps(s, s->sym_phase_f);
  if (!isfinite(k)) return;           /* a NaN input: the step's residual reports it */
  int p = -(int)lround(k);
  p = ((p % n) + n) % n;
  if (p == s->sym_p) return;
  /* pi = sym_perm^p along each cycle of sym_perm: one pass for any shift (a pass of sym_perm for each segment
   * of it took a tenth of the step at 240 segments, where the patch crosses a segment every other step and the
   * two sets of factors lie many segments apart; seventeenth session) */
  int* restrict pi = s->sym_pi;
  for (int c = 0; c < s->sym_ncyc; ++c) {
    const int* cyc = s->sym_cyc + s->sym_cyc_ptr[c];
    const int len = s->sym_cyc_ptr[c + 1] - s->sym_cyc_ptr[c];
    for (int j = 0, to = p % len; j < len; ++j, to = to + 1 == len ? 0 : to + 1) pi[cyc[j]] = cyc[to];
  }
  /* the solve's permutation pi^-1 o perm: sym_lu_perm[k] = j where pi(j) = perm[k] */
  for (int j = 0; j < nx; ++j) s->sym_lu_perm[s->lu_perm_inv[pi[j]]] = j;
  s->sym_p = p;
}

/* the other set of factors in hand (alt_*), this one put aside */
static void bank_swap(ftcas_instance* s) {
  double* t;
  t = s->lu; s->lu = s->alt_lu; s->alt_lu = t;
  t = s->lu_inv_pivot; s->lu_inv_pivot = s->alt_inv_pivot; s->alt_inv_pivot = t;
  t = s->fix_modes_at; s->fix_modes_at = s->alt_fix_modes_at; s->alt_fix_modes_at = t;
  int i = s->fix_valid; s->fix_valid = s->alt_fix_valid; s->alt_fix_valid = i;
  i = s->lu_age; s->lu_age = s->alt_lu_age; s->alt_lu_age = i;
  double d = s->lu_h; s->lu_h = s->alt_lu_h; s->alt_lu_h = d;
  d = s->sym_phase_f; s->sym_phase_f = s->alt_phase_f; s->alt_phase_f = d;
}

/* how far (in segments, 0 .. 1/2) the phase is from the nearest shift of factors made at phase f */
static double bank_mismatch(const ftcas_instance* s, double f) {
  const double k = phase_steps(s, f);
  return fabs(k - nearbyint(k));
}

/* the set of factors a step at phase sym_phase_now starts from: the nearer of the two that serve step h */
static void bank_choose(ftcas_instance* s, double h, int limit) {
  const int alt_ok = s->alt_lu_h == h && s->alt_lu_age <= limit;
  if (!alt_ok) return;
  const int cur_ok = s->lu_h == h && s->lu_age <= limit;
  if (!cur_ok || bank_mismatch(s, s->alt_phase_f) < bank_mismatch(s, s->sym_phase_f)) bank_swap(s);
}

/* no factors a step may start from (a new state, a failed step, another matrix factored) */
static void lu_forget(ftcas_instance* s) {
  s->lu_h = 0.0;
  s->alt_lu_h = 0.0;
}

/* dx = -J^-1 r with the factors in hand */
static void solve(ftcas_instance* s) {
  const int nx = s->m->nx;
  for (int i = 0; i < nx; ++i) s->dx[i] = -s->r[i];
  /* factors of another phase (sym_follow): in the shifted numbering */
  ftcas_lu_solve_planned_in(&s->m->lu, s->sym_p ? s->sym_lu_perm : s->m->lu.perm, s->lu_plan, s->lu,
                            s->lu_inv_pivot, s->dx, s->lu_work);
}

static int factor_solve(ftcas_instance* s, double t) {
  int st = factor(s, t);
  if (st == FTCAS_OK) solve(s);
  return st;
}

ftcas_instance* ftcas_new(const ftcas_model* m, char* err, int errlen) {
  if (!m || m->abi_version != FTCAS_ABI_VERSION) {
    if (err) snprintf(err, errlen, "model is NULL or built for another ftcas runtime ABI");
    return NULL;
  }
  if (m->soil) {
    const ftcas_soil_model* g = m->soil;
    if (!(g->nx > 0 && g->ny > 0 && g->dx > 0.0 && g->dy > 0.0 && isfinite(g->x0) && isfinite(g->y0)
          && g->narrays >= 0 && (g->narrays == 0 || g->arrays))) {
      if (err) snprintf(err, errlen, "bad ground memory grid (%d x %d cells of %g x %g m)", g->nx, g->ny, g->dx, g->dy);
      return NULL;
    }
    for (int k = 0; k < g->narrays; ++k) {
      const ftcas_soil_array* sa = &g->arrays[k];
      const int na = sa->array >= 0 && sa->array < m->narrays ? m->arrays[sa->array].nmode : -1;
      if (na < 0 || sa->zmax < 0 || sa->zmax >= na || sa->contact < 0 || sa->contact >= na || sa->tip_x < 0
          || sa->tip_x >= na || sa->tip_y < 0 || sa->tip_y >= na || !sa->length || !sa->width) {
        if (err) snprintf(err, errlen, "bad ground memory array %d (model array %d)", k, sa->array);
        return NULL;
      }
    }
  }
  for (int ia = 0; ia < m->narrays; ++ia)
    if (m->arrays[ia].nfix_rows > 0 && !m->kernels[m->arrays[ia].kernel].rows_jac) {
      if (err) snprintf(err, errlen, "array %s has fix rows but its kernel %s no rows_jac function",
                        m->arrays[ia].name, m->kernels[m->arrays[ia].kernel].name);
      return NULL;
    }
  /* the kernels' four-lane functions read the parameters their generation found alike in every element from one
   * lane: data that differ there (not the data the kernels were generated with) would give other elements' values */
  for (int ia = 0; ia < m->narrays; ++ia) {
    const ftcas_array* a = &m->arrays[ia];
    const ftcas_kernel* k = &m->kernels[a->kernel];
    for (int j = 0; j < k->nuniform_params; ++j) {
      const int p = k->uniform_params[j];
      if (p >= a->np) {
        if (err) snprintf(err, errlen, "model data: kernel %s reads parameter %d, array %s has %d", k->name, p, a->name,
                          a->np);
        return NULL;
      }
      for (int e = 1; e < a->count; ++e)
        if (!(a->params[(size_t)e * a->np + p] == a->params[p])) {
          if (err) snprintf(err, errlen, "model data: parameter %d of array %s differs between elements %d and 0, but "
                            "kernel %s was generated for data where it is alike; regenerate the model's code", p,
                            a->name, e, k->name);
          return NULL;
        }
    }
  }
  if (m->sym_period > 1 && !(m->newton_cyclic_second_set_angle >= 0.0 && isfinite(m->newton_cyclic_second_set_angle))) {
    if (err) snprintf(err, errlen, "model data: newton_cyclic_second_set_angle must be a finite angle >= 0 (rad), got %g",
                      m->newton_cyclic_second_set_angle);
    return NULL;
  }
  ftcas_instance* s = (ftcas_instance*)calloc(1, sizeof(ftcas_instance));
  if (!s) {
    if (err) snprintf(err, errlen, "out of memory");
    return NULL;
  }
  s->m = m;
  s->mass_diagonal = 1;
  for (int i = 0; i < m->nq + m->nz && s->mass_diagonal; ++i)
    s->mass_diagonal = m->mass_rowptr[i] == i && m->mass_rowptr[i + 1] == i + 1 && m->mass_colind[i] == i;
  s->newton_tol = m->newton_tol;
  s->newton_rtol = m->newton_rtol;
  int ok = 1;
  const int nx = m->nx, nqz = m->nq + m->nz;
  s->x = dalloc(nx, &ok); s->x_old = dalloc(nx, &ok); s->xa = dalloc(nx, &ok);
  s->v = dalloc(m->nq, &ok); s->v_old = dalloc(m->nq, &ok); s->va = dalloc(m->nq, &ok);
  s->acc = dalloc(nqz, &ok); s->acc_old = dalloc(nqz, &ok); s->acc_prev = dalloc(nqz, &ok); s->acc_m = dalloc(nqz, &ok);
  s->u = dalloc(m->nu, &ok); s->ua = dalloc(m->nu, &ok);
  s->u_depth = dalloc((size_t)(FTCAS_MAX_DEPTH + 1) * (m->nu ? m->nu : 1), &ok);
  s->modes = dalloc(m->nmode, &ok);
  s->r = dalloc(nx, &ok); s->dx = dalloc(nx, &ok); s->jac = dalloc(m->jac_nnz, &ok);
  s->lu_work = dalloc(nx, &ok); s->lu_inv_pivot = dalloc(nx, &ok);
  s->lu_iwork = (int*)calloc(nx ? nx : 1, sizeof(int));
  if (s->lu_iwork) {
    const long nplan = ftcas_lu_plan_size(&m->lu, s->lu_iwork);
    s->lu_plan = (int*)malloc((size_t)nplan * sizeof(int));
    if (s->lu_plan) {
      ftcas_lu_plan_build(&m->lu, s->lu_plan, s->lu_iwork);
      s->lu = dalloc((size_t)ftcas_lu_planned_size(&m->lu, s->lu_plan), &ok);
    }
  }
  s->mass = dalloc(m->mass_nnz, &ok);
  if (m->sym_period > 1 && m->newton_cyclic_reuse_steps > 0 && m->sym_perm && m->sym_phase) {
    s->sym_on = 1;
    s->sym_pi = (int*)malloc(sizeof(int) * (size_t)(nx ? nx : 1));
    s->sym_cyc = (int*)malloc(sizeof(int) * (size_t)(nx ? nx : 1));
    s->sym_cyc_ptr = (int*)malloc(sizeof(int) * (size_t)(nx + 1));
    s->sym_lu_perm = (int*)malloc(sizeof(int) * (size_t)(nx ? nx : 1));
    s->lu_perm_inv = (int*)malloc(sizeof(int) * (size_t)(nx ? nx : 1));
    if (!s->sym_pi || !s->sym_cyc || !s->sym_cyc_ptr || !s->sym_lu_perm || !s->lu_perm_inv) ok = 0;
    for (int k = 0; ok && k < nx; ++k) s->lu_perm_inv[m->lu.perm[k]] = k;
    /* a ring so fine that no step lies that far from a set's phase keeps one set (alt_lu, allocated, is never
     * touched). At least a quarter segment: a set that stopped serving nearer its phase has none half a segment
     * off to serve better (a coarse ring's quarter car: fewer factorisations so) */
    s->second_set_segments = fmax(0.25, m->newton_cyclic_second_set_angle * m->sym_period / 6.283185307179586);
    s->alt_inv_pivot = dalloc(nx, &ok);
    if (s->lu_plan) s->alt_lu = dalloc((size_t)ftcas_lu_planned_size(&m->lu, s->lu_plan), &ok);
    /* a permutation: each unknown some entry's image once (sym_cyc marks the images, before the cycles) */
    for (int i = 0; ok && i < nx; ++i) s->sym_cyc[i] = -1;
    for (int i = 0; ok && i < nx; ++i) {
      const int j = m->sym_perm[i];
      if (j < 0 || j >= nx || s->sym_cyc[j] >= 0) {
        if (err) snprintf(err, errlen, "model data: the cyclic symmetry's sym_perm is no permutation of the %d unknowns (entry %d)", nx, i);
        ftcas_free(s);
        return NULL;
      }
      s->sym_cyc[j] = i;
    }
    /* its cycles, each unknown's from the first one not yet laid out (sym_pi, the identity, marks them) */
    for (int i = 0; ok && i < nx; ++i) s->sym_pi[i] = -1;
    for (int i = 0, at = 0; ok && i < nx; ++i) {
      if (s->sym_pi[i] >= 0) continue;
      s->sym_cyc_ptr[s->sym_ncyc++] = at;
      for (int j = i; s->sym_pi[j] < 0; j = m->sym_perm[j]) {
        s->sym_pi[j] = j;
        s->sym_cyc[at++] = j;
      }
      s->sym_cyc_ptr[s->sym_ncyc] = at;
    }
  }
  int mx = 1, mj = 1, mu = 1, my = 1, mm = 1, mmode = 1;
  int sa = 10, sr = 2, si = 0, sw = 0;
  for (int ia = 0; ia < m->narrays; ++ia) {
    const ftcas_array* a = &m->arrays[ia];
    const int n = a->nq + a->nz + a->nw;
    if (n > mx) mx = n;
    if (a->nnz_jac > mj) mj = a->nnz_jac;
    if (a->nu > mu) mu = a->nu;
    if (a->ny > my) my = a->ny;
    if (a->nnz_mass > mm) mm = a->nnz_mass;
    if (a->nmode > mmode) mmode = a->nmode;
  }
  for (int k = 0; k < m->nkernels; ++k) {
    const ftcas_kernel* kk = &m->kernels[k];
    work_max(kk->eval_work, &sa, &sr, &si, &sw);
    work_max(kk->mass_work, &sa, &sr, &si, &sw);
    work_max(kk->output_work, &sa, &sr, &si, &sw);
    work_max(kk->update_work, &sa, &sr, &si, &sw);
    work_max(kk->active_work, &sa, &sr, &si, &sw);
    work_max(kk->residual_work, &sa, &sr, &si, &sw);
    work_max(kk->bound_work, &sa, &sr, &si, &sw);
    work_max(kk->rows_jac_work, &sa, &sr, &si, &sw);
  }
  s->xloc = dalloc(mx, &ok); s->vloc = dalloc(mx, &ok); s->aloc = dalloc(mx, &ok); s->uloc = dalloc(mu, &ok); s->rloc = dalloc(mx, &ok);
  s->jloc = dalloc(mj, &ok); s->yloc = dalloc(my > mmode ? my : mmode, &ok); s->mloc = dalloc(mm, &ok);
  s->y_all = dalloc(m->ny, &ok);
  s->lane_stride = mx;
  s->lane_x = dalloc((size_t)FTCAS_LANES * mx, &ok); s->lane_v = dalloc((size_t)FTCAS_LANES * mx, &ok);
  s->lane_a = dalloc((size_t)FTCAS_LANES * mx, &ok); s->lane_r = dalloc((size_t)FTCAS_LANES * mx, &ok);
  s->lane_ystride = my > mmode ? my : mmode;
  s->lane_y = dalloc((size_t)FTCAS_LANES * s->lane_ystride, &ok);
  s->far_off = (int*)calloc(m->narrays ? m->narrays : 1, sizeof(int));
  {
    size_t nfar = 0;
    for (int ia = 0; ia < m->narrays && s->far_off; ++ia) {
      const ftcas_kernel* kk = &m->kernels[m->arrays[ia].kernel];
      s->far_off[ia] = kk->active && kk->active_margin > 0.0 ? (int)nfar : -1;
      if (s->far_off[ia] >= 0) nfar += (size_t)m->arrays[ia].count;
    }
    s->far = (unsigned char*)calloc(nfar ? nfar : 1, 1);
    s->far_prev = (unsigned char*)calloc(nfar ? nfar : 1, 1);
    s->by_mode = (unsigned char*)calloc(nfar ? nfar : 1, 1);   /* the modes start at 0: none */
    if (!s->by_mode) ok = 0;
    s->near = (int*)calloc(nfar ? nfar : 1, sizeof(int));
    s->near_count = (int*)calloc(m->narrays ? m->narrays : 1, sizeof(int));
    if (!s->near || !s->near_count) ok = 0;
    s->act_last = dalloc(nfar, &ok);
    size_t largest = 0;
    for (int ia = 0; ia < m->narrays; ++ia)
      if (s->far_off[ia] >= 0 && (size_t)m->arrays[ia].count > largest) largest = (size_t)m->arrays[ia].count;
    s->scr_pending = (int*)calloc(largest + 1, sizeof(int));
    s->scr_pending_to = (int*)calloc(largest + 1, sizeof(int));
    s->scr_pending_group = (int*)calloc(largest + 1, sizeof(int));
    s->scr_bound_at = (int*)calloc(largest + 1, sizeof(int));
    s->scr_checks = (int*)calloc(largest + 1, sizeof(int));
    if (!s->scr_pending || !s->scr_pending_to || !s->scr_pending_group || !s->scr_bound_at || !s->scr_checks) ok = 0;
    s->scr_bound = dalloc(largest + FTCAS_LANES, &ok);
    s->scr_act = dalloc(largest + FTCAS_LANES, &ok);
    size_t checked = 0;               /* the largest array with activity checks, screened or not */
    for (int ia = 0; ia < m->narrays; ++ia)
      if (m->kernels[m->arrays[ia].kernel].active && (size_t)m->arrays[ia].count > checked)
        checked = (size_t)m->arrays[ia].count;
    s->iter_checks = (int*)calloc(checked + 1, sizeof(int));
    if (!s->iter_checks) ok = 0;
    s->iter_act = dalloc(checked + FTCAS_LANES, &ok);
    s->y_zeroed = (unsigned char*)calloc(nfar ? nfar : 1, 1);
    if (!s->y_zeroed) ok = 0;
    /* groups of a group bound: consecutive elements with the same local variables and bound parameters */
    s->group_head = (unsigned char*)calloc(nfar ? nfar : 1, 1);
    s->group_len = (int*)calloc(nfar ? nfar : 1, sizeof(int));
    if (!s->group_head || !s->group_len) ok = 0;
    for (int ia = 0; ia < m->narrays && s->group_head && s->group_len; ++ia) {
      const ftcas_array* a = &m->arrays[ia];
      const ftcas_kernel* kk = &m->kernels[a->kernel];
      if (s->far_off[ia] < 0 || !kk->bound) continue;
      for (int e = 0; e < a->count; ++e) {
        int same = same_unknowns_as_previous(a, e);
        for (int j = 0; j < kk->nbound_params && same; ++j) {
          const int p = kk->bound_params[j];
          same = a->params[(size_t)e * a->np + p] == a->params[(size_t)(e - 1) * a->np + p];
        }
        s->group_head[s->far_off[ia] + e] = !same;
      }
      for (int e = a->count - 1, len = 0; e >= 0; --e) {   /* each group's length at its first element */
        ++len;
        if (s->group_head[s->far_off[ia] + e]) {
          s->group_len[s->far_off[ia] + e] = len;
          len = 0;
        }
      }
    }
  }
  /* runs of elements with the same unknowns, in arrays that have any */
  s->xrun_off = (int*)calloc(m->narrays ? m->narrays : 1, sizeof(int));
  {
    size_t nrun = 0;
    for (int ia = 0; ia < m->narrays && s->xrun_off; ++ia) {
      const ftcas_array* a = &m->arrays[ia];
      int repeats = 0;                /* (an array without unknowns gathers nothing) */
      for (int e = 1; e < a->count && a->nq + a->nz + a->nw > 0 && !repeats; ++e) repeats = same_unknowns_as_previous(a, e);
      s->xrun_off[ia] = repeats ? (int)nrun : -1;
      if (repeats) nrun += (size_t)a->count;
    }
    s->xrun = (int*)calloc(nrun ? nrun : 1, sizeof(int));
    for (int ia = 0; ia < m->narrays && s->xrun_off && s->xrun; ++ia) {
      const ftcas_array* a = &m->arrays[ia];
      const int off = s->xrun_off[ia];
      if (off < 0) continue;
      for (int e = 0; e < a->count; ++e) s->xrun[off + e] = same_unknowns_as_previous(a, e) ? s->xrun[off + e - 1] : e;
    }
    if (!s->xrun_off || !s->xrun) ok = 0;
  }
  /* elements whose four-lane functions read their unknowns and rates where they lie (lanes_gather): the q, z
   * and w parts of their local variables each consecutive in x, none fixed at zero (a belt node's with its
   * neighbours', a tread block's segment: all but the ring's seam) */
  s->direct_off = (int*)calloc(m->narrays ? m->narrays : 1, sizeof(int));
  {
    size_t ndirect = 0;
    for (int ia = 0; ia < m->narrays && s->direct_off; ++ia) {
      const ftcas_kernel* kk = &m->kernels[m->arrays[ia].kernel];
      const int any = kk->residual4 || kk->active4 || kk->bound4 || kk->update4 || kk->output4;
      s->direct_off[ia] = any && m->arrays[ia].nq + m->arrays[ia].nz + m->arrays[ia].nw > 0 ? (int)ndirect : -1;
      if (s->direct_off[ia] >= 0) ndirect += (size_t)m->arrays[ia].count;
    }
    s->direct = (unsigned char*)calloc(ndirect ? ndirect : 1, 1);
    for (int ia = 0; ia < m->narrays && s->direct_off && s->direct; ++ia) {
      const ftcas_array* a = &m->arrays[ia];
      if (s->direct_off[ia] < 0) continue;
      const int nx = a->nq + a->nz + a->nw;
      const int from[3] = {0, a->nq, a->nq + a->nz}, to[3] = {a->nq, a->nq + a->nz, nx};
      for (int e = 0; e < a->count; ++e) {
        const int* xm = a->xmap + (size_t)e * nx;
        int in_place = 0;
        for (int part = 0; part < 3; ++part) {
          int piece = 1;
          for (int j = from[part]; j < to[part]; ++j) piece &= xm[j] >= 0 && xm[j] == xm[from[part]] + (j - from[part]);
          in_place |= piece << part;
        }
        s->direct[s->direct_off[ia] + e] = (unsigned char)in_place;
      }
    }
    if (!s->direct_off || !s->direct) ok = 0;
  }
  /* arrays whose inactive elements add nothing to the global outputs: with only those recorded, the
   * output kernel is skipped where the (cheaper) activity check says inactive */
  s->sums_vanish = (unsigned char*)calloc(m->narrays ? m->narrays : 1, 1);
  s->gout_arrays = (unsigned char*)calloc((size_t)(m->ngout ? m->ngout : 1) * (m->narrays ? m->narrays : 1), 1);
  for (int ia = 0; ia < m->narrays && s->sums_vanish; ++ia) {
    const ftcas_kernel* kk = &m->kernels[m->arrays[ia].kernel];
    s->sums_vanish[ia] = kk->active && kk->vanishing && m->arrays[ia].ny > 0;
  }
  /* which arrays each global output sums (ftcas_select_outputs), and whether each such output vanishes */
  for (int k = 0; k < m->ngout && s->sums_vanish && s->gout_arrays; ++k)
    for (int j = m->gout_ptr[k]; j < m->gout_ptr[k + 1]; ++j) {
      int local = 0;
      const int ia = array_of_output(m, m->gout_idx[j], &local);
      if (ia < 0) continue;
      s->gout_arrays[(size_t)k * m->narrays + ia] = 1;
      if (s->sums_vanish[ia] && !m->kernels[m->arrays[ia].kernel].vanishing[local]) s->sums_vanish[ia] = 0;
    }
  /* the runs of the global outputs' terms (ftcas_outputs passes over those of an array out of action) */
  {
    const int nterms = m->ngout ? m->gout_ptr[m->ngout] : 0;
    s->gout_run_ptr = (int*)calloc((size_t)m->ngout + 1, sizeof(int));
    s->gout_run_from = (int*)calloc((size_t)nterms + 1, sizeof(int));
    s->gout_run_to = (int*)calloc((size_t)nterms + 1, sizeof(int));
    s->gout_run_array = (int*)calloc((size_t)nterms + 1, sizeof(int));
    s->out_zero = (unsigned char*)calloc(m->narrays ? m->narrays : 1, 1);
    if (!s->gout_run_ptr || !s->gout_run_from || !s->gout_run_to || !s->gout_run_array || !s->out_zero) ok = 0;
    for (int k = 0, nrun = 0; k < m->ngout && ok && s->sums_vanish; ++k) {
      for (int j = m->gout_ptr[k]; j < m->gout_ptr[k + 1]; ++j) {
        int local = 0;
        const int ia = array_of_output(m, m->gout_idx[j], &local);
        const int cls = ia >= 0 && s->sums_vanish[ia] && s->far_off[ia] >= 0 ? ia : -1;
        if (nrun == s->gout_run_ptr[k] || s->gout_run_array[nrun - 1] != cls) {
          s->gout_run_from[nrun] = j;
          s->gout_run_array[nrun++] = cls;
        }
        s->gout_run_to[nrun - 1] = j + 1;
      }
      s->gout_run_ptr[k + 1] = nrun;
    }
  }
  s->gout_want = (unsigned char*)calloc(m->ngout ? m->ngout : 1, 1);
  s->array_needed = (unsigned char*)calloc(m->narrays ? m->narrays : 1, 1);
  s->y_members_ptr = (int*)calloc((size_t)m->narrays + 1, sizeof(int));
  s->y_members = (int*)calloc(m->narrays ? m->narrays : 1, sizeof(int));
  if (!s->y_members_ptr || !s->y_members) ok = 0;
  for (int ia = 0, n = 0; ia < m->narrays && s->y_members_ptr && s->y_members; ++ia) {
    for (int ib = 0, j = 0; ib < m->narrays && m->arrays[ia].role == 2 && j < m->arrays[ia].ny; ++ib)
      if (m->arrays[ib].y_from == ia) {
        s->y_members[n++] = ib;
        j += m->arrays[ib].ny;
      }
    s->y_members_ptr[ia + 1] = n;
  }
  s->grounded = (unsigned char*)calloc(m->narrays ? m->narrays : 1, 1);
  if (!s->grounded) ok = 0;
  for (int ia = 0; ia < m->narrays && s->grounded; ++ia) {
    const ftcas_array* a = &m->arrays[ia];
    for (long j = 0; j < (long)a->count * (a->nq + a->nz + a->nw); ++j) s->grounded[ia] |= a->xmap[j] < 0;
  }
  if (s->gout_want && s->array_needed && s->gout_arrays) ftcas_select_outputs(s, NULL);
  s->arg = (const double**)calloc(sa, sizeof(double*));
  s->res = (double**)calloc(sr, sizeof(double*));
  s->iw = (int*)calloc(si ? si : 1, sizeof(int));
  s->w = dalloc(sw, &ok);
  /* fix rows: room for every element's rows at once */
  s->fix_off = (int*)calloc(m->narrays ? m->narrays : 1, sizeof(int));
  {
    size_t nmodes = 0, nrows = 0, nvals = 0;
    for (int ia = 0; ia < m->narrays && s->fix_off; ++ia) {
      const ftcas_array* a = &m->arrays[ia];
      s->fix_off[ia] = a->nfix_rows > 0 ? (int)nmodes : -1;
      if (a->nfix_rows <= 0) continue;
      nmodes += (size_t)a->count * a->nfix_modes;
      const int n = a->nq + a->nz + a->nw;
      for (int e = 0; e < a->count; ++e)
        for (int j = 0; j < a->nfix_rows; ++j) {
          const int g = a->xmap[(size_t)e * n + a->fix_rows[j]];
          nrows++;
          nvals += (size_t)(m->jac_rowptr[g + 1] - m->jac_rowptr[g]);
        }
    }
    s->fix_modes_at = dalloc(nmodes, &ok);
    if (s->sym_on) s->alt_fix_modes_at = dalloc(nmodes, &ok);
    s->fix_val = dalloc(nvals, &ok);
    s->fix_row = (int*)calloc(nrows ? nrows : 1, sizeof(int));
    s->fix_start = (int*)calloc(nrows ? nrows : 1, sizeof(int));
    if (!s->fix_off || !s->fix_row || !s->fix_start) ok = 0;
  }
  if (m->soil) {
    const ftcas_soil_model* g = m->soil;
    size_t most = 1;                  /* cells a footprint can cover */
    for (int k = 0; k < g->narrays; ++k) {
      const ftcas_soil_array* sa = &g->arrays[k];
      for (int e = 0; e < m->arrays[sa->array].count; ++e) {
        double cx = ceil(fabs(sa->length[e]) / g->dx) + 1.0, cy = ceil(fabs(sa->width[e]) / g->dy) + 1.0;
        if (!(cx <= g->nx)) cx = g->nx;
        if (!(cy <= g->ny)) cy = g->ny;
        if ((size_t)cx * (size_t)cy > most) most = (size_t)cx * (size_t)cy;
      }
    }
    s->soil = dalloc((size_t)g->nx * (size_t)g->ny, &ok);     /* zero: virgin soil */
    s->soil_cells_buf = dalloc(most, &ok);
  }
  if (!ok || !s->lu_iwork || !s->lu_plan || !s->sums_vanish || !s->gout_want || !s->array_needed || !s->gout_arrays || !s->arg || !s->res || !s->iw || !s->far_off || !s->far || !s->far_prev) {
    ftcas_free(s);
    if (err) snprintf(err, errlen, "out of memory creating an instance of %d unknowns", nx);
    return NULL;
  }
  /* mass and capacity: constant for the life of the instance */
  for (int ia = 0; ia < m->narrays; ++ia) {
    const ftcas_array* a = &m->arrays[ia];
    if (!a->nnz_mass) continue;
    for (int e = 0; e < a->count; ++e) {
      if (call(s, a, e, K_MASS, NULL, 0.0, NULL, s->mloc, NULL)) {
        if (err) snprintf(err, errlen, "mass kernel failed on %s[%d]", a->name, e);
        ftcas_free(s);
        return NULL;
      }
      const int* mp = a->mass_pos + (size_t)e * a->nnz_mass;
      for (int k = 0; k < a->nnz_mass; ++k)
        if (mp[k] >= 0) s->mass[mp[k]] += s->mloc[k];
    }
  }
  for (int k = 0; k < m->mass_nnz; ++k) {
    if (!isfinite(s->mass[k])) {
      if (err) snprintf(err, errlen, "non-finite mass or capacity entry %d", k);
      ftcas_free(s);
      return NULL;
    }
  }
  s->stats.min_step = INFINITY;
  s->msg[0] = '\0';
  return s;
}

static int check_finite(ftcas_instance* s, const double* a, int n, const char* what, const char* const* names) {
  for (int i = 0; i < n; ++i)
    if (!isfinite(a[i])) {
      if (names) return fail(s, FTCAS_ERR_INPUT, "%s %s is not finite (%g)", what, names[i], a[i]);
      return fail(s, FTCAS_ERR_INPUT, "%s[%d] is not finite (%g)", what, i, a[i]);
    }
  return FTCAS_OK;
}

int ftcas_set_state(ftcas_instance* s, double t, const double* x, const double* v, const double* modes,
                    const double* u) {
  if (!s) return FTCAS_ERR_ARG;
  const ftcas_model* m = s->m;
  if (!isfinite(t)) return fail(s, FTCAS_ERR_INPUT, "time is not finite");
  int st;
  if (x && (st = check_finite(s, x, m->nx, "state", m->var_names))) return st;
  if (v && (st = check_finite(s, v, m->nq, "velocity of", m->var_names))) return st;
  if (modes && (st = check_finite(s, modes, m->nmode, "mode", NULL))) return st;
  if (u && (st = check_finite(s, u, m->nu, "input", m->input_names))) return st;
  s->t = t;
  s->act_valid = 0;                   /* a new state: the next step screens from scratch */
  s->act_final = 0;
  lu_forget(s);                       /* ... and factors afresh */
  s->h_prev = 0.0;                    /* ... and predicts from this state alone */
  if (x) memcpy(s->x, x, sizeof(double) * m->nx);
  if (v) memcpy(s->v, v, sizeof(double) * m->nq);
  if (modes) memcpy(s->modes, modes, sizeof(double) * m->nmode);
  for (int ia = 0; modes && ia < m->narrays; ++ia)
    for (int e = 0; e < m->arrays[ia].count && s->far_off[ia] >= 0; ++e) by_mode_refresh(s, ia, e);
  if (u) memcpy(s->u, u, sizeof(double) * m->nu);
  return FTCAS_OK;
}

void ftcas_get_state(const ftcas_instance* s, double* t, double* x, double* v, double* acc, double* modes,
                     double* u) {
  const ftcas_model* m = s->m;
  if (t) *t = s->t;
  if (x) memcpy(x, s->x, sizeof(double) * m->nx);
  if (v) memcpy(v, s->v, sizeof(double) * m->nq);
  if (acc) memcpy(acc, s->acc, sizeof(double) * (m->nq + m->nz));
  if (modes) memcpy(modes, s->modes, sizeof(double) * m->nmode);
  if (u) memcpy(u, s->u, sizeof(double) * m->nu);
}

/* |dx_i| in units of this instance's tolerance: <= 1 is converged */
static double correction_ratio(const ftcas_instance* s, int i) {
  return fabs(s->dx[i]) / (s->newton_tol * s->m->nominal[i] + s->newton_rtol * fabs(s->x[i]));
}

static double correction_norm(const ftcas_instance* s, int* worst) {
  const ftcas_model* m = s->m;
  double err = 0.0;
  for (int i = 0; i < m->nx; ++i) {
    const double e = correction_ratio(s, i);
    if (!(e <= err)) {   /* also catches NaN */
      err = e;
      *worst = i;
      if (!isfinite(e)) return INFINITY;
    }
  }
  return err;
}

/* x += dx and the largest correction in units of the tolerance (of the updated x, as correction_norm), in
 * one pass the compiler can take two entries at a time: INFINITY where some ratio is Inf or NaN, as there.
 * The unknown it is in, for messages: correction_norm's worst */
static double apply_correction(ftcas_instance* s) {
  const int nx = s->m->nx;
  const double tol = s->newton_tol, rtol = s->newton_rtol;
  const double* restrict nominal = s->m->nominal;
  const double* restrict dx = s->dx;
  double* restrict x = s->x;
  double err = 0.0, nonfinite = 0.0;
  int i = 0;
#if defined(__GNUC__) && !defined(FTCAS_NO_VECTOR)
  /* four unknowns at a time in GCC's vector types: the scalar loop stays scalar (GCC keeps a max or sum of
   * doubles in order without -ffast-math) and waits on its divisions one by one; the max and the sum are the
   * same in any order */
  typedef double v4d __attribute__((vector_size(32)));
  typedef long long v4m __attribute__((vector_size(32)));
  const v4m magnitude = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
  v4d most = {0.0, 0.0, 0.0, 0.0}, sum = {0.0, 0.0, 0.0, 0.0};
  for (; i + 4 <= nx; i += 4) {
    v4d xv, dv, nv;
    memcpy(&xv, x + i, sizeof xv);
    memcpy(&dv, dx + i, sizeof dv);
    memcpy(&nv, nominal + i, sizeof nv);
    xv += dv;
    memcpy(x + i, &xv, sizeof xv);
    const v4d e = (v4d)((v4m)dv & magnitude) / (tol * nv + rtol * (v4d)((v4m)xv & magnitude));
    sum += e * 0.0;
    const v4m larger = e > most;
    most = (v4d)(((v4m)e & larger) | ((v4m)most & ~larger));
  }
  for (int l = 0; l < 4; ++l) {
    nonfinite += sum[l];
    err = most[l] > err ? most[l] : err;
  }
#endif
  for (; i < nx; ++i) {
    x[i] += dx[i];
    const double e = fabs(dx[i]) / (tol * nominal[i] + rtol * fabs(x[i]));
    nonfinite += e * 0.0;             /* NaN exactly where e is Inf or NaN */
    err = e > err ? e : err;
  }
  return nonfinite == nonfinite ? err : INFINITY;
}

int ftcas_initialize(ftcas_instance* s) {
  if (!s) return FTCAS_ERR_ARG;
  const ftcas_model* m = s->m;
  const int nqz = m->nq + m->nz;
  const double c[6] = {0.0, 0.0, 1.0, 0.0, 1.0, 0.0};
  int st, worst = -1;
  double err = INFINITY;
  s->act_valid = s->act_final = 0;
  lu_forget(s);                       /* initialisation factors another matrix into lu */
  s->h_prev = 0.0;                    /* ... and sets new accelerations */
  memset(s->acc, 0, sizeof(double) * nqz);
  for (int it = 0; it < m->newton_max_iter; ++it) {
    if ((st = assemble(s, s->x, s->v, s->acc, s->u, s->modes, s->t, c, s->r, s->jac))) return st;
    add_inertia(s, s->acc, 1.0, 1.0, s->r, s->jac);
    if ((st = factor_solve(s, s->t))) return st;
    for (int i = 0; i < nqz; ++i) s->acc[i] += s->dx[i];
    for (int i = nqz; i < m->nx; ++i) s->x[i] += s->dx[i];
    /* accelerations enter linearly: only the algebraic part needs a convergence test */
    err = 0.0;
    for (int i = nqz; i < m->nx; ++i) {
      const double e = correction_ratio(s, i);
      if (!(e <= err)) { err = e; worst = i; }
    }
    if (m->nw == 0 || err <= 1.0) return FTCAS_OK;
  }
  char buf[32];
  return fail(s, FTCAS_ERR_NEWTON, "initialization did not converge (algebraic variable %s)",
              var_name(m, worst, buf, sizeof buf));
}

int ftcas_static(ftcas_instance* s, int max_iter) {
  if (!s) return FTCAS_ERR_ARG;
  const ftcas_model* m = s->m;
  const double c[6] = {1.0, 0.0, 0.0, 1.0, 1.0, 0.0};
  int st, worst = -1;
  s->act_valid = s->act_final = 0;
  lu_forget(s);                       /* static solves factor other matrices into lu */
  s->h_prev = 0.0;
  memset(s->v, 0, sizeof(double) * m->nq);
  memset(s->acc, 0, sizeof(double) * (m->nq + m->nz));
  for (int it = 0; it < max_iter; ++it) {
    if ((st = assemble(s, s->x, s->v, s->acc, s->u, s->modes, s->t, c, s->r, s->jac))) return st;
    /* a sliver of capacity keeps states whose rate does not depend on them (a sticking slider)
     * where they are, without moving the equilibrium of the others */
    add_inertia(s, s->acc, 0.0, 1e-6, s->r, s->jac);
    if ((st = factor_solve(s, s->t))) return st;
    for (int i = 0; i < m->nx; ++i) s->x[i] += s->dx[i];
    if (correction_norm(s, &worst) <= 1.0) return FTCAS_OK;
  }
  char buf[32];
  return fail(s, FTCAS_ERR_NEWTON, "static equilibrium not found in %d Newton iterations (largest correction in %s)",
              max_iter, var_name(m, worst, buf, sizeof buf));
}

/* Newmark's scheme (alpha_f = alpha_m = 0, the default) evaluates at the step's end itself: x, v, acc stand for
 * xa, va, acc_m, which alpha_point leaves alone */
static int alpha_at_end(const ftcas_model* m) { return m->alpha_f == 0.0 && m->alpha_m == 0.0; }

/* accelerations, velocities and rates at n+1 from the unknown x (Newmark relations), and the point the alpha
 * scheme evaluates at, xa, va, acc_m (not at the step's end: alpha_at_end), in one pass: no pointer of the
 * instance aliases another, which lets the compiler take two entries at a time */
static void alpha_point(ftcas_instance* s, double h) {
  const ftcas_model* m = s->m;
  const int nq = m->nq, nqz = m->nq + m->nz, nx = m->nx;
  const double b = m->beta, g = m->gamma, af = m->alpha_f, am = m->alpha_m;
  const double* restrict x = s->x;
  const double* restrict x_old = s->x_old;
  const double* restrict v_old = s->v_old;
  const double* restrict acc_old = s->acc_old;
  double* restrict v = s->v;
  double* restrict acc = s->acc;
  /* reciprocals once instead of two divisions an unknown (GCC keeps divisions without -ffast-math) */
  const double inv_bhh = 1.0 / (b * h * h), inv_gh = 1.0 / (g * h), acc_keep = 0.5 / b - 1.0;
  if (alpha_at_end(m)) {
    for (int i = 0; i < nq; ++i) {
      const double a = (x[i] - x_old[i] - h * v_old[i]) * inv_bhh - acc_keep * acc_old[i];
      acc[i] = a;
      v[i] = v_old[i] + h * ((1.0 - g) * acc_old[i] + g * a);
    }
    for (int i = nq; i < nqz; ++i) acc[i] = (x[i] - x_old[i] - h * (1.0 - g) * acc_old[i]) * inv_gh;
    return;
  }
  double* restrict xa = s->xa;
  double* restrict va = s->va;
  double* restrict acc_m = s->acc_m;
  for (int i = 0; i < nq; ++i) {
    const double a = (x[i] - x_old[i] - h * v_old[i]) * inv_bhh - acc_keep * acc_old[i];
    const double vi = v_old[i] + h * ((1.0 - g) * acc_old[i] + g * a);
    acc[i] = a;
    v[i] = vi;
    xa[i] = (1.0 - af) * x[i] + af * x_old[i];
    va[i] = (1.0 - af) * vi + af * v_old[i];
    acc_m[i] = (1.0 - am) * a + am * acc_old[i];
  }
  for (int i = nq; i < nqz; ++i) {
    const double a = (x[i] - x_old[i] - h * (1.0 - g) * acc_old[i]) * inv_gh;
    acc[i] = a;
    xa[i] = (1.0 - af) * x[i] + af * x_old[i];
    acc_m[i] = (1.0 - am) * a + am * acc_old[i];
  }
  for (int i = nqz; i < nx; ++i) xa[i] = (1.0 - af) * x[i] + af * x_old[i];
}

static void restore(ftcas_instance* s) {
  const ftcas_model* m = s->m;
  memcpy(s->x, s->x_old, sizeof(double) * m->nx);
  memcpy(s->v, s->v_old, sizeof(double) * m->nq);
  memcpy(s->acc, s->acc_old, sizeof(double) * (m->nq + m->nz));
}

/* --- ground memory (ftcas_soil_model) ------------------------------------------------------------ */

/* cells [*i0, *i1) of a footprint from c - half to c + half on a grid of n cells from x0 by d: those whose
 * centres x0 + i d lie in [c - half, c + half), so that footprints side by side share no cell (as
 * ftcas.road.soil.SoilMemory) */
static void soil_cells(double c, double half, double x0, double d, int n, int* i0, int* i1) {
  double a = ceil((c - half - x0) / d), b = ceil((c + half - x0) / d);
  if (!(a >= 0.0)) a = 0.0;          /* also NaN */
  if (!(b >= 0.0)) b = 0.0;
  if (a > n) a = n;
  if (b > n) b = n;
  *i0 = (int)a;
  *i1 = (int)b;
}

/* the median of v[0 .. n) (n >= 1; v is reordered): the middle value, or the mean of the two middle
 * values for even n (as numpy.median) */
static double soil_median(double* v, int n) {
  const int k = n / 2;
  int lo = 0, hi = n - 1;
  while (lo < hi) {                   /* quickselect: v[k] the k-th smallest, v[0 .. k) <= v[k] */
    const double pivot = v[(lo + hi) / 2];
    int i = lo, j = hi;
    while (i <= j) {
      while (v[i] < pivot) ++i;
      while (v[j] > pivot) --j;
      if (i <= j) {
        const double t = v[i];
        v[i++] = v[j];
        v[j--] = t;
      }
    }
    if (k <= j) hi = j;
    else if (k >= i) lo = i;
    else break;
  }
  if (n % 2) return v[k];
  double lower = v[0];
  for (int q = 1; q < k; ++q)
    if (v[q] > lower) lower = v[q];
  return 0.5 * (lower + v[k]);
}

static int soil_exchange(ftcas_instance* s, int record) {
  const ftcas_soil_model* g = s->m->soil;
  if (!g || !s->soil) return FTCAS_OK;
  double* grid = s->soil;
  /* touching elements press the soil under their footprints first, then the others read it */
  for (int pass = record ? 0 : 1; pass < 2; ++pass) {
    for (int k = 0; k < g->narrays; ++k) {
      const ftcas_soil_array* sa = &g->arrays[k];
      const ftcas_array* a = &s->m->arrays[sa->array];
      for (int e = 0; e < a->count; ++e) {
        double* me = s->modes + a->mode_off + (size_t)e * a->nmode;
        const int touching = me[sa->contact] > 0.5;
        if (record && touching != (pass == 0)) continue;
        int i0, i1, j0, j1;
        soil_cells(me[sa->tip_x], 0.5 * sa->length[e], g->x0, g->dx, g->nx, &i0, &i1);
        soil_cells(me[sa->tip_y], 0.5 * sa->width[e], g->y0, g->dy, g->ny, &j0, &j1);
        const int inside = i0 < i1 && j0 < j1;
        if (pass == 0) {
          const double z = me[sa->zmax];
          if (!inside) continue;
          for (int i = i0; i < i1; ++i) {
            double* row = grid + (size_t)i * g->ny;
            for (int j = j0; j < j1; ++j)
              if (row[j] < z) row[j] = z;
          }
        } else {
          /* the soil most of the block's face meets: the median z_max of its cells (0 outside the grid) */
          double z = 0.0;
          if (inside) {
            double* v = s->soil_cells_buf;
            int n = 0;
            for (int i = i0; i < i1; ++i) {
              const double* row = grid + (size_t)i * g->ny;
              for (int j = j0; j < j1; ++j) v[n++] = row[j];
            }
            z = soil_median(v, n);
          }
          me[sa->zmax] = z;
        }
      }
    }
  }
  return FTCAS_OK;
}

double* ftcas_soil_grid(ftcas_instance* s, int* nx, int* ny, double* x0, double* y0, double* dx, double* dy) {
  const ftcas_soil_model* g = s && s->soil ? s->m->soil : NULL;
  if (nx) *nx = g ? g->nx : 0;
  if (ny) *ny = g ? g->ny : 0;
  if (x0) *x0 = g ? g->x0 : 0.0;
  if (y0) *y0 = g ? g->y0 : 0.0;
  if (dx) *dx = g ? g->dx : 0.0;
  if (dy) *dy = g ? g->dy : 0.0;
  return g ? s->soil : NULL;
}

int ftcas_soil_reset(ftcas_instance* s, const double* zmax) {
  if (!s) return FTCAS_ERR_ARG;
  const ftcas_soil_model* g = s->m->soil;
  if (!g || !s->soil) return fail(s, FTCAS_ERR_ARG, "the model has no ground memory");
  const size_t n = (size_t)g->nx * (size_t)g->ny;
  if (!zmax) {
    memset(s->soil, 0, sizeof(double) * n);
    return FTCAS_OK;
  }
  for (size_t k = 0; k < n; ++k)
    if (!(zmax[k] >= 0.0) || !isfinite(zmax[k]))
      return fail(s, FTCAS_ERR_INPUT, "ground memory cell (%d, %d): z_max = %g must be a finite number >= 0",
                  (int)(k / g->ny), (int)(k % g->ny), zmax[k]);
  memcpy(s->soil, zmax, sizeof(double) * n);
  return FTCAS_OK;
}

int ftcas_soil_exchange(ftcas_instance* s, int record) {
  if (!s) return FTCAS_ERR_ARG;
  s->act_final = 0;                   /* modes change */
  return soil_exchange(s, record);
}

/* element e's modes from its update's results y */
static void take_modes(ftcas_instance* s, const ftcas_array* a, int e, const double* y) {
  double* me = s->modes + a->mode_off + (size_t)e * a->nmode;
  for (int k = 0; k < a->nmode; ++k) {
    if (me[k] != y[k]) s->stats.mode_changes++;
    me[k] = y[k];
  }
  by_mode_refresh(s, (int)(a - s->m->arrays), e);
}

/* the updates of the n <= FTCAS_LANES elements e[0 .. n) of array a by its four-lane function: every lane reads
 * its own modes alone, so that all read them before any is written (as one at a time) */
static int update_lanes(ftcas_instance* s, const ftcas_array* a, int* e, int n, const double* c) {
  const ftcas_kernel* k = &s->m->kernels[a->kernel];
  if (lanes_eval(s, a, k->update4, e, n, k->rates_read, s->x, s->v, s->acc, s->modes, &s->t, c, s->lane_y,
                 s->lane_ystride))
    return fail(s, FTCAS_ERR_KERNEL, "mode update failed on %s[%d..%d]", a->name, e[0], e[n - 1]);
  for (int l = 0; l < n; ++l) take_modes(s, a, e[l], s->lane_y + (size_t)l * s->lane_ystride);
  return FTCAS_OK;
}

/* skip_far: elements screened out of this step and the one before keep their modes (an element that
 * declares an activity distance must leave its modes alone while out of action) */
static int update_modes_(ftcas_instance* s, double h, int skip_far) {
  const ftcas_model* m = s->m;
  const double c[6] = {0.0, 0.0, 0.0, 0.0, 0.0, h};
  for (int ia = 0; ia < m->narrays; ++ia) {
    const ftcas_array* a = &m->arrays[ia];
    if (!a->nmode || a->role == 2) continue;   /* a fused array reads its member's modes, which it updates */
    const int off = skip_far ? s->far_off[ia] : -1;
    const int lanes = s->m->kernels[a->kernel].update4 != 0;
    int pending[FTCAS_LANES], npending = 0;
    gather_cache gc = {-1, -1};
    gather_inputs(s, a, s->u);
    for (int e = 0; e < a->count; ++e) {
      /* eight far elements at once (a tread's far segments) */
      if (off >= 0 && !(e & 7) && e + 8 <= a->count && eight_set(s->far + off + e) &&
          eight_set(s->far_prev + off + e)) {
        e += 7;
        continue;
      }
      if (off >= 0 && s->far[off + e] && s->far_prev[off + e]) continue;
      if (lanes) {
        pending[npending++] = e;
        if (npending == FTCAS_LANES) {
          const int st = update_lanes(s, a, pending, npending, c);
          if (st) return st;
          npending = 0;
        }
        continue;
      }
      gather_cached(s, a, e, s->x, s->v, s->acc, &gc);
      if (call(s, a, e, K_UPDATE, s->modes, s->t, c, s->yloc, NULL))
        return fail(s, FTCAS_ERR_KERNEL, "mode update failed on %s[%d]", a->name, e);
      take_modes(s, a, e, s->yloc);
    }
    if (npending) {
      const int st = update_lanes(s, a, pending, npending, c);
      if (st) return st;
    }
  }
  /* the ground remembers: touching elements press it, the others take the rut under them */
  return soil_exchange(s, 1);
}

static int update_modes(ftcas_instance* s, double h) { return update_modes_(s, h, 0); }

/* after an accepted step: the screening of this step becomes the previous one */
static int update_modes_after_step(ftcas_instance* s, double h, int screened) {
  int st = update_modes_(s, h, screened);
  size_t nfar = 0;
  for (int ia = 0; ia < s->m->narrays; ++ia)
    if (s->far_off[ia] >= 0) nfar = (size_t)s->far_off[ia] + (size_t)s->m->arrays[ia].count;
  if (screened) memcpy(s->far_prev, s->far, nfar);
  else memset(s->far_prev, 0, nfar);
  return st;
}

/* one generalized-alpha step of size h without halving */
static int step_once(ftcas_instance* s, double h, const double* u_next) {
  const ftcas_model* m = s->m;
  const int nx = m->nx, nq = m->nq, nqz = m->nq + m->nz;
  const double am = m->alpha_m, af = m->alpha_f, b = m->beta, g = m->gamma;
  const double c_mass = (1.0 - am) / (b * h * h), c_cap = (1.0 - am) / (g * h);
  /* d(x_af, v_af, a_am, z_af, w_af) / d(x_{n+1}) */
  const double c[6] = {1.0 - af, (1.0 - af) * g / (b * h), c_mass, 1.0 - af, 1.0 - af, h};
  const double t_a = s->t + (1.0 - af) * h;
  double* ua = s->ua;
  /* where the iterations evaluate: the alpha point (alpha_at_end: the step's end) */
  const int at_end = alpha_at_end(m);
  const double* xe = at_end ? s->x : s->xa;
  const double* ve = at_end ? s->v : s->va;
  const double* ae = at_end ? s->acc : s->acc_m;
  int st, worst = -1;

  memcpy(s->x_old, s->x, sizeof(double) * nx);
  memcpy(s->v_old, s->v, sizeof(double) * nq);
  memcpy(s->acc_old, s->acc, sizeof(double) * nqz);
  for (int j = 0; j < m->nu; ++j) ua[j] = (1.0 - af) * u_next[j] + af * s->u[j];
  /* predictor: the end of the step's acceleration (and first-order rate) as it was two steps back, a_{n+1} =
   * a_{n-1}, after a step of the same size, else as at its start (constant acceleration). The trapezoidal
   * rule leaves the stiff part of the accelerations alternating from step to step (its amplification -> -1
   * as h omega -> infinity; the tread's and side walls' contact and friction forces excite it at every
   * step), which a_{n-1} predicts and a_n gets wrong by twice its size; the smooth part it predicts to
   * 2 h a' instead of h a'. rt: 3.95 -> 3.36 Newton iterations a step. (Tried: the trend
   * a_n + (a_n - a_{n-1}), 4.1-4.2 iterations; -a_n / 2, 3.3 but more factorisations; a_n + a_{n-1} - a_{n-2},
   * exact for a trend plus the alternation, 3.4: README.) */
  const double* a_pred = s->h_prev == h ? s->acc_prev : s->acc;
  for (int i = 0; i < nq; ++i) s->x[i] += h * s->v[i] + h * h * ((0.5 - b) * s->acc[i] + b * a_pred[i]);
  for (int i = nq; i < nqz; ++i) s->x[i] += h * ((1.0 - g) * s->acc[i] + g * a_pred[i]);

  /* elements out of reach at the predicted end of the step are left out of its iterations */
  int n_far = 0;
  if (!s->no_screening) {
    alpha_point(s, h);
    if ((st = screen(s, 1, xe, ve, ae, ua, s->modes, t_a, c, &n_far))) {
      restore(s);
      return st;
    }
  }
  s->screening = n_far > 0;
  st = FTCAS_ERR_NEWTON;
  int exhausted = 1;
  /* simplified Newton: start from the factors of the step before (newton_reuse, same h) or factor the
   * Jacobian on the first iteration, and keep them while the corrections shrink fast; refactor when they
   * do not (contact switching, strong non-linearity). The iterations that keep the factors evaluate
   * residuals only. Old factors serve because each element's equations keep their form across its mode
   * switches (the side walls' friction sliders relax towards a held position while they stick, with the
   * same diagonal as sliding), and the rows of those that switched since get their corrections from rows
   * of their present modes (fix_rows_build); a step they fail is retried on fresh ones. Factors serve at
   * most newton_reuse_steps steps after the one they were made in: the contact patch moves on under them,
   * so the steps on old factors need more iterations the older they are, and more refactorisations
   * mid-step, than a fresh start at a fixed age costs (the benchmark's rt set at 1e-5: 3.04 iterations and
   * 0.23 factorisations a step at 4 steps, 3.41 and 0.31 without a limit). A model with a cyclic symmetry
   * (a tire ring) solves with them in the numbering of the phase they were made at (sym_follow), so that
   * they move on with the patch, and keeps them up to newton_cyclic_reuse_steps, with a second set at another
   * phase (bank_choose; rt: 0.02 factorisations a step, 3.01 iterations). */
  int stale;
  if (s->sym_on) {
    s->sym_phase_now = sym_phase(m, u_next, s->x);      /* at the predicted end of the step */
    if (m->newton_reuse) bank_choose(s, h, m->newton_cyclic_reuse_steps);
    stale = m->newton_reuse && s->lu_h == h && s->lu_age <= m->newton_cyclic_reuse_steps;
    if (stale) sym_follow(s);
  } else {
    stale = m->newton_reuse && s->lu_h == h && s->lu_age <= m->newton_reuse_steps;
  }
  int fresh = !stale;
  s->fix_built = 0;                   /* the rows to fix: at the first iteration on the kept factors */
  double prev_err = INFINITY;
  int stalled = 0;
  for (int it = 1; it <= m->newton_max_iter; ++it) {
    alpha_point(s, h);
    double* jac = fresh ? s->jac : NULL;
    if ((st = assemble(s, xe, ve, ae, ua, s->modes, t_a, c, s->r, jac))) { exhausted = 0; break; }
    add_inertia(s, ae, c_mass, c_cap, s->r, jac);
    /* factors that stopped serving far from their own phase are kept as the other set (they serve there),
     * factors that did so near it are stale (the state moved on: a cleat) and are replaced. Far is a quarter
     * segment and an angle of the ring (newton_cyclic_second_set_angle): at 240 segments a quarter segment is
     * 2 mm of tread, where factors are stale rather than off, and a second set that far off had the steps, half
     * a segment apart, alternate between the sets and refactor each stale one in turn past the cleat */
    if (fresh && s->sym_on && s->lu_h == h && bank_mismatch(s, s->sym_phase_f) > s->second_set_segments) bank_swap(s);
    if (fresh && (st = factor(s, t_a))) { exhausted = 0; break; }
    if (fresh) s->lu_h = h;
    if (m->newton_fix_rows && !fresh && !s->fix_built && (st = fix_rows_build(s, xe, ve, ae, ua, t_a, c, c_cap))) {
      exhausted = 0;
      break;
    }
    solve(s);
    if (m->newton_fix_rows && !fresh) fix_rows_apply(s);
    s->stats.newton_iterations++;
    const double err = apply_correction(s);
    /* no progress with a Jacobian of this very point, twice in a row: a non-smooth element flips
     * between two states (a block on a cleat edge); more iterations only repeat them, a halved step
     * gets past */
    stalled = fresh && !(err <= 0.9 * prev_err) ? stalled + 1 : 0;
    /* converged: this correction within the tolerance, or the error left after it, theta / (1 - theta) of
     * it for an iteration contracting by theta = err / prev_err <= 1/4 (Hairer & Wanner's test), so the
     * iteration that would only confirm this one is not run. theta from the third correction on: the first is the
     * predictor's error, where the iteration is least linear, and its ratio to the second overstates the
     * contraction (twelfth session: from the second correction on, rt 2.46 instead of 3.19 iterations a step
     * at 1e-6, but the hub forces 5.3 N instead of 0.22 N from the 1e-12 roll: as a tolerance some ten
     * times looser). (Tried in the eighth session, and again in the tenth, it ran the uniformity rig's 1 ms
     * steps into a state no halving got past: the tread's forces jumped at touch-down, normal and
     * tangential, which they no longer do: tread.py.) */
    const int contracting = err <= 0.25 * prev_err;   /* fast enough to keep the factors */
    const double theta = err / prev_err;
    const int converged = err <= 1.0 || (it > 2 && contracting && err * theta / (1.0 - theta) <= 1.0);
    fresh = !contracting;
    prev_err = err;
    if (!isfinite(err)) {
      char buf[32];
      correction_norm(s, &worst);
      st = fail(s, FTCAS_ERR_NEWTON, "Newton diverged at t=%.9g (h=%.3g) in %s", s->t + h, h,
                var_name(m, worst, buf, sizeof buf));
      exhausted = 0;
      break;
    }
    if (stalled >= 2 && !converged) {
      char buf[32];
      correction_norm(s, &worst);
      st = fail(s, FTCAS_ERR_NEWTON, "Newton stalled at t=%.9g (h=%.3g): the corrections stopped shrinking (%s)",
                s->t + h, h, var_name(m, worst, buf, sizeof buf));
      exhausted = 0;
      break;
    }
    /* the step's end: its kinematics at the converged point (the screening's check below looks there) */
    if (converged) alpha_point(s, h);
    if (converged && s->screening) {
      /* did a screened element come into action after all? then redo the step looking at everyone */
      int woke = 0;
      s->screening = 0;
      if ((st = screen(s, 0, xe, ve, ae, ua, s->modes, t_a, c, &woke))) { exhausted = 0; break; }
      if (woke) {
        s->stats.screening_redos++;
        restore(s);
        s->no_screening = 1;
        st = step_once(s, h, u_next);
        s->no_screening = 0;
        return st;
      }
    }
    if (converged) {
      const int screened = n_far > 0 && !s->no_screening;
      s->screening = 0;
      s->t += h;
      memcpy(s->u, u_next, sizeof(double) * m->nu);
      s->stats.steps++;
      s->lu_age++;
      s->stats.last_newton_iterations = it;
      if (h < s->stats.min_step) s->stats.min_step = h;
      s->act_valid = 1;               /* every screened element was looked at in this step */
      /* ... and the far ones at its end, where the step leaves the state, when the alpha point is the step's end
       * (Newmark: alpha_f = alpha_m = 0, the default trapezoidal rule): ftcas_outputs may take those */
      s->act_final = screened && m->alpha_f == 0.0 && m->alpha_m == 0.0;
      /* the next step's predictor: this step's starting acc, by swapping buffers (acc_old is written anew
       * at the next step's start, and nothing reads it before) */
      double* held = s->acc_prev;
      s->acc_prev = s->acc_old;
      s->acc_old = held;
      s->h_prev = h;
      return update_modes_after_step(s, h, screened);
    }
    st = FTCAS_ERR_NEWTON;
  }
  if (exhausted) {
    char buf[32];
    correction_norm(s, &worst);
    fail(s, FTCAS_ERR_NEWTON, "Newton did not converge in %d iterations at t=%.9g (h=%.3g); largest correction in %s",
         m->newton_max_iter, s->t + h, h, var_name(m, worst, buf, sizeof buf));
  }
  s->screening = 0;
  restore(s);
  s->act_valid = s->act_final = 0;
  lu_forget(s);
  /* a step begun on old factors and failed is retried as if there had been none: it fails, halves and
   * converges exactly where a step without reuse does */
  if (stale) return step_once(s, h, u_next);
  s->stats.failed_steps++;
  return st;
}

static int advance(ftcas_instance* s, double h, const double* u_next, int depth) {
  int st = step_once(s, h, u_next);
  if (st == FTCAS_OK || st == FTCAS_ERR_INPUT || st == FTCAS_ERR_ARG) return st;
  if (depth >= s->m->max_halvings || depth >= FTCAS_MAX_DEPTH) return st;
  s->stats.halvings++;
  double* u_mid = s->u_depth + (size_t)depth * s->m->nu;
  for (int j = 0; j < s->m->nu; ++j) u_mid[j] = 0.5 * (s->u[j] + u_next[j]);
  if ((st = advance(s, 0.5 * h, u_mid, depth + 1))) return st;
  return advance(s, 0.5 * h, u_next, depth + 1);
}

int ftcas_step(ftcas_instance* s, double h, const double* u_next) {
  if (!s) return FTCAS_ERR_ARG;
  if (!(h > 0.0) || !isfinite(h)) return fail(s, FTCAS_ERR_ARG, "time step must be a positive number, got %g", h);
  int st;
  if (u_next && (st = check_finite(s, u_next, s->m->nu, "input", s->m->input_names))) return st;
  double* u_target = s->u_depth + (size_t)FTCAS_MAX_DEPTH * s->m->nu;
  memcpy(u_target, u_next ? u_next : s->u, sizeof(double) * s->m->nu);
  s->msg[0] = '\0';
  return advance(s, h, u_target, 0);
}

int ftcas_update_modes(ftcas_instance* s, double h) {
  if (!s || !(h >= 0.0)) return FTCAS_ERR_ARG;
  s->act_valid = s->act_final = 0;
  lu_forget(s);
  return update_modes(s, h);
}

/* element e's outputs out into the per-element outputs yy (a fused array's: its members', y_from, one after the
 * other in array order) */
static void store_outputs(const ftcas_instance* s, int ia, int e, const double* out, double* yy) {
  const ftcas_model* m = s->m;
  const ftcas_array* a = &m->arrays[ia];
  if (a->role != 2) {
    memcpy(yy + a->y_off + (size_t)e * a->ny, out, sizeof(double) * a->ny);
    return;
  }
  /* a fused array's outputs, member by member (y_members: those whose outputs it gives, in order), copied here:
   * a call of memcpy for a member's few values cost as much as the copy */
  for (int k = s->y_members_ptr[ia]; k < s->y_members_ptr[ia + 1]; ++k) {
    const ftcas_array* b = &m->arrays[s->y_members[k]];
    double* to = yy + b->y_off + (size_t)e * b->ny;
    for (int j = 0; j < b->ny; ++j) to[j] = out[j];
    out += b->ny;
  }
}

/* the outputs of the n <= FTCAS_LANES elements e[0 .. n) of array ia by its four-lane function, into yy (NULL:
 * evaluated only) */
static int output_lanes(ftcas_instance* s, int ia, int* e, int n, double* yy) {
  const ftcas_array* a = &s->m->arrays[ia];
  const ftcas_kernel* k = &s->m->kernels[a->kernel];
  if (lanes_eval(s, a, k->output4, e, n, k->rates_read, s->x, s->v, s->acc, s->modes, &s->t, NULL, s->lane_y,
                 s->lane_ystride))
    return fail(s, FTCAS_ERR_KERNEL, "output kernel failed on %s[%d..%d]", a->name, e[0], e[n - 1]);
  for (int l = 0; yy && l < n; ++l) store_outputs(s, ia, e[l], s->lane_y + (size_t)l * s->lane_ystride, yy);
  return FTCAS_OK;
}

/* terms [from, to) of a global output whose terms start at first, into its partial sums: those before grouped in
 * groups of four, term j into sum[(j - first) % 4], the rest into sum[0] */
static void gout_terms(const double* yy, const int* idx, int first, int grouped, int from, int to, double* sum) {
  int j = from;
  for (; j < to && j < grouped && ((j - first) & 3); ++j) sum[(j - first) & 3] += yy[idx[j]];
  double s0 = sum[0], s1 = sum[1], s2 = sum[2], s3 = sum[3];
  for (; j + 3 < to && j + 3 < grouped; j += 4) {
    s0 += yy[idx[j]];
    s1 += yy[idx[j + 1]];
    s2 += yy[idx[j + 2]];
    s3 += yy[idx[j + 3]];
  }
  sum[0] = s0;
  sum[1] = s1;
  sum[2] = s2;
  sum[3] = s3;
  for (; j < to && j < grouped; ++j) sum[(j - first) & 3] += yy[idx[j]];
  for (; j < to; ++j) sum[0] += yy[idx[j]];
}

int ftcas_outputs(ftcas_instance* s, double* y, double* g) {
  const ftcas_model* m = s->m;
  double* yy = y ? y : (g ? s->y_all : NULL);
  for (int ia = 0; ia < m->narrays; ++ia) {
    const ftcas_array* a = &m->arrays[ia];
    if (!a->ny || a->y_from >= 0 || (!y && !s->array_needed[ia])) continue;
    const ftcas_kernel* kk = &m->kernels[a->kernel];
    /* looked at first: the elements screened out of the last step (likely inactive still) */
    const unsigned char* hint = !y && g && s->sums_vanish[ia] && s->far_off[ia] >= 0 ? s->far_prev + s->far_off[ia]
                                                                                     : NULL;
    const unsigned char* heads = hint && kk->bound ? s->group_head + s->far_off[ia] : NULL;
    /* the far elements' activity as the step's end check found it, at this very state, where the activity
     * reads no modes (the update after the step changed them) */
    const double* final_act = hint && s->act_final && !kk->active_reads_modes ? s->act_last + s->far_off[ia] : NULL;
    /* (with hint, the outputs go to y_all, which keeps them: an inactive element's zeros are written once) */
    unsigned char* zeroed = hint ? s->y_zeroed + s->far_off[ia] : NULL;
    group_bound gb = {0, 0.0};
    gather_cache gc = {-1, -1};
    const int lanes = kk->output4 != 0;
    int pending[FTCAS_LANES], npending = 0, computed = 0;
    gather_inputs(s, a, s->u);
    const unsigned char* on = hint ? s->by_mode + s->far_off[ia] : NULL;   /* active by a mode */
    for (int e = 0; e < a->count; ++e) {
      /* eight elements at once that the step's end found out of action, not active by a mode, their zeros
       * written: nothing to do (a misuse contact's points, most of the time) */
      if (final_act && !(e & 7) && e + 8 <= a->count) {
        int out = eight_set(hint + e) && eight_set(zeroed + e) && eight_clear(on + e);
        for (int j = 0; j < 8 && out; ++j) out = !(final_act[e + j] > 0.0);
        if (out) {
          e += 7;
          continue;
        }
      }
      if (heads && heads[e]) gb.valid = 0;
      if (hint && hint[e]) {
        double act;
        if (final_act) {              /* looked at where the step ended */
          act = on[e] ? 1.0 : final_act[e];
        } else {
          const int st = screened_activity(s, a, kk, e, heads ? &gb : NULL, s->x, s->v, s->acc, s->modes, s->t,
                                           NULL, &act, &gc);
          if (st) return st;
        }
        if (!(act > 0.0)) {
          if (!zeroed[e]) {
            double* ye = yy + a->y_off + (size_t)e * a->ny;
            for (int j = 0; j < a->ny; ++j)
              if (kk->vanishing[j]) ye[j] = 0.0;
            zeroed[e] = 1;
          }
          continue;
        }
      }
      if (zeroed) zeroed[e] = 0;      /* written below */
      computed = 1;
      if (lanes) {
        pending[npending++] = e;
        if (npending == FTCAS_LANES) {
          const int st = output_lanes(s, ia, pending, npending, yy);
          if (st) return st;
          npending = 0;
        }
        continue;
      }
      gather_cached(s, a, e, s->x, s->v, s->acc, &gc);
      if (call(s, a, e, K_OUTPUT, s->modes, s->t, NULL, s->yloc, NULL))
        return fail(s, FTCAS_ERR_KERNEL, "output kernel failed on %s[%d]", a->name, e);
      if (yy) store_outputs(s, ia, e, s->yloc, yy);
    }
    if (npending) {
      const int st = output_lanes(s, ia, pending, npending, yy);
      if (st) return st;
    }
    s->out_zero[ia] = zeroed && !computed;
  }
  if (g) {
    for (int k = 0; k < m->ngout; ++k) {
      if (!s->gout_want[k]) {
        g[k] = NAN;                   /* not asked for (ftcas_select_outputs) */
        continue;
      }
      /* four partial sums: one chain of additions waited on each one's latency (a hub force sums some 600
       * element outputs); term j of the groups of four into sum (j - first) % 4, those after them into the first,
       * and the runs of an array out of action (its zeros: the misuse contacts' points, two thirds of a hub force's
       * terms on a rolling tire) passed over */
      double sum[4] = {0.0, 0.0, 0.0, 0.0};
      const int first = m->gout_ptr[k], grouped = first + ((m->gout_ptr[k + 1] - first) & ~3);
      for (int r = s->gout_run_ptr[k]; r < s->gout_run_ptr[k + 1]; ++r)
        if (s->gout_run_array[r] < 0 || !s->out_zero[s->gout_run_array[r]])
          gout_terms(yy, m->gout_idx, first, grouped, s->gout_run_from[r], s->gout_run_to[r], sum);
      g[k] = (sum[0] + sum[1]) + (sum[2] + sum[3]);
    }
  }
  return FTCAS_OK;
}

int ftcas_simulate(ftcas_instance* s, int nsteps, double h, const double* u_traj, double* x_rec, double* y_rec,
                   double* g_rec) {
  if (!s || nsteps < 0) return FTCAS_ERR_ARG;
  const ftcas_model* m = s->m;
  int st;
  for (int n = 0; n < nsteps; ++n) {
    if ((st = ftcas_step(s, h, u_traj ? u_traj + (size_t)n * m->nu : NULL))) return st;
    if (x_rec) memcpy(x_rec + (size_t)n * m->nx, s->x, sizeof(double) * m->nx);
    if ((y_rec || g_rec) && (st = ftcas_outputs(s, y_rec ? y_rec + (size_t)n * m->ny : NULL,
                                                 g_rec ? g_rec + (size_t)n * m->ngout : NULL)))
      return st;
  }
  return FTCAS_OK;
}

int ftcas_eval(ftcas_instance* s, const double* x, const double* v, const double* acc, const double* u,
               const double* modes, double t, const double* c, double* r, double* jac) {
  if (!s || !x || !r || !c) return FTCAS_ERR_ARG;
  return assemble(s, x, v ? v : s->v, acc ? acc : s->acc, u ? u : s->u, modes ? modes : s->modes, t, c, r, jac);
}

void ftcas_mass_values(const ftcas_instance* s, double* mass) {
  memcpy(mass, s->mass, sizeof(double) * s->m->mass_nnz);
}

const char* ftcas_message(const ftcas_instance* s) { return s ? s->msg : "no instance"; }

void ftcas_get_stats(const ftcas_instance* s, ftcas_stats* stats) { *stats = s->stats; }
