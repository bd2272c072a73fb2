"""The exported C library (``ftcas export clib``): bit-identical to the Python path, independent
instances, clean errors, sanitizer-clean, no allocation while stepping."""
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ftcas.cli.main import main as ftcas_main

ROOT = Path(__file__).resolve().parents[1]
TIR = ROOT / "models" / "passenger_205_55R16.tir"
NUMERICS = dict(segments=60, shapes=3, blocks=24, strips=8)
HEIGHT, SPEED, STEPS, H = 0.296, 10.0, 12, 2e-4
HUB = ("hub_force_x", "hub_force_y", "hub_force_z", "hub_moment_x", "hub_moment_y", "hub_moment_z")
SANITIZE = "-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                                reason="needs gcc and make")

COUNTING_MALLOC = r'''
#include <stddef.h>
#include <stdio.h>
long ftcas_alloc_count = 0;
static long total = 0;
void* __real_malloc(size_t n);
void* __real_calloc(size_t n, size_t m);
void* __real_realloc(void* p, size_t n);
void* __wrap_malloc(size_t n) { ++ftcas_alloc_count; ++total; return __real_malloc(n); }
void* __wrap_calloc(size_t n, size_t m) { ++ftcas_alloc_count; ++total; return __real_calloc(n, m); }
void* __wrap_realloc(void* p, size_t n) { ++ftcas_alloc_count; ++total; return __real_realloc(p, n); }
__attribute__((destructor)) static void report(void) { fprintf(stderr, "total allocations: %ld\n", total); }
'''

ERRORS_C = r'''
#include <math.h>
#include <stdio.h>
#include "ftcas_tire.h"
static const double rot[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero3[3] = {0, 0, 0};
int main(void) {
  char err[256];
  ftcas_tire* t = ftcas_tire_create(err, sizeof err);
  if (!t) { printf("create %s\n", err); return 9; }
  double pos[3] = {0, 0, NAN};
  int st = ftcas_tire_set_rim(t, pos, rot, zero3, zero3);
  printf("nan_set_rim %d %s\n", st, ftcas_tire_message(t));
  st = ftcas_tire_step(t, 1e-4);
  printf("nan_step %d %s\n", st, ftcas_tire_message(t));
  double vel[3] = {INFINITY, 0, 0}; pos[2] = 0.3;
  st = ftcas_tire_set_rim(t, pos, rot, vel, zero3);
  printf("inf_set_rim %d %s\n", st, ftcas_tire_message(t));
  st = ftcas_tire_settle(t);
  printf("inf_settle %d %s\n", st, ftcas_tire_message(t));
  ftcas_tire_free(t);
  t = ftcas_tire_create(err, sizeof err);
  pos[2] = -0.5;                                    /* the rim 0.5 m below the road */
  st = ftcas_tire_set_rim(t, pos, rot, zero3, zero3);
  printf("deep_set_rim %d\n", st);
  st = ftcas_tire_settle(t);
  printf("deep_settle %d %s\n", st, ftcas_tire_message(t));
  ftcas_tire_free(t);
  t = ftcas_tire_create(err, sizeof err);           /* the same, stepping instead of settling */
  ftcas_tire_set_rim(t, pos, rot, zero3, zero3);
  st = ftcas_tire_step(t, 1e-4);
  printf("deep_step %d %s\n", st, ftcas_tire_message(t));
  double v;
  st = ftcas_tire_output(t, "no_such_output", &v);
  printf("bad_output %d %s\n", st, ftcas_tire_message(t));
  st = ftcas_tire_set_input(t, "no_such_input", 1.0);
  printf("bad_input %d %s\n", st, ftcas_tire_message(t));
  st = ftcas_tire_set_input(t, "tread_depth", NAN);
  printf("nan_input %d %s\n", st, ftcas_tire_message(t));
  st = ftcas_tire_set_input(t, "tread_depth", 0.004);
  printf("good_input %d\n", st);
  ftcas_tire_free(t);
  return 0;
}
'''


def _make(directory: Path, *targets: str, cflags: str = "-O1", ldflags: str = "") -> None:
    run = subprocess.run(["make", "-j8", "-s", f"CFLAGS={cflags}", f"LDFLAGS={ldflags}", *targets], cwd=directory,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]


@pytest.fixture(scope="session")
def project(tmp_path_factory):
    """The exported project, built at -O1 (library, example, error host, counted example)."""
    out = tmp_path_factory.mktemp("clib") / "tire"
    args = ["export", "clib", str(TIR), "-o", str(out)]
    for key, value in NUMERICS.items():
        args += [f"--{key}", str(value)]
    assert ftcas_main(args) == 0
    (out / "errors.c").write_text(ERRORS_C)
    (out / "counting_malloc.c").write_text(COUNTING_MALLOC)
    _make(out, "all")
    subprocess.run(["gcc", "-O1", "-std=c99", "-o", "errors", "errors.c", "libftcas_tire.a", "-lm"], cwd=out,
                   check=True, timeout=120)
    subprocess.run(["gcc", "-O1", "-std=c99", "-o", "example_counted", "example.o", "counting_malloc.c",
                    "libftcas_tire.a", "-Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc", "-lm"],
                   cwd=out, check=True, timeout=120)
    return out


