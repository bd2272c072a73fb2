/* ftcas tire: the tire-level C API (ftcas_tire.h) over the generic runtime and the embedded model
 * data (ftcas_model_data.h). Allocates only in ftcas_tire_create. */
#include "ftcas_tire.h"
#include "ftcas_model_data.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { POS, ROT, VEL, OMEGA, ACC, ALPHA, NRIM };
static const int rim_len[NRIM] = {3, 9, 3, 3, 3, 3};
static const char* const rim_prefix[NRIM] = {"rim_pos_", "rim_rot_", "rim_vel_", "rim_omega_", "rim_acc_",
                                              "rim_alpha_"};
static const char* const xyz[3] = {"x", "y", "z"};
static const char* const rot_suffix[9] = {"11", "12", "13", "21", "22", "23", "31", "32", "33"};
static const char* const hub_names[6] = {"hub_force_x", "hub_force_y", "hub_force_z",
                                         "hub_moment_x", "hub_moment_y", "hub_moment_z"};

struct ftcas_tire {
  const ftcas_model* m;
  const ftcas_tire_params* par;
  ftcas_instance* s;
  double* u;          /* nu: inputs for the end of the next step (accelerations filled in by step) */
  double* zeros;      /* nq zeros: velocities of a static state */
  double* g;          /* ngout: global outputs at the current state */
  unsigned char* hub_only;  /* ngout flags: the hub wrench's six */
  int g_valid;        /* 2: every global output of the current state in g, 1: the hub wrench's, 0: none */
  int irim[NRIM][9];
  int ipressure, ifriction, itemperature;
  int ihub[6];
  double vel_prev[3], omega_prev[3];   /* rim velocities at the current time */
  char msg[256];
};

static int tire_fail(ftcas_tire* t, int code, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(t->msg, sizeof t->msg, fmt, ap);
  va_end(ap);
  return code;
}

/* a runtime failure: keep the runtime's message, prefixed with what was being done */
static int runtime_fail(ftcas_tire* t, int code, const char* what) {
  snprintf(t->msg, sizeof t->msg, "%s failed (status %d): %s", what, code, ftcas_message(t->s));
  return code;
}

ftcas_tire* ftcas_tire_create(char* err, int errlen) {
  const ftcas_model* m = ftcas_model_data();
  const ftcas_model_meta* meta = ftcas_model_info();
  ftcas_tire* t = (ftcas_tire*)calloc(1, sizeof(ftcas_tire));
  if (!t) {
    if (err) snprintf(err, errlen, "out of memory");
    return NULL;
  }
  t->m = m;
  t->par = ftcas_tire_model_params();
  char name[32];
  for (int k = 0; k < NRIM; ++k)
    for (int i = 0; i < rim_len[k]; ++i) {
      snprintf(name, sizeof name, "%s%s", rim_prefix[k], k == ROT ? rot_suffix[i] : xyz[i]);
      if ((t->irim[k][i] = ftcas_input_index(name)) < 0) {
        if (err) snprintf(err, errlen, "model %s has no input %s: not a tire on a prescribed rim", meta->name, name);
        ftcas_tire_free(t);
        return NULL;
      }
    }
  t->ipressure = ftcas_input_index("inflation_pressure");
  t->ifriction = ftcas_input_index("road_friction_scale");
  t->itemperature = ftcas_input_index("tread_temperature");
  for (int k = 0; k < 6; ++k) t->ihub[k] = ftcas_output_index(hub_names[k]);
  if (t->ipressure < 0 || t->ifriction < 0 || t->itemperature < 0) {
    if (err) snprintf(err, errlen, "model %s lacks an operating input (inflation_pressure, road_friction_scale, "
                      "tread_temperature)", meta->name);
    ftcas_tire_free(t);
    return NULL;
  }
  for (int k = 0; k < 6; ++k)
    if (t->ihub[k] < 0) {
      if (err) snprintf(err, errlen, "model %s has no global output %s", meta->name, hub_names[k]);
      ftcas_tire_free(t);
      return NULL;
    }
  t->u = (double*)calloc(m->nu ? m->nu : 1, sizeof(double));
  t->zeros = (double*)calloc(m->nq ? m->nq : 1, sizeof(double));
  t->g = (double*)calloc(m->ngout ? m->ngout : 1, sizeof(double));
  t->hub_only = (unsigned char*)calloc(m->ngout ? m->ngout : 1, 1);
  if (!t->u || !t->zeros || !t->g || !t->hub_only) {
    if (err) snprintf(err, errlen, "out of memory");
    ftcas_tire_free(t);
    return NULL;
  }
  for (int k = 0; k < 6; ++k) t->hub_only[t->ihub[k]] = 1;
  t->s = ftcas_new(m, err, errlen);
  if (!t->s) {
    ftcas_tire_free(t);
    return NULL;
  }
  /* standing unloaded at the origin: the inputs Tire.inputs() gives in Python */
  memcpy(t->u, meta->input_defaults, sizeof(double) * m->nu);
  for (int k = 0; k < NRIM; ++k)
    for (int i = 0; i < rim_len[k]; ++i)
      t->u[t->irim[k][i]] = (k == ROT && (i == 0 || i == 4 || i == 8)) ? 1.0 : 0.0;
  t->u[t->irim[POS][2]] = t->par->unloaded_radius;
  t->u[t->ipressure] = t->par->inflation_pressure;
  int st = ftcas_set_state(t->s, 0.0, meta->x_start, t->zeros, meta->mode_start, t->u);
  if (st) {
    if (err) snprintf(err, errlen, "initial state: %s", ftcas_message(t->s));
    ftcas_tire_free(t);
    return NULL;
  }
  t->msg[0] = '\0';
  return t;
}

