/* ftcas runtime: the compiled model (constant, shareable) and per-instance step driver.
 *
 * A model is a set of element arrays, each applying one generated kernel to `count` elements
 * through fixed index maps (MuJoCo-style split: ftcas_model is constant data, ftcas_instance owns
 * all run-time memory). The step solves the generalized-alpha residual with Newton's method and a
 * fixed-pattern sparse LU; no heap allocation and no global state inside a step, so instances may
 * run side by side and in threads.
 */
#ifndef FTCAS_RUNTIME_H
#define FTCAS_RUNTIME_H

#include "ftcas_lu.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FTCAS_ABI_VERSION 16

/* status codes */
#define FTCAS_OK 0
#define FTCAS_ERR_INPUT 1      /* a NaN or infinite input, state or time step */
#define FTCAS_ERR_NEWTON 2     /* Newton did not converge, even after step halving */
#define FTCAS_ERR_SINGULAR 3   /* the step Jacobian is singular */
#define FTCAS_ERR_KERNEL 4     /* a kernel failed or produced a non-finite residual */
#define FTCAS_ERR_ARG 5        /* a bad argument (null pointer, h <= 0) */
#define FTCAS_ERR_MEMORY 6     /* allocation failed (only at instance creation) */

/* CasADi's generated-function signature (generated with casadi_int = int) */
typedef int (*ftcas_fn)(const double** arg, double** res, int* iw, double* w, int mem);
typedef int (*ftcas_work_fn)(int* sz_arg, int* sz_res, int* sz_iw, int* sz_w);

/* the four functions of one element kernel; every one takes the arguments
 * (q, v, a, z, w, modes, u, p, t, c): see ftcas/modeling/kernel.py */
typedef struct {
  const char* name;
  ftcas_fn eval;       /* -> (r local residual, J local Jacobian nonzeros) */
  ftcas_fn mass;       /* -> local mass/capacity nonzeros */
  ftcas_fn output;     /* -> per-element outputs */
  ftcas_fn update;     /* -> modes after an accepted step */
  ftcas_work_fn eval_work, mass_work, output_work, update_work;
  ftcas_fn active;     /* optional (may be 0): > 0 where the element contributes; others are skipped */
  ftcas_work_fn active_work;
  double active_margin; /* > 0: elements further than this from activity are screened out for a step */
  ftcas_fn residual;   /* -> r alone: for Newton iterations that keep their factors */
  ftcas_work_fn residual_work;
  const unsigned char* vanishing; /* 0, or per output: 1 where it is exactly zero whenever active <= 0 */
  int active_rates;    /* 1: the activity check reads velocities or accelerations (else only x is gathered) */
  int active_mode;     /* >= 0: the element is active wherever this mode of it is > 0.5 (no check needed) */
  int rates_read;      /* bits: 1 some function reads velocities, 2 accelerations (else they are not gathered) */
  ftcas_fn bound;      /* optional (may be 0): B <= 0 proves every element of a group inactive (one call a group) */
  ftcas_work_fn bound_work;
  int nbound_params;   /* a group: consecutive elements with the same local variables and the same values of */
  const int* bound_params; /* ... these parameters (those B reads) */
  ftcas_fn rows_jac;   /* optional (may be 0): the step Jacobian's entries in the mode rows alone (fix_rows) */
  ftcas_work_fn rows_jac_work;
  int nrows_jac;           /* how many: entry k is the rows_jac_entries[k]-th nonzero of eval's J */
  const int* rows_jac_entries;
  int active_reads_modes;  /* 1: the activity check reads the element's modes */
  /* optional (may be 0): residual, update, output, activity check and group bound for four elements at once, the
   * same bits lane by lane; lane l's arguments at arg[4 i + l], its results at res[4 o + l]; the inputs u, time t
   * and coefficients c are the same for every lane, read from lane 0's (generators/c_lanes.py) */
  ftcas_fn residual4, update4, output4, active4, bound4;
  /* the parameters (of p) the four-lane functions read from the array's first element's (arg[40]): every element
   * of the kernel's arrays has each of them alike in the model data the kernels were generated with (ftcas_new
   * checks) */
  int nuniform_params;
  const int* uniform_params;
} ftcas_kernel;

