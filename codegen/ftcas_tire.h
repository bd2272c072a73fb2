/* ftcas tire: a small tire-level C API over the generic ftcas runtime (ftcas_runtime.h).
 *
 * One ftcas_tire is one running tire on a prescribed rim: the host sets the rim pose and
 * velocities for the end of the next step, steps, and reads the wrench of the tire on the rim.
 * Frames and units: SI (m, s, N, Pa, K, rad); global frame z up, the road at z = 0 (flat road);
 * the rim rotation rot[9] is row-major and maps rim coordinates to global ones (rim y = axle).
 * All memory is allocated in ftcas_tire_create; no heap use and no global state afterwards, so
 * several instances may run side by side (or in threads, one instance per thread).
 */
#ifndef FTCAS_TIRE_H
#define FTCAS_TIRE_H

#include "ftcas_runtime.h"

#ifdef __cplusplus
extern "C" {
#endif

/* constants of the embedded tire (generated: ftcas_tire_data.c) */
typedef struct {
  const char* name;
  double unloaded_radius;       /* m, outer radius of the unloaded tire */
  double rim_radius;            /* m */
  double inflation_pressure;    /* Pa, the property file's */
  int flat_road;                /* 1: the road is the plane z = 0 (enables the rim-below-road check) */
} ftcas_tire_params;
const ftcas_tire_params* ftcas_tire_model_params(void);

/* load increments of ftcas_tire_settle and the lift (m) above the road it starts from */
#define FTCAS_TIRE_SETTLE_INCREMENTS 8
#define FTCAS_TIRE_SETTLE_LIFT 0.005
#define FTCAS_TIRE_STATIC_ITER 60

typedef struct ftcas_tire ftcas_tire;

/* a tire standing unloaded at the origin (start values, rim_pos_z = unloaded radius, the file's
 * pressure); NULL on failure with the reason in err (may be NULL) */
ftcas_tire* ftcas_tire_create(char* err, int errlen);
void ftcas_tire_free(ftcas_tire* t);

/* operating conditions, taking effect at the end of the next step (or at ftcas_tire_settle) */
int ftcas_tire_set_operating(ftcas_tire* t, double pressure_pa, double friction_scale, double tread_temperature_k);
/* any further run-time input by name (see ftcas_model_info()->input_names), e.g. "tread_depth" (m),
 * "cold_inflation_pressure" (Pa), "ambient_temperature" (K), taking effect like the operating conditions;
 * FTCAS_ERR_ARG for an unknown name, FTCAS_ERR_INPUT for a value that is not finite */
int ftcas_tire_set_input(ftcas_tire* t, const char* name, double value);
/* the rim at the end of the next step: position of its centre, rotation (row-major, rim -> global),
 * velocity and angular velocity (global frame). Accelerations are finite differences of these
 * velocities against the previous ones, formed in ftcas_tire_step. */
int ftcas_tire_set_rim(ftcas_tire* t, const double pos[3], const double rot[9], const double vel[3],
                       const double omega[3]);
/* static equilibrium at the rim pose set last (a test rig's press): the standing rim (velocities
 * zero) is lowered in FTCAS_TIRE_SETTLE_INCREMENTS steps from FTCAS_TIRE_SETTLE_LIFT above the
 * unloaded height to its pose, each a static solve followed by a mode update; then the rim
 * velocities set last are restored (the tire is released at that speed) and consistent
 * accelerations are computed (initialize). Rim accelerations are zero at the release. */
int ftcas_tire_settle(ftcas_tire* t);
/* advance t -> t + h with the rim state and operating conditions set before. On a flat road a rim
 * whose flange (rim_radius about the axle) reaches below z = 0 is an impossible state:
 * FTCAS_ERR_INPUT (ftcas_tire_settle checks the same) */
int ftcas_tire_step(ftcas_tire* t, double h);
/* force and moment of the tire on the rim, at the rim centre, global frame (NaN if unavailable); only the
 * elements that feed them are evaluated (once per step however often it is called) */
void ftcas_tire_hub_wrench(ftcas_tire* t, double force[3], double moment[3]);
/* any global output by name (see ftcas_model_info()->output_names); the first call after a step evaluates
 * them all */
int ftcas_tire_output(ftcas_tire* t, const char* name, double* value);
/* text of the last error, "" if none */
const char* ftcas_tire_message(ftcas_tire* t);
double ftcas_tire_time(ftcas_tire* t);
/* the underlying runtime instance (full state access, statistics) */
ftcas_instance* ftcas_tire_instance(ftcas_tire* t);

#ifdef __cplusplus
}
#endif
#endif
