/* ftcas FMU core: what the FMI 2 and FMI 3 co-simulation wrappers share (header-only, included by
 * exactly one translation unit: fmi2_cs.c or fmi3_cs.c).
 *
 * Value references (both standards):
 *   0              time (FMI 3 independent variable)
 *   1 .. NIN       real inputs (fmu_in_names, ftcas_fmu_config.h)
 *   101 .. NOUT    real outputs (fmu_out_names: the model's global outputs they show)
 *   201            internal_step (s): largest step of the implicit integrator inside a communication step
 *   202            settle_at_start (Boolean): static equilibrium at the start pose at the end of initialization
 *   203            road (Integer): 0 = the road compiled in at export
 *   204            newton_tolerance: the steps' Newton tolerance (settling keeps the one built in)
 *
 * All memory is allocated in fmu_core_new; fmu_core_step and the getters and setters allocate nothing.
 */
#ifndef FTCAS_FMU_CORE_H
#define FTCAS_FMU_CORE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ftcas_model_data.h"
#include "ftcas_fmu_config.h"

#define FMU_VR_TIME 0
#define FMU_VR_IN0 1
#define FMU_VR_OUT0 101
#define FMU_VR_INTERNAL_STEP 201
#define FMU_VR_SETTLE 202
#define FMU_VR_ROAD 203
#define FMU_VR_NEWTON_TOL 204

#define FMU_OK 0
#define FMU_WARNING 1
#define FMU_ERROR 3

#define FMU_NACC 6
#define FMU_SETTLE_STEP 0.0025   /* m: largest rim travel per static increment while settling */
#define FMU_SETTLE_LIFT 0.005    /* m: the settling path starts this far above the default pose */

typedef void (*fmu_log_fn)(void* owner, int status, const char* category, const char* message);

typedef struct {
  ftcas_instance* s;
  const ftcas_model* m;
  const ftcas_model_meta* meta;
  int nu, ng;
  double in[FTCAS_FMU_NIN];        /* FMU input values, as last set */
  double in_prev[FTCAS_FMU_NIN];   /* FMU input values at the previous communication point */
  int in_map[FTCAS_FMU_NIN];       /* model input index of each FMU input */
  int is_rate[FTCAS_FMU_NIN];      /* a velocity input: held at its start value while settling */
  int acc_map[FMU_NACC];           /* model index of rim_acc_x/y/z, rim_alpha_x/y/z (-1: none) */
  int acc_src[FMU_NACC];           /* FMU input index of the velocity each one differentiates */
  int out_map[FTCAS_FMU_NOUT];     /* global output index of each FMU output */
  int pos_z;                       /* model index of rim_pos_z */
  double out[FTCAS_FMU_NOUT];
  double *u_prev, *u_next, *u_sub, *u_a, *v0, *g;
  double t, internal_step, newton_tol;
  int settle, road, initialized, failed;
  fmu_log_fn log;
  void* owner;
  char msg[512];
} fmu_core;

static void fmu_logf(fmu_core* c, int status, const char* category, const char* fmt, ...)
    __attribute__((format(printf, 4, 5)));

#include <stdarg.h>
static void fmu_logf(fmu_core* c, int status, const char* category, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(c->msg, sizeof c->msg, fmt, ap);
  va_end(ap);
  /* the message is handed on as a format string (FMI 2): no conversion specifiers in it */
  for (char* p = c->msg; *p; ++p)
    if (*p == '%') *p = '#';
  if (c->log) c->log(c->owner, status, category, c->msg);
}

static void fmu_core_defaults(fmu_core* c) {
  for (int i = 0; i < FTCAS_FMU_NIN; ++i) c->in[i] = c->in_prev[i] = fmu_in_start[i];
  c->internal_step = FTCAS_FMU_INTERNAL_STEP;
  c->newton_tol = c->m->newton_tol;
  c->settle = 1;
  c->road = 0;
  c->t = 0.0;
  c->initialized = 0;
  c->failed = 0;
  if (c->s && c->m->soil) ftcas_soil_reset(c->s, NULL);   /* soft soil: a virgin ground (no ruts) */
}

static void fmu_core_free(fmu_core* c) {
  if (!c) return;
  if (c->s) ftcas_free(c->s);
  free(c->u_prev); free(c->u_next); free(c->u_sub); free(c->u_a); free(c->v0); free(c->g);
  free(c);
}

