"""Export a tire as a self-contained C project: generated kernels and model data, the runtime,
the tire-level API (``codegen/ftcas_tire.[ch]``), a Makefile, a CMakeLists.txt, an example host.

The project needs only a C99 compiler and libm: no Python, no CasADi.
"""
from __future__ import annotations

from pathlib import Path

from ftcas.codegen import source

TIRE_SOURCES = ("ftcas_tire.c", "ftcas_tire.h")
LIB_C = ("ftcas_kernels.c", "ftcas_step.c", "ftcas_lu.c", "ftcas_model_data.c", "ftcas_tire_data.c", "ftcas_tire.c")

EXAMPLE_C = r'''/* example host of the ftcas tire library: settle a tire at a rim height, roll it at constant
 * speed on the road, print the hub wrench per step.
 *
 *   ./example HEIGHT SPEED STEPS H [INSTANCES=2] [HEIGHT_B]
 *
 * stdout: one line per step "t fx fy fz mx my mz" (instance A, %.17g). A second instance B runs
 * the same case interleaved with A, step by step, and must give bit-identical results (exit 3 if
 * not); with HEIGHT_B it runs at that height instead and prints its lines prefixed "B ".
 * stderr: microseconds per step and, when linked with a malloc counter, the allocations counted
 * between the first and the last step. Exit 1 with the library's message on any error.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ftcas_tire.h"

/* an optional allocation counter a test may link in (see the README) */
extern long ftcas_alloc_count __attribute__((weak));

typedef struct {
  ftcas_tire* tire;
  double height, omega;
} runner;

static int fail(const char* what, ftcas_tire* t) {
  fprintf(stderr, "example: %s: %s\n", what, ftcas_tire_message(t));
  return 1;
}

/* the rim at time tk: moving along +x at speed, spinning about its axle (y) */
static int set_rim(runner* r, double tk, double speed) {
  const double angle = r->omega * tk;
  const double c = cos(angle), s = sin(angle);
  const double pos[3] = {speed * tk, 0.0, r->height};
  const double rot[9] = {c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c};
  const double vel[3] = {speed, 0.0, 0.0};
  const double omega[3] = {0.0, r->omega, 0.0};
  return ftcas_tire_set_rim(r->tire, pos, rot, vel, omega);
}

static int start(runner* r, double height, double speed) {
  char err[256];
  const ftcas_tire_params* p = ftcas_tire_model_params();
  r->tire = ftcas_tire_create(err, sizeof err);
  if (!r->tire) {
    fprintf(stderr, "example: cannot create a tire: %s\n", err);
    return 1;
  }
  r->height = height;
  r->omega = speed / (p->unloaded_radius - (p->unloaded_radius - height) / 3.0);
  if (set_rim(r, 0.0, speed)) return fail("rim", r->tire);
  if (ftcas_tire_settle(r->tire)) return fail("settle", r->tire);
  return 0;
}

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char** argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: %s HEIGHT SPEED STEPS H [INSTANCES=2] [HEIGHT_B]\n", argv[0]);
    return 2;
  }
  const double height = atof(argv[1]), speed = atof(argv[2]), h = atof(argv[4]);
  const int steps = atoi(argv[3]);
  const int ninst = argc > 5 ? atoi(argv[5]) : 2;
  const int b_own = argc > 6;
  const double height_b = b_own ? atof(argv[6]) : height;
  if (steps < 1 || !(h > 0) || ninst < 1 || ninst > 2) {
    fprintf(stderr, "example: need STEPS >= 1, H > 0, INSTANCES 1 or 2\n");
    return 2;
  }
  runner a = {0}, b = {0};
  int rc = start(&a, height, speed);
  if (!rc && ninst == 2) rc = start(&b, height_b, speed);
  if (rc) goto done;
  printf("# t fx fy fz mx my mz (N, Nm; tire on rim, global frame)\n");
  fflush(stdout);
  long allocs_first = 0;
  double t_first = 0.0, wall = 0.0;
  for (int k = 1; k <= steps; ++k) {
    const double tk = k * h;
    double fa[3], ma[3], fb[3], mb[3];
    double t0 = now();
    if (set_rim(&a, tk, speed) || ftcas_tire_step(a.tire, h)) { rc = fail("A step", a.tire); goto done; }
    ftcas_tire_hub_wrench(a.tire, fa, ma);
    wall += now() - t0;
    if (ninst == 2) {
      if (set_rim(&b, tk, speed) || ftcas_tire_step(b.tire, h)) { rc = fail("B step", b.tire); goto done; }
      ftcas_tire_hub_wrench(b.tire, fb, mb);
    }
    printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", ftcas_tire_time(a.tire), fa[0], fa[1], fa[2], ma[0], ma[1],
           ma[2]);
    if (ninst == 2 && b_own)
      printf("B %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", ftcas_tire_time(b.tire), fb[0], fb[1], fb[2], mb[0],
             mb[1], mb[2]);
    if (ninst == 2 && !b_own && (memcmp(fa, fb, sizeof fa) || memcmp(ma, mb, sizeof ma))) {
      fprintf(stderr, "example: instances A and B differ at step %d\n", k);
      rc = 3;
      goto done;
    }
    if (k == 1) {
      allocs_first = &ftcas_alloc_count ? ftcas_alloc_count : 0;
      t_first = wall;
    }
  }
  if (&ftcas_alloc_count)
    fprintf(stderr, "allocations between the first and the last step: %ld\n", ftcas_alloc_count - allocs_first);
  fprintf(stderr, "microseconds per step: %.1f (instance A, %d steps%s)\n",
          1e6 * (steps > 1 ? (wall - t_first) / (steps - 1) : wall), steps, steps > 1 ? " after the first" : "");
done:
  ftcas_tire_free(a.tire);
  ftcas_tire_free(b.tire);
  return rc;
}
'''