@pytest.fixture(scope="session")
def sanitized(project, tmp_path_factory):
    out = tmp_path_factory.mktemp("clib_asan") / "tire"
    shutil.copytree(project, out, ignore=shutil.ignore_patterns("*.o", "*.a", "*.so", "example", "example_counted", "errors"))
    _make(out, "example", cflags=f"-O1 -g {SANITIZE}", ldflags="-fsanitize=address,undefined")
    subprocess.run(["gcc", "-O1", "-g", "-std=c99", *SANITIZE.split(), "-o", "errors", "errors.c",
                    "libftcas_tire.a", "-lm"], cwd=out, check=True, timeout=120)
    return out


def _run(exe: Path, *args, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, timeout=120,
                          env={**os.environ, **(env or {})})


def _rows(stdout: str, prefix: str = "") -> np.ndarray:
    rows = []
    for line in stdout.splitlines():
        if line.startswith("#"):
            continue
        if prefix:
            if not line.startswith(prefix):
                continue
            line = line[len(prefix):]
        elif line[0].isalpha():
            continue
        rows.append([float(v) for v in line.split()])
    return np.array(rows)


def python_path(height: float, speed: float, steps: int, h: float) -> np.ndarray:
    """The example's run through the Python runtime, with the same inputs computed the same way."""
    from ftcas.tire.model import Tire
    tire = Tire.from_file(TIR, **NUMERICS)
    f = tire.flat
    col = {name: i for i, name in enumerate(f.input_names)}
    r0 = tire.unloaded_radius
    omega = speed / (r0 - (r0 - height) / 3.0)

    def rim(u, tk, vel_prev, omega_prev):
        angle = omega * tk
        c, s = math.cos(angle), math.sin(angle)
        values = {"rim_pos_x": speed * tk, "rim_pos_y": 0.0, "rim_pos_z": height,
                  "rim_vel_x": speed, "rim_vel_y": 0.0, "rim_vel_z": 0.0,
                  "rim_omega_x": 0.0, "rim_omega_y": omega, "rim_omega_z": 0.0}
        for name, v in zip(("11", "12", "13", "21", "22", "23", "31", "32", "33"), (c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)):
            values["rim_rot_" + name] = v
        for k, a in enumerate("xyz"):     # finite differences, as ftcas_tire_step forms them
            values[f"rim_acc_{a}"] = (values[f"rim_vel_{a}"] - vel_prev[k]) / h if vel_prev is not None else 0.0
            values[f"rim_alpha_{a}"] = (values[f"rim_omega_{a}"] - omega_prev[k]) / h if omega_prev is not None else 0.0
        for name, v in values.items():
            u[col[name]] = v
        return [values[f"rim_vel_{a}"] for a in "xyz"], [values[f"rim_omega_{a}"] for a in "xyz"]

    inst = tire.compiled.instance()
    u = tire.inputs()                      # standing unloaded at the origin, as ftcas_tire_create
    inst.reset(u=u)
    vel, om = rim(u, 0.0, None, None)
    # ftcas_tire_settle: lowered from 5 mm above the unloaded height in 8 increments
    start, stop = -0.005, r0 - height
    step = (stop - start) / 8
    standing = u.copy()                    # pressed standing: rim velocities zero
    for name in ("rim_vel_x", "rim_vel_y", "rim_vel_z", "rim_omega_x", "rim_omega_y", "rim_omega_z"):
        standing[col[name]] = 0.0
    for i in range(9):
        standing[col["rim_pos_z"]] = height if i == 8 else r0 - (float(i) * step + start)
        inst.reset(t=inst.time, x=inst.x, modes=inst.modes, u=standing)
        if i > 0:
            inst.static_equilibrium(max_iter=60)
        inst.update_modes()
    inst.reset(t=inst.time, x=inst.x, modes=inst.modes, u=u)     # released at the rolling speed
    inst.initialize()
    rows = []
    for k in range(1, steps + 1):
        vel, om = rim(u, k * h, vel, om)
        rows.append(u.copy())
    res = inst.simulate(steps, h, u=np.array(rows), record_x=False, record_outputs="global")
    return np.column_stack([res.t] + [res.output(name) for name in HUB])