/* NULL on failure (logged through log) */
static fmu_core* fmu_core_new(fmu_log_fn log, void* owner) {
  fmu_core tmp;
  memset(&tmp, 0, sizeof tmp);
  tmp.log = log;
  tmp.owner = owner;
  fmu_core* c = (fmu_core*)calloc(1, sizeof(fmu_core));
  if (!c) {
    fmu_logf(&tmp, FMU_ERROR, "logStatusError", "out of memory");
    return NULL;
  }
  c->log = log;
  c->owner = owner;
  c->m = ftcas_model_data();
  c->meta = ftcas_model_info();
  c->nu = c->m->nu;
  c->ng = c->m->ngout;
  char err[256] = {0};
  c->s = ftcas_new(c->m, err, (int)sizeof err);
  if (!c->s) {
    fmu_logf(c, FMU_ERROR, "logStatusError", "cannot create the model instance: %s", err);
    fmu_core_free(c);
    return NULL;
  }
  int n = c->nu > 0 ? c->nu : 1, nq = c->m->nq > 0 ? c->m->nq : 1, ng = c->ng > 0 ? c->ng : 1;
  c->u_prev = (double*)calloc(n, sizeof(double));
  c->u_next = (double*)calloc(n, sizeof(double));
  c->u_sub = (double*)calloc(n, sizeof(double));
  c->u_a = (double*)calloc(n, sizeof(double));
  c->v0 = (double*)calloc(nq, sizeof(double));
  c->g = (double*)calloc(ng, sizeof(double));
  if (!c->u_prev || !c->u_next || !c->u_sub || !c->u_a || !c->v0 || !c->g) {
    fmu_logf(c, FMU_ERROR, "logStatusError", "out of memory");
    fmu_core_free(c);
    return NULL;
  }
  for (int i = 0; i < FTCAS_FMU_NIN; ++i) {
    c->in_map[i] = ftcas_input_index(fmu_in_names[i]);
    c->is_rate[i] = strncmp(fmu_in_names[i], "rim_vel_", 8) == 0 || strncmp(fmu_in_names[i], "rim_omega_", 10) == 0;
  }
  static const char* const acc_names[FMU_NACC] = {"rim_acc_x", "rim_acc_y", "rim_acc_z",
                                                  "rim_alpha_x", "rim_alpha_y", "rim_alpha_z"};
  static const char* const src_names[FMU_NACC] = {"rim_vel_x", "rim_vel_y", "rim_vel_z",
                                                  "rim_omega_x", "rim_omega_y", "rim_omega_z"};
  for (int k = 0; k < FMU_NACC; ++k) {
    c->acc_map[k] = ftcas_input_index(acc_names[k]);
    c->acc_src[k] = -1;
    for (int i = 0; i < FTCAS_FMU_NIN; ++i)
      if (strcmp(fmu_in_names[i], src_names[k]) == 0) c->acc_src[k] = i;
  }
  for (int j = 0; j < FTCAS_FMU_NOUT; ++j) c->out_map[j] = ftcas_output_index(fmu_out_names[j]);
  c->pos_z = ftcas_input_index("rim_pos_z");
  fmu_core_defaults(c);
  return c;
}

/* model input vector from FMU input values `in` and accelerations `acc` (FMU_NACC, or NULL = 0) */
static void fmu_build_u(const fmu_core* c, const double* in, const double* acc, double* u) {
  for (int i = 0; i < c->nu; ++i) u[i] = c->meta->input_defaults[i];
  for (int i = 0; i < FTCAS_FMU_NIN; ++i)
    if (c->in_map[i] >= 0) u[c->in_map[i]] = in[i];
  for (int k = 0; k < FMU_NACC; ++k)
    if (c->acc_map[k] >= 0) u[c->acc_map[k]] = acc ? acc[k] : 0.0;
}

static int fmu_check_inputs(fmu_core* c) {
  for (int i = 0; i < FTCAS_FMU_NIN; ++i)
    if (!isfinite(c->in[i])) {
      fmu_logf(c, FMU_ERROR, "logStatusError", "input %s is not a finite number (%g) at t = %g s",
               fmu_in_names[i], c->in[i], c->t);
      return FMU_ERROR;
    }
  return FMU_OK;
}

static int fmu_fail(fmu_core* c, int st, const char* what) {
  c->failed = 1;
  fmu_logf(c, FMU_ERROR, "logStatusError", "%s failed at t = %g s (ftcas status %d): %s", what, c->t, st,
           ftcas_message(c->s));
  return FMU_ERROR;
}