MAKEFILE = """\
# ftcas tire library ({name}): make [CFLAGS=...]  ->  libftcas_tire.a, libftcas_tire.so, example
ifeq ($(origin CC),default)
CC = gcc
endif
# -fno-semantic-interposition: calls between the library's own functions bind locally and inline (the
# generated kernels' small helpers), some 7 % of a step; drop it for a compiler that lacks it. -O3 and
# -fno-math-errno keep IEEE arithmetic (the same results as -O2), some 3-5 % faster
CFLAGS ?= -O3 -fno-math-errno -fno-semantic-interposition
ALL_CFLAGS = $(CFLAGS) -std=c99 -fPIC
LDLIBS = -lm
SRCS = {srcs}
OBJS = $(SRCS:.c=.o)

all: libftcas_tire.a libftcas_tire.so example

%.o: %.c *.h
\t$(CC) $(ALL_CFLAGS) -c $< -o $@

libftcas_tire.a: $(OBJS)
\t$(AR) rcs $@ $(OBJS)

libftcas_tire.so: $(OBJS)
\t$(CC) $(ALL_CFLAGS) -shared -o $@ $(OBJS) $(LDFLAGS) $(LDLIBS)

example: example.o libftcas_tire.a
\t$(CC) $(ALL_CFLAGS) -o $@ example.o libftcas_tire.a $(LDFLAGS) $(LDLIBS)

clean:
\trm -f *.o libftcas_tire.a libftcas_tire.so example

.PHONY: all clean
"""

CMAKE = """\
cmake_minimum_required(VERSION 3.10)
project(ftcas_tire C)
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_C_FLAGS_RELEASE "-O3")
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  # calls between the library's own functions bind locally and inline (the kernels' small helpers); sqrt
  # inline (the step tests for NaN itself)
  set(CMAKE_C_FLAGS_RELEASE "${{CMAKE_C_FLAGS_RELEASE}} -fno-math-errno -fno-semantic-interposition")
endif()
set(FTCAS_SOURCES {srcs})
add_library(ftcas_tire_objects OBJECT ${{FTCAS_SOURCES}})
set_target_properties(ftcas_tire_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(ftcas_tire_static STATIC $<TARGET_OBJECTS:ftcas_tire_objects>)
add_library(ftcas_tire_shared SHARED $<TARGET_OBJECTS:ftcas_tire_objects>)
set_target_properties(ftcas_tire_static ftcas_tire_shared PROPERTIES OUTPUT_NAME ftcas_tire)
target_link_libraries(ftcas_tire_static m)
target_link_libraries(ftcas_tire_shared m)
add_executable(example example.c)
target_link_libraries(example ftcas_tire_static m)
"""