def test_example_bit_identical_to_python(project):
    run = _run(project / "example", repr(HEIGHT), repr(SPEED), STEPS, repr(H))
    assert run.returncode == 0, run.stderr
    c = _rows(run.stdout)
    assert c.shape == (STEPS, 7)
    py = python_path(HEIGHT, SPEED, STEPS, H)
    assert np.array_equal(c[:, 1:], py[:, 1:]), np.abs(c[:, 1:] - py[:, 1:]).max(axis=0)
    np.testing.assert_allclose(c[:, 0], py[:, 0], rtol=0, atol=1e-15)
    assert 3000 < c[-1, 3] < 10000          # the tire carries the rim: hub_force_z up, kN range


def test_instances_are_independent(project):
    exe = project / "example"
    both = _run(exe, HEIGHT, SPEED, 6, H, 2, 0.300)
    assert both.returncode == 0, both.stderr
    alone_a = _run(exe, HEIGHT, SPEED, 6, H, 1)
    alone_b = _run(exe, 0.300, SPEED, 6, H, 1)
    assert alone_a.returncode == 0 and alone_b.returncode == 0
    a, b = _rows(both.stdout), _rows(both.stdout, "B ")
    assert a.shape == b.shape == (6, 7)
    assert np.array_equal(a, _rows(alone_a.stdout)) and np.array_equal(b, _rows(alone_b.stdout))
    assert not np.array_equal(a, b)
    same = _run(exe, HEIGHT, SPEED, 6, H)         # B repeats A, compared bit by bit inside the example
    assert same.returncode == 0, same.stderr


def _statuses(stdout: str) -> dict:
    out = {}
    for line in stdout.splitlines():
        key, status, *msg = line.split(" ", 2)
        out[key] = (int(status), msg[0] if msg else "")
    return out


def test_errors_are_statuses_not_crashes(project):
    run = _run(project / "errors")
    assert run.returncode == 0, run.stdout + run.stderr
    s = _statuses(run.stdout)
    assert s["nan_set_rim"][0] == 1 and "rim_pos_z" in s["nan_set_rim"][1]
    assert s["nan_step"][0] == 1 and "rim_pos_z" in s["nan_step"][1]      # FTCAS_ERR_INPUT
    assert s["inf_set_rim"][0] == 1 and "rim_vel_x" in s["inf_set_rim"][1]
    assert s["inf_settle"][0] == 1 and s["inf_settle"][1]
    assert s["deep_set_rim"][0] == 0
    for key in ("deep_settle", "deep_step"):      # on the flat road: the rim inside the road, FTCAS_ERR_INPUT
        assert s[key][0] == 1 and "below the road" in s[key][1], (key, s[key])
    assert s["bad_output"][0] == 5 and "no_such_output" in s["bad_output"][1]
    assert s["bad_input"][0] == 5 and "no_such_input" in s["bad_input"][1]      # FTCAS_ERR_ARG
    assert s["nan_input"][0] == 1 and "tread_depth" in s["nan_input"][1]        # FTCAS_ERR_INPUT
    assert s["good_input"][0] == 0


def test_sanitizers_clean(sanitized):
    env = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1", "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1"}
    run = _run(sanitized / "example", HEIGHT, SPEED, 3, H, env=env)
    assert run.returncode == 0, run.stderr
    assert "runtime error" not in run.stderr and "Sanitizer" not in run.stderr
    assert _rows(run.stdout).shape == (3, 7)
    errors = _run(sanitized / "errors", env=env)
    assert errors.returncode == 0, errors.stderr
    assert "runtime error" not in errors.stderr and "Sanitizer" not in errors.stderr


def test_no_allocation_while_stepping(project):
    run = _run(project / "example_counted", HEIGHT, SPEED, 8, H)
    assert run.returncode == 0, run.stderr
    assert "allocations between the first and the last step: 0\n" in run.stderr, run.stderr
    total = int(run.stderr.split("total allocations:")[1].split()[0])
    assert total > 10                        # the counter sees the instances' allocations


def test_project_files_and_cli_errors(project, tmp_path):
    for name in ("Makefile", "CMakeLists.txt", "README.txt", "example.c", "ftcas_tire.h", "ftcas_tire.c",
                 "ftcas_model_data.c", "ftcas_kernels.c", "libftcas_tire.a", "libftcas_tire.so"):
        assert (project / name).is_file(), name
    assert "Status codes" in (project / "README.txt").read_text()
    assert ftcas_main(["export", "clib", str(tmp_path / "none.tir"), "-o", str(tmp_path / "x")]) == 2
    assert ftcas_main(["export", "clib", str(TIR), "-o", str(tmp_path / "x"), "--road", "nonsense"]) == 2
    assert ftcas_main(["export", "clib", str(TIR), "-o", str(tmp_path / "x"), "--newton-tol", "-1"]) == 2
