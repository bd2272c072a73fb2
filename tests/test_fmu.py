"""Co-simulation FMU export (FMI 2.0 and 3.0) driven by fmpy: validation, a standing loaded tire against
the Python rig, a short rolling run, and a NaN input that must fail cleanly."""
import json
import subprocess
import sys
import zipfile

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
import fmpy.validation  # noqa: E402

from ftcas.generators.fmu import export_fmu  # noqa: E402
from ftcas.rigs.loading import press  # noqa: E402
from ftcas.tire.model import Tire  # noqa: E402

from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "models" / "passenger_205_55R16.tir"
NUMERICS = dict(segments=60, shapes=3, blocks=24, strips=8)
DEFLECTION = 0.012
VERSIONS = (2, 3)


@pytest.fixture(scope="module")
def tire():
    return Tire.from_file(MODEL, **NUMERICS)


@pytest.fixture(scope="module")
def fmus(tire, tmp_path_factory):
    out = tmp_path_factory.mktemp("fmu")
    return {v: export_fmu(tire, out / f"tire{v}.fmu", fmi_version=v) for v in VERSIONS}


@pytest.fixture(scope="module")
def standing_reference(tire):
    """Python path: static force at the deflection, then 0.05 s of the same dynamic run the FMU does."""
    i = tire.flat.global_output_names.index("hub_force_z")
    inst = press(tire, DEFLECTION)
    static = float(inst.outputs()[1][i])
    inst.initialize()
    res = inst.simulate(250, 2e-4, record_x=False, record_outputs="global")
    return static, res.g[24::25, i]


@pytest.mark.parametrize("version", VERSIONS)
def test_fmu_validates_and_has_its_parts(fmus, version):
    path = fmus[version]
    assert fmpy.validation.validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path))
    assert md.fmiVersion == ("2.0" if version == 2 else "3.0")
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    names = {v.name: v for v in md.modelVariables}
    for n in ("rim_pos_z", "rim_rot_11", "rim_vel_x", "rim_omega_y", "inflation_pressure", "road_friction_scale",
              "tread_temperature", "cold_inflation_pressure", "cold_temperature", "air_temperature", "tread_depth"):
        assert names[n].causality == "input"
    for n in ("force_x", "force_y", "force_z", "moment_x", "moment_y", "moment_z", "contact_force_z", "contact_blocks"):
        assert names[n].causality == "output"
    assert float(names["internal_step"].start) == 2e-4
    assert names["settle_at_start"].causality == "parameter"
    assert names["road"].causality == "parameter"
    assert names["newton_tolerance"].causality == "parameter" and float(names["newton_tolerance"].start) == 1e-10
    platform = "linux64" if version == 2 else "x86_64-linux"
    files = zipfile.ZipFile(path).namelist()
    assert f"binaries/{platform}/{md.coSimulation.modelIdentifier}.so" in files
    assert {"sources/ftcas_kernels.c", "sources/ftcas_step.c", f"sources/fmi{version}_cs.c"} <= set(files)


@pytest.mark.parametrize("version", VERSIONS)
def test_standing_loaded_tire_matches_python(tire, fmus, standing_reference, version):
    static, dynamic = standing_reference
    res = fmpy.simulate_fmu(str(fmus[version]), start_values={"rim_pos_z": tire.unloaded_radius - DEFLECTION},
                            stop_time=0.05, output_interval=0.005, output=["force_z", "contact_blocks"])
    fz = res["force_z"]
    assert abs(fz[0] - static) <= 0.01 * static          # settled at the start pose: the press result
    assert np.all(fz > 0) and np.all(res["contact_blocks"] > 0)
    # the run after settling is the Python one, step by step (same C, same inputs, same substeps)
    np.testing.assert_allclose(fz[1:], dynamic, rtol=1e-9)
    # the model relaxes a little after the quasi-static loading path (tread tips): stays near static
    assert abs(np.mean(fz) - static) <= 0.03 * static


def _rolling_input(tire, speed=5.0, duration=0.1, ramp=0.03):
    rolling_radius = tire.unloaded_radius - DEFLECTION / 3
    t = np.linspace(0.0, duration, 101)
    s = np.clip(t / ramp, 0, 1)
    shape = s * s * (3 - 2 * s)
    travel = np.where(t < ramp, ramp * (s ** 3 - 0.5 * s ** 4), 0.5 * ramp + (t - ramp))    # integral of shape
    phi = speed * travel / rolling_radius
    cols = ("rim_pos_x", "rim_vel_x", "rim_omega_y", "rim_rot_11", "rim_rot_13", "rim_rot_31", "rim_rot_33")
    sig = np.zeros(len(t), dtype=[("time", float)] + [(c, float) for c in cols])
    sig["time"] = t
    sig["rim_pos_x"] = speed * travel
    sig["rim_vel_x"] = speed * shape
    sig["rim_omega_y"] = speed * shape / rolling_radius
    sig["rim_rot_11"], sig["rim_rot_13"] = np.cos(phi), np.sin(phi)
    sig["rim_rot_31"], sig["rim_rot_33"] = -np.sin(phi), np.cos(phi)
    return sig


