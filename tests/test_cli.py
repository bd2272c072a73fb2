"""The ``ftcas`` console script, run as a subprocess: output formats, exit codes, error messages."""
import json
from pathlib import Path

import pytest

from helpers import PNG_MAGIC, ROOT, assert_user_error, ftcas

CHAIN = ROOT / "models" / "examples" / "spring_chain.py"
RING = ROOT / "models" / "examples" / "ring_of_masses.py"


@pytest.mark.parametrize("args", [["--help"], ["inspect", "--help"], ["bench", "--help"],
                                  ["bench", "compile", "--help"], ["bench", "step", "--help"],
                                  ["bench", "tolerance", "--help"], ["demo", "--help"]])
def test_help_exits_0(args):
    proc = ftcas(*args)
    assert proc.returncode == 0, proc.stderr
    assert "usage: ftcas" in proc.stdout


def test_version():
    proc = ftcas("--version")
    assert proc.returncode == 0
    assert proc.stdout.startswith("ftcas ")


def test_no_command_is_a_usage_error():
    proc = ftcas()
    assert proc.returncode == 2
    assert "usage: ftcas" in proc.stderr


def test_inspect_json_chain(tmp_path):
    proc = ftcas("inspect", CHAIN, "--json", cache=tmp_path / "cache")
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)          # exactly one JSON object on stdout
    for key in ("dofs", "states", "algebraic", "inputs", "parameters", "elements", "kernels", "jacobian_size",
                "jacobian_nnz", "jacobian_density", "lu_nnz", "components"):
        assert key in info, key
    n = 10
    assert info["dofs"] == n and info["states"] == 0 and info["algebraic"] == 0 and info["inputs"] == 0
    assert info["jacobian_size"] == n
    # fixed-fixed chain: tridiagonal, n diagonal + 2 (n - 1) neighbour entries
    assert info["jacobian_nnz"] == n + 2 * (n - 1) == 28
    assert info["jacobian_density"] == pytest.approx(28 / n ** 2)
    assert info["lu_nnz"] == 28              # a tridiagonal matrix factors without fill
    assert info["elements"] == n + (n + 1) and info["kernels"] == 2
    # mass m per mass; k, k3, d, length per spring
    assert info["parameters"] == n * 1 + (n + 1) * 4
    comps = {c["name"]: c for c in info["components"]}
    assert comps["mass"]["component"] == "PointMass" and comps["mass"]["count"] == n
    assert comps["spring"]["count"] == n + 1 and comps["spring"]["local"]["dofs"] == 2
    assert "kinetic_energy" in comps["mass"]["outputs"]
    # inspect flattens only: nothing was compiled
    assert not list((tmp_path / "cache").glob("*.so"))


def test_inspect_options_reach_build_system():
    proc = ftcas("inspect", RING, "--json", "--option", "n=12", "-o", "k=1e5")
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    assert info["dofs"] == 12
    assert info["jacobian_nnz"] == 3 * 12    # cyclic tridiagonal
    assert info["options"] == {"n": 12, "k": 1e5}
    # the compiled step assembles each mass with its link to the next in one call; the grounded foundation alone
    assert info["fused"] == [{"name": "segment+link", "members": ["segment", "link"], "count": 12, "unknowns": 2,
                              "jacobian_entries": 4, "outputs_of": []}]


def test_inspect_table():
    proc = ftcas("inspect", CHAIN)
    assert proc.returncode == 0, proc.stderr
    for word in ("PointMass", "SpringDamper", "Jacobian non-zeros", "28", "LU ordering"):
        assert word in proc.stdout


def test_inspect_sparsity_png(tmp_path):
    png = tmp_path / "plots" / "chain.png"
    proc = ftcas("inspect", CHAIN, "--sparsity", png, "--json")
    assert proc.returncode == 0, proc.stderr
    assert png.stat().st_size > 1000
    assert png.read_bytes()[:8] == PNG_MAGIC
    assert json.loads(proc.stdout)["sparsity_png"] == str(png)


def test_missing_model_file():
    proc = ftcas("inspect", ROOT / "no_such_model.py")
    assert_user_error(proc)
    assert "no such model file" in proc.stderr


def test_model_file_without_build_system(tmp_path):
    bad = tmp_path / "empty_model.py"
    bad.write_text("X = 1\n")
    proc = ftcas("inspect", bad)
    assert_user_error(proc)
    assert "build_system" in proc.stderr