static int fmu_update_outputs(fmu_core* c) {
  int st = ftcas_outputs(c->s, NULL, c->g);
  if (st) return fmu_fail(c, st, "output evaluation");
  for (int j = 0; j < FTCAS_FMU_NOUT; ++j) c->out[j] = c->out_map[j] >= 0 ? c->g[c->out_map[j]] : 0.0;
  return FMU_OK;
}

/* the start state: optionally settled into static equilibrium along a path from the default pose */
static int fmu_core_initialize(fmu_core* c) {
  int st;
  if (c->failed) return FMU_ERROR;
  if (fmu_check_inputs(c)) return FMU_ERROR;
  if (!(c->internal_step > 0.0) || !isfinite(c->internal_step)) {
    fmu_logf(c, FMU_ERROR, "logStatusError", "internal_step must be a positive number of seconds, got %g",
             c->internal_step);
    return FMU_ERROR;
  }
  if (c->road != 0) {
    fmu_logf(c, FMU_ERROR, "logStatusError", "road = %d: only road 0 (compiled in at export: %s) exists",
             c->road, FTCAS_FMU_ROAD);
    return FMU_ERROR;
  }
  if (!(c->newton_tol > 0.0 && c->newton_tol < 1.0)) {
    fmu_logf(c, FMU_ERROR, "logStatusError", "newton_tolerance must lie in (0, 1), got %g (built in: %g)",
             c->newton_tol, c->m->newton_tol);
    return FMU_ERROR;
  }
  /* settle with the tolerance built in (a reset instance may still have the last run's) */
  if ((st = ftcas_set_newton_tolerance(c->s, c->m->newton_tol, c->m->newton_rtol)))
    return fmu_fail(c, st, "Newton tolerance");
  fmu_build_u(c, c->in, NULL, c->u_next);
  if (c->settle) {
    /* start: the default pose (upright, unloaded, at rest) lifted clear of the road */
    double hold[FTCAS_FMU_NIN];
    for (int i = 0; i < FTCAS_FMU_NIN; ++i) hold[i] = c->is_rate[i] ? fmu_in_start[i] : c->in[i];
    fmu_build_u(c, fmu_in_start, NULL, c->u_a);
    if (c->pos_z >= 0) c->u_a[c->pos_z] += FMU_SETTLE_LIFT;
    fmu_build_u(c, hold, NULL, c->u_sub);               /* the target pose, velocities at rest */
    double travel = 0.0;
    for (int i = 0; i < FTCAS_FMU_NIN; ++i) {
      int k = c->in_map[i];
      if (k < 0) continue;
      double d = fabs(c->u_sub[k] - c->u_a[k]);
      if (strncmp(fmu_in_names[i], "rim_pos_", 8) == 0 && d > travel) travel = d;
      if (strncmp(fmu_in_names[i], "rim_rot_", 8) == 0 && 0.3 * d > travel) travel = 0.3 * d;
    }
    int n = (int)ceil(travel / FMU_SETTLE_STEP - 1e-9);
    if (n < 8) n = 8;
    if (n > 2000) n = 2000;
    if ((st = ftcas_set_state(c->s, c->t, c->meta->x_start, c->v0, c->meta->mode_start, c->u_a)))
      return fmu_fail(c, st, "setting the start state");
    if ((st = ftcas_update_modes(c->s, 0.0))) return fmu_fail(c, st, "mode update");
    for (int k = 1; k <= n; ++k) {
      double w = (double)k / n;
      for (int i = 0; i < c->nu; ++i) c->u_prev[i] = c->u_a[i] + (c->u_sub[i] - c->u_a[i]) * w;
      if ((st = ftcas_set_state(c->s, c->t, NULL, c->v0, NULL, c->u_prev))) return fmu_fail(c, st, "settling");
      if ((st = ftcas_static(c->s, 60))) return fmu_fail(c, st, "static equilibrium at the start pose");
      if ((st = ftcas_update_modes(c->s, 0.0))) return fmu_fail(c, st, "mode update");
    }
    if ((st = ftcas_set_state(c->s, c->t, NULL, c->v0, NULL, c->u_next))) return fmu_fail(c, st, "setting inputs");
  } else {
    if ((st = ftcas_set_state(c->s, c->t, c->meta->x_start, c->v0, c->meta->mode_start, c->u_next)))
      return fmu_fail(c, st, "setting the start state");
    if ((st = ftcas_update_modes(c->s, 0.0))) return fmu_fail(c, st, "mode update");
  }
  if ((st = ftcas_initialize(c->s))) return fmu_fail(c, st, "initialization");
  if ((st = ftcas_set_newton_tolerance(c->s, c->newton_tol, c->newton_tol)))
    return fmu_fail(c, st, "Newton tolerance");
  memcpy(c->u_prev, c->u_next, sizeof(double) * c->nu);
  memcpy(c->in_prev, c->in, sizeof c->in);
  c->initialized = 1;
  return fmu_update_outputs(c);
}