typedef struct {
  const char* name;
  int kernel;              /* index into ftcas_model.kernels */
  int count;
  int nq, nz, nw;          /* local variables: x_loc = [q; z; w] */
  int nmode, nu, np, ny;
  int nnz_jac, nnz_mass;
  const int* xmap;         /* count * (nq+nz+nw): global x index, -1 = ground (fixed zero) */
  const int* umap;         /* nu: global input index */
  int mode_off;            /* modes of element e: modes[mode_off + e*nmode ...] */
  int y_off;               /* outputs of element e: y[y_off + e*ny ...] */
  const double* params;    /* count * np */
  const int* jac_pos;      /* count * nnz_jac: position in the global Jacobian values, -1 = skip */
  const int* mass_pos;     /* count * nnz_mass: position in the global mass values, -1 = skip */
  int role;                /* 0: an array; 1: its residual and Jacobian come from a fused array; 2: a fused array
                            * (one kernel for its members' residuals and Jacobians: no updates or mass of its own;
                            * its modes are those of its one member with modes) */
  int y_from;              /* -1, or a member's outputs come from this fused array: its ny outputs are those of
                            * the members with y_from pointing at it, one after the other in array order (the
                            * side walls' hub wrench with one call a node) */
  /* first-order state rows whose step Jacobian depends on the element's modes and that no other element
   * assembles (a friction element's slider: stick or slide), and those modes: while the step iterates on LU
   * factors of other modes, it corrects these rows' Newton corrections with their own Jacobian rows */
  int nfix_rows;
  const int* fix_rows;     /* nfix_rows local row indices */
  int nfix_modes;
  const int* fix_modes;    /* nfix_modes indices into the element's modes */
  int sym_shift;           /* elements one step of the model's cyclic symmetry moves it by (0: stays) */
} ftcas_array;

/* ground memory (soft soil, ftcas/road/soil.py): the largest sinkage z_max (m) the soil of each cell of
 * a regular x-y grid has seen, shared by the contact elements of the listed arrays. After every
 * accepted step (and in ftcas_update_modes) each element touching the ground (mode `contact` > 0.5)
 * writes max(cell, its mode `zmax`) into the cells under its footprint, then every other element
 * takes as its `zmax` the median z_max of the cells under its footprint: the soil most of its face
 * meets (0 outside the grid: virgin soil). The median, not the mean or the least: a footprint that
 * has moved a little (a block lifting off and touching down again, the belt flattening) takes in a
 * neighbour's cell at its edge, which must neither put it into a rut it never made (a deeper
 * neighbour) nor make it forget its own (a shallower one).
 * A footprint is length x width about the element's position (modes `tip_x`, `tip_y`); it covers the
 * cells whose centres lie in it, i = ceil((x - length/2 - x0) / dx) .. ceil((x + length/2 - x0) / dx)
 * (exclusive), clipped to the grid, and the same along y: footprints side by side share no cell. */
typedef struct {
  int array;                /* index into ftcas_model.arrays */
  int zmax, contact, tip_x, tip_y;  /* offsets of these modes within one element's modes */
  const double* length;     /* count: footprint length along x of each element (m) */
  const double* width;      /* count: footprint width along y (m) */
} ftcas_soil_array;

typedef struct {
  double x0, y0;            /* centre of cell (0, 0) (m) */
  double dx, dy;            /* cell size (m) */
  int nx, ny;               /* cells along x and y; cell (i, j) is grid[i * ny + j] */
  double rebound;           /* elastic fraction of z_max: the rut left is (1 - rebound) z_max */
  int narrays;
  const ftcas_soil_array* arrays;
} ftcas_soil_model;