def test_model_file_that_raises(tmp_path):
    bad = tmp_path / "broken_model.py"
    bad.write_text("raise RuntimeError('broken on purpose')\n")
    proc = ftcas("inspect", bad)
    assert_user_error(proc)
    assert "broken on purpose" in proc.stderr


@pytest.mark.parametrize("option", ["n=abc", "n", "=3", "no_such_option=1", "n=0", "m=-1"])
def test_bad_option(option):
    proc = ftcas("inspect", CHAIN, "--option", option)
    assert_user_error(proc)


def test_json_error_is_one_object():
    proc = ftcas("inspect", CHAIN, "--json", "--option", "n=abc")
    assert_user_error(proc)
    err = json.loads(proc.stdout)
    assert err["exit_code"] == 2 and "abc" in err["error"]


def test_bad_sparsity_suffix(tmp_path):
    assert_user_error(ftcas("inspect", CHAIN, "--sparsity", tmp_path / "x.txt"))


def test_bad_bench_counts():
    assert_user_error(ftcas("bench", "step", "--counts", "60,x"))
    assert_user_error(ftcas("bench", "--newton-tol", "0"))
    assert_user_error(ftcas("bench", "--duration", "-1"))
    assert_user_error(ftcas("bench", "tolerance", "--tolerances", "1e-6"))         # one is no comparison
    assert_user_error(ftcas("bench", "tolerance", "--tolerances", "1e-6,2"))
    assert_user_error(ftcas("bench", "tolerance", "--tolerances", "1e-6,x"))
    assert_user_error(ftcas("bench", "tolerance", "--duration", "0"))
    assert_user_error(ftcas("bench", "tolerance", "--set", "fast"))


def test_bench_tolerance_json():
    """The tolerance study on the rt set, briefly: one pressed state, two rolling tolerances, the looser one
    cheaper in iterations and within a fraction of a newton of the tighter one's hub forces."""
    proc = ftcas("bench", "tolerance", "--duration", "0.02", "--tolerances", "1e-6,1e-10", "--json", timeout=400)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout)
    assert out["set"] == "rt" and out["reference_tol"] == 1e-10 and out["press_tol"] == 1e-10
    tight, loose = out["rows"]
    assert (tight["newton_tol"], loose["newton_tol"]) == (1e-10, 1e-6)
    assert tight["max_force_diff_n"] == 0.0 and 0.0 <= loose["max_force_diff_n"] < 0.1
    assert loose["newton_per_step"] < tight["newton_per_step"]


def test_demo_mechanism_smoke(tmp_path):
    out = tmp_path / "demo"
    proc = ftcas("demo", "--mechanism", "--json", "--out", out, timeout=300)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    models = {m["model"]: m for m in result["models"]}
    assert set(models) == {"spring_chain", "ring_of_masses"}
    for m in models.values():
        for key in ("unknowns", "jacobian_nnz", "compile_s", "cached", "wall_per_simulated_s", "max_energy_drift"):
            assert key in m, key
        assert m["steps"] == 10_000
        assert m["max_energy_drift"] < 1e-8      # average acceleration: no numerical damping
    assert models["spring_chain"]["unknowns"] == 10 and models["ring_of_masses"]["unknowns"] == 60
    ring = models["ring_of_masses"]["modes"]
    assert ring["lowest_peak_hz"] == pytest.approx(ring["analytic_hz"][0], abs=1.0)
    for path in result["plots"].values():
        data = Path(path).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 1000
    assert {Path(p).name for p in result["plots"].values()} == {"chain_response.png", "ring_spectrum.png",
                                                                 "ring_sparsity.png"}


def test_demo_runs_the_default_tire(tmp_path):
    out = tmp_path / "tire_demo"
    proc = ftcas("demo", "--json", "--out", out, timeout=600)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    tire = result["tire"]
    assert tire["model"].endswith("passenger_205_55R16.tir")
    assert 600 < tire["cornering_stiffness_n_per_deg"] < 1100
    assert 0.08 < tire["footprint_mm"][0] / 1e3 < 0.2
    assert tire["cleat_peak_n"]["fz"] > 100
    assert [p["alpha_deg"] for p in tire["slip"]] == [0.0, 1.0, 2.0, 4.0, 8.0]
    assert all(p["fy_n"] < 0 for p in tire["slip"][1:])
    for path in result["plots"].values():
        data = Path(path).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 1000
    assert {Path(p).name for p in result["plots"].values()} == {"modes.png", "static.png", "footprint.png",
                                                                 "slip.png", "cleat.png"}