/* one communication step [t, t + h]: inputs linear between the two points, accelerations of the
 * rim from the velocity inputs' difference quotient, constant over the step */
static int fmu_core_step(fmu_core* c, double t0, double h) {
  int st;
  if (c->failed) {
    fmu_logf(c, FMU_ERROR, "logStatusError", "the FMU failed earlier; reset or instantiate it again");
    return FMU_ERROR;
  }
  if (!c->initialized) {
    fmu_logf(c, FMU_ERROR, "logStatusError", "doStep before the end of initialization");
    return FMU_ERROR;
  }
  if (!(h > 0.0) || !isfinite(h)) {
    fmu_logf(c, FMU_ERROR, "logStatusError", "communication step size must be positive, got %g", h);
    return FMU_ERROR;
  }
  if (fmu_check_inputs(c)) {
    c->failed = 1;
    return FMU_ERROR;
  }
  (void)t0;   /* the instance keeps its own time; t0 equals it for a conforming importer */
  double acc[FMU_NACC];
  for (int k = 0; k < FMU_NACC; ++k)
    acc[k] = c->acc_src[k] >= 0 ? (c->in[c->acc_src[k]] - c->in_prev[c->acc_src[k]]) / h : 0.0;
  fmu_build_u(c, c->in, acc, c->u_next);
  for (int k = 0; k < FMU_NACC; ++k)
    if (c->acc_map[k] >= 0) c->u_prev[c->acc_map[k]] = acc[k];
  if ((st = ftcas_set_state(c->s, c->t, NULL, NULL, NULL, c->u_prev))) return fmu_fail(c, st, "setting inputs");
  int n = (int)ceil(h / c->internal_step - 1e-9);
  if (n < 1) n = 1;
  double hs = h / n;
  for (int i = 1; i <= n; ++i) {
    double w = (double)i / n;
    for (int k = 0; k < c->nu; ++k) c->u_sub[k] = c->u_prev[k] + (c->u_next[k] - c->u_prev[k]) * w;
    if ((st = ftcas_step(c->s, hs, c->u_sub))) return fmu_fail(c, st, "step");
  }
  ftcas_get_state(c->s, &c->t, NULL, NULL, NULL, NULL, NULL);
  memcpy(c->u_prev, c->u_next, sizeof(double) * c->nu);
  memcpy(c->in_prev, c->in, sizeof c->in);
  return fmu_update_outputs(c);
}

/* getters and setters of real (Float64) variables; 1 = unknown value reference */
static int fmu_get_real(const fmu_core* c, unsigned vr, double* value) {
  if (vr == FMU_VR_TIME) { *value = c->t; return 0; }
  if (vr >= FMU_VR_IN0 && vr < FMU_VR_IN0 + FTCAS_FMU_NIN) { *value = c->in[vr - FMU_VR_IN0]; return 0; }
  if (vr >= FMU_VR_OUT0 && vr < FMU_VR_OUT0 + FTCAS_FMU_NOUT) { *value = c->out[vr - FMU_VR_OUT0]; return 0; }
  if (vr == FMU_VR_INTERNAL_STEP) { *value = c->internal_step; return 0; }
  if (vr == FMU_VR_NEWTON_TOL) { *value = c->newton_tol; return 0; }
  return 1;
}

static int fmu_set_real(fmu_core* c, unsigned vr, double value) {
  if (vr >= FMU_VR_IN0 && vr < FMU_VR_IN0 + FTCAS_FMU_NIN) { c->in[vr - FMU_VR_IN0] = value; return 0; }
  if (vr == FMU_VR_INTERNAL_STEP && !c->initialized) { c->internal_step = value; return 0; }
  if (vr == FMU_VR_NEWTON_TOL && !c->initialized) { c->newton_tol = value; return 0; }
  return 1;
}

#endif