void ftcas_tire_free(ftcas_tire* t) {
  if (!t) return;
  if (t->s) ftcas_free(t->s);
  free(t->u);
  free(t->zeros);
  free(t->g);
  free(t->hub_only);
  free(t);
}

int ftcas_tire_set_operating(ftcas_tire* t, double pressure_pa, double friction_scale, double tread_temperature_k) {
  if (!t) return FTCAS_ERR_ARG;
  t->u[t->ipressure] = pressure_pa;
  t->u[t->ifriction] = friction_scale;
  t->u[t->itemperature] = tread_temperature_k;
  if (!isfinite(pressure_pa) || !isfinite(friction_scale) || !isfinite(tread_temperature_k))
    return tire_fail(t, FTCAS_ERR_INPUT, "operating conditions are not finite (pressure %g Pa, friction scale %g, "
                     "tread temperature %g K)", pressure_pa, friction_scale, tread_temperature_k);
  return FTCAS_OK;
}

int ftcas_tire_set_input(ftcas_tire* t, const char* name, double value) {
  if (!t) return FTCAS_ERR_ARG;
  const int i = name ? ftcas_input_index(name) : -1;
  if (i < 0)
    return tire_fail(t, FTCAS_ERR_ARG, "no input named %s in model %s (see ftcas_model_info()->input_names)",
                     name ? name : "(null)", ftcas_model_info()->name);
  if (!isfinite(value)) return tire_fail(t, FTCAS_ERR_INPUT, "input %s is not finite (%g)", name, value);
  t->u[i] = value;
  return FTCAS_OK;
}

int ftcas_tire_set_rim(ftcas_tire* t, const double pos[3], const double rot[9], const double vel[3],
                       const double omega[3]) {
  if (!t) return FTCAS_ERR_ARG;
  if (!pos || !rot || !vel || !omega) return tire_fail(t, FTCAS_ERR_ARG, "ftcas_tire_set_rim: a NULL argument");
  const double* src[4] = {pos, rot, vel, omega};
  int bad = -1, bad_i = 0;
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < rim_len[k]; ++i) {
      t->u[t->irim[k][i]] = src[k][i];     /* stored anyway: a step with it fails too */
      if (bad < 0 && !isfinite(src[k][i])) { bad = k; bad_i = i; }
    }
  if (bad >= 0)
    return tire_fail(t, FTCAS_ERR_INPUT, "rim input %s%s is not finite (%g)", rim_prefix[bad],
                     bad == ROT ? rot_suffix[bad_i] : xyz[bad_i], src[bad][bad_i]);
  return FTCAS_OK;
}

/* the lowest point of the rim flange circle must stay above a flat road */
static int check_rim(ftcas_tire* t) {
  if (!t->par->flat_road) return FTCAS_OK;
  const double axis_z = t->u[t->irim[ROT][7]];      /* global z of the rim's y axis (the axle) */
  const double lean = 1.0 - axis_z * axis_z;
  const double lowest = t->u[t->irim[POS][2]] - t->par->rim_radius * sqrt(lean > 0.0 ? lean : 0.0);
  if (lowest < 0.0)
    return tire_fail(t, FTCAS_ERR_INPUT, "impossible rim position: the rim (radius %.1f mm, centre at z = %.1f mm) "
                     "reaches %.1f mm below the road", 1e3 * t->par->rim_radius, 1e3 * t->u[t->irim[POS][2]],
                     -1e3 * lowest);
  return FTCAS_OK;
}