typedef struct {
  int abi_version;
  int nq, nz, nw, nx, nu, nmode, ny, narrays, nkernels;
  const ftcas_array* arrays;
  const ftcas_kernel* kernels;
  int jac_nnz;
  const int* jac_rowptr;   /* CSR of the step Jacobian (nx x nx) */
  const int* jac_colind;
  int mass_nnz;
  const int* mass_rowptr;  /* CSR of the mass/capacity matrix over rows of q and z */
  const int* mass_colind;
  const int* mass_to_jac;  /* position of each mass entry in the Jacobian values */
  ftcas_lu_pattern lu;     /* symbolic LU of the Jacobian pattern */
  double alpha_m, alpha_f, beta, gamma;
  double newton_tol, newton_rtol, pivot_tol;
  int newton_max_iter, max_halvings;
  int newton_reuse;               /* 1: a step starts from the factors of the step before (same h) */
  int newton_reuse_steps;         /* ... for at most this many steps after the one they were made in */
  int newton_fix_rows;            /* 1: on kept factors, the arrays' fix_rows take their corrections from their own rows */
  const double* nominal;          /* nx: scale of each unknown in the convergence test */
  const char* const* var_names;   /* nx, or NULL */
  const char* const* input_names; /* nu, or NULL */
  int ngout;                      /* global outputs: sums of per-element outputs */
  const int* gout_ptr;            /* ngout + 1 */
  const int* gout_idx;
  const ftcas_soil_model* soil;   /* ground memory, or NULL: none */
  /* a cyclic symmetry (a tire ring): the model looks the same after its phase atan2(y, x) grows by 2 pi /
   * sym_period with each unknown i in the place of sym_perm[i] (array elements e -> e + sym_shift); y and x
   * are linear in the inputs, sym_phase = y's nu coefficients and constant, then x's; plus sym_phase_coef[k] times
   * the unknown x[sym_phase_unknown[k]] for k < sym_nphase_unknowns (a free rim's spin). Kept LU factors then
   * serve for at most newton_cyclic_reuse_steps steps, solved in the numbering of the phase they were made
   * at. sym_period 0: none (or newton_cyclic_reuse_steps 0: unused). Factors that stop serving a step whose phase
   * lies more than newton_cyclic_second_set_angle (rad), and more than a quarter segment, from theirs (in the
   * shift's grid) are kept as a second set */
  int sym_period;
  const int* sym_perm;
  const double* sym_phase;
  int sym_nphase_unknowns;
  const int* sym_phase_unknown;
  const double* sym_phase_coef;
  int newton_cyclic_reuse_steps;
  double newton_cyclic_second_set_angle;
} ftcas_model;

typedef struct ftcas_instance ftcas_instance;

typedef struct {
  long long steps, newton_iterations, halvings, mode_changes, failed_steps;
  int last_newton_iterations;
  double min_step;
  long long factorizations;  /* LU factorisations of the step Jacobian (each with a full Jacobian assembly) */
  long long activity_checks; /* evaluations of an element's activity or of a group's bound (screening) */
  long long screening_redos; /* steps redone without screening: a screened element came into action */
  long long row_fixes;       /* Newton corrections of fix rows redone with their own Jacobian rows */
} ftcas_stats;

/* create / destroy: the only functions that allocate */
ftcas_instance* ftcas_new(const ftcas_model* m, char* err, int errlen);
void ftcas_free(ftcas_instance* s);

/* state: t, x (nx), v (nq), modes (nmode), u (nu); NULL keeps the current value */
int ftcas_set_state(ftcas_instance* s, double t, const double* x, const double* v, const double* modes,
                    const double* u);
void ftcas_get_state(const ftcas_instance* s, double* t, double* x, double* v, double* acc, double* modes,
                     double* u);