@pytest.mark.parametrize("version", VERSIONS)
def test_newton_tolerance_parameter(tire, fmus, version):
    """Settled with the tolerance built in, stepping at 1e-6 lands on the same standing load; a tolerance
    out of (0, 1) is an error status at initialization, never a crash."""
    start = {"rim_pos_z": tire.unloaded_radius - DEFLECTION}
    loose = fmpy.simulate_fmu(str(fmus[version]), start_values={**start, "newton_tolerance": 1e-6}, stop_time=0.02,
                              output_interval=0.005, output=["force_z"])
    tight = fmpy.simulate_fmu(str(fmus[version]), start_values=start, stop_time=0.02, output_interval=0.005,
                              output=["force_z"])
    assert loose["force_z"][-1] == pytest.approx(tight["force_z"][-1], rel=1e-6)
    messages = []
    with pytest.raises(Exception, match="status 3"):
        fmpy.simulate_fmu(str(fmus[version]), start_values={**start, "newton_tolerance": 2.0}, stop_time=0.01,
                          output_interval=0.005, validate=False, logger=lambda *a: messages.append(str(a[-1])))
    assert any("newton_tolerance must lie in (0, 1), got 2" in m for m in messages), messages


@pytest.mark.parametrize("version", VERSIONS)
def test_rolling_run_keeps_load(tire, fmus, version):
    sig = _rolling_input(tire)
    res = fmpy.simulate_fmu(str(fmus[version]), start_values={"rim_pos_z": tire.unloaded_radius - DEFLECTION},
                            stop_time=0.1, output_interval=0.005, input=sig,
                            output=["force_x", "force_z", "moment_y", "contact_blocks"])
    assert res["time"][-1] == pytest.approx(0.1)
    assert np.all(np.isfinite(res["force_x"])) and np.all(res["force_z"] > 0)
    assert np.all(res["contact_blocks"] > 0)


NAN_SCRIPT = r"""
import json, sys
import numpy as np
import fmpy
path, how = sys.argv[1], sys.argv[2]
messages = []
def logger(*args):
    messages.append(args[-1].decode() if isinstance(args[-1], bytes) else str(args[-1]))
kw = dict(stop_time=0.01, output_interval=0.005, logger=logger, validate=False)
if how == "start":
    kw["start_values"] = {"rim_pos_z": float("nan")}
else:
    sig = np.zeros(3, dtype=[("time", float), ("rim_pos_z", float)])
    sig["time"] = [0.0, 0.005, 0.01]
    sig["rim_pos_z"] = [0.3, float("nan"), 0.3]
    kw["input"] = sig
try:
    fmpy.simulate_fmu(path, **kw)
    error = None
except Exception as exc:
    error = f"{type(exc).__name__}: {exc}"
print("RESULT " + json.dumps({"error": error, "messages": messages}))
"""


@pytest.mark.parametrize("how", ("start", "input"))
@pytest.mark.parametrize("version", VERSIONS)
def test_nan_input_is_an_error_not_a_crash(fmus, version, how):
    proc = subprocess.run([sys.executable, "-c", NAN_SCRIPT, str(fmus[version]), how], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr[-2000:]
    line = [x for x in proc.stdout.splitlines() if x.startswith("RESULT ")][-1]
    result = json.loads(line[len("RESULT "):])
    assert result["error"] and "status 3" in result["error"]
    assert any("rim_pos_z is not a finite number" in m for m in result["messages"]), result["messages"]


def test_cli_export_fmu(tmp_path):
    from helpers import assert_user_error, ftcas
    out = tmp_path / "cli.fmu"
    proc = ftcas("export", "fmu", MODEL, "-o", out, "--fmi", "2", "--segments", "60", "--shapes", "3",
                 "--blocks", "24", "--strips", "8")
    assert proc.returncode == 0, proc.stderr
    assert fmpy.validation.validate_fmu(str(out)) == []
    assert_user_error(ftcas("export", "fmu", tmp_path / "missing.tir", "-o", out))