int ftcas_tire_settle(ftcas_tire* t) {
  if (!t) return FTCAS_ERR_ARG;
  t->msg[0] = '\0';
  t->g_valid = 0;
  for (int i = 0; i < 3; ++i) {
    t->u[t->irim[ACC][i]] = 0.0;
    t->u[t->irim[ALPHA][i]] = 0.0;
  }
  int st = FTCAS_OK;
  if (isfinite(t->u[t->irim[POS][2]]) && (st = check_rim(t))) return st;
  double time;
  ftcas_get_state(t->s, &time, NULL, NULL, NULL, NULL, NULL);
  const int iz = t->irim[POS][2];
  const double r0 = t->par->unloaded_radius, z_target = t->u[iz];
  const double start = -FTCAS_TIRE_SETTLE_LIFT, stop = r0 - z_target;
  const double step = (stop - start) / FTCAS_TIRE_SETTLE_INCREMENTS;
  /* a static solve is of a standing tire: rim velocities zero while pressing, restored after */
  double vel[3], omega[3];
  for (int i = 0; i < 3; ++i) {
    vel[i] = t->u[t->irim[VEL][i]];
    omega[i] = t->u[t->irim[OMEGA][i]];
    t->u[t->irim[VEL][i]] = 0.0;
    t->u[t->irim[OMEGA][i]] = 0.0;
  }
  for (int i = 0; i <= FTCAS_TIRE_SETTLE_INCREMENTS && !st; ++i) {
    t->u[iz] = i == FTCAS_TIRE_SETTLE_INCREMENTS ? z_target : r0 - ((double)i * step + start);
    if ((st = ftcas_set_state(t->s, time, NULL, t->zeros, NULL, t->u))) {
      runtime_fail(t, st, "settle");
    } else if (i > 0 && (st = ftcas_static(t->s, FTCAS_TIRE_STATIC_ITER))) {
      tire_fail(t, st, "settle: no static equilibrium with the rim %.1f mm below the unloaded height "
                "(status %d): %s", 1e3 * (r0 - t->u[iz]), st, ftcas_message(t->s));
    } else if ((st = ftcas_update_modes(t->s, 0.0))) {
      runtime_fail(t, st, "settle: mode update");
    }
  }
  t->u[iz] = z_target;
  for (int i = 0; i < 3; ++i) {
    t->u[t->irim[VEL][i]] = vel[i];
    t->u[t->irim[OMEGA][i]] = omega[i];
  }
  if (st) return st;
  if ((st = ftcas_set_state(t->s, time, NULL, t->zeros, NULL, t->u))) return runtime_fail(t, st, "settle");
  if ((st = ftcas_initialize(t->s))) return runtime_fail(t, st, "settle: initialization");
  for (int i = 0; i < 3; ++i) {
    t->vel_prev[i] = t->u[t->irim[VEL][i]];
    t->omega_prev[i] = t->u[t->irim[OMEGA][i]];
  }
  return FTCAS_OK;
}

int ftcas_tire_step(ftcas_tire* t, double h) {
  if (!t) return FTCAS_ERR_ARG;
  t->msg[0] = '\0';
  t->g_valid = 0;
  if (!(h > 0.0) || !isfinite(h)) return tire_fail(t, FTCAS_ERR_ARG, "time step must be a positive number, got %g", h);
  for (int i = 0; i < 3; ++i) {
    t->u[t->irim[ACC][i]] = (t->u[t->irim[VEL][i]] - t->vel_prev[i]) / h;
    t->u[t->irim[ALPHA][i]] = (t->u[t->irim[OMEGA][i]] - t->omega_prev[i]) / h;
  }
  int st;
  if (isfinite(t->u[t->irim[POS][2]]) && (st = check_rim(t))) return st;
  if ((st = ftcas_step(t->s, h, t->u))) return runtime_fail(t, st, "step");
  for (int i = 0; i < 3; ++i) {
    t->vel_prev[i] = t->u[t->irim[VEL][i]];
    t->omega_prev[i] = t->u[t->irim[OMEGA][i]];
  }
  return FTCAS_OK;
}

/* the global outputs of the current state, all of them (all = 1) or the hub wrench's alone: a host that
 * reads only the wrench does not pay for the contact outputs of every tread block */
static int outputs(ftcas_tire* t, int all) {
  if (t->g_valid >= (all ? 2 : 1)) return FTCAS_OK;
  if (!all) ftcas_select_outputs(t->s, t->hub_only);
  int st = ftcas_outputs(t->s, NULL, t->g);
  if (!all) ftcas_select_outputs(t->s, NULL);
  if (st) return runtime_fail(t, st, "outputs");
  t->g_valid = all ? 2 : 1;
  return FTCAS_OK;
}

void ftcas_tire_hub_wrench(ftcas_tire* t, double force[3], double moment[3]) {
  int ok = t && outputs(t, 0) == FTCAS_OK;
  for (int k = 0; k < 3; ++k) {
    if (force) force[k] = ok ? t->g[t->ihub[k]] : NAN;
    if (moment) moment[k] = ok ? t->g[t->ihub[3 + k]] : NAN;
  }
}

int ftcas_tire_output(ftcas_tire* t, const char* name, double* value) {
  if (!t) return FTCAS_ERR_ARG;
  if (!name || !value) return tire_fail(t, FTCAS_ERR_ARG, "ftcas_tire_output: a NULL argument");
  int k = ftcas_output_index(name);
  if (k < 0) {
    *value = NAN;
    return tire_fail(t, FTCAS_ERR_ARG, "no global output named '%s'", name);
  }
  int st = outputs(t, 1);
  *value = st ? NAN : t->g[k];
  return st;
}

const char* ftcas_tire_message(ftcas_tire* t) { return t ? t->msg : "no tire (NULL)"; }

double ftcas_tire_time(ftcas_tire* t) {
  double time = NAN;
  if (t) ftcas_get_state(t->s, &time, NULL, NULL, NULL, NULL, NULL);
  return time;
}

ftcas_instance* ftcas_tire_instance(ftcas_tire* t) { return t ? t->s : NULL; }