README = """\
ftcas tire library: {name}
{underline}
Generated by ftcas from {source} ({segments} belt segments, {shapes} shape functions,
{blocks} tread blocks per segment, {strips} strips; road: {road}). Unknowns: {nx}, inputs: {nu},
global outputs: {ngout}. Needs only a C99 compiler and libm.

Build:  make            (libftcas_tire.a, libftcas_tire.so, example; CFLAGS=... to change -O3 -fno-math-errno -fno-semantic-interposition)
   or:  cmake -S . -B build && cmake --build build
Run:    ./example HEIGHT SPEED STEPS H   e.g. ./example {height:.4f} 10 100 2e-4
        (rim HEIGHT m above the road, rolling at SPEED m/s; prints "t fx fy fz mx my mz" per step)

API (ftcas_tire.h; the generic runtime is ftcas_runtime.h, the model data ftcas_model_data.h):
  ftcas_tire* ftcas_tire_create(char* err, int errlen)   tire standing unloaded at the origin
  void ftcas_tire_free(ftcas_tire*)
  int  ftcas_tire_set_operating(t, pressure_pa, friction_scale, tread_temperature_k)
  int  ftcas_tire_set_input(t, name, value)   any other run-time input: {inputs}
  int  ftcas_tire_set_rim(t, pos[3], rot[9], vel[3], omega[3])   rim state at the end of the next step
  int  ftcas_tire_settle(t)       static equilibrium at the rim pose set last (standing, lowered in 8
                                  increments), then released at the rim velocities set last
  int  ftcas_tire_step(t, h)      advance t -> t + h
  void ftcas_tire_hub_wrench(t, force[3], moment[3])   evaluates only the elements that feed it
  int  ftcas_tire_output(t, name, &value)    any global output (evaluates them all): {outputs}
  const char* ftcas_tire_message(t)   double ftcas_tire_time(t)
  ftcas_set_newton_tolerance(ftcas_tire_instance(t), tol, rtol)   the step's Newton tolerance (in each
                                  unknown's nominal; built in: {tol:g}): settle tight, then step looser,
                                  e.g. 1e-6 (ftcas's README: what it costs and moves)
Only ftcas_tire_create allocates; there is no global state: instances are independent.

Frames and units: SI (m, s, N, Nm, Pa, K, rad). Global frame: z up, flat road at z = 0.
The rim: pos = centre (global), rot = row-major rotation rim -> global (rim y axis = axle), vel and
omega in the global frame. Rim accelerations are the finite differences (v_new - v_old) / h of the
velocities of consecutive steps. hub force / moment: of the tire on the rim, at the rim centre,
global frame. Unloaded radius {r0:.6f} m, rim radius {rim:.6f} m, inflation pressure {p:.0f} Pa.

Soft soil (--road soil:NAME): the ground remembers (ruts). After every step the touching tread
blocks write their largest sinkage into a grid of cells and blocks off the ground take the rut
under them; ftcas_soil_grid(ftcas_tire_instance(t), &nx, &ny, &x0, &y0, &dx, &dy) gives the grid
(z_max in m, cell (i, j) at [i * ny + j], centred at x0 + i dx, y0 + j dy), ftcas_soil_reset sets it
(NULL: virgin soil), e.g. to hand one tire's ruts to another (ftcas_runtime.h).

Status codes: 0 ok, 1 FTCAS_ERR_INPUT (NaN or infinite input), 2 FTCAS_ERR_NEWTON (no
convergence, even after step halving), 3 FTCAS_ERR_SINGULAR (singular Jacobian), 4 FTCAS_ERR_KERNEL
(a kernel failed or gave non-finite values), 5 FTCAS_ERR_ARG (bad argument, h <= 0), 6
FTCAS_ERR_MEMORY (only at creation). On an error ftcas_tire_message says what failed. On the
flat road, a rim whose flange reaches below z = 0 is rejected by step and settle (FTCAS_ERR_INPUT).

Allocation counter: the example reads an optional `long ftcas_alloc_count` (weak symbol); link it
with a file defining it and __wrap_malloc/__wrap_calloc/__wrap_realloc plus
-Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc to count allocations during the steps.
"""


def tire_data_source(tire, flat_road: bool = True) -> str:
    p = tire.params
    return ("/* generated by ftcas: constants of the embedded tire */\n#include \"ftcas_tire.h\"\n\n"
            "static const ftcas_tire_params params = {\"%s\", %r, %r, %r, %d};\n\n"
            "const ftcas_tire_params* ftcas_tire_model_params(void) { return &params; }\n"
            % (tire.name, float(tire.unloaded_radius), float(p.rim_radius), float(p.inflation_pressure), int(flat_road)))


def project_sources(tire, road_spec: str = "flat") -> dict[str, str]:
    """File name -> text of the whole C project of ``tire`` (its flat model, road included)."""
    from ftcas.generators.c_model_data import standalone_sources
    flat = tire.flat
    files = dict(standalone_sources(flat))
    for name in TIRE_SOURCES:
        files[name] = source(name).read_text()
    files["ftcas_tire_data.c"] = tire_data_source(tire, flat_road=road_spec.strip().lower() == "flat")
    files["example.c"] = EXAMPLE_C
    files["Makefile"] = MAKEFILE.format(name=tire.name, srcs=" ".join(LIB_C))
    files["CMakeLists.txt"] = CMAKE.format(srcs=" ".join(LIB_C))
    v = tire.params.values
    title = f"ftcas tire library: {tire.name}"
    files["README.txt"] = README.format(
        name=tire.name, underline="=" * len(title), source=tire.source, segments=tire.params.segments,
        shapes=tire.params.shapes, blocks=v.get("blocks_per_segment", "-"), strips=v.get("tread_strips", "-"),
        road=road_spec, nx=flat.nx, nu=flat.nu, ngout=len(flat.global_output_names),
        outputs=", ".join(flat.global_output_names),
        inputs=", ".join(n for n in flat.input_names if not n.startswith("rim_")), height=tire.unloaded_radius - 0.02,
        r0=tire.unloaded_radius, rim=tire.params.rim_radius, p=tire.params.inflation_pressure, tol=flat.newton.tol)
    return files


def export_clib(tire, directory: str | Path, road_spec: str = "flat") -> list[Path]:
    """Write the C project of ``tire`` into ``directory`` (created if needed); returns the files."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in project_sources(tire, road_spec).items():
        path = directory / name
        path.write_text(text)
        written.append(path)
    return written


__all__ = ["export_clib", "project_sources", "tire_data_source", "EXAMPLE_C"]