/* consistent accelerations, state rates and algebraic variables at the current state */
int ftcas_initialize(ftcas_instance* s);
/* static equilibrium (v = 0, rates = 0) at fixed inputs, Newton from the current x */
int ftcas_static(ftcas_instance* s, int max_iter);
/* re-evaluate the modes (discrete and element history states) at the current state, as after a
 * step of size h (0: no time passes) */
int ftcas_update_modes(ftcas_instance* s, double h);
/* advance from t to t + h with inputs u_next (nu, or NULL = hold) at t + h */
int ftcas_step(ftcas_instance* s, double h, const double* u_next);
/* nsteps steps of size h; u_traj (nsteps x nu, row-major) or NULL; records (each may be NULL):
 * x_rec nsteps x nx, y_rec nsteps x ny, g_rec nsteps x ngout (without y_rec too) */
int ftcas_simulate(ftcas_instance* s, int nsteps, double h, const double* u_traj, double* x_rec, double* y_rec,
                   double* g_rec);
/* per-element outputs (ny) and global outputs (ngout) at the current state; either may be NULL */
int ftcas_outputs(ftcas_instance* s, double* y, double* g);
/* which global outputs ftcas_outputs computes: want[k] != 0 for those wanted (ngout flags), NULL: all
 * (the default). The others come out NaN, and without per-element outputs (y NULL) the elements that
 * feed none of the wanted ones are not evaluated: a host that reads the hub wrench alone pays for it alone */
int ftcas_select_outputs(ftcas_instance* s, const unsigned char* want);
/* this instance's Newton convergence test from now on: max_i |dx_i| / (tol * nominal_i + rtol * |x_i|) <= 1
 * (the model's newton_tol and newton_rtol until set); tol in (0, 1), rtol in [0, 1), else FTCAS_ERR_ARG. A
 * host may solve its initial state tight and step looser (see the README's benchmark on what it costs) */
int ftcas_set_newton_tolerance(ftcas_instance* s, double tol, double rtol);
/* summed element residual r (nx) and Jacobian values (jac_nnz, may be NULL) at a given point, with
 * Jacobian coefficients c = (cq, cv, ca, cz, cw); without the constant mass terms. v, acc (nq+nz), u,
 * modes may be NULL: the instance's current values */
int ftcas_eval(ftcas_instance* s, const double* x, const double* v, const double* acc, const double* u,
               const double* modes, double t, const double* c, double* r, double* jac);
/* mass/capacity values (mass_nnz) */
void ftcas_mass_values(const ftcas_instance* s, double* mass);
/* the ground memory (see ftcas_soil_model): the instance's z_max grid, nx * ny values (cell (i, j) at
 * i * ny + j, centred at x0 + i dx, y0 + j dy; 0 = virgin soil), allocated in ftcas_new; the host
 * may read and write it between steps. NULL (and nx = ny = 0) when the model has no ground memory.
 * Any of the out arguments may be NULL. */
double* ftcas_soil_grid(ftcas_instance* s, int* nx, int* ny, double* x0, double* y0, double* dx, double* dy);
/* set the whole grid from zmax (nx * ny values >= 0), or to virgin soil (zmax NULL); FTCAS_ERR_ARG
 * without ground memory, FTCAS_ERR_INPUT for a negative or non-finite value (the grid is kept) */
int ftcas_soil_reset(ftcas_instance* s, const double* zmax);
/* the exchange between the elements and the ground now: record != 0 as after a step (touching elements
 * record, then the others read the ground under them); record == 0 records nothing and hands every
 * element, touching or not, the ground under it (a static press that loads the soil monotonically
 * starts each increment from the ground as it was). FTCAS_OK without ground memory. */
int ftcas_soil_exchange(ftcas_instance* s, int record);
const char* ftcas_message(const ftcas_instance* s);
void ftcas_get_stats(const ftcas_instance* s, ftcas_stats* stats);

#ifdef __cplusplus
}
#endif
#endif
